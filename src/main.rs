//! `grasp-harness`: arguments → library call → exit code (0 ok, 1 regression, 2 error, 130 interrupted).

use std::process::ExitCode;

use clap::Parser;
use grasp_harness::cli::Cli;
use grasp_harness::commands::dispatch;
use grasp_harness::console::warn_line;
use grasp_harness::error::HarnessError;

fn main() -> ExitCode {
    match dispatch(Cli::parse()) {
        Ok(code) => code,
        Err(HarnessError::Interrupted { done, total }) => {
            warn_line(&format!(
                "interrupted: {done} of {total} trials written; continue with --resume"
            ));
            ExitCode::from(130)
        }
        Err(e) => {
            warn_line(&format!("error: {e}"));
            ExitCode::from(2)
        }
    }
}
