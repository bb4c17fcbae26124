//! The robot as kinematics: URDF reading, the kinematic model with its collision shapes,
//! and inverse kinematics.

pub mod ik;
pub mod model;
pub mod urdf;
