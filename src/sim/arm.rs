//! The arm prepared once for Rapier: the URDF's links merged and loaded as a multibody
//! blueprint, with the indices of the named joints and links, cloned into every trial world.

use std::collections::HashMap;
use std::path::Path;

use nalgebra::{Isometry3, Translation3, UnitQuaternion};
use rapier3d::prelude::{
    ColliderBuilder, MassProperties, MeshConverter, RigidBodyBuilder, SharedShape,
};
use rapier3d_urdf::{UrdfLoaderOptions, UrdfRobot};

/// The arm as data: a URDF and the names that matter for grasping.
#[derive(Clone, Debug)]
pub struct ArmSpec {
    /// The robot; mesh filenames must already be absolute paths.
    pub urdf: urdf_rs::Robot,
    /// The arm's joint names in chain order (revolute, or prismatic).
    pub arm_joints: Vec<String>,
    /// The two prismatic finger joints; the second mirrors the first (URDF mimic).
    pub finger_joints: [String; 2],
    /// The links whose colliders are the fingers.
    pub finger_links: [String; 2],
    /// The link the TCP is attached to.
    pub tcp_link: String,
    /// TCP = pose(tcp_link) * tcp_offset.
    pub tcp_offset: Isometry3<f64>,
}

/// Everything derived once from an [`ArmSpec`]: the loaded Rapier robot (shapes shared),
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
    /// Index in `robot.joints` of the two finger joints.
    pub(crate) finger_joint_ids: [usize; 2],
    /// Index in `robot.links` of the two finger links.
    pub(crate) finger_link_ids: [usize; 2],
    /// Index in `robot.links` of the body carrying the TCP.
    pub(crate) tcp_link_id: usize,
    /// TCP in that body's frame (includes fixed joints of squeezed links and `tcp_offset`).
    pub(crate) tcp_local: Isometry3<f64>,
    /// Number of arm joints.
    pub(crate) n_arm: usize,
}

const _: () = {
    const fn assert_send_sync<T: Send + Sync>() {}
    assert_send_sync::<PreparedArm>();
};

fn urdf_origin(o: &urdf_rs::Pose) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(o.xyz[0], o.xyz[1], o.xyz[2]),
        UnitQuaternion::from_euler_angles(o.rpy[0], o.rpy[1], o.rpy[2]),
    )
}

fn iso_to_urdf(iso: &Isometry3<f64>) -> urdf_rs::Pose {
    let (r, p, y) = iso.rotation.euler_angles();
    let t = iso.translation.vector;
    urdf_rs::Pose {
        xyz: urdf_rs::Vec3([t.x, t.y, t.z]),
        rpy: urdf_rs::Vec3([r, p, y]),
    }
}

