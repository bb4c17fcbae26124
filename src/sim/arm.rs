//! The arm prepared once for Rapier from the checked [`RobotModel`]: fixed links folded
//! into their parents, loaded as a multibody blueprint with compound colliders, and the
//! model's joints, links and TCP mapped to Rapier indices; cloned into every trial world.

use std::path::Path;

use nalgebra::Isometry3;
use rapier3d::prelude::{ColliderBuilder, MassProperties, RigidBodyBuilder, SharedShape};
use rapier3d_urdf::{UrdfLoaderOptions, UrdfRobot};

use crate::error::Result;
use crate::robot::gripper::Mimic;
use crate::robot::model::{urdf_pose, JointKind, RobotModel};
use crate::robot::urdf::urdf_err;
use crate::robot::width::WidthSlope;

/// Everything derived once from a [`RobotModel`]: the loaded Rapier robot (shapes shared),
/// indices of the named joints and links, and motor efforts. Cloned into each trial world.
#[derive(Clone, Debug)]
pub struct PreparedArm {
    /// The loaded robot (bodies with URDF inertials, convex-hull colliders).
    pub(crate) robot: UrdfRobot,
    /// Index in `robot.joints` of each arm joint.
    pub(crate) arm_joint_ids: Vec<usize>,
    /// Whether each arm joint is prismatic (else revolute).
    pub(crate) arm_prismatic: Vec<bool>,
    /// URDF `limit.effort` of each arm joint (N·m or N).
    pub(crate) arm_efforts: Vec<f64>,
    /// The gripper's joints (drive first, then its `<mimic>` followers): index in
    /// `robot.joints`, how each follows the drive, and whether it is prismatic.
    pub(crate) gripper_joints: Vec<PreparedGripperJoint>,
    /// Index in `robot.links` of the two pad links.
    pub(crate) pad_link_ids: [usize; 2],
    /// Index in `robot.links` of the body carrying the TCP.
    pub(crate) tcp_link_id: usize,
    /// TCP in that body's frame (includes fixed joints of squeezed links and `tcp_offset`).
    pub(crate) tcp_local: Isometry3<f64>,
    /// Number of arm joints.
    pub(crate) n_arm: usize,
    /// How the pad-to-pad width is read after the hold.
    pub(crate) gap: GapRule,
    /// How the pad-to-pad width changes with the drive, every follower moving with it: the
    /// grip force's lever through the whole linkage.
    pub(crate) width_slope: WidthSlope,
    /// ... with the drive moving alone (the followers held, as `servo` holds them).
    pub(crate) drive_slope: WidthSlope,
    /// Whether each body of `robot` is a gripper link (below a gripper joint): a kinematic
    /// arm's joints leading to the other bodies are kinematic.
    pub(crate) gripper_body: Vec<bool>,
}

/// How the pad-to-pad width of the gripper is read in the physics world.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum GapRule {
    /// Two prismatic joints, one under each pad, moving them apart along one line (the
    /// Panda): the width is exactly `zero_width` + the sum of the two joint coordinates.
    Linear {
        /// Pad-to-pad width with both joints at 0 (from the model's shapes).
        zero_width: f64,
    },
    /// Any other mechanism: parry's distance between the pads' colliders.
    Measured,
}

/// The gap rule of `model`'s gripper: [`GapRule::Linear`] when exactly two joints move the
/// gripper, both prismatic, plain copies of one value (multiplier 1, offset 0), each with
/// one pad below it, with opposite axes in one parent frame.
fn gap_rule(model: &RobotModel) -> GapRule {
    let g = &model.gripper;
    let linear = g.joints.len() == 2
        && g.joints
            .iter()
            .all(|j| j.kind == JointKind::Prismatic && j.mimic == Mimic::DRIVE)
        && {
            let (a, b) = (
                &model.links[g.joints[0].link],
                &model.links[g.joints[1].link],
            );
            a.parent == b.parent
                && a.origin.rotation.angle_to(&b.origin.rotation) == 0.0
                && (a.axis.into_inner() + b.axis.into_inner()).norm() == 0.0
        }
        && g.pads
            .iter()
            .zip(&g.joints)
            .all(|(&p, j)| model.is_below(p, j.link));
    if linear {
        GapRule::Linear {
            zero_width: model.pad_distance(&model.home, 0.0),
        }
    } else {
        GapRule::Measured
    }
}

