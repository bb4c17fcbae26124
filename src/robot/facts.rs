//! The `robot` report as data ([`RobotFacts`]): what the command prints, in SI units and
//! radians, with the problems and warnings, serializable for a library caller (the Python
//! package's `robot()` returns it as a dict). Filled by [`crate::robot::inspect`].

use serde::Serialize;

/// Everything the `robot` report states about a loaded robot.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct RobotFacts {
    /// Arm joints (degrees of freedom).
    pub dof: usize,
    /// The chain from base to TCP, one entry per link.
    pub chain: Vec<ChainLink>,
    /// The TCP's link and its offset in that link's frame (metres).
    pub tcp_link: String,
    /// TCP offset in `tcp_link`'s frame, metres.
    pub tcp_offset: [f64; 3],
    /// The TCP pose at home.
    pub home_tcp: Pose,
    /// The gripper: drive, followers, pads and widths.
    pub gripper: GripperFacts,
    /// Collision shapes of every link that has any.
    pub colliders: Vec<LinkColliders>,
    /// Self-collision pairs checked.
    pub self_pairs_checked: usize,
    /// Gripper pairs skipped (they touch somewhere in the gripper's range).
    pub skipped_pairs: Vec<[String; 2]>,
    /// Pairs `robot.srdf` disables.
    pub srdf_pairs: Vec<[String; 2]>,
    /// Checked pairs closer than `acceptance.margin` at home with the gripper open.
    pub home_contacts: Vec<[String; 2]>,
    /// Every problem, one line each (the command's `problem:` lines; it exits 2 if any).
    pub problems: Vec<String>,
    /// Warnings (of a preview), one line each.
    pub warnings: Vec<String>,
}

/// One link of the chain and the joint that moves it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ChainLink {
    /// Link name.
    pub link: String,
    /// Its joint's name (`None` for the root).
    pub joint: Option<String>,
    /// `fixed`, `revolute` or `prismatic`, as the model moves it.
    pub kind: String,
    /// 0-based arm joint index, if an arm joint drives it.
    pub arm_joint: Option<usize>,
    /// Joint axis (unit vector) of a moving joint.
    pub axis: Option<[f64; 3]>,
    /// [lower, upper] limits of an arm joint (rad or m).
    pub limits: Option<[f64; 2]>,
    /// Home value of an arm joint (rad or m).
    pub home: Option<f64>,
}

/// A pose: position (m), z-axis direction, URDF roll-pitch-yaw (rad).
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct Pose {
    /// Position, metres.
    pub position: [f64; 3],
    /// The frame's z-axis in world coordinates.
    pub z_axis: [f64; 3],
    /// Roll, pitch, yaw, radians.
    pub rpy: [f64; 3],
}

/// The gripper as the report states it.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct GripperFacts {
    /// The drive joint's name.
    pub drive: String,
    /// Its kind (`revolute` or `prismatic`).
    pub kind: String,
    /// Drive value when open (rad or m).
    pub open: f64,
    /// Drive value when closed (rad or m).
    pub closed: f64,
    /// The drive's [lower, upper] limits.
    pub limits: [f64; 2],
    /// Followers: value = multiplier × drive + offset.
    pub followers: Vec<Follower>,
    /// The two pad links.
    pub pads: [String; 2],
    /// Pad-to-pad width open, metres.
    pub open_width: f64,
    /// Pad-to-pad width closed, metres.
    pub closed_width: f64,
    /// The TCP's projection onto the pad-centre line (0 at the first pad, 1 at the second).
    pub tcp_along: f64,
    /// The TCP's distance from that line, metres.
    pub tcp_off_line: f64,
}

/// A joint that follows the gripper's drive.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Follower {
    /// Joint name.
    pub name: String,
    /// `revolute` or `prismatic`.
    pub kind: String,
    /// Mimic multiplier.
    pub multiplier: f64,
    /// Mimic offset.
    pub offset: f64,
}

/// The collision shapes of one link.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LinkColliders {
    /// Link name.
    pub link: String,
    /// Number of shapes.
    pub shapes: usize,
    /// Counts by kind, e.g. "2 cuboid, 1 capsule".
    pub kinds: String,
}
