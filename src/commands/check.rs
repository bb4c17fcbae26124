//! `check`: the regression gate's command — the run judged (a finished one, or the scene
//! run now with the baseline entry's trials and seed), the verdict printed, or with
//! `--write` the run recorded as the baseline entry.

use std::path::PathBuf;
use std::process::ExitCode;

use crate::analysis::gate::baseline::{Baseline, Entry};
use crate::analysis::gate::counts::Counts;
use crate::analysis::gate::verdict::{check_alpha, check_min_rate, compare};
use crate::analysis::report::page::write_report;
use crate::cli::{default_scene, CheckArgs};
use crate::console::warn_line;
use crate::error::{HarnessError, Result};
use crate::run::files::RunFolder;
use crate::run::finished::finished_run;
use crate::run::lock::FolderLock;
use crate::run::request::{RunOptions, RunRequest};
use crate::run::runner::run_locked;
use crate::scene;

/// `check` as a command: its exit code (0 pass, 1 regression); an interrupted check has no
/// verdict and no `--resume`: a line says so, exit 130.
pub fn check_command(a: &CheckArgs) -> Result<ExitCode> {
    match check(a) {
        Ok(code) => Ok(ExitCode::from(code)),
        Err(HarnessError::Interrupted { done, total }) => {
            warn_line(&format!("interrupted: check stopped after {done} of {total} trials, no verdict; run the check again"));
            Ok(ExitCode::from(130))
        }
        Err(e) => Err(e),
    }
}

/// `check`: returns the exit code (0 pass, 1 regression) or an error (exit 2).
///
/// `--alpha` and `--min-rate` are validated before anything is read or run.
pub fn check(a: &CheckArgs) -> Result<u8> {
    check_alpha(a.alpha).map_err(|m| HarnessError::arg("--alpha", m))?;
    if let Some(r) = a.min_rate {
        check_min_rate(r).map_err(|m| HarnessError::arg("--min-rate", m))?;
    }
    let existing = if a.baseline.exists() {
        Some(Baseline::read(&a.baseline)?)
    } else if a.write {
        None
    } else {
        return Err(HarnessError::io(
            &a.baseline,
            "reading baseline",
            std::io::Error::from(std::io::ErrorKind::NotFound),
        ));
    };
    // The folder stays locked while it is judged: nothing rewrites it under the verdict.
    let (run_dir, _lock) = match &a.run {
        Some(d) => (d.clone(), FolderLock::take_existing(d)?),
        None => check_run_now(a, existing.as_ref())?,
    };
    let (settings, summary) = finished_run(&run_dir)?;
    if a.write {
        let mut b = existing.unwrap_or_default();
        b.upsert(Entry::from_run(&settings, &summary)?);
        b.write(&a.baseline)?;
        crate::console::say_line(&format!(
            "recorded baseline for scene {} ({}): {}/{} successes, seed {}, in {}",
            settings.scene,
            settings.mode.as_str(),
            summary.successes,
            summary.trials,
            settings.seed,
            a.baseline.display()
        ));
        return Ok(0);
    }
    let b = existing.expect("read above");
    let entry = b.entry(&settings.scene, settings.mode.as_str())?;
    let counts = Counts::from_summary(&summary)?;
    let verdict = compare(entry, &counts, a.alpha, a.min_rate)?;
    let changes = entry.changes(&settings)?;
    crate::console::say(&verdict.report(&changes));
    if let Some(file) = &a.report {
        let mut runs: Vec<PathBuf> = a.baseline_run.iter().cloned().collect();
        runs.push(run_dir.clone());
        write_report(&runs, file)?;
        crate::console::say_line(&format!("report: {}", file.display()));
    }
    Ok(verdict.exit_code() as u8)
}

/// The run of a `check` without `--run`: the scene run now with the baseline entry's trial
/// count and seed (or, with `--write`, the given or previous ones). Returns its folder,
/// still locked.
fn check_run_now(a: &CheckArgs, existing: Option<&Baseline>) -> Result<(PathBuf, FolderLock)> {
    let scene_path = a.scene.clone().unwrap_or_else(default_scene);
    let loaded = scene::load(&scene_path, &a.set)?;
    let (trials, seed) = if a.write {
        let entry = existing.and_then(|b| b.entry(&loaded.scene.name, a.mode.as_str()).ok());
        (
            a.trials.or(entry.map(|e| e.trials)).unwrap_or(1000),
            a.seed.or(entry.map(|e| e.seed)).unwrap_or(1),
        )
    } else {
        let b = existing.expect("read by check");
        let e = b.entry(&loaded.scene.name, a.mode.as_str())?;
        (e.trials, e.seed)
    };
    let out = a.out.clone().unwrap_or_else(|| {
        PathBuf::from("results").join(format!("check-{}-{}", loaded.name, a.mode.as_str()))
    });
    let opts = RunOptions {
        trials,
        seed,
        mode: a.mode,
        threads: a.threads,
        out: Some(out.clone()),
        force: true,
        progress: !a.quiet,
        by_check: true,
        ..RunOptions::default()
    };
    let req = RunRequest::new(loaded, opts)?;
    let lock = FolderLock::take(&out)?;
    let folder = RunFolder::new(&out);
    if folder.holds_run() && !folder.check_mark.exists() && !a.force {
        return Err(HarnessError::NotCheckRun { dir: out.clone() });
    }
    run_locked(&req, &lock)?;
    Ok((out, lock))
}
