//! The robot model: the one parsed and checked description of the robot (URDF plus the
//! scene's robot section) that kinematics, clearance checks and the physics arm all use.
//!
//! It holds the chain from base to TCP, joint kinds, limits and efforts, the fingers, the
//! collision shapes of every link, and each link's and driven joint's URDF index. Kinematics
//! are f64 nalgebra from urdf-rs directly; collision shapes come from rapier3d-urdf via
//! [`crate::geometry::urdf_link_shapes`] (so clearance checks and physics see the same
//! geometry). All checks of names, types and values happen here, in
//! [`RobotModel::from_urdf`]; later steps (e.g. [`crate::sim::arm::PreparedArm`]) trust it.

use std::path::{Path, PathBuf};

use nalgebra::{Isometry3, Translation3, Unit, UnitQuaternion, Vector3};
use parry3d::math::Pose;
use parry3d::shape::SharedShape;

use crate::error::{HarnessError, Result};
use crate::geometry::{element_shapes, MeshCollision};
use crate::robot::gripper::{attach, mimic_relations, GripperConfig, Mimic};
use crate::robot::names;
use crate::robot::srdf::Srdf;
use crate::robot::urdf::{read_urdf_with, urdf_err, UrdfIndex};
use crate::validate::finite;
use serde::{Deserialize, Serialize};

/// The robot description: which URDF, which joints move, where the TCP is.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotConfig {
    /// URDF path, relative to the scene file's folder.
    pub urdf: PathBuf,
    /// Arm joint names in chain order (the IK variables).
    pub arm_joints: Vec<String>,
    /// The link the TCP is attached to (with a separate gripper URDF, a gripper link is
    /// named with `gripper.prefix`, e.g. `gripper_base_link`).
    pub tcp_link: String,
    /// TCP offset in `tcp_link`'s frame, metres (e.g. [0, 0, 0.105] for the Panda hand).
    #[serde(default)]
    pub tcp_offset: [f64; 3],
    /// TCP rotation in `tcp_link`'s frame, URDF roll-pitch-yaw, radians: where the tool
    /// frame is not z-forward, this turns it so that the TCP's z points at the object.
    #[serde(default)]
    pub tcp_rpy: [f64; 3],
    /// The arm's base (its URDF root) in the world: translation, metres.
    #[serde(default)]
    pub base_xyz: [f64; 3],
    /// ... and rotation, URDF roll-pitch-yaw, radians.
    #[serde(default)]
    pub base_rpy: [f64; 3],
    /// Home configuration of the arm joints: radians (`[0.0, -0.785, ...]`), or the name of
    /// a `group_state` of `robot.srdf` (`"ready"`). Give it or `home_deg`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub home: Option<Home>,
    /// Home configuration in degrees (a prismatic arm joint's value in metres), instead of
    /// `home`. Optional. Default: none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub home_deg: Option<Vec<f64>>,
    /// A MoveIt SRDF beside the URDF, relative to the scene file: its `disable_collisions`
    /// pairs are not checked for self-collision (`robot` lists them) and its `group_state`
    /// poses can be named as `home`. Optional. Default: none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub srdf: Option<PathBuf>,
    /// Extra folders searched for `package://NAME/...` mesh URIs (after the URDF's folder
    /// and its ancestors), relative to the scene file's folder. Optional, default none.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub package_paths: Vec<PathBuf>,
    /// How collision meshes become shapes, for clearance checks and physics alike.
    /// Optional, default `convex_hull`.
    #[serde(default, skip_serializing_if = "MeshCollision::is_default")]
    pub mesh_collision: MeshCollision,
}

impl RobotConfig {
    /// Checks the scene's robot section on its own (counts, finite values, no name used
    /// twice); the names are checked against the URDF when it is loaded. Messages name
    /// `robot.*`.
    pub fn validate(&self) -> std::result::Result<(), String> {
        if self.arm_joints.is_empty() {
            return Err("robot.arm_joints: must name at least one joint".into());
        }
        let (field, values) = match (&self.home, &self.home_deg) {
            (Some(_), Some(_)) => {
                return Err("robot.home and robot.home_deg: give one of them, not both".into())
            }
            (None, None) => return Err(
                "robot.home: missing (radians, `home = [...]`; degrees, `home_deg = [...]`; or an SRDF group_state, `home = \"ready\"` with robot.srdf)".into(),
            ),
            (Some(Home::Named(n)), None) => {
                if self.srdf.is_none() {
                    return Err(format!(
                        "robot.home = \"{n}\" names an SRDF group_state, but robot.srdf is not set"
                    ));
                }
                ("home", None)
            }
            (Some(Home::Radians(v)), None) => ("home", Some(v)),
            (None, Some(v)) => ("home_deg", Some(v)),
        };
        if let Some(values) = values {
            if values.len() != self.arm_joints.len() {
                return Err(format!(
                    "robot.{field}: expected {} values (one per arm joint), got {}",
                    self.arm_joints.len(),
                    values.len()
                ));
            }
            for (i, q) in values.iter().enumerate() {
                finite(&format!("robot.{field}[{i}]"), *q)?;
            }
        }
        let mut seen = std::collections::HashSet::new();
        if let Some(n) = self.arm_joints.iter().find(|n| !seen.insert(n.as_str())) {
            return Err(format!("robot.arm_joints: joint `{n}` is named twice"));
        }
        for (field, v) in [
            ("tcp_offset", &self.tcp_offset),
            ("tcp_rpy", &self.tcp_rpy),
            ("base_xyz", &self.base_xyz),
            ("base_rpy", &self.base_rpy),
        ] {
            for (i, x) in v.iter().enumerate() {
                finite(&format!("robot.{field}[{i}]"), *x)?;
            }
        }
        Ok(())
    }

