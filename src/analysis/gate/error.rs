//! Why the gate could not judge: a missing, corrupt or old-format baseline, a baseline
//! without an entry for the run's scene and mode, an incomplete run, a bad `alpha` (all exit
//! code 2).

use std::path::PathBuf;

/// Why the gate could not judge (exit code 2). Each message is one line naming the file or
/// the field.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GateError {
    /// Reading or writing a file failed.
    #[error("{path}: {message}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The operation and the OS error.
        message: String,
    },
    /// The baseline file is not valid JSON, lacks a field, or its numbers do not add up.
    #[error("{path}: not a valid baseline: {message}")]
    Corrupt {
        /// The baseline file.
        path: PathBuf,
        /// What is wrong, naming the entry and field (JSON line/column for syntax errors).
        message: String,
    },
    /// The baseline is of the counts-only format 1, which the paired gate cannot judge by.
    #[error("{}: format_version {version} holds only counts, and the paired gate needs each trial's outcome: regenerate it with `grasp-harness check --baseline {} --write` (re-runs every entry with its seed and trials)", .path.display(), .path.display())]
    OldFormat {
        /// The baseline file.
        path: PathBuf,
        /// Its `format_version`.
        version: u32,
    },
    /// The baseline has no entry for this scene and mode.
    #[error("{source_name}: no baseline for {wanted}; it has {available}")]
    NoEntry {
        /// The baseline file (or `baseline` if it was not read from a file).
        source_name: String,
        /// What was asked for: "scene `lying` in mode `dynamic`", "mode `dynamic`".
        wanted: String,
        /// The `scene/mode` pairs it does have, or `no entries`.
        available: String,
    },
    /// The baseline entry or the run cannot be compared (another scene or mode, an
    /// incomplete run, a malformed override or scene text, a bad `alpha`/`min_rate`).
    #[error("{what}: {message}")]
    Invalid {
        /// What is wrong: a field, an argument or a side (`baseline`, `run`).
        what: String,
        /// Why.
        message: String,
    },
}

/// A [`GateError::Invalid`] naming `what` is wrong and why.
pub(crate) fn invalid(what: impl Into<String>, message: impl Into<String>) -> GateError {
    GateError::Invalid {
        what: what.into(),
        message: message.into(),
    }
}
