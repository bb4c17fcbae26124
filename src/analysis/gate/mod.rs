//! The regression gate: decides whether a build regressed against a committed baseline
//! (`results/baseline.json`) on the same trials, and says why in a few lines.
//!
//! The rule ([`verdict`]): trial k of the baseline and of the new run are the same cylinder
//! (same seed), so the gate pairs them: b trials went success → failure, c failure →
//! success, and a run **regresses** iff the one-sided exact McNemar p = P[Bin(b + c, ½) ≥ b]
//! is < `alpha` (default [`verdict::DEFAULT_ALPHA`] = 0.01), or a floor `min_rate` is given
//! and the new rate is below it. Both comparisons are strict. With `--sequential` the same
//! pairs are judged at looks by a group-sequential design ([`sequential`]) that fails with
//! alpha spending and passes once the loss is bounded below what the gate can see.
//!
//! Parts, in data-flow order: [`baseline`] (the file format: read, write, record a run),
//! [`codes`] (each trial's outcome as a letter), [`diff`] (the settings that changed),
//! [`power`] (what the paired and the unpaired test can see), [`sequential`] (the looks and
//! their boundaries), [`verdict`] (the rule), [`simulate`] (the rule's false-alarm rate and
//! power by simulation), [`text`] (the report), [`error`] (why the gate could not judge;
//! every [`error::GateError`] is an input problem, exit code 2).

pub mod baseline;
pub mod codes;
pub mod diff;
pub mod error;
pub mod power;
pub mod sequential;
pub mod simulate;
pub mod text;
pub mod verdict;
