//! The simulated grasp in Rapier (the only modules that name Rapier types): settings, the
//! prepared arm, the world of one trial, the motion plan, the motor controller, parry
//! contact checks and the step loop that judges the outcome.

pub mod arm;
pub mod articulation;
pub mod contact;
pub mod controller;
pub mod evidence;
pub mod free_space;
pub mod grip;
pub mod motion;
pub mod path;
pub mod robust;
pub mod settings;
pub mod simulate;
pub mod stiction;
pub mod world;
