//! The regression gate: decides whether a run's success rate regressed against a committed
//! baseline (`results/baseline.json`), and says why in a few lines.
//!
//! The rule ([`verdict::compare`]): a run **regresses** iff the one-sided Fisher exact test of
//! "new success probability < baseline's" gives `p < alpha` (default
//! [`verdict::DEFAULT_ALPHA`] = 0.01), or a floor `min_rate` is given and
//! `new_rate < min_rate`. Both comparisons are strict: `p == alpha` or `new_rate == min_rate`
//! passes.
//!
//! Parts, in data-flow order: [`baseline`] (the file format: read, write, record a run),
//! [`counts`] (the trial counts one side brings), [`diff`] (the settings that changed),
//! [`power`] (what a paired and an unpaired test can see), [`sequential`] (a group-sequential
//! design on paired trials), [`simulate`] (their decisions by simulation), [`verdict`] (the
//! rule), [`text`] (the verdict's report), [`error`] (why the gate could not judge; every
//! [`error::GateError`] is an input problem, exit code 2).

pub mod baseline;
pub mod counts;
pub mod diff;
pub mod error;
pub mod power;
pub mod sequential;
pub mod simulate;
pub mod text;
pub mod verdict;