    /// The base pose, or None when it is the identity (the URDF root at the world origin).
    pub fn base_pose(&self) -> Option<Isometry3<f64>> {
        (self.base_xyz != [0.0; 3] || self.base_rpy != [0.0; 3])
            .then(|| xyz_rpy(&self.base_xyz, &self.base_rpy))
    }
}

/// `robot.home`: radians, one per arm joint, or the name of an SRDF `group_state`.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(untagged)]
pub enum Home {
    /// Radians (metres for a prismatic arm joint), in `robot.arm_joints` order.
    Radians(Vec<f64>),
    /// A `group_state` of `robot.srdf`.
    Named(String),
}

impl From<Vec<f64>> for Home {
    fn from(v: Vec<f64>) -> Self {
        Home::Radians(v)
    }
}

impl<'de> Deserialize<'de> for Home {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        struct V;
        impl<'de> serde::de::Visitor<'de> for V {
            type Value = Home;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str(
                    "an array of radians, one per arm joint, or the name of an SRDF group_state",
                )
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> std::result::Result<Home, E> {
                Ok(Home::Named(v.to_string()))
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(
                self,
                mut seq: A,
            ) -> std::result::Result<Home, A::Error> {
                let mut v = Vec::new();
                while let Some(x) = seq.next_element::<f64>()? {
                    v.push(x);
                }
                Ok(Home::Radians(v))
            }
        }
        d.deserialize_any(V)
    }
}

/// The isometry of a URDF-style translation and roll-pitch-yaw. URDF rpy is fixed-axis
/// roll-pitch-yaw: R = Rz(yaw) Ry(pitch) Rx(roll).
pub fn xyz_rpy(xyz: &[f64; 3], rpy: &[f64; 3]) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(xyz[0], xyz[1], xyz[2]),
        UnitQuaternion::from_euler_angles(rpy[0], rpy[1], rpy[2]),
    )
}

/// The isometry of a URDF `<origin>` ([`xyz_rpy`]).
pub fn urdf_pose(p: &urdf_rs::Pose) -> Isometry3<f64> {
    xyz_rpy(&p.xyz.0, &p.rpy.0)
}

/// How a joint moves.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointKind {
    /// No motion (fixed joints, and moving joints the scene does not drive: held at 0).
    Fixed,
    /// Rotation about `axis`, radians.
    Revolute,
    /// Translation along `axis`, metres.
    Prismatic,
}

/// Which variable drives a link's parent joint.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Drive {
    /// Not driven (fixed, or held at its zero position).
    None,
    /// Arm joint `i` of `robot.arm_joints`.
    Arm(usize),
    /// The gripper's drive joint or one of its `<mimic>` followers.
    Gripper(Mimic),
}

/// One link with the joint that attaches it to its parent.
#[derive(Debug, Clone)]
pub struct LinkModel {
    /// URDF link name.
    pub name: String,
    /// Index of the link in the URDF's `links`.
    pub urdf_link: usize,
    /// Index in the URDF's `joints` of the joint to the parent (None for the root).
    pub urdf_joint: Option<usize>,
    /// Parent link index (None for the root).
    pub parent: Option<usize>,
    /// Name of the joint to the parent.
    pub joint_name: Option<String>,
    /// Joint origin in the parent link frame.
    pub origin: Isometry3<f64>,
    /// Joint motion.
    pub kind: JointKind,
    /// Unit joint axis in the joint frame.
    pub axis: Unit<Vector3<f64>>,
    /// What drives the joint.
    pub drive: Drive,
    /// Collision shapes with their poses in the link frame.
    pub shapes: Vec<(Pose, SharedShape)>,
}

/// Limits and effort of one driven joint.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointLimits {
    /// Lower position limit.
    pub lower: f64,
    /// Upper position limit.
    pub upper: f64,
    /// Effort limit (N·m or N), from the URDF `limit.effort`.
    pub effort: f64,
    /// Velocity limit, from the URDF `limit.velocity`.
    pub velocity: f64,
}

/// One joint of the gripper mechanism: the drive or a follower.
#[derive(Debug, Clone)]
pub struct GripperJoint {
    /// Joint name (in the combined robot).
    pub name: String,
    /// The model link it moves (its child).
    pub link: usize,
    /// Revolute or prismatic.
    pub kind: JointKind,
    /// How it follows the drive ([`Mimic::DRIVE`] for the drive itself).
    pub mimic: Mimic,
    /// Its URDF limits.
    pub limits: JointLimits,
}

/// The gripper: its drive and followers, pads, and the widths derived from their geometry.
#[derive(Debug, Clone)]
pub struct GripperModel {
    /// The drive first, then its followers in URDF joint order.
    pub joints: Vec<GripperJoint>,
    /// The two pad links (model link indices).
    pub pads: [usize; 2],
    /// Drive value when open.
    pub open: f64,
    /// Drive value when closed on nothing.
    pub closed: f64,
    /// Pad-to-pad distance with the drive at `open` (the arm at home), metres: derived from
    /// forward kinematics and the pads' collision shapes, never declared.
    pub opening: f64,
    /// Pad-to-pad distance with the drive at `closed`.
    pub closed_width: f64,
    /// Link pairs that would be self-collision pairs but touch (closer than the clearance
    /// margin) somewhere in the gripper's range with no arm joint between them: a linkage
    /// drawn as a tree overlaps itself, and these pairs are skipped, as an SRDF's
    /// `disable_collisions` does. Filled by [`RobotModel::skip_touching_gripper_pairs`].
    pub skipped_pairs: Vec<(usize, usize)>,
}

impl GripperModel {
    /// The drive joint.
    pub fn drive(&self) -> &GripperJoint {
        &self.joints[0]
    }
}

