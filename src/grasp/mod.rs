//! The grasp side of a trial, robot-agnostic where it can be: the sampled cylinder, the
//! seed document's candidates, their clearance acceptance, and the candidate search that tries them in order (the
//! seed's "sweep"; [`crate::sweep`] is the parameter sweep of whole runs).

pub mod acceptance;
pub mod candidates;
pub mod preview;
pub mod sampling;
pub mod seed;
