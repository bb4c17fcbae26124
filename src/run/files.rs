//! The run folder's files: their names (`trials.csv`, `run.json`, `summary.json`) and
//! their JSON I/O (reading a harness file, writing one atomically).

use std::io::Write;
use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::error::{HarnessError, Result};

/// The per-trial rows ([`crate::run::csv`]).
pub const TRIALS_CSV: &str = "trials.csv";
/// The settings that identify the run ([`crate::run::runner::RunSettings`]).
pub const RUN_JSON: &str = "run.json";
/// The counts of the rows written so far ([`crate::run::summary::Summary`]).
pub const SUMMARY_JSON: &str = "summary.json";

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
}

impl RunFolder {
    /// The file paths of the run folder `dir` (nothing is read or created).
    pub fn new(dir: &Path) -> Self {
        RunFolder {
            dir: dir.to_path_buf(),
            csv: dir.join(TRIALS_CSV),
            run_json: dir.join(RUN_JSON),
            summary_json: dir.join(SUMMARY_JSON),
        }
    }

    /// Creates the folder (and its parents) if it does not exist.
    pub fn create_dir(&self) -> Result<()> {
        std::fs::create_dir_all(&self.dir)
            .map_err(|e| HarnessError::io(&self.dir, "creating output folder", e))
    }

    /// Whether the folder already holds a run: a `run.json` or a `trials.csv`.
    pub fn holds_run(&self) -> bool {
        self.run_json.exists() || self.csv.exists()
    }
}

/// Reads a JSON file written by this harness (run.json, summary.json).
pub fn read_json<T: serde::de::DeserializeOwned>(path: &Path) -> Result<T> {
    let text = std::fs::read_to_string(path).map_err(|e| HarnessError::io(path, "reading", e))?;
    serde_json::from_str(&text).map_err(|e| {
        HarnessError::Run(format!(
            "{}: not a valid file of this harness: {e}",
            path.display()
        ))
    })
}

/// Writes `value` as pretty JSON to `path` atomically: a temporary file in the same folder,
/// flushed and synced, then renamed over the target.
pub fn write_json_atomic<T: Serialize>(path: &Path, value: &T) -> Result<()> {
    let tmp = path.with_extension("json.tmp");
    let text = serde_json::to_string_pretty(value)
        .map_err(|e| HarnessError::Run(format!("{}: {e}", path.display())))?;
    let write = || -> std::io::Result<()> {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(text.as_bytes())?;
        f.write_all(b"\n")?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    };
    write().map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        HarnessError::io(path, "writing", e)
    })
}
