//! The robot as kinematics: URDF reading and value checks, the kinematic model with its collision shapes,
//! and inverse kinematics.

pub mod gripper;
pub mod ik;
pub mod model;
pub mod urdf;
pub mod urdf_values;
