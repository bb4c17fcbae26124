//! Parameter sweeps (`grasp-harness sweep`): one scene field (or a grid of several) varied
//! over values, each value a normal run folder made by [`crate::run`], all with the same
//! seed so that trial k of every value samples the same cylinder (common random numbers),
//! then a table of the values paired trial by trial against a reference, and its page.
//!
//! Modules, in data-flow order (imports point one way, down this list; `sweep` uses `run`
//! and `analysis`, and neither of them uses `sweep`): [`values`] (`--vary` parsing) →
//! [`definition`] (`sweep.json`, the grid's points and their folders) → [`runner`] (the
//! runs, resume) → [`table`] (`sweep.csv`, McNemar pairing) → [`merge`] (the shards of a
//! sweep) → [`page`] (the sweep's `report.html`).

pub mod definition;
pub mod merge;
pub mod page;
pub mod runner;
pub mod table;
pub mod values;