/// One gripper joint of the prepared arm.
#[derive(Clone, Copy, Debug)]
pub(crate) struct PreparedGripperJoint {
    /// Index in `robot.joints`.
    pub(crate) id: usize,
    /// How it follows the drive.
    pub(crate) mimic: Mimic,
    /// Prismatic (else revolute).
    pub(crate) prismatic: bool,
}

const _: () = {
    const fn assert_send_sync<T: Send + Sync>() {}
    assert_send_sync::<PreparedArm>();
};

fn iso_to_urdf(iso: &Isometry3<f64>) -> urdf_rs::Pose {
    let (r, p, y) = iso.rotation.euler_angles();
    let t = iso.translation.vector;
    urdf_rs::Pose {
        xyz: urdf_rs::Vec3([t.x, t.y, t.z]),
        rpy: urdf_rs::Vec3([r, p, y]),
    }
}

/// A URDF with its fixed-joint links folded into their parents, and where each original
/// link and joint went.
struct MergedUrdf {
    /// The merged robot.
    robot: urdf_rs::Robot,
    /// Index in `robot.links` of each original link (None if folded into its parent).
    link_of: Vec<Option<usize>>,
    /// Index in `robot.joints` of each original joint (None if removed by folding).
    joint_of: Vec<Option<usize>>,
}

/// Folds every link attached by a fixed joint into its parent (collisions, visuals and the
/// inertial, by the parallel-axis theorem), except the links in `keep`. A multibody pays for
/// every link in each substep's mass matrix, moving or not.
fn merge_fixed_links(urdf: &urdf_rs::Robot, keep: &[&str]) -> MergedUrdf {
    use std::collections::HashMap;
    // The fixed joints are folded in URDF order, each child into the link that is its
    // parent by then (a parent folded earlier hands its children on): the same order, and
    // so the same sums, as folding the first remaining fixed joint again and again, but in
    // time linear in the links (by name, not by scanning every link for every joint).
    let mut links: Vec<Option<urdf_rs::Link>> = urdf.links.iter().cloned().map(Some).collect();
    let mut joints: Vec<Option<urdf_rs::Joint>> = urdf.joints.iter().cloned().map(Some).collect();
    let mut by_name: HashMap<&str, usize> = HashMap::with_capacity(links.len());
    for (i, l) in urdf.links.iter().enumerate().rev() {
        by_name.insert(l.name.as_str(), i); // the first link of a name, as a scan finds it
    }
    // Joints by their parent link's name (as it is now).
    let mut children: HashMap<String, Vec<usize>> = HashMap::new();
    for (i, j) in urdf.joints.iter().enumerate() {
        children.entry(j.parent.link.clone()).or_default().push(i);
    }
    for ji in 0..joints.len() {
        let fold = joints[ji].as_ref().is_some_and(|j| {
            j.joint_type == urdf_rs::JointType::Fixed && !keep.contains(&j.child.link.as_str())
        });
        if !fold {
            continue;
        }
        let joint = joints[ji].take().expect("checked");
        let t = urdf_pose(&joint.origin);
        let Some(child) = by_name
            .remove(joint.child.link.as_str())
            .and_then(|ci| links[ci].take())
        else {
            continue;
        };
        let Some(&pi) = by_name.get(joint.parent.link.as_str()) else {
            continue;
        };
        let parent = links[pi].as_mut().expect("a named link is present");
        for mut c in child.collision {
            c.origin = iso_to_urdf(&(t * urdf_pose(&c.origin)));
            parent.collision.push(c);
        }
        for mut v in child.visual {
            v.origin = iso_to_urdf(&(t * urdf_pose(&v.origin)));
            parent.visual.push(v);
        }
        parent.inertial = merged_inertial(&parent.inertial, &child.inertial, &t);
        let moved = children.remove(&joint.child.link).unwrap_or_default();
        for &k in &moved {
            if let Some(j) = joints[k].as_mut() {
                j.parent.link = joint.parent.link.clone();
                j.origin = iso_to_urdf(&(t * urdf_pose(&j.origin)));
            }
        }
        children
            .entry(joint.parent.link.clone())
            .or_default()
            .extend(moved);
    }
    let mut link_of = vec![None; urdf.links.len()];
    let mut robot_links = Vec::new();
    for (o, l) in links.into_iter().enumerate() {
        if let Some(l) = l {
            link_of[o] = Some(robot_links.len());
            robot_links.push(l);
        }
    }
    let mut joint_of = vec![None; urdf.joints.len()];
    let mut robot_joints = Vec::new();
    for (o, j) in joints.into_iter().enumerate() {
        if let Some(j) = j {
            joint_of[o] = Some(robot_joints.len());
            robot_joints.push(j);
        }
    }
    let mut robot = urdf.clone();
    robot.links = robot_links;
    robot.joints = robot_joints;
    MergedUrdf {
        robot,
        link_of,
        joint_of,
    }
}

