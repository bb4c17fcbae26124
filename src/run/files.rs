//! The run folder's files: their names (`trials.csv`, `run.json`, `summary.json`,
//! `progress.json`, `.lock`, `.check-run`) and their JSON I/O (reading a harness file, writing one
//! atomically through a temporary file private to this process).

use std::io::Write;
use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::error::{HarnessError, Result};

/// The per-trial rows ([`crate::run::csv`]).
pub const TRIALS_CSV: &str = "trials.csv";
/// The settings that identify the run ([`crate::run::settings::RunSettings`]).
pub const RUN_JSON: &str = "run.json";
/// The counts of the rows written so far ([`crate::run::summary::Summary`]).
pub const SUMMARY_JSON: &str = "summary.json";

/// The recorded extent and digest of `trials.csv` ([`crate::run::progress::Kept`]).
pub const PROGRESS_JSON: &str = "progress.json";
/// Marks a folder whose run `check` made: a later `check` may overwrite it.
pub const CHECK_MARK: &str = ".check-run";
/// The lock file of the folder ([`crate::run::lock::FolderLock`]).
pub const LOCK_FILE: &str = ".lock";

/// The paths of a run folder's files.
#[derive(Debug, Clone)]
pub struct RunFolder {
    /// The folder.
    pub dir: PathBuf,
    /// `trials.csv`.
    pub csv: PathBuf,
    /// `run.json`.
    pub run_json: PathBuf,
    /// `summary.json`.
    pub summary_json: PathBuf,
    /// `progress.json`.
    pub progress_json: PathBuf,
    /// [`CHECK_MARK`].
    pub check_mark: PathBuf,
}

impl RunFolder {
    /// The file paths of the run folder `dir` (nothing is read or created).
    pub fn new(dir: &Path) -> Self {
        RunFolder {
            dir: dir.to_path_buf(),
            csv: dir.join(TRIALS_CSV),
            run_json: dir.join(RUN_JSON),
            summary_json: dir.join(SUMMARY_JSON),
            progress_json: dir.join(PROGRESS_JSON),
            check_mark: dir.join(CHECK_MARK),
        }
    }

    /// Creates the folder (and its parents) if it does not exist.
    pub fn create_dir(&self) -> Result<()> {
        std::fs::create_dir_all(&self.dir)
            .map_err(|e| HarnessError::io(&self.dir, "creating output folder", e))
    }

    /// Whether the folder already holds a run: a `run.json`, `trials.csv` or `progress.json`.
    pub fn holds_run(&self) -> bool {
        self.run_json.exists() || self.csv.exists() || self.progress_json.exists()
    }
}

/// Reads a JSON file written by this harness (run.json, summary.json).
pub fn read_json<T: serde::de::DeserializeOwned>(path: &Path) -> Result<T> {
    let text = crate::read::text(path).map_err(|e| HarnessError::io(path, "reading", e))?;
    serde_json::from_str(&text)
        .map_err(|e| HarnessError::corrupt(path, format!("not a valid file of this harness: {e}")))
}

/// The temporary file `<name>.<pid>.tmp` next to `path`: no two processes share one.
pub fn temp_path(path: &Path) -> PathBuf {
    let mut name = path.file_name().unwrap_or_default().to_os_string();
    name.push(format!(".{}.tmp", std::process::id()));
    path.with_file_name(name)
}

/// Writes `text` to `path` atomically: [`temp_path`], then renamed over the target; an
/// error names `path` and `what` was written (e.g. `writing report`).
pub fn write_text_atomic(path: &Path, text: &str, what: &str) -> Result<()> {
    let tmp = temp_path(path);
    std::fs::write(&tmp, text.as_bytes())
        .and_then(|_| std::fs::rename(&tmp, path))
        .map_err(|e| {
            let _ = std::fs::remove_file(&tmp);
            HarnessError::io(path, what, e)
        })
}

/// Writes `value` as pretty JSON to `path` atomically: [`temp_path`], flushed and synced,
/// then renamed over the target.
pub fn write_json_atomic<T: Serialize>(path: &Path, value: &T) -> Result<()> {
    let tmp = write_json_temp(path, value)?;
    std::fs::rename(&tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        HarnessError::io(path, "writing", e)
    })
}

/// Writes `value` as pretty JSON to [`temp_path`] of `path`, synced, and returns the
/// temporary path (the caller renames it into place or removes it).
pub fn write_json_temp<T: Serialize>(path: &Path, value: &T) -> Result<PathBuf> {
    let tmp = temp_path(path);
    let text = serde_json::to_string_pretty(value)
        .map_err(|e| HarnessError::internal(path.display().to_string(), e))?;
    let write = || -> std::io::Result<()> {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(text.as_bytes())?;
        f.write_all(b"\n")?;
        f.sync_all()
    };
    write().map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        HarnessError::io(path, "writing", e)
    })?;
    Ok(tmp)
}