/// The robot as the harness uses it.
#[derive(Debug, Clone)]
pub struct RobotModel {
    /// The URDF (arm and gripper combined) with mesh filenames resolved to absolute paths.
    pub urdf: urdf_rs::Robot,
    /// The URDF file (the arm's).
    pub urdf_path: PathBuf,
    /// All links, parents before children.
    pub links: Vec<LinkModel>,
    /// The base's pose in the world (None: the identity).
    pub base: Option<Isometry3<f64>>,
    /// Link indices from the root to the TCP link (inclusive).
    pub chain: Vec<usize>,
    /// TCP link index.
    pub tcp_link: usize,
    /// TCP offset in the TCP link's frame.
    pub tcp_offset: Isometry3<f64>,
    /// Limits of the arm joints, in `robot.arm_joints` order.
    pub arm_limits: Vec<JointLimits>,
    /// Index of the link each arm joint moves (its child), in `arm_joint_names` order.
    pub arm_joint_links: Vec<usize>,
    /// The gripper.
    pub gripper: GripperModel,
    /// Link index pairs checked for self-collision (both have shapes, not parent and child,
    /// not skipped as a gripper pair that touches in its range).
    pub self_pairs: Vec<(usize, usize)>,
    /// The `disable_collisions` pairs of `robot.srdf` (model link indices, lower first, in
    /// the SRDF's order): never in `self_pairs`.
    pub srdf_pairs: Vec<(usize, usize)>,
    /// Home configuration, in the joints' units (radians; metres for a prismatic joint).
    pub home: Vec<f64>,
    /// Arm joint names.
    pub arm_joint_names: Vec<String>,
    /// How collision meshes became shapes (`robot.mesh_collision`); the physics arm
    /// converts them the same way.
    pub mesh_collision: MeshCollision,
}

/// Where the robot's files are: the arm URDF, and a separate gripper URDF if there is one.
#[derive(Debug, Clone)]
pub struct RobotFiles {
    /// The arm's URDF (with the gripper when there is no separate one).
    pub arm: PathBuf,
    /// The separate gripper URDF.
    pub gripper: Option<PathBuf>,
    /// Extra folders searched for `package://` meshes (`robot.package_paths`, resolved).
    pub package_paths: Vec<PathBuf>,
    /// The SRDF (`robot.srdf`, resolved).
    pub srdf: Option<PathBuf>,
}

impl RobotModel {
    /// Loads the URDF(s), joins a separate gripper to the arm, and checks every name used.
    pub fn load(files: &RobotFiles, cfg: &RobotConfig, gripper: &GripperConfig) -> Result<Self> {
        let mut urdf = read_urdf_with(&files.arm, &files.package_paths)?;
        if let Some(g) = &files.gripper {
            let gripper_urdf = read_urdf_with(g, &files.package_paths)?;
            urdf = attach(urdf, gripper_urdf, &files.arm, g, gripper)?;
        }
        let srdf = files.srdf.as_deref().map(Srdf::read).transpose()?;
        Self::from_urdf_with(urdf, &files.arm, cfg, gripper, srdf.as_ref())
    }

    /// [`Self::from_urdf_with`] without an SRDF.
    pub fn from_urdf(
        urdf: urdf_rs::Robot,
        path: &Path,
        cfg: &RobotConfig,
        gcfg: &GripperConfig,
    ) -> Result<Self> {
        Self::from_urdf_with(urdf, path, cfg, gcfg, None)
    }

    /// Builds the model from a parsed URDF (mesh paths already resolved), in one pass that
    /// checks everything the harness and the physics arm rely on: the tree, the names the
    /// scene uses, joint types, limits and efforts, the mimic followers of the gripper's
    /// drive and the pads' collision geometry. Errors name `path` and the joint or link
    /// (exit code 2).
    ///
    /// With `srdf` (`robot.srdf`), its `disable_collisions` pairs are not checked (they are
    /// listed in [`Self::srdf_pairs`]) and `robot.home` may name one of its `group_state`s.
    pub fn from_urdf_with(
        urdf: urdf_rs::Robot,
        path: &Path,
        cfg: &RobotConfig,
        gcfg: &GripperConfig,
        srdf: Option<&Srdf>,
    ) -> Result<Self> {
        let index = UrdfIndex::new(&urdf, path)?;
        let names = SceneNames::of(cfg, gcfg);
        check_scene_names(&urdf, &index, path, &names)?;
        let drive = index.joint(&names.drive).expect("checked names");
        let mimics = mimic_relations(&urdf, &index, drive, path)?;
        let order = index.topological_order(&urdf, path)?;
        // URDF link index → model link index.
        let mut model_of = vec![0; order.len()];
        for (n, &o) in order.iter().enumerate() {
            model_of[o] = n;
        }
        let drives = drives(&index, cfg, &mimics);
        let links = build_links(
            &urdf,
            &index,
            &order,
            &model_of,
            path,
            &drives,
            cfg.mesh_collision,
        )?;
        let link_named = |n: &str| model_of[index.link(n).expect("checked names")];
        let joint_link = |n: &str| {
            let j = index.joint(n).expect("checked names");
            link_named(&urdf.joints[j].child.link)
        };
        let tcp_link = link_named(&cfg.tcp_link);
        let chain = tcp_chain(&links, tcp_link, path, cfg)?;
        let arm_limits = cfg
            .arm_joints
            .iter()
            .map(|n| joint_limits(&urdf.joints[index.joint(n).expect("checked")], path))
            .collect::<Result<Vec<_>>>()?;
        let home = home_values(&urdf, &index, path, cfg, srdf)?;
        check_home(&home, &arm_limits, path, cfg)?;
        let arm_joint_links: Vec<usize> = cfg.arm_joints.iter().map(|n| joint_link(n)).collect();
        check_arm_motors(&arm_limits, path, cfg)?;
        let pads = [link_named(&names.pads[0]), link_named(&names.pads[1])];
        let gripper = gripper_joints(&urdf, &links, &mimics, &model_of, &index, path)?;
        check_gripper(&links, &gripper, &pads, path, gcfg)?;
        let mut self_pairs = self_collision_pairs(&links);
        let srdf_pairs = match srdf {
            Some(s) => srdf_pairs(s, &links, gcfg)?,
            None => Vec::new(),
        };
        self_pairs.retain(|p| !srdf_pairs.contains(p));
        let mut model = RobotModel {
            urdf,
            urdf_path: path.to_path_buf(),
            links,
            base: cfg.base_pose(),
            chain,
            tcp_link,
            tcp_offset: xyz_rpy(&cfg.tcp_offset, &cfg.tcp_rpy),
            arm_limits,
            arm_joint_links,
            gripper: GripperModel {
                joints: gripper,
                pads,
                open: gcfg.open,
                closed: gcfg.closed,
                opening: 0.0,
                closed_width: 0.0,
                skipped_pairs: Vec::new(),
            },
            self_pairs,
            srdf_pairs,
            home,
            arm_joint_names: cfg.arm_joints.clone(),
            mesh_collision: cfg.mesh_collision,
        };
        model.gripper.opening = model.pad_distance(&model.home, gcfg.open);
        model.gripper.closed_width = model.pad_distance(&model.home, gcfg.closed);
        Ok(model)
    }

