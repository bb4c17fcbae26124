//! The harness's error type: bad input and I/O failures, each naming where it happened.
//!
//! A failed grasp is never an error (it is an [`crate::outcome::Outcome`]); these are the
//! problems that stop a run before or while it writes, and map to exit code 2. Each variant
//! carries what went wrong (the file, folder, field, joint or value) and has one message;
//! callers match on variants, never on the text.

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
    /// A scene's `extends` chain cannot be resolved.
    #[error("{file}: extends: {problem}")]
    Extends {
        /// The scene file whose `extends` fails.
        file: PathBuf,
        /// Why.
        problem: ExtendsProblem,
    },
    /// A URDF file is missing, malformed, or lacks a link/joint the scene names.
    #[error("{file}: {message}")]
    Urdf {
        /// The URDF file.
        file: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// The scene's home configuration lies outside an arm joint's limits in the URDF.
    #[error("{file}: robot.home[{index}] = {value} is outside joint `{joint}` limits [{lower}, {upper}]{source_note}")]
    HomeOutsideLimits {
        /// The URDF file.
        file: PathBuf,
        /// Index of the arm joint in `robot.home` / `robot.arm_joints`.
        index: usize,
        /// Its home value.
        value: f64,
        /// The joint.
        joint: String,
        /// Its lower limit.
        lower: f64,
        /// Its upper limit.
        upper: f64,
        /// Where the value came from when not `robot.home` radians: `" (robot.home_deg[3] =
        /// 28.6)"` or ``" (group_state `ready` of robot.srdf)"``; else empty.
        source_note: String,
    },
    /// A command-line argument is invalid.
    #[error("argument {arg}: {message}")]
    Arg {
        /// The argument, e.g. `--trials`.
        arg: String,
        /// What was expected.
        message: String,
    },
    /// A value of a `--vary` argument does not load with the scene.
    #[error("argument --vary: `{arg}`: value `{value}` of field `{field}`: {}", .cause.problem())]
    VaryValue {
        /// The `--vary` argument as given.
        arg: String,
        /// The value.
        value: String,
        /// The varied field.
        field: String,
        /// Why the scene does not load with it.
        cause: Box<HarnessError>,
    },
    /// A point of a sweep's grid does not make a run.
    #[error("argument --vary: {args}: the point {point}: {}", .cause.problem())]
    VaryPoint {
        /// The `--vary` arguments as given, space-separated.
        args: String,
        /// The point, `field=value,…`.
        point: String,
        /// Why its run cannot be made.
        cause: Box<HarnessError>,
    },
    /// Reading or writing a file failed.
    #[error("{path}: {op}: {source}")]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// The operation, e.g. `writing`.
        op: String,
        /// The OS error.
        source: std::io::Error,
    },
    /// A file the harness wrote (rows, `run.json`, `progress.json`, …) is corrupt, foreign
    /// or does not fit its run.
    #[error("{file}: {problem}")]
    Corrupt {
        /// The file (or its folder).
        file: PathBuf,
        /// What is wrong with it.
        problem: String,
    },
    /// A run folder already holds a run that the request may not replace.
    #[error("{dir}: already holds {held}; use --resume to continue it (same settings) or --force to start over")]
    HoldsRun {
        /// The folder.
        dir: PathBuf,
        /// What it holds.
        held: HeldRun,
    },
    /// `check` would overwrite a run it did not make.
    #[error("{dir}: already holds a run not made by check; check overwrites only its own runs: use --force or another --out")]
    NotCheckRun {
        /// The folder.
        dir: PathBuf,
    },
    /// `check --run DIR` of a run that is not of its baseline entry's trials (the gate pairs
    /// trial k with trial k).
    #[error("{dir}: seed {seed} and {trials} trials, but baseline {entry} pairs seed {entry_seed} and {entry_trials} trials; run those (check runs them when --run is not given)")]
    NotEntryTrials {
        /// The run folder.
        dir: PathBuf,
        /// Its seed.
        seed: u64,
        /// Its trials.
        trials: u64,
        /// The entry, `scene/mode`.
        entry: String,
        /// The entry's seed.
        entry_seed: u64,
        /// The entry's trials.
        entry_trials: u64,
    },
    /// The scene file a baseline entry was made from is not there to run again.
    #[error("baseline {entry}: scene file {file} not found; run check from the folder the baseline was made in, or give --scene")]
    EntrySceneMissing {
        /// The entry, `scene/mode`.
        entry: String,
        /// Its scene file, as recorded.
        file: PathBuf,
    },
    /// `--resume` of a folder without a readable `run.json`.
    #[error("{dir}: no readable run.json to resume from")]
    NothingToResume {
        /// The folder.
        dir: PathBuf,
    },
    /// `--resume` with settings other than the folder's run.
    #[error("{dir}: holds a run with different settings ({}); --resume needs the same scene, overrides, seed, trials, mode, shard and input files, or use --force to start over", .differences.join(", "))]
    ResumeDiffers {
        /// The folder.
        dir: PathBuf,
        /// What differs, old value first ([`crate::run::settings::RunSettings::differences`]).
        differences: Vec<String>,
    },
    /// A folder is missing, or locked by another process.
    #[error("{dir}: {problem}")]
    Folder {
        /// The folder.
        dir: PathBuf,
        /// Why it cannot be used.
        problem: FolderProblem,
    },
    /// A file a recorded run read is gone or changed since.
    #[error("{file}: {}", if *.gone { "read by the recorded run but missing or unreadable now" } else { "changed since the run was made (SHA-256 differs); the recorded run cannot be continued or reproduced" })]
    InputChanged {
        /// The file, as `run.json` records it.
        file: String,
        /// Gone (or unreadable) rather than changed.
        gone: bool,
    },
    /// The shards given to `merge` (of a run or of a sweep) are not one whole run.
    #[error("{0}")]
    Shards(ShardsProblem),
    /// A sweep folder does not fit what was asked.
    #[error("{dir}: {problem}")]
    Sweep {
        /// The sweep folder (or a value's folder in it).
        dir: PathBuf,
        /// What is wrong.
        problem: SweepProblem,
    },
    /// `replay` computed another row than the recorded one.
    #[error("replay of trial {trial} differs from the recorded row")]
    ReplayDiffers {
        /// The trial.
        trial: u64,
    },
    /// Something the harness does itself failed (threads, serialising, drawing).
    #[error("{what}: {message}")]
    Internal {
        /// What was being done.
        what: String,
        /// The failure.
        message: String,
    },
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