/// The inertial of a parent link and a child rigidly attached at `t` (the child's frame in
/// the parent's), in the parent frame: total mass, common COM, and the summed tensors by the
/// parallel-axis theorem.
fn merged_inertial(
    parent: &urdf_rs::Inertial,
    child: &urdf_rs::Inertial,
    t: &Isometry3<f64>,
) -> urdf_rs::Inertial {
    use nalgebra::Matrix3;
    // Inertials in the parent frame: COM c_i, tensor R_i I_i R_iᵀ about c_i.
    let part = |inr: &urdf_rs::Inertial, pose: &Isometry3<f64>| {
        let o = pose * urdf_pose(&inr.origin);
        let i = &inr.inertia;
        let m = Matrix3::new(
            i.ixx, i.ixy, i.ixz, i.ixy, i.iyy, i.iyz, i.ixz, i.iyz, i.izz,
        );
        let r = o.rotation.to_rotation_matrix();
        (
            inr.mass.value,
            o.translation.vector,
            r.matrix() * m * r.matrix().transpose(),
        )
    };
    let a = part(parent, &Isometry3::identity());
    let b = part(child, t);
    let m = a.0 + b.0;
    let c = if m > 0.0 {
        (a.0 * a.1 + b.0 * b.1) / m
    } else {
        a.1
    };
    let mut inertia = Matrix3::zeros();
    for (mi, ci, ii) in [a, b] {
        let d = ci - c;
        inertia += ii + mi * (Matrix3::identity() * d.norm_squared() - d * d.transpose());
    }
    urdf_rs::Inertial {
        origin: urdf_rs::Pose {
            xyz: urdf_rs::Vec3([c.x, c.y, c.z]),
            rpy: urdf_rs::Vec3([0.0; 3]),
        },
        mass: urdf_rs::Mass { value: m },
        inertia: urdf_rs::Inertia {
            ixx: inertia[(0, 0)],
            ixy: inertia[(0, 1)],
            ixz: inertia[(0, 2)],
            iyy: inertia[(1, 1)],
            iyz: inertia[(1, 2)],
            izz: inertia[(2, 2)],
        },
    }
}