    /// Number of arm joints (IK variables).
    pub fn dof(&self) -> usize {
        self.arm_limits.len()
    }

    fn joint_transform(
        link: &LinkModel,
        q: &[f64],
        g: f64,
        measured: Option<f64>,
    ) -> Isometry3<f64> {
        let value = match link.drive {
            Drive::None => return link.origin,
            Drive::Arm(i) => q[i],
            Drive::Gripper(m) => measured.unwrap_or_else(|| m.value(g)),
        };
        match link.kind {
            JointKind::Fixed => link.origin,
            JointKind::Revolute => link.origin * UnitQuaternion::from_axis_angle(&link.axis, value),
            JointKind::Prismatic => {
                link.origin * Translation3::from(link.axis.into_inner() * value)
            }
        }
    }

    /// World poses of every link at arm configuration `q` and gripper drive value `g`
    /// (every `<mimic>` follower at its multiplier · g + offset).
    pub fn link_poses(&self, q: &[f64], g: f64) -> Vec<Isometry3<f64>> {
        self.poses_with(q, g, None)
    }

    /// [`Self::link_poses`] with the gripper's drive joint alone moved on by `shift`
    /// (its followers stay at their values for `g`; the drive's own value is `g`).
    pub fn link_poses_drive_shifted(&self, q: &[f64], g: f64, shift: f64) -> Vec<Isometry3<f64>> {
        let drive = self.gripper.joints.first().map(|j| j.link);
        self.poses_with(q, g, drive.map(|l| (l, g + shift)))
    }

    /// [`Self::link_poses`] with the gripper's first follower at its measured value
    /// `follower` instead of its mimic value (a physics trace records the drive and it).
    pub fn link_poses_measured(&self, q: &[f64], g: f64, follower: f64) -> Vec<Isometry3<f64>> {
        let link = self.gripper.joints.get(1).map(|j| j.link);
        self.poses_with(q, g, link.map(|l| (l, follower)))
    }

    fn poses_with(&self, q: &[f64], g: f64, measured: Option<(usize, f64)>) -> Vec<Isometry3<f64>> {
        let mut out: Vec<Isometry3<f64>> = Vec::with_capacity(self.links.len());
        for (i, link) in self.links.iter().enumerate() {
            let value = measured.filter(|(l, _)| *l == i).map(|(_, v)| v);
            let local = Self::joint_transform(link, q, g, value);
            let pose = match (link.parent, &self.base) {
                (Some(p), _) => out[p] * local,
                (None, Some(base)) => base * local,
                (None, None) => local,
            };
            out.push(pose);
        }
        out
    }

    /// The least distance between the two pads' collision shapes at arm configuration `q`
    /// and drive value `g` (0 when they touch or overlap).
    pub fn pad_distance(&self, q: &[f64], g: f64) -> f64 {
        self.pad_distance_drive_shifted(q, g, 0.0)
    }

    /// [`Self::pad_distance`] with the drive joint alone moved on by `shift`.
    pub fn pad_distance_drive_shifted(&self, q: &[f64], g: f64, shift: f64) -> f64 {
        let poses = self.link_poses_drive_shifted(q, g, shift);
        let placed = |l: usize| {
            let p = crate::geometry::to_pose(&poses[l]);
            self.links[l]
                .shapes
                .iter()
                .map(move |(local, s)| (p * *local, s))
        };
        let [a, b] = self.gripper.pads;
        let mut best = f64::INFINITY;
        for (pa, sa) in placed(a) {
            for (pb, sb) in placed(b) {
                let d = parry3d::query::distance(&pa, sa.as_ref(), &pb, sb.as_ref())
                    .map_or(0.0, |d| d.distance as f64);
                best = best.min(d);
            }
        }
        best
    }

    /// Forward kinematics of the TCP at arm configuration `q`.
    pub fn tcp_pose(&self, q: &[f64]) -> Isometry3<f64> {
        let mut pose = self.base.unwrap_or_else(Isometry3::identity);
        for &l in &self.chain {
            pose *= Self::joint_transform(&self.links[l], q, 0.0, None);
        }
        pose * self.tcp_offset
    }

