//! One writer per run folder: an OS file lock on `DIR/.lock`, held while a command reads
//! or writes the folder, so a second process is refused before it inspects or deletes
//! anything.

use std::fs::{File, OpenOptions, TryLockError};
use std::path::Path;

use crate::error::{FolderProblem, HarnessError, Result};
use crate::run::files::LOCK_FILE;

/// The held lock of one run folder; released when dropped (or when the process dies).
#[derive(Debug)]
pub struct FolderLock {
    _file: File,
}

impl FolderLock {
    /// Creates `dir` if absent and takes its lock ([`FolderLock::take_existing`]).
    pub fn take(dir: &Path) -> Result<FolderLock> {
        std::fs::create_dir_all(dir)
            .map_err(|e| HarnessError::io(dir, "creating output folder", e))?;
        Self::take_existing(dir)
    }

    /// Takes the locks of the existing folders `dirs` ([`FolderLock::take_existing`]),
    /// each folder once however often it is named (naming one twice is for the caller to
    /// refuse, by its own message).
    pub fn take_all(dirs: &[std::path::PathBuf]) -> Result<Vec<FolderLock>> {
        let mut seen = std::collections::HashSet::new();
        dirs.iter()
            .filter(|d| seen.insert(std::fs::canonicalize(d).unwrap_or_else(|_| d.to_path_buf())))
            .map(|d| Self::take_existing(d))
            .collect()
    }

    /// Takes the lock of the existing folder `dir` without waiting; a missing folder, or one
    /// locked by another process, is an error naming it.
    pub fn take_existing(dir: &Path) -> Result<FolderLock> {
        if !dir.is_dir() {
            return Err(HarnessError::Folder {
                dir: dir.to_path_buf(),
                problem: FolderProblem::Missing,
            });
        }
        let path = dir.join(LOCK_FILE);
        let file = OpenOptions::new()
            .create(true)
            .truncate(false)
            .write(true)
            .open(&path)
            .map_err(|e| HarnessError::io(&path, "opening lock file", e))?;
        match file.try_lock() {
            Ok(()) => Ok(FolderLock { _file: file }),
            Err(TryLockError::WouldBlock) => Err(HarnessError::Folder {
                dir: dir.to_path_buf(),
                problem: FolderProblem::InUse { lock: path },
            }),
            Err(TryLockError::Error(e)) => Err(HarnessError::io(&path, "locking", e)),
        }
    }
}