/// What a run folder holds, for the refusal to start another run in it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum HeldRun {
    /// A finished run.
    Finished,
    /// An interrupted run with this many trials written.
    Unfinished {
        /// Trials written.
        trials: u64,
    },
    /// Files of a run whose summary cannot be read.
    Other,
}

impl std::fmt::Display for HeldRun {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            HeldRun::Finished => write!(f, "a finished run"),
            HeldRun::Unfinished { trials } => {
                write!(f, "an unfinished run ({trials} trials written)")
            }
            HeldRun::Other => write!(f, "files of another run"),
        }
    }
}

/// Why a folder cannot be used.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum FolderProblem {
    /// It does not exist.
    #[error("no such run folder")]
    Missing,
    /// It is a file.
    #[error("not a run folder (it is a file)")]
    NotAFolder,
    /// It has no `run.json`.
    #[error("not a run folder of this harness (no run.json)")]
    NoRunJson,
    /// It has no `trials.csv`.
    #[error("the run has no trials.csv")]
    NoRows,
    /// Its `trials.csv` holds only the header.
    #[error("the run has no trials (trials.csv holds only its header)")]
    NoTrials,
    /// Another process holds its lock file.
    #[error("in use by another grasp-harness process (it holds {}); wait for it to finish or use another folder", .lock.display())]
    InUse {
        /// The lock file.
        lock: PathBuf,
    },
    /// It holds one shard of a run where a whole run is needed.
    #[error("holds shard {shard} of a run; only whole runs are judged: merge the shards first")]
    Shard {
        /// The shard, `I/N`.
        shard: String,
    },
    /// A run was asked for in a folder holding a sweep (a folder is one kind).
    #[error("holds a sweep (sweep.json); a run cannot share its folder: use another --out (a sweep's value runs are under its values/)")]
    IsSweep,
    /// `sweep --resume` in a folder holding a run, not a sweep.
    #[error("holds a run (run.json), not a sweep; --resume continues only a sweep: use another --out, or --force to replace the run with the sweep")]
    IsRun,
    /// The folder holds both a run's files and a sweep's.
    #[error("holds both a run (run.json or trials.csv) and a sweep (sweep.json); a folder is one kind: use `sweep --force` to replace both with a sweep, or another folder")]
    Mixed,
    /// A shard to merge is not finished (or not yet started).
    #[error("is not a finished shard ({missing} missing); finish it (--resume) before merging")]
    UnfinishedShard {
        /// The file it lacks.
        missing: String,
    },
    /// `merge --out` names a folder holding a run or a sweep (without `--force`).
    #[error("already holds a {what}; use --force to overwrite")]
    MergeTarget {
        /// `run` or `sweep`.
        what: &'static str,
    },
}