    /// TCP pose and the 6×n geometric Jacobian (rows: linear velocity, angular velocity).
    pub fn tcp_jacobian(
        &self,
        q: &[f64],
    ) -> (
        Isometry3<f64>,
        nalgebra::OMatrix<f64, nalgebra::U6, nalgebra::Dyn>,
    ) {
        let n = self.dof();
        let mut axes = Vec::with_capacity(n);
        let mut pose = self.base.unwrap_or_else(Isometry3::identity);
        for &l in &self.chain {
            let link = &self.links[l];
            let before = pose * link.origin;
            pose *= Self::joint_transform(link, q, 0.0, None);
            if let Drive::Arm(i) = link.drive {
                axes.push((
                    i,
                    link.kind,
                    before.translation.vector,
                    before.rotation * link.axis.into_inner(),
                ));
            }
        }
        let tcp = pose * self.tcp_offset;
        let p = tcp.translation.vector;
        let mut j = nalgebra::OMatrix::<f64, nalgebra::U6, nalgebra::Dyn>::zeros(n);
        for (i, kind, origin, axis) in axes {
            match kind {
                JointKind::Revolute => {
                    let lin = axis.cross(&(p - origin));
                    j.fixed_view_mut::<3, 1>(0, i).copy_from(&lin);
                    j.fixed_view_mut::<3, 1>(3, i).copy_from(&axis);
                }
                JointKind::Prismatic => j.fixed_view_mut::<3, 1>(0, i).copy_from(&axis),
                JointKind::Fixed => {}
            }
        }
        (tcp, j)
    }

    /// Whether `q` lies inside the arm's joint limits (with a tiny tolerance).
    pub fn within_limits(&self, q: &[f64]) -> bool {
        q.iter()
            .zip(&self.arm_limits)
            .all(|(v, l)| *v >= l.lower - 1e-9 && *v <= l.upper + 1e-9)
    }

    /// Removes from [`Self::self_pairs`] the pairs with no arm joint between them that come
    /// closer than `margin` at any of 11 drive values from open to closed (the arm at
    /// home), and lists them in the gripper's `skipped_pairs`.
    pub fn skip_touching_gripper_pairs(&mut self, margin: f64) {
        let samples: Vec<Vec<Isometry3<f64>>> = (0..=10)
            .map(|k| {
                let g =
                    self.gripper.open + (self.gripper.closed - self.gripper.open) * k as f64 / 10.0;
                self.link_poses(&self.home, g)
            })
            .collect();
        let groups = self.arm_groups();
        let arm_between = |a: usize, b: usize| groups[a] != groups[b];
        let touches = |a: usize, b: usize| {
            samples.iter().any(|poses| {
                shapes_closer(&self.links[a], &poses[a], &self.links[b], &poses[b], margin)
            })
        };
        let (skip, keep): (Vec<_>, Vec<_>) = self
            .self_pairs
            .iter()
            .partition(|&&(a, b)| !arm_between(a, b) && touches(a, b));
        self.self_pairs = keep;
        self.gripper.skipped_pairs = skip;
    }

    /// Whether link `l` is `ancestor` or hangs below it.
    pub fn is_below(&self, l: usize, ancestor: usize) -> bool {
        to_root(&self.links, l).any(|i| i == ancestor)
    }

    /// Whether the tree path between links `a` and `b` passes an arm joint (one call costs
    /// a pass over the links; for many pairs use [`Self::arm_groups`] once).
    pub fn arm_joint_between(&self, a: usize, b: usize) -> bool {
        let g = self.arm_groups();
        g[a] != g[b]
    }

    /// For each link, the group of links it shares without an arm joint between: the tree
    /// cut at every arm joint falls into subtrees, and the path between two links passes an
    /// arm joint exactly when they lie in different ones. The group is named by its top
    /// link (the root, or a link whose own joint is an arm joint). Linear in the links
    /// (parents come before their children in [`Self::links`]).
    pub fn arm_groups(&self) -> Vec<usize> {
        let mut group: Vec<usize> = Vec::with_capacity(self.links.len());
        for (l, link) in self.links.iter().enumerate() {
            let top = match link.parent {
                Some(p) if !matches!(link.drive, Drive::Arm(_)) => {
                    // Parents come first; a parent after its child is walked to instead.
                    group.get(p).copied().unwrap_or_else(|| self.group_top(p))
                }
                _ => l,
            };
            group.push(top);
        }
        group
    }

    /// The top link of `l`'s group (see [`Self::arm_groups`]), by walking to the root.
    fn group_top(&self, l: usize) -> usize {
        to_root(&self.links, l)
            .find(|&i| {
                self.links[i].parent.is_none() || matches!(self.links[i].drive, Drive::Arm(_))
            })
            .unwrap_or(l)
    }
}

/// Link `l`, its parent, and so on up to the root.
fn to_root(links: &[LinkModel], l: usize) -> impl Iterator<Item = usize> + '_ {
    std::iter::successors(Some(l), move |&i| links[i].parent)
}

/// Whether any shape of link `a` at `pa` is closer than `margin` to one of link `b` at `pb`.
pub(super) fn shapes_closer(
    a: &LinkModel,
    pa: &Isometry3<f64>,
    b: &LinkModel,
    pb: &Isometry3<f64>,
    margin: f64,
) -> bool {
    let (pa, pb) = (crate::geometry::to_pose(pa), crate::geometry::to_pose(pb));
    a.shapes.iter().any(|(la, sa)| {
        b.shapes.iter().any(|(lb, sb)| {
            parry3d::query::distance(&(pa * *la), sa.as_ref(), &(pb * *lb), sb.as_ref())
                .map_or(true, |d| (d.distance as f64) < margin)
        })
    })
}

