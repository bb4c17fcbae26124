#![warn(missing_docs)]
//! grasp-harness: tests robot grasps of randomized cylinders in Rapier physics simulation.
//!
//! The data flow of a trial: a scene file ([`scene`], which only aggregates the config
//! types that live beside the code they configure) → a cylinder sampled from (run seed,
//! trial index) ([`grasp::sampling`]) → the seed document's candidates, eqs. 1–10
//! ([`grasp::seed`]) → IK on the URDF chain ([`robot`]) and parry clearance checks
//! ([`grasp::acceptance`]), tried in order by [`grasp::candidates`] → in dynamic mode, the Rapier
//! world driven by joint motors with parry contact checks ([`sim`], the only modules that
//! name Rapier types, with the nalgebra ↔ glam border in [`geometry`]) → one
//! [`outcome::Outcome`] in a [`run::record::TrialRecord`] ([`run::trial`]).
//!
//! The data flow of a run: a [`run::request::RunRequest`] (a loaded scene and
//! [`run::request::RunOptions`]) → ordered, interrupt-safe CSV rows, `run.json` and a
//! summary ([`run::runner`]) → the regression gate and the HTML report ([`analysis`]), and
//! 3-D clips of single trials with the culprit of their outcome named ([`view`],
//! [`run::culprit`]). A [`sweep`] runs one such run per value of varied scene fields and
//! pairs them trial by trial, and `check` ([`commands::check`]) reruns a baseline's trials
//! and pairs them the same way ([`analysis::gate`], the regression gate). [`cli`] turns
//! arguments into options and requests, [`commands`] runs the subcommands, and `main` maps
//! their result to an exit code.
//!
//! Imports follow these flows: no module imports one that imports it back
//! (`python3 ../shared/tools/modgraph.py src` lists cycles). Two leaves sit in later
//! folders: the statistics ([`analysis::stats`], which the run summary uses for its Wilson
//! interval) and the gate's error type, which [`error`] wraps; [`error`], [`validate`],
//! [`stop`], [`panics`] and [`console`] serve every stage.
//!
//! A run from code (the command line's `grasp-harness --trials 20 --mode kinematic`):
//!
//! ```
//! use grasp_harness::run::record::Mode;
//! use grasp_harness::run::request::{RunOptions, RunRequest};
//!
//! let scene = grasp_harness::scene::load("scenes/default.toml".as_ref(), &[])?;
//! let options = RunOptions {
//!     trials: 20,
//!     mode: Mode::Kinematic,
//!     out: Some(std::env::temp_dir().join("grasp-harness-doc-lib")),
//!     force: true,
//!     ..RunOptions::default()
//! };
//! let summary = grasp_harness::run::runner::run(&RunRequest::new(scene, options)?)?;
//! assert_eq!(summary.trials, 20);
//! println!("{}", summary.human());
//! # Ok::<(), grasp_harness::error::HarnessError>(())
//! ```

pub mod analysis;
pub mod cli;
pub mod commands;
pub mod console;
pub mod error;
pub mod geometry;
pub mod grasp;
pub mod outcome;
pub mod panics;
pub mod read;
pub mod robot;
pub mod run;
pub mod scene;
pub mod sim;
pub mod stop;
pub mod sweep;
pub mod validate;
pub mod view;