/// Loads the merged URDF with rapier3d-urdf (fixed root, URDF inertials, meshes converted
/// by `mesh`, the model's `robot.mesh_collision`) and gives every link one compound collider.
fn load_multibody(merged: &urdf_rs::Robot, mesh: crate::geometry::MeshCollision) -> UrdfRobot {
    let options = UrdfLoaderOptions {
        make_roots_fixed: true,
        squeeze_empty_fixed_links: true,
        enable_joint_collisions: false,
        apply_imported_mass_props: true,
        mesh_converter: Some(mesh.converter()),
        rigid_body_blueprint: RigidBodyBuilder::dynamic()
            .gravity_scale(0.0)
            .can_sleep(false),
        // Explicit zero mass: the URDF inertials are the mass; this also skips computing
        // every hull's volume integral at each world build.
        collider_blueprint: ColliderBuilder::default().mass_properties(MassProperties::default()),
        ..UrdfLoaderOptions::default()
    };
    let mut robot = crate::geometry::load_urdf_robot(merged, options, mesh);
    // One compound collider per link instead of one collider per primitive: the
    // project's Panda has 92 primitives, and as separate colliders they cost the broad
    // and narrow phase more than the contacts are worth.
    for link in &mut robot.links {
        if link.colliders.len() > 1 {
            let parts: Vec<_> = link
                .colliders
                .iter()
                .map(|c| (*c.collider.position(), c.collider.shared_shape().clone()))
                .collect();
            let collider = ColliderBuilder::new(SharedShape::compound(parts))
                .mass_properties(MassProperties::default())
                .build();
            link.colliders = vec![rapier3d_urdf::UrdfCollider {
                collider,
                visual: None,
            }];
        }
    }
    robot
}

/// Maps the model's URDF indices to indices in the loaded Rapier robot.
struct RapierIndex<'a> {
    robot: &'a UrdfRobot,
    merged: &'a MergedUrdf,
    model: &'a RobotModel,
}

impl RapierIndex<'_> {
    /// Index in `robot.joints` of the joint that moves model link `link`.
    fn joint(&self, link: usize) -> Result<usize> {
        let l = &self.model.links[link];
        self.model_joint(l.urdf_joint.expect("a driven link has a joint"))
            .ok_or_else(|| {
                let name = l.joint_name.as_deref().unwrap_or_default();
                urdf_err(
                    &self.model.urdf_path,
                    format!("joint '{name}' was removed while loading"),
                )
            })
    }

    fn model_joint(&self, urdf_joint: usize) -> Option<usize> {
        let ui = self.merged.joint_of[urdf_joint]?;
        self.robot
            .joints
            .iter()
            .position(|j| j.source_urdf_joint_index() == ui)
    }

    /// Index in `robot.links` of the body of model link `link` (None if it has none).
    fn link(&self, link: usize) -> Option<usize> {
        let ui = self.merged.link_of[self.model.links[link].urdf_link]?;
        self.robot
            .links
            .iter()
            .position(|l| l.urdf_link_index == ui)
    }

    /// Rapier link index of each pad link; each must be a body with a collider.
    fn pad_links(&self) -> Result<[usize; 2]> {
        let mut ids = [0; 2];
        for (k, &f) in self.model.gripper.pads.iter().enumerate() {
            let name = &self.model.links[f].name;
            let err = |m: String| urdf_err(&self.model.urdf_path, m);
            let id = self
                .link(f)
                .ok_or_else(|| err(format!("pad link '{name}' has no body (empty link?)")))?;
            if self.robot.links[id].colliders.is_empty() {
                return Err(err(format!("pad link '{name}' has no collider")));
            }
            ids[k] = id;
        }
        Ok(ids)
    }

    /// The body carrying the TCP and the TCP in its frame: walks up fixed joints from a
    /// squeezed or merged link to one that has a body.
    fn tcp(&self) -> Result<(usize, Isometry3<f64>)> {
        let model = self.model;
        let mut tcp_local = model.tcp_offset;
        let mut l = model.tcp_link;
        loop {
            if let Some(id) = self.link(l) {
                return Ok((id, tcp_local));
            }
            let link = &model.links[l];
            let err = |m: &str| urdf_err(&model.urdf_path, format!("tcp link '{}' {m}", link.name));
            let (Some(parent), Some(pj)) = (link.parent, link.urdf_joint) else {
                return Err(err("has no body and no parent"));
            };
            if model.urdf.joints[pj].joint_type != urdf_rs::JointType::Fixed {
                return Err(err("has no body and a moving parent joint"));
            }
            tcp_local = link.origin * tcp_local;
            l = parent;
        }
    }
}

