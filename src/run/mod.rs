//! Trials and runs: the CSV record and the culprit of its outcome, one trial end to end,
//! the run request and a caller's control of it, the parallel runner with its ordered output, the run's identity
//! (`run.json`), summaries, shards and replay, and what keeps a run folder's data whole: its lock, the digest of its rows,
//! their verification and the digests of its inputs; and the `[fault]` a scene may inject
//! on chosen trials to test the regression gate.

pub mod control;
pub mod csv;
pub mod culprit;
pub mod fault;
pub mod files;
pub mod finished;
pub mod inputs;
pub mod kind;
pub mod lock;
pub mod progress;
pub mod record;
pub mod replay;
pub mod request;
pub mod runner;
pub mod settings;
pub mod shards;
pub mod summary;
pub mod trial;
pub mod verify;
