//! The arm and its gripper inside one trial world: one Rapier multibody (the robot in reduced
//! coordinates, so a finger's rail or a knuckle's hinge holds exactly), in one of two forms
//! (`physics.arm`):
//!
//! - **dynamic**: every arm joint driven by a motor along the plan (position target and
//!   velocity feed-forward), so the arm yields when it hits something and lags a little on
//!   fast moves;
//! - **kinematic**: the arm's joints are Rapier's kinematic multibody joints, moved every step
//!   exactly along the plan (the arm of a position-controlled robot whose controller tracks
//!   perfectly): the engine never changes their velocities, and the multibody's mass matrix is
//!   sized by the gripper's degrees of freedom alone. Contacts of the pads and of any arm link
//!   with the cylinder stay fully dynamic; an arm link pushes the cylinder without yielding.
//!   Rapier 0.36 cannot solve a motor or a limit of a multibody that also has kinematic
//!   degrees of freedom (its rows are the full size, the factorisation the reduced one), so
//!   this form carries no motors and no limits: the gripper is driven by joint springs,
//!   damping and forces (see [`JointDrive`]), which need neither.
//!
//! The gripper is driven the same way in both forms.

use rapier3d::dynamics::{GenericJoint, JointAxesMask, Multibody, MultibodyDofCoupling};
use rapier3d::math::Vector;
use rapier3d::prelude::{
    ColliderHandle, JointAxis, MotorModel, MultibodyJointHandle, PhysicsWorld, RigidBodyHandle,
    RigidBodySet,
};
use rapier3d_urdf::{UrdfColliderHandle, UrdfLinkHandle, UrdfRobot, UrdfRobotHandles};

use crate::robot::gripper::Mimic;
use crate::sim::arm::PreparedArm;
use crate::sim::grip::JointDrive;
use crate::sim::settings::{ArmMode, PhysicsSettings};

/// Joint reference: positions and velocities.
#[derive(Clone, Debug, Default)]
pub struct JointRef {
    /// Target joint positions (rad or m).
    pub q: Vec<f64>,
    /// Feed-forward joint velocities (rad/s or m/s).
    pub qd: Vec<f64>,
}

/// The arm's joints in the multibody.
pub struct ArmJoints {
    /// A joint handle of the multibody (its first arm joint), to reach it.
    pub handle: MultibodyJointHandle,
    /// Multibody link id of each arm joint, in the model's arm joint order.
    pub links: Vec<usize>,
    /// Index of each arm joint's coordinate in its link's joint coordinates.
    pub coords: Vec<usize>,
    /// Motor axis of each arm joint (dynamic arm).
    pub axes: Vec<JointAxis>,
    /// Whether the arm's joints are kinematic (moved along the plan) rather than motor-driven.
    pub kinematic: bool,
}

/// One gripper joint in the multibody.
#[derive(Clone, Copy, Debug)]
pub struct GripperJoint {
    /// Its multibody link id.
    pub link: usize,
    /// Index of its coordinate in the link's joint coordinates and spatial axes (0 = LinX
    /// for prismatic, 3 = AngX for revolute).
    pub coord: usize,
    /// How it follows the drive.
    pub mimic: Mimic,
}

/// Handles of the arm inside one trial world.
pub struct ArmHandles {
    /// The arm's joints.
    pub joints: ArmJoints,
    /// The gripper joints (drive first, then its followers).
    pub gripper: Vec<GripperJoint>,
    /// The rigid body whose pose times the prepared TCP offset is the TCP.
    pub tcp_body: RigidBodyHandle,
    /// Colliders of each pad link.
    pub pad_colliders: [Vec<ColliderHandle>; 2],
    /// Every robot rigid body, in link order (for runaway checks and resets).
    pub bodies: Vec<RigidBodyHandle>,
}

/// The motor axis of a one-DoF joint and the index of its coordinate in the link's joint
/// coordinates: (LinX, 0) for a prismatic joint, (AngX, 3) for a revolute one.
fn axis_of(prismatic: bool) -> (JointAxis, usize) {
    if prismatic {
        (JointAxis::LinX, 0)
    } else {
        (JointAxis::AngX, 3)
    }
}

