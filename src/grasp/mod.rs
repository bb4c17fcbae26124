//! The grasp side of a trial, robot-agnostic where it can be: the sampled cylinder, the
//! seed document's candidates, their clearance acceptance, and the sweep that tries them.

pub mod acceptance;
pub mod sampling;
pub mod seed;
pub mod sweep;
