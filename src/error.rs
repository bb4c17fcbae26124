//! The harness's error type: bad input and I/O failures, each naming where it happened.
//!
//! A failed grasp is never an error (it is an [`crate::outcome::Outcome`]); these are the
//! problems that stop a run before or while it writes, and map to exit code 2.

use std::path::PathBuf;

/// Everything that can stop the harness, with enough context to fix it from one line.
#[derive(Debug, thiserror::Error)]
pub enum HarnessError {
    /// A scene file (or a `--set` override) is malformed or impossible.
    #[error("{file}: {message}")]
    Scene {
        /// The scene file.
        file: PathBuf,
        /// What is wrong, naming the field (and line/column for syntax errors).
        message: String,
    },
    /// A URDF file is missing, malformed, or lacks a link/joint the scene names.
    #[error("{file}: {message}")]
    Urdf {
        /// The URDF file.
        file: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// A command-line argument is invalid.
    #[error("argument {arg}: {message}")]
    Arg {
        /// The argument, e.g. `--trials`.
        arg: String,
        /// What was expected.
        message: String,
    },
    /// Reading or writing a file failed.
    #[error("{path}: {message}")]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// The operation and the OS error.
        message: String,
    },
    /// An existing run folder, baseline or CSV does not fit what was asked.
    #[error("{0}")]
    Run(String),
    /// The regression gate could not judge (corrupt baseline, no entry, bad run).
    #[error(transparent)]
    Gate(#[from] crate::analysis::gate::error::GateError),
    /// The run was interrupted (SIGINT/SIGTERM) after writing the finished trials.
    #[error(
        "interrupted after {done} of {total} trials; finished rows and summary.json were written"
    )]
    Interrupted {
        /// Trials completed and written.
        done: u64,
        /// Trials requested.
        total: u64,
    },
}

impl HarnessError {
    /// An I/O error on `path` during `op` (e.g. "writing").
    pub fn io(path: impl Into<PathBuf>, op: &str, err: std::io::Error) -> Self {
        HarnessError::Io {
            path: path.into(),
            message: format!("{op}: {err}"),
        }
    }

    /// A bad argument.
    pub fn arg(arg: &str, message: impl Into<String>) -> Self {
        HarnessError::Arg {
            arg: arg.to_string(),
            message: message.into(),
        }
    }
}

/// Result alias used across the crate.
pub type Result<T, E = HarnessError> = std::result::Result<T, E>;

/// A parser's message on one line (toml's and urdf-rs's messages can span several): its
/// non-empty lines, trimmed, joined by `; `.
pub fn one_line(s: &str) -> String {
    s.split('\n')
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect::<Vec<_>>()
        .join("; ")
}
