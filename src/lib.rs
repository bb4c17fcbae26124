//! grasp-harness: tests robot grasps of randomized cylinders in Rapier physics simulation.
//!
//! Data flow: a scene file ([`scene`]) → a cylinder sampled per trial from (run seed, trial
//! index) ([`sampling`]) → the seed document's candidate sweep, eqs. 1–10 ([`grasp`]) → IK on
//! the URDF chain ([`robot`], [`ik`]) and parry clearance checks ([`acceptance`]) → in dynamic
//! mode, a Rapier world driven by joint motors with parry contact checks → a
//! [`trial::TrialRecord`] with one [`trial::Outcome`] → CSV rows and a summary ([`report`]),
//! run in parallel with ordered, interrupt-safe output ([`runner`]).

pub mod acceptance;
pub mod analysis;
pub mod cli;
pub mod contact;
pub mod controller;
pub mod convert;
pub mod dynamic_trial;
pub mod dynamics;
pub mod error;
pub mod grasp;
pub mod ik;
pub mod replay;
pub mod report;
pub mod robot;
pub mod runner;
pub mod sampling;
pub mod scene;
pub mod shards;
pub mod trial;
pub mod world;
