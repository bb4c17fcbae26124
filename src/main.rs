//! `grasp-harness`: arguments → library call → exit code (0 ok, 1 regression, 2 error, 130 interrupted).

use std::process::ExitCode;

use clap::Parser;
use grasp_harness::cli::{self, Cli, Command};
use grasp_harness::error::HarnessError;

fn main() -> ExitCode {
    let args = Cli::parse();
    match dispatch(args) {
        Ok(code) => code,
        Err(HarnessError::Interrupted { done, total }) => {
            eprintln!("interrupted: {done} of {total} trials written; continue with --resume");
            ExitCode::from(130)
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}

fn dispatch(args: Cli) -> Result<ExitCode, HarnessError> {
    match args.command {
        Some(Command::Pose(p)) => {
            println!("{}", cli::pose_json(&p)?);
            Ok(ExitCode::SUCCESS)
        }
        Some(Command::Run(r)) => run(&r),
        Some(Command::Check(c)) => Ok(ExitCode::from(cli::check(&c)?)),
        Some(Command::Report(r)) => {
            let path = cli::report(&r)?;
            println!("wrote {}", path.display());
            Ok(ExitCode::SUCCESS)
        }
        Some(Command::Merge(m)) => {
            let summary = grasp_harness::run::shards::merge(&m.out, &m.shards, m.force)?;
            print!("{}", summary.human());
            println!("wrote {}", m.out.join("trials.csv").display());
            Ok(ExitCode::SUCCESS)
        }
        Some(Command::Replay(r)) => {
            let rep = grasp_harness::run::replay::replay(&r.run, r.trial, r.trajectory.as_deref())?;
            print!("{}", rep.text);
            if rep.reproduced {
                Ok(ExitCode::SUCCESS)
            } else {
                Err(HarnessError::Run(format!(
                    "replay of trial {} differs from the recorded row",
                    r.trial
                )))
            }
        }
        None => run(&args.run),
    }
}

fn run(r: &cli::RunArgs) -> Result<ExitCode, HarnessError> {
    let (cfg, ctx) = cli::prepare_run(r)?;
    let _ = grasp_harness::run::runner::interrupt_flag();
    let result = grasp_harness::run::runner::run(&cfg, &ctx);
    let summary_path = cfg.out.join("summary.json");
    let summary = match result {
        Ok(summary) => summary,
        Err(e @ HarnessError::Interrupted { .. }) => {
            // The finished trials are written: report what is there, then say interrupted.
            if r.report {
                match cli::run_report(&cfg.out) {
                    Ok(path) => eprintln!("wrote {} (of the trials written)", path.display()),
                    Err(re) => eprintln!("error: no report: {re}"),
                }
            }
            return Err(e);
        }
        Err(e) => return Err(e),
    };
    print!("{}", summary.human());
    println!(
        "wrote {} and {}",
        cfg.out.join("trials.csv").display(),
        summary_path.display()
    );
    if r.report {
        println!("wrote {}", cli::run_report(&cfg.out)?.display());
    }
    Ok(ExitCode::SUCCESS)
}