/// Why the shards given to `merge` are not one whole run.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ShardsProblem {
    /// A folder holds a whole run.
    #[error("{}: is not a shard{}", .dir.display(), if *.whole { " (run without --shard)" } else { "" })]
    NotAShard {
        /// The folder.
        dir: PathBuf,
        /// It is the first folder given (the message then says it ran without `--shard`).
        whole: bool,
    },
    /// The same shard twice.
    #[error("shard {shard} given twice: {} and {}", .first.display(), .second.display())]
    Twice {
        /// The shard, `I/N`.
        shard: String,
        /// Its first folder.
        first: PathBuf,
        /// Its second folder.
        second: PathBuf,
    },
    /// Shards not given.
    #[error("missing shard(s): {}{}", .missing.join(", "), and_more(*.more))]
    Missing {
        /// The first missing shards, `I/N`.
        missing: Vec<String>,
        /// How many more are missing than listed.
        more: u64,
    },
    /// A shard of another run.
    #[error("{}: belongs to another run than {} (scene, URDF, input files, overrides, seed, trials, mode or harness version differ)", .dir.display(), .first.display())]
    OtherRun {
        /// The shard's folder.
        dir: PathBuf,
        /// The first shard's folder.
        first: PathBuf,
    },
    /// A shard of a split into another number of parts.
    #[error("{}: shard of {count} parts, others have {others}", .dir.display())]
    Parts {
        /// The shard's folder.
        dir: PathBuf,
        /// Its number of parts.
        count: u64,
        /// The others'.
        others: u64,
    },
    /// A recorded shard that cannot be one (`I >= N` or `N > trials`).
    #[error("{}: shard {shard} of a {trials}-trial run is not a valid shard (need I < N <= trials)", .file.display())]
    Invalid {
        /// Its `run.json`.
        file: PathBuf,
        /// The shard, `I/N`.
        shard: String,
        /// Trials of the run.
        trials: u64,
    },
    /// A sweep folder that is not a shard of the same sweep.
    #[error("{}: {why}; merge needs all shards of one sweep", .dir.display())]
    OtherSweep {
        /// The folder.
        dir: PathBuf,
        /// How it differs.
        why: String,
    },
    /// A shard of a sweep not given.
    #[error(
        "shard {index}/{count} of the sweep is missing; merge needs all {count} shard folders"
    )]
    SweepShardMissing {
        /// The missing shard's index.
        index: u64,
        /// The number of shards.
        count: u64,
    },
}

/// Why a scene's `extends` cannot be resolved.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ExtendsProblem {
    /// `extends` is not a string.
    #[error("expected the parent scene's file name (a string), got a {0}")]
    NotAString(&'static str),
    /// The parent cannot be read.
    #[error("cannot read the parent scene {} ({reason}); it is found relative to this file", .parent.display())]
    Unreadable {
        /// The parent, as this file names it joined to this file's folder.
        parent: PathBuf,
        /// The OS error.
        reason: String,
    },
    /// The scene that extends another has no `name` of its own.
    #[error("a scene that extends another needs its own `name` (name and description are never inherited)")]
    NoName,
    /// The chain comes back to a file it has read.
    #[error("the chain of parents loops: {}", .0.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(" -> "))]
    Cycle(Vec<PathBuf>),
    /// The chain is longer than the bound.
    #[error("more than {0} scenes in the chain of parents")]
    TooLong(usize),
}

