//! grasp-harness: tests robot grasps of randomized cylinders in Rapier physics simulation.
//!
//! The data flow of a trial, and the modules in that order (imports run one way, down this
//! list): a scene file ([`scene`], which only aggregates the config types that live beside
//! the code they configure) → a cylinder sampled from (run seed, trial index)
//! ([`grasp::sampling`]) → the seed document's candidates, eqs. 1–10 ([`grasp::seed`]) → IK
//! on the URDF chain ([`robot`]) and parry clearance checks ([`grasp::acceptance`]), tried in
//! order by [`grasp::sweep`] → in dynamic mode, the Rapier world driven by joint motors with
//! parry contact checks ([`sim`], the only modules that name Rapier types, with the
//! nalgebra ↔ glam border in [`geometry`]) → one [`outcome::Outcome`] in a
//! [`run::record::TrialRecord`] ([`run::trial`]) → ordered, interrupt-safe CSV rows and a
//! summary ([`run::runner`]) → statistics, the regression gate and the HTML report
//! ([`analysis`]), and 3-D clips of single trials ([`view`]). A [`sweep`] runs one such run per value of varied scene fields and pairs
//! them trial by trial. [`cli`] turns arguments into these calls.

pub mod analysis;
pub mod cli;
pub mod console;
pub mod error;
pub mod geometry;
pub mod grasp;
pub mod outcome;
pub mod panics;
pub mod robot;
pub mod run;
pub mod scene;
pub mod sim;
pub mod stop;
pub mod sweep;
pub mod validate;
pub mod view;
