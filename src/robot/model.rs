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

use crate::error::Result;
use crate::geometry::MeshCollision;
use crate::robot::urdf::{read_urdf, urdf_err, UrdfIndex};
use crate::validate::{finite, positive};
use serde::{Deserialize, Serialize};

/// The robot description: which URDF, which joints move, where the TCP is.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotConfig {
    /// URDF path, relative to the scene file's folder.
    pub urdf: PathBuf,
    /// Arm joint names in chain order (the IK variables).
    pub arm_joints: Vec<String>,
    /// The two finger joints; the second mirrors the first (the URDF `mimic`).
    pub finger_joints: Vec<String>,
    /// The links whose colliders are the fingers, in the same order as `finger_joints`.
    pub finger_links: Vec<String>,
    /// The link the TCP is attached to.
    pub tcp_link: String,
    /// TCP offset in `tcp_link`'s frame, metres (e.g. [0, 0, 0.105] for the Panda hand).
    #[serde(default)]
    pub tcp_offset: [f64; 3],
    /// Home configuration of the arm joints, radians.
    pub home: Vec<f64>,
    /// Open finger joint position, metres per finger.
    pub finger_open: f64,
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
        if self.home.len() != self.arm_joints.len() {
            return Err(format!(
                "robot.home: expected {} values (one per arm joint), got {}",
                self.arm_joints.len(),
                self.home.len()
            ));
        }
        for (i, q) in self.home.iter().enumerate() {
            finite(&format!("robot.home[{i}]"), *q)?;
        }
        if self.finger_joints.len() != 2 {
            return Err(format!(
                "robot.finger_joints: expected 2 joint names, got {}",
                self.finger_joints.len()
            ));
        }
        if self.finger_links.len() != 2 {
            return Err(format!(
                "robot.finger_links: expected 2 link names, got {}",
                self.finger_links.len()
            ));
        }
        unique_names(&self.arm_joints, &self.finger_joints, &self.finger_links)?;
        for (i, v) in self.tcp_offset.iter().enumerate() {
            finite(&format!("robot.tcp_offset[{i}]"), *v)?;
        }
        positive("robot.finger_open", self.finger_open)?;
        Ok(())
    }
}