/// Inserts the arm (its colliders already set up in `robot`) at `home` with the gripper
/// drive at `open`: a dynamic arm with its motors aimed at home and, when the settings say
/// so, the followers coupled; a kinematic arm without motors or limits.
pub fn insert(
    world: &mut PhysicsWorld,
    arm: &PreparedArm,
    robot: UrdfRobot,
    phys: &PhysicsSettings,
    home: &[f64],
    open: f64,
) -> ArmHandles {
    let kinematic = phys.arm == ArmMode::Kinematic;
    let handles = insert_robot(world, arm, robot, kinematic);
    let mbj = &world.multibody_joints;
    let link_of = |j: usize| {
        let h = handles.joints[j]
            .joint
            .expect("a robot joint in the multibody");
        mbj.get(h).map(|(_, id)| id).expect("joint in multibody")
    };
    let arm_joints = ArmJoints {
        handle: handles.joints[arm.arm_joint_ids[0]]
            .joint
            .expect("arm joint"),
        links: arm.arm_joint_ids.iter().map(|&j| link_of(j)).collect(),
        coords: arm.arm_prismatic.iter().map(|&p| axis_of(p).1).collect(),
        axes: arm.arm_prismatic.iter().map(|&p| axis_of(p).0).collect(),
        kinematic,
    };
    let gripper = (arm.gripper_joints.iter())
        .map(|g| GripperJoint {
            link: link_of(g.id),
            coord: axis_of(g.prismatic).1,
            mimic: g.mimic,
        })
        .collect();
    let pad = |k: usize| {
        let link = &handles.links[arm.pad_link_ids[k]];
        link.colliders.iter().map(|c| c.handle).collect()
    };
    let h = ArmHandles {
        joints: arm_joints,
        gripper,
        tcp_body: handles.links[arm.tcp_link_id].body,
        pad_colliders: [pad(0), pad(1)],
        bodies: handles.links.iter().map(|l| l.body).collect(),
    };
    let (mb, _) = world
        .multibody_joints
        .get_mut(h.joints.handle)
        .expect("arm multibody");
    place_home(mb, &mut world.bodies, &h, home, open);
    if !kinematic {
        if phys.gripper_followers.couples() {
            couple_followers(mb, &h.gripper);
        }
        set_arm_motors(mb, arm, phys, &h.joints, home);
    }
    // Rigid bodies were moved by hand: zero their velocities too.
    for &b in &h.bodies {
        if let Some(rb) = world.bodies.get_mut(b) {
            rb.set_linvel(Vector::ZERO, false);
            rb.set_angvel(Vector::ZERO, false);
        }
    }
    h
}

/// Inserts the robot's bodies, colliders and multibody joints, self-contacts off: as
/// rapier3d-urdf does for a dynamic arm; for a kinematic one, the joints not leading into
/// the gripper kinematic and every joint without motors or limits.
fn insert_robot(
    world: &mut PhysicsWorld,
    arm: &PreparedArm,
    mut robot: UrdfRobot,
    kinematic: bool,
) -> UrdfRobotHandles<Option<MultibodyJointHandle>> {
    if !kinematic {
        return robot.insert_using_multibody_joints(
            &mut world.bodies,
            &mut world.colliders,
            &mut world.multibody_joints,
            rapier3d_urdf::UrdfMultibodyOptions::DISABLE_SELF_CONTACTS,
        );
    }
    let links: Vec<UrdfLinkHandle> = (robot.links.drain(..))
        .map(|link| {
            let body = world.bodies.insert(link.body);
            let colliders = (link.colliders.into_iter())
                .map(|co| UrdfColliderHandle {
                    handle: world.colliders.insert_with_parent(
                        co.collider,
                        body,
                        &mut world.bodies,
                    ),
                    visual: co.visual,
                })
                .collect();
            UrdfLinkHandle { body, colliders }
        })
        .collect();
    let joints = (robot.joints.drain(..))
        .map(|j| {
            let (link1, link2) = (links[j.link1].body, links[j.link2].body);
            let mut data: GenericJoint = j.joint;
            data.limit_axes = JointAxesMask::empty();
            data.motor_axes = JointAxesMask::empty();
            let mbj = &mut world.multibody_joints;
            let joint = if arm.gripper_body[j.link2] {
                mbj.insert(link1, link2, data, false)
            } else {
                mbj.insert_kinematic(link1, link2, data, false)
            };
            if let Some((mb, _)) = joint.and_then(|h| mbj.get_mut(h)) {
                mb.set_self_contacts_enabled(false);
            }
            rapier3d_urdf::UrdfJointHandle {
                joint,
                link1,
                link2,
            }
        })
        .collect();
    UrdfRobotHandles { links, joints }
}