/// Why a sweep folder does not fit what was asked.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum SweepProblem {
    /// `--resume` with another definition.
    #[error("holds a sweep with a different definition ({}); --resume needs the same --vary, scene, --set, seed, trials, mode and shard, or use --force to start over", .differences.join(", "))]
    Differs {
        /// What differs, old first.
        differences: Vec<String>,
    },
    /// A fresh sweep in a folder holding a sweep or a run (without `--force`).
    #[error("already holds a {what}; use --resume to continue it (same definition) or --force to start over")]
    Holds {
        /// `sweep` or `run`.
        what: &'static str,
    },
    /// A value's folder holds another run than the value's.
    #[error("holds another run than value {index} of this sweep ({point}); rerun the sweep with --force")]
    ForeignValue {
        /// The value's index.
        index: usize,
        /// The value, `field=value,…`.
        point: String,
    },
    /// The sweep's table cannot be made yet.
    #[error("the sweep is not finished or its runs do not verify ({cause}); finish it with sweep --resume")]
    Unfinished {
        /// Why, as the run machinery said.
        cause: String,
    },
}

/// ` and N more` for `N > 0` more items than a message lists.
fn and_more(n: u64) -> String {
    if n > 0 {
        format!(" and {n} more")
    } else {
        String::new()
    }
}

impl HarnessError {
    /// An I/O error on `path` during `op` (e.g. "writing").
    pub fn io(path: impl Into<PathBuf>, op: &str, err: std::io::Error) -> Self {
        HarnessError::Io {
            path: path.into(),
            op: op.to_string(),
            source: err,
        }
    }

    /// A bad argument.
    pub fn arg(arg: &str, message: impl Into<String>) -> Self {
        HarnessError::Arg {
            arg: arg.to_string(),
            message: message.into(),
        }
    }

    /// A corrupt or foreign file (or folder) and what is wrong with it.
    pub fn corrupt(file: impl Into<PathBuf>, problem: impl Into<String>) -> Self {
        HarnessError::Corrupt {
            file: file.into(),
            problem: problem.into(),
        }
    }

    /// A failure of the harness's own work: what it was doing and the failure.
    pub fn internal(what: impl Into<String>, message: impl std::fmt::Display) -> Self {
        HarnessError::Internal {
            what: what.into(),
            message: message.to_string(),
        }
    }

    /// What went wrong without where: the message of a scene or argument error without its
    /// file or argument, every other error's whole message (for errors that name their own
    /// place, such as [`HarnessError::VaryValue`]).
    pub fn problem(&self) -> String {
        match self {
            HarnessError::Scene { message, .. } | HarnessError::Arg { message, .. } => {
                message.clone()
            }
            other => other.to_string(),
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_say_where_and_what() {
        let held = HarnessError::HoldsRun {
            dir: "out".into(),
            held: HeldRun::Unfinished { trials: 7 },
        };
        assert_eq!(
            held.to_string(),
            "out: already holds an unfinished run (7 trials written); use --resume to continue it (same settings) or --force to start over"
        );
        let missing = HarnessError::Shards(ShardsProblem::Missing {
            missing: vec!["2/3".into()],
            more: 4,
        });
        assert_eq!(missing.to_string(), "missing shard(s): 2/3 and 4 more");
        let scene = HarnessError::Scene {
            file: "s.toml".into(),
            message: "physics.dt: must be a finite number > 0, got 0".into(),
        };
        let vary = HarnessError::VaryValue {
            arg: "physics.dt=0".into(),
            value: "0".into(),
            field: "physics.dt".into(),
            cause: Box::new(scene),
        };
        assert_eq!(
            vary.to_string(),
            "argument --vary: `physics.dt=0`: value `0` of field `physics.dt`: physics.dt: must be a finite number > 0, got 0"
        );
    }
}