/// Folds every link attached by a fixed joint into its parent (collisions, visuals and the
/// inertial, by the parallel-axis theorem), except the links in `keep`. A multibody pays for
/// every link in each substep's mass matrix, moving or not.
fn merge_fixed_links(urdf: &urdf_rs::Robot, keep: &[&str]) -> urdf_rs::Robot {
    use nalgebra::Matrix3;
    let mut robot = urdf.clone();
    while let Some(ji) = robot.joints.iter().position(|j| {
        j.joint_type == urdf_rs::JointType::Fixed && !keep.contains(&j.child.link.as_str())
    }) {
        let joint = robot.joints.remove(ji);
        let t = urdf_origin(&joint.origin);
        let Some(ci) = robot.links.iter().position(|l| l.name == joint.child.link) else {
            continue;
        };
        let child = robot.links.remove(ci);
        let Some(parent) = robot.links.iter_mut().find(|l| l.name == joint.parent.link) else {
            continue;
        };
        for mut c in child.collision {
            c.origin = iso_to_urdf(&(t * urdf_origin(&c.origin)));
            parent.collision.push(c);
        }
        for mut v in child.visual {
            v.origin = iso_to_urdf(&(t * urdf_origin(&v.origin)));
            parent.visual.push(v);
        }
        // Inertials in the parent frame: COM c_i, tensor R_i I_i R_iᵀ about c_i.
        let part = |inr: &urdf_rs::Inertial, pose: &Isometry3<f64>| {
            let o = pose * urdf_origin(&inr.origin);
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
        let a = part(&parent.inertial, &Isometry3::identity());
        let b = part(&child.inertial, &t);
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
        parent.inertial = urdf_rs::Inertial {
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
        };
        for j in robot
            .joints
            .iter_mut()
            .filter(|j| j.parent.link == joint.child.link)
        {
            j.parent.link = joint.parent.link.clone();
            j.origin = iso_to_urdf(&(t * urdf_origin(&j.origin)));
        }
    }
    robot
}

impl PreparedArm {
    /// Loads the arm once. Errors name unknown or unsuitable joints and links, and links whose
    /// collision meshes produced no collider (an unresolved path is silent in the loader).
    pub fn new(spec: &ArmSpec) -> Result<Self, String> {
        let urdf = &spec.urdf;
        let joint_idx: HashMap<&str, usize> = urdf
            .joints
            .iter()
            .enumerate()
            .map(|(i, j)| (j.name.as_str(), i))
            .collect();
        let link_idx: HashMap<&str, usize> = urdf
            .links
            .iter()
            .enumerate()
            .map(|(i, l)| (l.name.as_str(), i))
            .collect();

        let unknown_joints: Vec<&str> = spec
            .arm_joints
            .iter()
            .chain(spec.finger_joints.iter())
            .map(String::as_str)
            .filter(|n| !joint_idx.contains_key(n))
            .collect();
        let unknown_links: Vec<&str> = spec
            .finger_links
            .iter()
            .chain(std::iter::once(&spec.tcp_link))
            .map(String::as_str)
            .filter(|n| !link_idx.contains_key(n))
            .collect();
        if !unknown_joints.is_empty() || !unknown_links.is_empty() {
            return Err(format!(
                "robot '{}': unknown joints [{}], unknown links [{}]",
                urdf.name,
                unknown_joints.join(", "),
                unknown_links.join(", ")
            ));
        }
        if spec.arm_joints.is_empty() {
            return Err("arm_joints is empty".into());
        }
        use urdf_rs::JointType as T;
        let mut arm_prismatic = Vec::new();
        let mut arm_efforts = Vec::new();
        for name in &spec.arm_joints {
            let j = &urdf.joints[joint_idx[name.as_str()]];
            match j.joint_type {
                T::Revolute | T::Continuous => arm_prismatic.push(false),
                T::Prismatic => arm_prismatic.push(true),
                _ => {
                    return Err(format!(
                        "arm joint '{name}': expected revolute or prismatic"
                    ))
                }
            }
            if !(j.limit.effort.is_finite() && j.limit.effort > 0.0) {
                return Err(format!(
                    "arm joint '{name}': limit.effort = {} (needed as the motor's max force)",
                    j.limit.effort
                ));
            }
            arm_efforts.push(j.limit.effort);
        }
        for name in &spec.finger_joints {
            if urdf.joints[joint_idx[name.as_str()]].joint_type != T::Prismatic {
                return Err(format!("finger joint '{name}': expected prismatic"));
            }
        }

        let options = UrdfLoaderOptions {
            make_roots_fixed: true,
            squeeze_empty_fixed_links: true,
            enable_joint_collisions: false,
            apply_imported_mass_props: true,
            mesh_converter: Some(MeshConverter::ConvexHull),
            rigid_body_blueprint: RigidBodyBuilder::dynamic()
                .gravity_scale(0.0)
                .can_sleep(false),
            // Explicit zero mass: the URDF inertials are the mass; this also skips computing
            // every hull's volume integral at each world build.
            collider_blueprint: ColliderBuilder::default()
                .mass_properties(MassProperties::default()),
            ..UrdfLoaderOptions::default()
        };
        let keep: Vec<&str> = spec.finger_links.iter().map(String::as_str).collect();
        let merged = merge_fixed_links(urdf, &keep);
        let mut robot = UrdfRobot::from_robot(&merged, options, Path::new("/"));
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

        // Links with collision elements must have produced colliders.
        for l in &robot.links {
            let ul = &merged.links[l.urdf_link_index];
            if !ul.collision.is_empty() && l.colliders.is_empty() {
                return Err(format!(
                    "link '{}': its collision geometry produced no collider (mesh path not found or unsupported?)",
                    ul.name
                ));
            }
        }

        let m_joint_idx: HashMap<&str, usize> = merged
            .joints
            .iter()
            .enumerate()
            .map(|(i, j)| (j.name.as_str(), i))
            .collect();
        let m_link_idx: HashMap<&str, usize> = merged
            .links
            .iter()
            .enumerate()
            .map(|(i, l)| (l.name.as_str(), i))
            .collect();
        let rapier_joint = |name: &str| -> Result<usize, String> {
            let ui = m_joint_idx[name];
            robot
                .joints
                .iter()
                .position(|j| j.source_urdf_joint_index() == ui)
                .ok_or_else(|| format!("joint '{name}' was removed while loading"))
        };
        let rapier_link = |name: &str| {
            let ui = *m_link_idx.get(name)?;
            robot.links.iter().position(|l| l.urdf_link_index == ui)
        };

        let arm_joint_ids = spec
            .arm_joints
            .iter()
            .map(|n| rapier_joint(n))
            .collect::<Result<Vec<_>, _>>()?;
        let finger_joint_ids = [
            rapier_joint(&spec.finger_joints[0])?,
            rapier_joint(&spec.finger_joints[1])?,
        ];
        let mut finger_link_ids = [0; 2];
        for (k, name) in spec.finger_links.iter().enumerate() {
            let id = rapier_link(name)
                .ok_or_else(|| format!("finger link '{name}' has no body (empty link?)"))?;
            if robot.links[id].colliders.is_empty() {
                return Err(format!("finger link '{name}' has no collider"));
            }
            finger_link_ids[k] = id;
        }

        // TCP: walk up fixed joints from a squeezed (empty) link to a body that exists.
        let mut tcp_local = spec.tcp_offset;
        let mut ui = link_idx[spec.tcp_link.as_str()];
        let tcp_link_id = loop {
            if let Some(id) = rapier_link(&urdf.links[ui].name) {
                break id;
            }
            let name = &urdf.links[ui].name;
            let pj = urdf
                .joints
                .iter()
                .find(|j| j.child.link == *name)
                .ok_or_else(|| format!("tcp link '{name}' has no body and no parent"))?;
            if pj.joint_type != T::Fixed {
                return Err(format!(
                    "tcp link '{name}' has no body and a moving parent joint"
                ));
            }
            tcp_local = urdf_origin(&pj.origin) * tcp_local;
            ui = link_idx[pj.parent.link.as_str()];
        };

        Ok(PreparedArm {
            robot,
            n_arm: spec.arm_joints.len(),
            arm_joint_ids,
            arm_prismatic,
            arm_efforts,
            finger_joint_ids,
            finger_link_ids,
            tcp_link_id,
            tcp_local,
        })
    }

    /// Number of arm joints.
    pub fn arm_dofs(&self) -> usize {
        self.n_arm
    }
}