/// Joints were inserted at q = 0: writes home and the open gripper, runs forward
/// kinematics, moves the bodies there and zeroes the joint velocities.
fn place_home(
    mb: &mut Multibody,
    bodies: &mut RigidBodySet,
    h: &ArmHandles,
    home: &[f64],
    open: f64,
) {
    // Settle the root type and dof count, taking the root pose from its body (the base).
    mb.forward_kinematics(bodies, true);
    let mut disp = vec![0.0f32; mb.ndofs()];
    for (k, &l) in h.joints.links.iter().enumerate() {
        let a = mb.link(l).expect("arm link").assembly_id();
        disp[a] = home[k] as f32;
    }
    for g in &h.gripper {
        let a = mb.link(g.link).expect("gripper link").assembly_id();
        disp[a] = g.mimic.value(open) as f32;
    }
    mb.apply_displacements(&disp);
    mb.forward_kinematics(bodies, false);
    mb.update_rigid_bodies(bodies, true);
    mb.generalized_velocity_mut().fill(0.0);
}

/// Every follower holds its URDF mimic relation to the drive (ignored by the loader) as a
/// multibody DoF coupling: q_follower = multiplier · q_drive + offset.
fn couple_followers(mb: &mut Multibody, gripper: &[GripperJoint]) {
    let ids: Vec<usize> = (gripper.iter())
        .map(|g| mb.link(g.link).expect("gripper link").link_id())
        .collect();
    for (g, &id) in gripper.iter().zip(&ids).skip(1) {
        let coupling = MultibodyDofCoupling {
            link1: ids[0],
            dof1: 0,
            axis1: gripper[0].coord,
            link2: id,
            dof2: 0,
            axis2: g.coord,
            coeff: g.mimic.multiplier as f32,
            offset: g.mimic.offset as f32,
        };
        mb.add_dof_coupling(coupling);
    }
}

/// Acceleration-based motors on every arm joint of a dynamic arm, aimed at home, their
/// force limits the URDF efforts.
fn set_arm_motors(
    mb: &mut Multibody,
    arm: &PreparedArm,
    phys: &PhysicsSettings,
    j: &ArmJoints,
    home: &[f64],
) {
    for (k, &l) in j.links.iter().enumerate() {
        let data = &mut mb.link_mut(l).expect("arm link").joint.data;
        let ax = j.axes[k];
        data.set_motor_model(ax, MotorModel::AccelerationBased);
        data.set_motor(
            ax,
            home[k] as f32,
            0.0,
            phys.arm_kp as f32,
            phys.arm_kd as f32,
        );
        data.set_motor_max_force(ax, (arm.arm_efforts[k] * phys.arm_effort_scale) as f32);
    }
}

/// Each gripper joint's value and rate (m and m/s, or rad and rad/s), drive first.
pub fn gripper_state(world: &PhysicsWorld, h: &ArmHandles, out: &mut Vec<(f64, f64)>) {
    out.clear();
    let Some((mb, _)) = world.multibody_joints.get(h.joints.handle) else {
        return;
    };
    out.extend(h.gripper.iter().map(|g| {
        mb.link(g.link).map_or((f64::NAN, f64::NAN), |link| {
            let v = mb.joint_velocity(link)[0] as f64;
            (link.joint.coords()[g.coord] as f64, v)
        })
    }));
}