/// Collision shapes per URDF link (URDF order): every collision element must yield at
/// least one shape, each with a finite, non-degenerate bounding box.
fn link_shapes(
    urdf: &urdf_rs::Robot,
    path: &Path,
    mesh: MeshCollision,
) -> Result<Vec<Vec<(Pose, SharedShape)>>> {
    let per_element = crate::geometry::urdf_link_shapes(urdf, mesh);
    let mut out = Vec::with_capacity(per_element.len());
    for (l, elements) in urdf.links.iter().zip(per_element) {
        for (k, (c, shapes)) in l.collision.iter().zip(&elements).enumerate() {
            let bad = if shapes.is_empty() {
                "produced no collision shape"
            } else if !shapes.iter().all(|(p, s)| crate::geometry::is_solid(p, s)) {
                "produced a shape with a non-finite or flat bounding box"
            } else {
                continue;
            };
            let what = match &c.geometry {
                // Read again for the reason (a failed conversion is not kept).
                urdf_rs::Geometry::Mesh { filename, .. } => match element_shapes(c, mesh) {
                    Err(why) => {
                        return Err(urdf_err(
                            path,
                            format!(
                                "link `{}`: <collision> #{k}: mesh `{filename}`: {why}",
                                l.name
                            ),
                        ))
                    }
                    Ok(_) => format!("mesh `{filename}` (unreadable, empty or degenerate?)"),
                },
                g => format!("{g:?}"),
            };
            return Err(urdf_err(
                path,
                format!("link `{}`: <collision> #{k}: {what} {bad}", l.name),
            ));
        }
        out.push(elements.into_iter().flatten().collect());
    }
    Ok(out)
}

/// The URDF names the scene uses, as they are in the combined robot.
struct SceneNames<'a> {
    arm: &'a [String],
    tcp: &'a str,
    drive: String,
    pads: [String; 2],
    mount: Option<&'a str>,
}

impl<'a> SceneNames<'a> {
    fn of(cfg: &'a RobotConfig, g: &'a GripperConfig) -> Self {
        SceneNames {
            arm: &cfg.arm_joints,
            tcp: &cfg.tcp_link,
            drive: g.combined_name(&g.drive_joint),
            pads: [
                g.combined_name(&g.pad_links[0]),
                g.combined_name(&g.pad_links[1]),
            ],
            mount: g.mount_link.as_deref(),
        }
    }
}

/// Every joint and link the scene names exists in the URDF; an unknown one is an error
/// naming the nearest names and the ones the URDF has ([`names::hint`]).
fn check_scene_names(
    urdf: &urdf_rs::Robot,
    index: &UrdfIndex,
    path: &Path,
    names: &SceneNames,
) -> Result<()> {
    let joints: Vec<&str> = urdf.joints.iter().map(|j| j.name.as_str()).collect();
    let links: Vec<&str> = urdf.links.iter().map(|l| l.name.as_str()).collect();
    let no_joint = |field: &str, n: &str| {
        urdf_err(
            path,
            format!(
                "{field}: no joint `{n}` in the URDF; {}",
                names::hint(n, &joints, "joints")
            ),
        )
    };
    if let Some(n) = names.arm.iter().find(|n| index.joint(n).is_none()) {
        return Err(no_joint("robot.arm_joints", n));
    }
    if index.joint(&names.drive).is_none() {
        return Err(no_joint("gripper.drive_joint", &names.drive));
    }
    if let Some(n) = names.arm.iter().find(|n| **n == names.drive) {
        return Err(urdf_err(
            path,
            format!("gripper.drive_joint: joint `{n}` is also in robot.arm_joints"),
        ));
    }
    let wanted = names
        .pads
        .iter()
        .map(|n| ("gripper.pad_links", n.as_str()))
        .chain(std::iter::once(("robot.tcp_link", names.tcp)))
        .chain(names.mount.map(|m| ("gripper.mount_link", m)));
    for (field, n) in wanted {
        if index.link(n).is_none() {
            return Err(urdf_err(
                path,
                format!(
                    "{field}: no link `{n}` in the URDF; {}",
                    names::hint(n, &links, "links")
                ),
            ));
        }
    }
    Ok(())
}

/// The model's links in `order` (URDF link indices, parents first; `model_of` is its
/// inverse), each with its parent joint read and its collision shapes.
fn build_links(
    urdf: &urdf_rs::Robot,
    index: &UrdfIndex,
    order: &[usize],
    model_of: &[usize],
    path: &Path,
    drives: &[Drive],
    mesh_collision: MeshCollision,
) -> Result<Vec<LinkModel>> {
    let mut shapes = link_shapes(urdf, path, mesh_collision)?;
    let mut links = Vec::with_capacity(order.len());
    for &o in order {
        let mut link = LinkModel {
            name: urdf.links[o].name.clone(),
            urdf_link: o,
            urdf_joint: index.parent_joint(o),
            parent: None,
            joint_name: None,
            origin: Isometry3::identity(),
            kind: JointKind::Fixed,
            axis: Vector3::z_axis(),
            drive: Drive::None,
            shapes: std::mem::take(&mut shapes[o]),
        };
        if let Some(ji) = link.urdf_joint {
            let j = &urdf.joints[ji];
            link.drive = drives[ji];
            link.kind = joint_kind(j, link.drive, path)?;
            link.axis = joint_axis(j, link.kind, path)?;
            link.parent = Some(model_of[index.link(&j.parent.link).expect("checked links")]);
            link.joint_name = Some(j.name.clone());
            link.origin = urdf_pose(&j.origin);
        }
        links.push(link);
    }
    Ok(links)
}

/// What drives each URDF joint (by index): an arm joint, the gripper (its drive or a mimic
/// follower of it), or nothing. Arm joints come first; names were checked to exist.
fn drives(index: &UrdfIndex, cfg: &RobotConfig, mimics: &[Option<Mimic>]) -> Vec<Drive> {
    let mut out: Vec<Drive> = mimics
        .iter()
        .map(|m| m.map_or(Drive::None, Drive::Gripper))
        .collect();
    for (i, name) in cfg.arm_joints.iter().enumerate() {
        out[index.joint(name).expect("checked names")] = Drive::Arm(i);
    }
    out
}

