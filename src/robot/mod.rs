//! The robot as kinematics: URDF reading and value checks, the kinematic model with its collision shapes,
//! inverse kinematics, and the inspection of a loaded robot (as text and as data).

pub mod facts;
pub mod grasp_frame;
pub mod gripper;
pub mod ik;
pub mod inspect;
pub mod model;
pub mod names;
pub mod srdf;
pub mod tcp_check;
pub mod urdf;
pub mod urdf_values;
pub mod width;
