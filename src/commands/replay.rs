//! `replay`: one trial re-run from its run's `run.json`, its account on stdout, and with
//! `--trajectory` its steps as CSV, with `--view` its 3-D clip.

use std::process::ExitCode;

use crate::cli::ReplayArgs;
use crate::console::{say, say_line};
use crate::error::{HarnessError, Result};
use crate::run::kind::{check_output, one_kind};
use crate::view::clips::{check_clip_path, write_replayed};

/// `replay` as a command: exit 0 when the replay reproduces the recorded row (the clip, if
/// asked for, is written either way), else the error that says it differs.
pub fn replay_command(r: &ReplayArgs) -> Result<ExitCode> {
    // An output that may not be written is refused before the trial is replayed.
    one_kind(&r.run)?;
    if let Some(path) = &r.trajectory {
        check_output("--trajectory", path, &[&r.run])?;
    }
    if let Some(path) = &r.view {
        check_clip_path(&r.run, path)?;
    }
    let rep =
        crate::run::replay::replay(&r.run, r.trial, r.trajectory.as_deref(), r.view.is_some())?;
    say(&rep.text);
    if let Some(path) = &r.view {
        let c = write_replayed(&rep, &r.run, r.trial, path)?;
        say_line(&format!(
            "clip: {} bytes written to {} in {:.2} s",
            c.bytes,
            path.display(),
            c.seconds
        ));
    }
    if rep.reproduced {
        Ok(ExitCode::SUCCESS)
    } else {
        Err(HarnessError::ReplayDiffers { trial: r.trial })
    }
}