/// How joint `j` moves in the model: undriven joints are fixed; a driven one must be
/// revolute, continuous or prismatic.
fn joint_kind(j: &urdf_rs::Joint, drive: Drive, path: &Path) -> Result<JointKind> {
    use urdf_rs::JointType as T;
    match (&j.joint_type, drive) {
        (_, Drive::None) => Ok(JointKind::Fixed),
        (T::Revolute | T::Continuous, _) => Ok(JointKind::Revolute),
        (T::Prismatic, _) => Ok(JointKind::Prismatic),
        (t, _) => Err(urdf_err(
            path,
            format!(
                "joint `{}`: type {t:?} cannot be driven (need revolute or prismatic)",
                j.name
            ),
        )),
    }
}

/// The unit axis of joint `j` (z for a fixed one); a moving joint's axis must not be zero.
fn joint_axis(j: &urdf_rs::Joint, kind: JointKind, path: &Path) -> Result<Unit<Vector3<f64>>> {
    if kind == JointKind::Fixed {
        return Ok(Vector3::z_axis());
    }
    let a = Vector3::new(j.axis.xyz[0], j.axis.xyz[1], j.axis.xyz[2]);
    Unit::try_new(a, 1e-9).ok_or_else(|| urdf_err(path, format!("joint `{}`: zero axis", j.name)))
}

/// Link indices from the root to `tcp_link`; every arm joint must lie on it, and no gripper
/// joint may.
fn tcp_chain(
    links: &[LinkModel],
    tcp_link: usize,
    path: &Path,
    cfg: &RobotConfig,
) -> Result<Vec<usize>> {
    let mut chain: Vec<usize> = to_root(links, tcp_link).collect();
    chain.reverse();
    let mut on_chain = vec![false; cfg.arm_joints.len()];
    for &l in &chain {
        if let Drive::Arm(i) = links[l].drive {
            on_chain[i] = true;
        }
    }
    for (i, n) in cfg.arm_joints.iter().enumerate() {
        if !on_chain[i] {
            return Err(urdf_err(
                path,
                format!(
                    "robot.arm_joints: joint `{n}` is not between the base and robot.tcp_link `{}`",
                    cfg.tcp_link
                ),
            ));
        }
    }
    if let Some(&l) = chain
        .iter()
        .find(|&&l| matches!(links[l].drive, Drive::Gripper(_)))
    {
        return Err(urdf_err(
            path,
            format!(
                "robot.tcp_link: gripper joint `{}` lies between the base and the TCP; put the TCP on the gripper's base",
                links[l].joint_name.as_deref().unwrap_or_default()
            ),
        ));
    }
    Ok(chain)
}

/// Position limits (±2π for a continuous joint), effort and velocity of joint `j`.
fn joint_limits(j: &urdf_rs::Joint, path: &Path) -> Result<JointLimits> {
    let (lower, upper) = if matches!(j.joint_type, urdf_rs::JointType::Continuous) {
        (-std::f64::consts::PI * 2.0, std::f64::consts::PI * 2.0)
    } else {
        (j.limit.lower, j.limit.upper)
    };
    if !(lower.is_finite() && upper.is_finite() && lower <= upper) {
        return Err(urdf_err(
            path,
            format!("joint `{}`: bad limits [{lower}, {upper}]", j.name),
        ));
    }
    Ok(JointLimits {
        lower,
        upper,
        effort: j.limit.effort,
        velocity: j.limit.velocity,
    })
}

/// The home configuration lies inside the arm's joint limits.
/// The model link pairs of the SRDF's `disable_collisions` (lower index first, each once):
/// a name is the robot's link of that name, or with a separate gripper URDF that name with
/// `gripper.prefix` (an SRDF written for the gripper alone). An unknown name is an error
/// naming the nearest links.
fn srdf_pairs(srdf: &Srdf, links: &[LinkModel], g: &GripperConfig) -> Result<Vec<(usize, usize)>> {
    let find = |n: &str| {
        let prefixed = g.urdf.as_ref().map(|_| format!("{}{n}", g.prefix));
        links
            .iter()
            .position(|l| l.name == n)
            .or_else(|| prefixed.and_then(|p| links.iter().position(|l| l.name == p)))
    };
    let all: Vec<&str> = links.iter().map(|l| l.name.as_str()).collect();
    let mut out = Vec::new();
    for (a, b) in &srdf.disabled {
        let mut ends = [0; 2];
        for (k, n) in [a, b].into_iter().enumerate() {
            ends[k] = find(n).ok_or_else(|| {
                HarnessError::Scene {
                    file: srdf.path.clone(),
                    message: format!(
                        "robot.srdf: <disable_collisions link1=\"{a}\" link2=\"{b}\">: no link `{n}` in the robot; {}",
                        names::hint(n, &all, "links")
                    ),
                }
            })?;
        }
        let p = (ends[0].min(ends[1]), ends[0].max(ends[1]));
        if p.0 != p.1 && !out.contains(&p) {
            out.push(p);
        }
    }
    Ok(out)
}

fn check_home(
    home: &[f64],
    arm_limits: &[JointLimits],
    path: &Path,
    cfg: &RobotConfig,
) -> Result<()> {
    for (i, (q, l)) in home.iter().zip(arm_limits).enumerate() {
        if *q < l.lower || *q > l.upper {
            let source_note = match (&cfg.home, &cfg.home_deg) {
                (_, Some(deg)) => format!(" (robot.home_deg[{i}] = {})", deg[i]),
                (Some(Home::Named(n)), _) => format!(" (group_state `{n}` of robot.srdf)"),
                _ => String::new(),
            };
            return Err(HarnessError::HomeOutsideLimits {
                file: path.to_path_buf(),
                index: i,
                value: *q,
                joint: cfg.arm_joints[i].clone(),
                lower: l.lower,
                upper: l.upper,
                source_note,
            });
        }
    }
    Ok(())
}

