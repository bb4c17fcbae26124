//! What a folder is — a run (`run.json`, `trials.csv`, `progress.json`) or a sweep
//! (`sweep.json`), never both — and the one check every output file goes through: no
//! command writes over a run's or a sweep's own files, or over a file the run it reads
//! was made from.

use std::path::{Path, PathBuf};

use crate::error::{FolderProblem, HarnessError, Result};
use crate::run::files::{
    RunFolder, CHECK_MARK, LOCK_FILE, PROGRESS_JSON, RUN_JSON, SUMMARY_JSON, TRIALS_CSV,
};
use crate::run::inputs::absolute;
use crate::run::settings::RunSettings;

/// A sweep's definition file in its folder.
pub const SWEEP_JSON: &str = "sweep.json";
/// A sweep's table, one row per value.
pub const SWEEP_CSV: &str = "sweep.csv";

/// The files a run or a sweep owns: no output of any command may replace them.
pub const OWN_FILES: [&str; 8] = [
    TRIALS_CSV,
    RUN_JSON,
    SUMMARY_JSON,
    PROGRESS_JSON,
    SWEEP_JSON,
    SWEEP_CSV,
    LOCK_FILE,
    CHECK_MARK,
];

/// Whether `dir` holds a sweep (a `sweep.json`).
pub fn holds_sweep(dir: &Path) -> bool {
    dir.join(SWEEP_JSON).is_file()
}

/// Refuses a folder holding both a run and a sweep.
pub fn one_kind(dir: &Path) -> Result<()> {
    if holds_sweep(dir) && RunFolder::new(dir).holds_run() {
        return Err(HarnessError::Folder {
            dir: dir.to_path_buf(),
            problem: FolderProblem::Mixed,
        });
    }
    Ok(())
}

/// Refuses to write a run into a folder holding a sweep (whatever `--force` says: a run
/// never replaces a sweep).
pub fn not_a_sweep(dir: &Path) -> Result<()> {
    if holds_sweep(dir) {
        return Err(HarnessError::Folder {
            dir: dir.to_path_buf(),
            problem: FolderProblem::IsSweep,
        });
    }
    Ok(())
}

/// Removes the run files of `dir` (its rows, settings, summary, progress, check mark and
/// the run's report and clips), for a sweep started with `--force` over a run.
pub fn remove_run_files(dir: &Path) -> Result<()> {
    if !RunFolder::new(dir).holds_run() {
        return Ok(());
    }
    for name in [
        TRIALS_CSV,
        RUN_JSON,
        SUMMARY_JSON,
        PROGRESS_JSON,
        CHECK_MARK,
        "report.html",
    ] {
        let p = dir.join(name);
        if p.is_file() {
            std::fs::remove_file(&p).map_err(|e| HarnessError::io(&p, "removing old file", e))?;
        }
    }
    let clips = dir.join("clips");
    if clips.is_dir() {
        std::fs::remove_dir_all(&clips)
            .map_err(|e| HarnessError::io(&clips, "removing old clips", e))?;
    }
    Ok(())
}

/// `path` as the file a write would reach: absolute, every symbolic link followed (also a
/// dangling one), `..` resolved as far as the folders exist.
pub fn resolve(path: &Path) -> PathBuf {
    let mut p = std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf());
    for _ in 0..40 {
        if let Ok(c) = p.canonicalize() {
            return c;
        }
        match std::fs::read_link(&p) {
            Ok(t) => p = p.parent().map_or(t.clone(), |d| d.join(&t)),
            Err(_) => break,
        }
    }
    match (p.parent(), p.file_name()) {
        (Some(d), Some(n)) => d.canonicalize().map_or(p.clone(), |c| c.join(n)),
        _ => p,
    }
}

/// Refuses the output file `path` of argument `arg` when it would replace a run's or a
/// sweep's own file ([`OWN_FILES`] in a folder holding a run or a sweep, or in one of the
/// folders `reads` the command reads), or an input file of the run in one of `reads` (its
/// scene, URDF, meshes). The error names the file and why.
pub fn check_output(arg: &str, path: &Path, reads: &[&Path]) -> Result<()> {
    let target = resolve(path);
    let refuse = |why: String| {
        HarnessError::arg(
            arg,
            format!(
                "{}: {why}; refusing to overwrite it (choose another file)",
                path.display()
            ),
        )
    };
    let via = if target != absolute(path) {
        format!(" (it resolves to {})", target.display())
    } else {
        String::new()
    };
    let name = target.file_name().and_then(|n| n.to_str()).unwrap_or("");
    if let Some(dir) = target.parent() {
        let read = reads.iter().any(|r| resolve(r) == dir);
        let kind = if holds_sweep(dir) {
            Some("sweep")
        } else if RunFolder::new(dir).holds_run() || read {
            Some("run")
        } else {
            None
        };
        if let Some(kind) = kind.filter(|_| OWN_FILES.contains(&name)) {
            return Err(refuse(format!(
                "is the {name} of the {kind} in {}{via}",
                dir.display()
            )));
        }
    }
    for r in reads {
        if resolve(r) == target {
            return Err(refuse(format!(
                "is {}, which this command reads{via}",
                r.display()
            )));
        }
        let Some(text) = small_file(&r.join(RUN_JSON)) else {
            continue;
        };
        let Ok(settings) = serde_json::from_str::<RunSettings>(&text) else {
            continue;
        };
        if let Some(f) = settings
            .inputs
            .iter()
            .find(|f| Path::new(&f.path) == target)
        {
            return Err(refuse(format!(
                "is {}, an input file of the run in {}{via}",
                f.path,
                r.display()
            )));
        }
    }
    Ok(())
}

/// The text of the regular file `path` within [`crate::read::TEXT_LIMIT`] (a device, a
/// folder or a larger file is not read).
fn small_file(path: &Path) -> Option<String> {
    let meta = std::fs::metadata(path).ok()?;
    if !meta.is_file() {
        return None;
    }
    crate::read::text(path).ok()
}
