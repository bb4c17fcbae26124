//! Trials and runs: the CSV record and the culprit of its outcome, one trial end to end, the parallel runner with its
//! ordered output, summaries, shards and replay, and what keeps a run folder's data whole:
//! its lock, the digest of its rows, their verification and the digests of its inputs.

pub mod csv;
pub mod culprit;
pub mod files;
pub mod finished;
pub mod inputs;
pub mod lock;
pub mod progress;
pub mod record;
pub mod replay;
pub mod runner;
pub mod shards;
pub mod summary;
pub mod trial;
pub mod verify;