/// The home configuration, in the joints' units (radians, metres): `robot.home` as given,
/// `robot.home_deg` with each revolute joint's degrees made radians, or the `group_state`
/// of `srdf` that `robot.home` names.
fn home_values(
    urdf: &urdf_rs::Robot,
    index: &UrdfIndex,
    path: &Path,
    cfg: &RobotConfig,
    srdf: Option<&Srdf>,
) -> Result<Vec<f64>> {
    match (&cfg.home, &cfg.home_deg) {
        (_, Some(deg)) => Ok(cfg
            .arm_joints
            .iter()
            .zip(deg)
            .map(|(n, d)| {
                let j = &urdf.joints[index.joint(n).expect("checked names")];
                match j.joint_type {
                    urdf_rs::JointType::Prismatic => *d,
                    _ => d.to_radians(),
                }
            })
            .collect()),
        (Some(Home::Radians(v)), None) => Ok(v.clone()),
        (Some(Home::Named(n)), None) => match srdf {
            Some(s) => s.home(n, &cfg.arm_joints),
            None => Err(urdf_err(
                path,
                format!(
                    "robot.home = \"{n}\" names an SRDF group_state, but robot.srdf is not set"
                ),
            )),
        },
        (None, None) => Err(urdf_err(path, "robot.home: missing")),
    }
}

/// Every arm joint has a finite effort limit > 0 (the physics motor's max force).
fn check_arm_motors(arm_limits: &[JointLimits], path: &Path, cfg: &RobotConfig) -> Result<()> {
    for (name, l) in cfg.arm_joints.iter().zip(arm_limits) {
        if !(l.effort.is_finite() && l.effort > 0.0) {
            return Err(urdf_err(
                path,
                format!(
                    "robot.arm_joints: joint `{name}`: limit.effort = {} (needed > 0 as the motor's max force)",
                    l.effort
                ),
            ));
        }
    }
    Ok(())
}

/// The gripper's joints: the drive first, then every follower in URDF joint order.
fn gripper_joints(
    urdf: &urdf_rs::Robot,
    links: &[LinkModel],
    mimics: &[Option<Mimic>],
    model_of: &[usize],
    index: &UrdfIndex,
    path: &Path,
) -> Result<Vec<GripperJoint>> {
    let mut out = Vec::new();
    let drive = mimics.iter().position(|m| *m == Some(Mimic::DRIVE));
    let order = drive
        .into_iter()
        .chain((0..urdf.joints.len()).filter(|&j| Some(j) != drive && mimics[j].is_some()));
    for ji in order {
        let j = &urdf.joints[ji];
        let link = model_of[index.link(&j.child.link).expect("checked links")];
        out.push(GripperJoint {
            name: j.name.clone(),
            link,
            kind: links[link].kind,
            mimic: mimics[ji].expect("a gripper joint"),
            limits: joint_limits(j, path)?,
        });
    }
    Ok(out)
}

/// The drive's open and closed values lie in its limits; both pads have collision geometry
/// and move with the drive.
fn check_gripper(
    links: &[LinkModel],
    joints: &[GripperJoint],
    pads: &[usize; 2],
    path: &Path,
    g: &GripperConfig,
) -> Result<()> {
    let drive = &joints[0];
    for (field, v) in [("gripper.open", g.open), ("gripper.closed", g.closed)] {
        if v < drive.limits.lower || v > drive.limits.upper {
            return Err(urdf_err(
                path,
                format!(
                    "{field} = {v} is outside drive joint `{}` limits [{}, {}]",
                    drive.name, drive.limits.lower, drive.limits.upper
                ),
            ));
        }
    }
    for (k, &p) in pads.iter().enumerate() {
        let name = &links[p].name;
        if links[p].shapes.is_empty() {
            return Err(urdf_err(
                path,
                format!("gripper.pad_links: link `{name}` has no collision geometry"),
            ));
        }
        if !to_root(links, p).any(|i| matches!(links[i].drive, Drive::Gripper(_))) {
            return Err(urdf_err(
                path,
                format!(
                    "gripper.pad_links[{k}]: link `{name}` does not move with drive joint `{}` (no drive or <mimic> joint above it)",
                    drive.name
                ),
            ));
        }
    }
    Ok(())
}

/// Link index pairs checked for self-collision: both have shapes and they are not adjacent.
///
/// Links joined by fixed joints form one rigid group (e.g. link7 -> link8 -> hand).
/// "Parent and child" is judged between groups: links of the same group or of a group and
/// its parent group are adjacent and not checked against each other.
fn self_collision_pairs(links: &[LinkModel]) -> Vec<(usize, usize)> {
    let mut group = vec![0usize; links.len()];
    let mut group_parent: Vec<Option<usize>> = Vec::new();
    for (i, l) in links.iter().enumerate() {
        match l.parent {
            Some(p) if l.drive == Drive::None => group[i] = group[p],
            p => {
                group[i] = group_parent.len();
                group_parent.push(p.map(|p| group[p]));
            }
        }
    }
    // Pairs of shaped links in distinct, non-adjacent groups: work in the number of groups
    // and pairs, not in the square of the number of links.
    let mut members: Vec<Vec<usize>> = vec![Vec::new(); group_parent.len()];
    for (i, l) in links.iter().enumerate() {
        if !l.shapes.is_empty() {
            members[group[i]].push(i);
        }
    }
    let shaped: Vec<usize> = (0..members.len())
        .filter(|&g| !members[g].is_empty())
        .collect();
    let mut self_pairs = Vec::new();
    for (k, &ga) in shaped.iter().enumerate() {
        for &gb in &shaped[k + 1..] {
            if group_parent[gb] == Some(ga) || group_parent[ga] == Some(gb) {
                continue;
            }
            for &i in &members[ga] {
                self_pairs.extend(members[gb].iter().map(|&j| (i.min(j), i.max(j))));
            }
        }
    }
    // In (i, j) order, as a scan over all i < j would list them.
    self_pairs.sort_unstable();
    self_pairs
}
