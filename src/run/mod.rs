//! Trials and runs: the CSV record, one trial end to end, the parallel runner with its
//! ordered output, summaries, shards and replay.

pub mod csv;
pub mod files;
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