/// Links with collision elements must have produced colliders (an unresolved or
/// unsupported mesh is silent in the loader).
fn check_colliders(robot: &UrdfRobot, merged: &urdf_rs::Robot, path: &Path) -> Result<()> {
    for l in &robot.links {
        let ul = &merged.links[l.urdf_link_index];
        if !ul.collision.is_empty() && l.colliders.is_empty() {
            return Err(urdf_err(
                path,
                format!(
                    "link '{}': its collision geometry produced no collider (mesh path not found or unsupported?)",
                    ul.name
                ),
            ));
        }
    }
    Ok(())
}

impl PreparedArm {
    /// Prepares the arm of a checked [`RobotModel`] for Rapier: folds fixed links into their
    /// parents (the pad links stay), loads the multibody, and maps the model's joints and
    /// links to Rapier indices. The model has checked every name, type and effort; the
    /// errors left are the loader's (a link whose collision geometry produced no collider).
    pub fn new(model: &RobotModel) -> Result<Self> {
        let keep = model.gripper.pads.map(|f| model.links[f].name.as_str());
        let merged = merge_fixed_links(&model.urdf, &keep);
        let mut robot = load_multibody(&merged.robot, model.mesh_collision);
        if let Some(base) = &model.base {
            robot.append_transform(&crate::geometry::to_pose(base));
        }
        check_colliders(&robot, &merged.robot, &model.urdf_path)?;
        let index = RapierIndex {
            robot: &robot,
            merged: &merged,
            model,
        };
        let arm_joint_ids = model
            .arm_joint_links
            .iter()
            .map(|&l| index.joint(l))
            .collect::<Result<Vec<_>>>()?;
        let gripper_joints = model
            .gripper
            .joints
            .iter()
            .map(|g| {
                Ok(PreparedGripperJoint {
                    id: index.joint(g.link)?,
                    mimic: g.mimic,
                    prismatic: g.kind == JointKind::Prismatic,
                })
            })
            .collect::<Result<Vec<_>>>()?;
        let pad_link_ids = index.pad_links()?;
        let gap = gap_rule(model);
        let mut model_link = vec![usize::MAX; robot.links.len()];
        for l in 0..model.links.len() {
            if let Some(i) = index.link(l) {
                model_link[i] = l;
            }
        }
        let gripper_body = (model_link.iter())
            .map(|&l| (model.gripper.joints.iter()).any(|j| model.is_below(l, j.link)))
            .collect();
        let (tcp_link_id, tcp_local) = index.tcp()?;
        let arm_prismatic = model
            .arm_joint_links
            .iter()
            .map(|&l| model.links[l].kind == JointKind::Prismatic)
            .collect();
        Ok(PreparedArm {
            robot,
            n_arm: model.dof(),
            arm_joint_ids,
            arm_prismatic,
            arm_efforts: model.arm_limits.iter().map(|l| l.effort).collect(),
            gripper_joints,
            pad_link_ids,
            tcp_link_id,
            tcp_local,
            gap,
            width_slope: WidthSlope::of(model, matches!(gap, GapRule::Linear { .. }), false),
            drive_slope: WidthSlope::of(model, matches!(gap, GapRule::Linear { .. }), true),
            gripper_body,
        })
    }

    /// How each gripper joint follows the drive (the drive first).
    pub fn gripper_mimics(&self) -> Vec<Mimic> {
        self.gripper_joints.iter().map(|g| g.mimic).collect()
    }

    /// Number of arm joints.
    pub fn arm_dofs(&self) -> usize {
        self.n_arm
    }
}