/// Drives the gripper's joints for the next step: each joint's spring and damping, and its
/// effort as a pair of equal and opposite wrenches on the joint's two bodies (so it acts on
/// that joint's coordinate alone).
pub fn write_gripper(world: &mut PhysicsWorld, h: &ArmHandles, drives: &[JointDrive]) {
    let Some((mb, _)) = world.multibody_joints.get_mut(h.joints.handle) else {
        return;
    };
    for (g, d) in h.gripper.iter().zip(drives) {
        let Some(link) = mb.link_mut(g.link) else {
            continue;
        };
        link.joint
            .set_spring(g.coord, d.stiffness as f32, d.rest as f32);
        let a = link.assembly_id();
        mb.damping_mut()[a] = d.damping as f32;
    }
    // A parent may carry several joints (the Panda's hand both fingers): clear, then add.
    for g in &h.gripper {
        for b in joint_bodies(mb, g).into_iter().flatten() {
            if let Some(rb) = world.bodies.get_mut(b) {
                rb.reset_forces(false);
                rb.reset_torques(false);
            }
        }
    }
    for (g, d) in h.gripper.iter().zip(drives) {
        push(mb, &mut world.bodies, g, d.effort);
    }
}

/// The child and the parent body of gripper joint `g`.
fn joint_bodies(mb: &Multibody, g: &GripperJoint) -> [Option<RigidBodyHandle>; 2] {
    let link = mb.link(g.link);
    let parent = link.and_then(|l| l.parent_id()).and_then(|p| mb.link(p));
    [
        link.map(|l| l.rigid_body_handle()),
        parent.map(|p| p.rigid_body_handle()),
    ]
}

/// Adds generalized effort `e` (N or N·m) on gripper joint `g`: a force (prismatic) or torque
/// (revolute) along the joint's axis on its child body, and the opposite wrench about the same
/// point on its parent, so no other joint feels it.
fn push(mb: &Multibody, bodies: &mut RigidBodySet, g: &GripperJoint, e: f64) {
    let Some(link) = mb.link(g.link) else {
        return;
    };
    let Some(parent) = link.parent_id().and_then(|p| mb.link(p)) else {
        return;
    };
    let (c, p) = (link.rigid_body_handle(), parent.rigid_body_handle());
    let frame = link.joint().data.local_frame2;
    let axis = bodies[c].position().rotation * (frame.rotation * Vector::X);
    let (cc, cp) = (bodies[c].center_of_mass(), bodies[p].center_of_mass());
    let e = e as f32;
    if g.coord == 0 {
        let f = axis * e;
        bodies[c].add_force(f, false);
        bodies[p].add_force(-f, false);
        // The parent's force acts at the child's centre of mass.
        bodies[p].add_torque((cc - cp).cross(-f), false);
    } else {
        bodies[c].add_torque(axis * e, false);
        bodies[p].add_torque(-axis * e, false);
    }
}

/// Moves the arm along its reference for the next step of length `h`: the motor targets `r`
/// (position at the step's start, velocity over it) of a dynamic arm, or a kinematic arm's
/// joint velocities that take it to `end`, the reference at the step's end.
pub fn drive_arm(world: &mut PhysicsWorld, h: &ArmHandles, r: &JointRef, end: &[f64], step: f64) {
    let j = &h.joints;
    let Some((mb, _)) = world.multibody_joints.get_mut(j.handle) else {
        return;
    };
    for (k, &l) in j.links.iter().enumerate() {
        if j.kinematic {
            let Some(link) = mb.link(l) else { continue };
            let (a, q) = (link.assembly_id(), link.joint.coords()[j.coords[k]] as f64);
            mb.generalized_velocity_mut()[a] = ((end[k] - q) / step) as f32;
        } else if let Some(link) = mb.link_mut(l) {
            let m = &mut link.joint.data.motors[j.axes[k] as usize];
            m.target_pos = r.q[k] as f32;
            m.target_vel = r.qd[k] as f32;
        }
    }
}

/// The arm's joint values now.
pub fn arm_q(world: &PhysicsWorld, h: &ArmHandles, out: &mut Vec<f64>) {
    out.clear();
    let j = &h.joints;
    let Some((mb, _)) = world.multibody_joints.get(j.handle) else {
        return;
    };
    for (k, &l) in j.links.iter().enumerate() {
        out.push(
            mb.link(l)
                .map_or(f64::NAN, |x| x.joint.coords()[j.coords[k]] as f64),
        );
    }
}