/// No joint named twice (among the arm and finger joints) and two distinct finger links:
/// a repeated name would make the fingers one body and every grasp `no_candidate`.
fn unique_names(
    arm: &[String],
    fingers: &[String],
    links: &[String],
) -> std::result::Result<(), String> {
    let mut seen = std::collections::HashSet::new();
    for (field, name) in arm
        .iter()
        .map(|n| ("robot.arm_joints", n))
        .chain(fingers.iter().map(|n| ("robot.finger_joints", n)))
    {
        if !seen.insert(name.as_str()) {
            return Err(format!(
                "{field}: joint `{name}` is named twice in robot.arm_joints / robot.finger_joints"
            ));
        }
    }
    if links[0] == links[1] {
        return Err(format!(
            "robot.finger_links: both fingers name link `{}`; name the two finger links",
            links[0]
        ));
    }
    Ok(())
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
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Drive {
    /// Not driven (fixed, or held at its zero position).
    None,
    /// Arm joint `i` of `robot.arm_joints`.
    Arm(usize),
    /// One of the two coupled finger joints (both take the same finger value).
    Finger(usize),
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

/// The robot as the harness uses it.
#[derive(Debug, Clone)]
pub struct RobotModel {
    /// The URDF with mesh filenames resolved to absolute paths.
    pub urdf: urdf_rs::Robot,
    /// The URDF file.
    pub urdf_path: PathBuf,
    /// All links, parents before children.
    pub links: Vec<LinkModel>,
    /// Link indices from the root to the TCP link (inclusive).
    pub chain: Vec<usize>,
    /// TCP link index.
    pub tcp_link: usize,
    /// TCP offset in the TCP link's frame.
    pub tcp_offset: Isometry3<f64>,
    /// Limits of the arm joints, in `robot.arm_joints` order.
    pub arm_limits: Vec<JointLimits>,
    /// Limits of the two finger joints.
    pub finger_limits: [JointLimits; 2],
    /// Finger link indices (the links whose colliders are the fingers).
    pub finger_links: [usize; 2],
    /// Index of the link each arm joint moves (its child), in `arm_joint_names` order.
    pub arm_joint_links: Vec<usize>,
    /// Index of the link each finger joint moves (its child).
    pub finger_joint_links: [usize; 2],
    /// Link index pairs checked for self-collision (both have shapes, not parent and child).
    pub self_pairs: Vec<(usize, usize)>,
    /// Home configuration.
    pub home: Vec<f64>,
    /// Open finger position.
    pub finger_open: f64,
    /// Arm joint names.
    pub arm_joint_names: Vec<String>,
    /// Finger joint names.
    pub finger_joint_names: [String; 2],
    /// How collision meshes became shapes (`robot.mesh_collision`); the physics arm
    /// converts them the same way.
    pub mesh_collision: MeshCollision,
}

fn pose_of(p: &urdf_rs::Pose) -> Isometry3<f64> {
    // URDF rpy is fixed-axis roll-pitch-yaw: R = Rz(yaw) Ry(pitch) Rx(roll).
    let rot = UnitQuaternion::from_euler_angles(p.rpy[0], p.rpy[1], p.rpy[2]);
    Isometry3::from_parts(Translation3::new(p.xyz[0], p.xyz[1], p.xyz[2]), rot)
}

impl RobotModel {
    /// Loads the URDF named by the scene's robot section and checks every name it uses.
    pub fn load(path: &Path, cfg: &RobotConfig) -> Result<Self> {
        let urdf = read_urdf(path)?;
        Self::from_urdf(urdf, path, cfg)
    }

    /// Builds the model from a parsed URDF (mesh paths already resolved), in one pass that
    /// checks everything the harness and the physics arm rely on: the tree, the names the
    /// scene uses, joint types, limits and efforts, and the fingers' collision geometry.
    /// Errors name `path` and the joint or link (exit code 2).
    pub fn from_urdf(urdf: urdf_rs::Robot, path: &Path, cfg: &RobotConfig) -> Result<Self> {
        let index = UrdfIndex::new(&urdf, path)?;
        check_scene_names(&urdf, &index, path, cfg)?;
        let order = index.topological_order(&urdf, path)?;
        // URDF link index → model link index.
        let mut model_of = vec![0; order.len()];
        for (n, &o) in order.iter().enumerate() {
            model_of[o] = n;
        }
        let links = build_links(&urdf, &index, &order, &model_of, path, cfg)?;
        let link_named = |n: &str| model_of[index.link(n).expect("checked names")];
        let joint_link = |n: &str| {
            let j = index.joint(n).expect("checked names");
            link_named(&urdf.joints[j].child.link)
        };
        let tcp_link = link_named(&cfg.tcp_link);
        let chain = tcp_chain(&links, tcp_link, path, cfg)?;
        let (arm_limits, finger_limits) = read_limits(&urdf, &index, path, cfg)?;
        check_home(&arm_limits, &finger_limits, path, cfg)?;
        let finger_links = [
            link_named(&cfg.finger_links[0]),
            link_named(&cfg.finger_links[1]),
        ];
        check_finger_shapes(&links, &finger_links, path, cfg)?;
        let arm_joint_links: Vec<usize> = cfg.arm_joints.iter().map(|n| joint_link(n)).collect();
        let finger_joint_links = [
            joint_link(&cfg.finger_joints[0]),
            joint_link(&cfg.finger_joints[1]),
        ];
        check_motors(&urdf, &links, &arm_limits, &finger_joint_links, path, cfg)?;
        let self_pairs = self_collision_pairs(&links);
        Ok(RobotModel {
            urdf,
            urdf_path: path.to_path_buf(),
            links,
            chain,
            tcp_link,
            tcp_offset: Isometry3::translation(
                cfg.tcp_offset[0],
                cfg.tcp_offset[1],
                cfg.tcp_offset[2],
            ),
            arm_limits,
            finger_limits,
            finger_links,
            arm_joint_links,
            finger_joint_links,
            self_pairs,
            home: cfg.home.clone(),
            finger_open: cfg.finger_open,
            arm_joint_names: cfg.arm_joints.clone(),
            finger_joint_names: [cfg.finger_joints[0].clone(), cfg.finger_joints[1].clone()],
            mesh_collision: cfg.mesh_collision,
        })
    }

    /// Number of arm joints (IK variables).
    pub fn dof(&self) -> usize {
        self.arm_limits.len()
    }

    fn joint_transform(link: &LinkModel, q: &[f64], finger: f64) -> Isometry3<f64> {
        let value = match link.drive {
            Drive::None => return link.origin,
            Drive::Arm(i) => q[i],
            Drive::Finger(_) => finger,
        };
        match link.kind {
            JointKind::Fixed => link.origin,
            JointKind::Revolute => link.origin * UnitQuaternion::from_axis_angle(&link.axis, value),
            JointKind::Prismatic => {
                link.origin * Translation3::from(link.axis.into_inner() * value)
            }
        }
    }

    /// World poses of every link at arm configuration `q` and finger position `finger`.
    pub fn link_poses(&self, q: &[f64], finger: f64) -> Vec<Isometry3<f64>> {
        let mut out: Vec<Isometry3<f64>> = Vec::with_capacity(self.links.len());
        for link in &self.links {
            let local = Self::joint_transform(link, q, finger);
            let pose = match link.parent {
                Some(p) => out[p] * local,
                None => local,
            };
            out.push(pose);
        }
        out
    }

    /// Forward kinematics of the TCP at arm configuration `q`.
    pub fn tcp_pose(&self, q: &[f64]) -> Isometry3<f64> {
        let mut pose = Isometry3::identity();
        for &l in &self.chain {
            pose *= Self::joint_transform(&self.links[l], q, 0.0);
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
        let mut pose = Isometry3::identity();
        for &l in &self.chain {
            let link = &self.links[l];
            let before = pose * link.origin;
            pose *= Self::joint_transform(link, q, 0.0);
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
                urdf_rs::Geometry::Mesh { filename, .. } => {
                    format!("mesh `{filename}` (unreadable, empty or degenerate?)")
                }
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

/// Every joint and link the scene's robot section names exists in the URDF.
fn check_scene_names(
    urdf: &urdf_rs::Robot,
    index: &UrdfIndex,
    path: &Path,
    cfg: &RobotConfig,
) -> Result<()> {
    for (field, names) in [
        ("robot.arm_joints", &cfg.arm_joints),
        ("robot.finger_joints", &cfg.finger_joints),
    ] {
        if let Some(n) = names.iter().find(|n| index.joint(n).is_none()) {
            let all: Vec<&str> = urdf.joints.iter().map(|j| j.name.as_str()).collect();
            return Err(urdf_err(
                path,
                format!(
                    "{field}: no joint `{n}` in the URDF (it has: {})",
                    all.join(", ")
                ),
            ));
        }
    }
    for (field, names) in [
        ("robot.finger_links", &cfg.finger_links[..]),
        ("robot.tcp_link", std::slice::from_ref(&cfg.tcp_link)),
    ] {
        if let Some(n) = names.iter().find(|n| index.link(n).is_none()) {
            return Err(urdf_err(
                path,
                format!("{field}: no link `{n}` in the URDF"),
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
    cfg: &RobotConfig,
) -> Result<Vec<LinkModel>> {
    let mut shapes = link_shapes(urdf, path, cfg.mesh_collision)?;
    let drives = drives(urdf, index, cfg);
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
            link.origin = pose_of(&j.origin);
        }
        links.push(link);
    }
    Ok(links)
}

/// What drives each URDF joint (by index): an arm joint, a finger joint, or nothing. The
/// first mention wins, arm joints before finger joints; names were checked to exist.
fn drives(urdf: &urdf_rs::Robot, index: &UrdfIndex, cfg: &RobotConfig) -> Vec<Drive> {
    let mut out = vec![Drive::None; urdf.joints.len()];
    let arm = cfg
        .arm_joints
        .iter()
        .enumerate()
        .map(|(i, n)| (n, Drive::Arm(i)));
    let finger = cfg.finger_joints.iter().enumerate();
    for (name, drive) in arm.chain(finger.map(|(i, n)| (n, Drive::Finger(i)))) {
        let d = &mut out[index.joint(name).expect("checked names")];
        if *d == Drive::None {
            *d = drive;
        }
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

/// Link indices from the root to `tcp_link`; every arm joint must lie on it, and no finger
/// joint may.
fn tcp_chain(
    links: &[LinkModel],
    tcp_link: usize,
    path: &Path,
    cfg: &RobotConfig,
) -> Result<Vec<usize>> {
    let mut chain = vec![tcp_link];
    while let Some(p) = links[*chain.last().expect("non-empty")].parent {
        chain.push(p);
    }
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
    if chain
        .iter()
        .any(|&l| matches!(links[l].drive, Drive::Finger(_)))
    {
        return Err(urdf_err(
            path,
            "robot.finger_joints: a finger joint lies between the base and the TCP",
        ));
    }
    Ok(chain)
}

/// Limits of the arm joints (in `cfg.arm_joints` order) and of the two finger joints.
fn read_limits(
    urdf: &urdf_rs::Robot,
    index: &UrdfIndex,
    path: &Path,
    cfg: &RobotConfig,
) -> Result<(Vec<JointLimits>, [JointLimits; 2])> {
    let limits = |n: &str| joint_limits(&urdf.joints[index.joint(n).expect("checked names")], path);
    let arm = cfg
        .arm_joints
        .iter()
        .map(|n| limits(n))
        .collect::<Result<Vec<_>>>()?;
    let finger = [
        limits(&cfg.finger_joints[0])?,
        limits(&cfg.finger_joints[1])?,
    ];
    Ok((arm, finger))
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

/// The home configuration and the open finger position lie inside the joint limits.
fn check_home(
    arm_limits: &[JointLimits],
    finger_limits: &[JointLimits; 2],
    path: &Path,
    cfg: &RobotConfig,
) -> Result<()> {
    for (i, (q, l)) in cfg.home.iter().zip(arm_limits).enumerate() {
        if *q < l.lower || *q > l.upper {
            return Err(urdf_err(
                path,
                format!(
                    "robot.home[{i}] = {q} is outside joint `{}` limits [{}, {}]",
                    cfg.arm_joints[i], l.lower, l.upper
                ),
            ));
        }
    }
    for (i, l) in finger_limits.iter().enumerate() {
        if cfg.finger_open < l.lower || cfg.finger_open > l.upper {
            return Err(urdf_err(
                path,
                format!(
                    "robot.finger_open = {} is outside joint `{}` limits [{}, {}]",
                    cfg.finger_open, cfg.finger_joints[i], l.lower, l.upper
                ),
            ));
        }
    }
    Ok(())
}

/// Both finger links have collision geometry.
fn check_finger_shapes(
    links: &[LinkModel],
    finger_links: &[usize; 2],
    path: &Path,
    cfg: &RobotConfig,
) -> Result<()> {
    for (i, &f) in finger_links.iter().enumerate() {
        if links[f].shapes.is_empty() {
            return Err(urdf_err(
                path,
                format!(
                    "robot.finger_links: link `{}` has no collision geometry",
                    cfg.finger_links[i]
                ),
            ));
        }
    }
    Ok(())
}

/// What the physics arm's motors need: at least one arm joint, each with a finite effort
/// limit > 0 (the motor's max force), and prismatic finger joints.
fn check_motors(
    urdf: &urdf_rs::Robot,
    links: &[LinkModel],
    arm_limits: &[JointLimits],
    finger_joint_links: &[usize; 2],
    path: &Path,
    cfg: &RobotConfig,
) -> Result<()> {
    if cfg.arm_joints.is_empty() {
        return Err(urdf_err(
            path,
            "robot.arm_joints: must name at least one joint",
        ));
    }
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
    for (name, &l) in cfg.finger_joints.iter().zip(finger_joint_links) {
        if links[l].kind != JointKind::Prismatic {
            let t = &urdf.joints[links[l].urdf_joint.expect("a finger joint")].joint_type;
            return Err(urdf_err(
                path,
                format!("robot.finger_joints: joint `{name}` is {t:?}; fingers must be prismatic"),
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
