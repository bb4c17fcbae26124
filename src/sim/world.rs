//! Builds the Rapier world of one dynamic trial (table, cylinder, arm, in that order) from
//! the arm, the cylinder and a [`WorldSpec`].
//! Pose conversions go through [`crate::geometry`], the one nalgebra ↔ glam border.

use nalgebra::{Isometry3, Point3, Translation3};
use rapier3d::dynamics::{Multibody, MultibodyDofCoupling};
use rapier3d::math::Vector;
use rapier3d::prelude::{
    CoefficientCombineRule, ColliderBuilder, ColliderHandle, FrictionModel, Group,
    IntegrationParameters, InteractionGroups, InteractionTestMode, JointAxis, MotorModel,
    MultibodyJointHandle, PhysicsWorld, RigidBodyBuilder, RigidBodyHandle, RigidBodySet,
    SpringCoefficients,
};
use rapier3d_urdf::{UrdfMultibodyOptions, UrdfRobotHandles};

use crate::geometry::cylinder_rotation;
use crate::grasp::sampling::{Cylinder, TableConfig};
use crate::robot::gripper::Mimic;
use crate::sim::arm::PreparedArm;
use crate::sim::settings::{FrictionCombine, FrictionModelSetting, PhysicsSettings};

/// Pose and vector conversions at the nalgebra ↔ Rapier border (from [`crate::geometry`]).
pub use crate::geometry::{
    from_pose as pose_to_iso, from_vector as vec_to_na, to_pose as iso_to_pose,
};

/// Handles of the arm inside one trial world.
pub struct ArmHandles {
    /// A joint handle of the arm multibody (its first arm joint), to reach the multibody.
    pub multibody: MultibodyJointHandle,
    /// Multibody link id of each arm joint, in [`crate::robot::model::RobotModel::arm_joint_names`] order.
    pub arm_links: Vec<usize>,
    /// Index of each arm joint's coordinate in its link's joint coordinates (3 = revolute, 0 = prismatic).
    pub arm_axes: Vec<usize>,
    /// Motor axis of each arm joint.
    pub arm_motor_axes: Vec<JointAxis>,
    /// The gripper joints (drive first, then its followers).
    pub gripper: Vec<GripperAxis>,
    /// The rigid body whose pose times the prepared TCP offset is the TCP.
    pub tcp_body: RigidBodyHandle,
    /// Colliders of each pad link.
    pub pad_colliders: [Vec<ColliderHandle>; 2],
    /// Every arm rigid body, in link order (for runaway checks).
    pub bodies: Vec<RigidBodyHandle>,
}

/// One gripper joint in the multibody.
#[derive(Clone, Copy, Debug)]
pub struct GripperAxis {
    /// Multibody link id of the joint.
    pub link: usize,
    /// Its motor axis (LinX for prismatic, AngX for revolute).
    pub axis: JointAxis,
    /// Index of its coordinate in the link's joint coordinates (0 prismatic, 3 revolute).
    pub coord: usize,
    /// How it follows the drive.
    pub mimic: Mimic,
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

/// One trial's world and the handles the controller and checks need.
pub struct TrialWorld {
    /// The Rapier state.
    pub world: PhysicsWorld,
    /// The cylinder body.
    pub cylinder: RigidBodyHandle,
    /// The cylinder collider.
    pub cylinder_collider: ColliderHandle,
    /// The arm.
    pub arm: ArmHandles,
}

fn combine_rule(c: FrictionCombine) -> CoefficientCombineRule {
    match c {
        FrictionCombine::Average => CoefficientCombineRule::Average,
        FrictionCombine::Min => CoefficientCombineRule::Min,
        FrictionCombine::Multiply => CoefficientCombineRule::Multiply,
        FrictionCombine::Max => CoefficientCombineRule::Max,
        FrictionCombine::GeometricMean => CoefficientCombineRule::GeometricMean,
    }
}

/// Rapier integration parameters from the settings.
pub fn integration_parameters(phys: &PhysicsSettings) -> IntegrationParameters {
    let soft = SpringCoefficients::new(
        phys.contact_natural_frequency as f32,
        phys.contact_damping_ratio as f32,
    );
    IntegrationParameters {
        dt: phys.dt as f32,
        num_solver_iterations: phys.solver_iterations,
        num_internal_pgs_iterations: phys.internal_pgs_iterations,
        contact_recycling: phys.contact_recycling,
        max_ccd_substeps: phys.ccd_substeps,
        friction_model: match phys.friction_model {
            FrictionModelSetting::Coulomb => FrictionModel::Coulomb,
            FrictionModelSetting::Simplified => FrictionModel::Simplified,
        },
        contact_softness: soft,
        static_contact_softness: soft,
        ..IntegrationParameters::default()
    }
}

/// What a trial world is built from besides the arm and the cylinder: the physics settings,
/// the table and the cylinder's friction, borrowed from the scene (and checked when it was
/// loaded, [`crate::scene::validate`]).
#[derive(Clone, Copy, Debug)]
pub struct WorldSpec<'a> {
    /// The scene's `[physics]`.
    pub physics: &'a PhysicsSettings,
    /// The scene's `[table]`: fixed cuboid, top face at z = 0.
    pub table: &'a TableConfig,
    /// Friction coefficient of the cylinder (the scene's `cylinder.friction`).
    pub cylinder_friction: f64,
}

/// Builds the world: table, cylinder, arm (fixed order, so results are bit-deterministic),
/// puts the arm at `home` with the gripper drive at `open` (its followers at their mimic
/// values), and aims every motor at that pose.
pub fn build(
    arm: &PreparedArm,
    cyl: &Cylinder,
    spec: &WorldSpec,
    home: &[f64],
    open: f64,
) -> TrialWorld {
    let phys = spec.physics;
    let mut world = PhysicsWorld {
        gravity: Vector::new(0.0, 0.0, -phys.gravity as f32),
        integration_parameters: integration_parameters(phys),
        ..PhysicsWorld::default()
    };
    let rule = combine_rule(phys.friction_combine);
    insert_table(&mut world, spec.table, rule);
    let (cylinder, cylinder_collider) =
        insert_cylinder(&mut world, cyl, phys, spec.cylinder_friction, rule);
    let arm_handles = insert_arm(&mut world, arm, phys, rule);
    {
        let (mb, _) = world
            .multibody_joints
            .get_mut(arm_handles.multibody)
            .expect("arm multibody");
        place_home(mb, &mut world.bodies, &arm_handles, home, open);
        if phys.gripper_followers.couples() {
            couple_followers(mb, &arm_handles);
        }
        set_motors(mb, arm, phys, &arm_handles, home, open);
    }
    // Rigid bodies were moved by hand: zero their velocities too.
    for &b in &arm_handles.bodies {
        if let Some(rb) = world.bodies.get_mut(b) {
            rb.set_linvel(Vector::ZERO, false);
            rb.set_angvel(Vector::ZERO, false);
        }
    }
    TrialWorld {
        world,
        cylinder,
        cylinder_collider,
        arm: arm_handles,
    }
}

/// Arm colliders only meet the table and the cylinder (group 1 against group 2).
const ARM_GROUPS: InteractionGroups =
    InteractionGroups::new(Group::GROUP_1, Group::GROUP_2, InteractionTestMode::And);

/// The table: a fixed cuboid, top face at z = 0.
fn insert_table(world: &mut PhysicsWorld, t: &TableConfig, rule: CoefficientCombineRule) {
    let half_t = 0.5 * t.thickness;
    let table = world
        .bodies
        .insert(RigidBodyBuilder::fixed().translation(Vector::new(
            t.center[0] as f32,
            t.center[1] as f32,
            -half_t as f32,
        )));
    world.colliders.insert_with_parent(
        ColliderBuilder::cuboid(
            (0.5 * t.size[0]) as f32,
            (0.5 * t.size[1]) as f32,
            half_t as f32,
        )
        .friction(t.friction as f32)
        .friction_combine_rule(rule),
        table,
        &mut world.bodies,
    );
}

/// The cylinder: dynamic (kinematic when held); Rapier cylinders are y-up, so y is rotated
/// onto the axis.
fn insert_cylinder(
    world: &mut PhysicsWorld,
    cyl: &Cylinder,
    phys: &PhysicsSettings,
    friction: f64,
    rule: CoefficientCombineRule,
) -> (RigidBodyHandle, ColliderHandle) {
    let cyl_pose = Isometry3::from_parts(
        Translation3::from(cyl.center.coords),
        cylinder_rotation(&cyl.axis),
    );
    let builder = if cyl.held {
        RigidBodyBuilder::kinematic_position_based()
    } else {
        RigidBodyBuilder::dynamic()
    };
    let cylinder = world.bodies.insert(
        builder
            .pose(iso_to_pose(&cyl_pose))
            .angular_damping(phys.cylinder_angular_damping as f32)
            .linear_damping(phys.cylinder_linear_damping as f32)
            .can_sleep(false),
    );
    let collider = world.colliders.insert_with_parent(
        cylinder_shape(cyl, phys.cylinder_prism_sides)
            .mass(cyl.mass as f32)
            .friction(friction as f32)
            .friction_combine_rule(rule),
        cylinder,
        &mut world.bodies,
    );
    (cylinder, collider)
}

/// The cylinder's collider shape: Rapier's exact cylinder (`sides` < 3) or a convex prism.
fn cylinder_shape(cyl: &Cylinder, sides: usize) -> ColliderBuilder {
    let half_h = (0.5 * cyl.height) as f32;
    match sides {
        n if n >= 3 => {
            // Vertices at (k + ½)·2π/n around local y: a face is centred on local +x.
            let mut pts = Vec::with_capacity(2 * n);
            for k in 0..n {
                let a = (k as f64 + 0.5) * std::f64::consts::TAU / n as f64;
                let (x, z) = ((cyl.radius * a.cos()) as f32, (cyl.radius * a.sin()) as f32);
                pts.push(Vector::new(x, -half_h, z));
                pts.push(Vector::new(x, half_h, z));
            }
            ColliderBuilder::convex_hull(&pts)
                .unwrap_or_else(|| ColliderBuilder::cylinder(half_h, cyl.radius as f32))
        }
        _ => ColliderBuilder::cylinder(half_h, cyl.radius as f32),
    }
}

/// The arm: a multibody, self-contacts off, links weightless (gravity compensated), at q = 0.
fn insert_arm(
    world: &mut PhysicsWorld,
    arm: &PreparedArm,
    phys: &PhysicsSettings,
    rule: CoefficientCombineRule,
) -> ArmHandles {
    let mut robot = arm.robot.clone();
    for (i, link) in robot.links.iter_mut().enumerate() {
        link.body.set_gravity_scale(0.0, false);
        let mu = if arm.pad_link_ids.contains(&i) {
            phys.finger_friction
        } else {
            phys.arm_friction
        };
        for c in &mut link.colliders {
            c.collider.set_friction(mu as f32);
            c.collider.set_friction_combine_rule(rule);
            // Self-contacts are off, and filtering by group keeps the many overlapping arm
            // primitive pairs out of the narrow phase altogether.
            c.collider.set_collision_groups(ARM_GROUPS);
        }
    }
    let handles = robot.insert_using_multibody_joints(
        &mut world.bodies,
        &mut world.colliders,
        &mut world.multibody_joints,
        UrdfMultibodyOptions::DISABLE_SELF_CONTACTS,
    );
    arm_handles(world, arm, &handles)
}

/// Finds the multibody links, axes, colliders and bodies of the inserted arm.
fn arm_handles(
    world: &PhysicsWorld,
    arm: &PreparedArm,
    handles: &UrdfRobotHandles<Option<MultibodyJointHandle>>,
) -> ArmHandles {
    let joint_handle = |j: usize| {
        handles.joints[j]
            .joint
            .expect("arm joint inserted in multibody")
    };
    let link_of = |j: usize| {
        world
            .multibody_joints
            .get(joint_handle(j))
            .map(|(_, id)| id)
            .expect("joint in multibody")
    };
    let pad_colliders = |k: usize| {
        handles.links[arm.pad_link_ids[k]]
            .colliders
            .iter()
            .map(|c| c.handle)
            .collect()
    };
    ArmHandles {
        multibody: joint_handle(arm.arm_joint_ids[0]),
        arm_links: arm.arm_joint_ids.iter().map(|&j| link_of(j)).collect(),
        arm_axes: arm.arm_prismatic.iter().map(|&p| axis_of(p).1).collect(),
        arm_motor_axes: arm.arm_prismatic.iter().map(|&p| axis_of(p).0).collect(),
        gripper: arm
            .gripper_joints
            .iter()
            .map(|g| {
                let (axis, coord) = axis_of(g.prismatic);
                GripperAxis {
                    link: link_of(g.id),
                    axis,
                    coord,
                    mimic: g.mimic,
                }
            })
            .collect(),
        tcp_body: handles.links[arm.tcp_link_id].body,
        pad_colliders: [pad_colliders(0), pad_colliders(1)],
        bodies: handles.links.iter().map(|l| l.body).collect(),
    }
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
    for (k, &l) in h.arm_links.iter().enumerate() {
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
fn couple_followers(mb: &mut Multibody, h: &ArmHandles) {
    let d = h.gripper[0];
    let drive = mb.link(d.link).expect("drive").link_id();
    for g in &h.gripper[1..] {
        let coupling = MultibodyDofCoupling {
            link1: drive,
            dof1: 0,
            axis1: d.coord,
            link2: mb.link(g.link).expect("follower").link_id(),
            dof2: 0,
            axis2: g.coord,
            coeff: g.mimic.multiplier as f32,
            offset: g.mimic.offset as f32,
        };
        mb.add_dof_coupling(coupling);
    }
}

/// Acceleration-based motors on every arm and finger joint, aimed at home / open.
fn set_motors(
    mb: &mut Multibody,
    arm: &PreparedArm,
    phys: &PhysicsSettings,
    h: &ArmHandles,
    home: &[f64],
    open: f64,
) {
    for (k, &l) in h.arm_links.iter().enumerate() {
        let data = &mut mb.link_mut(l).expect("arm link").joint.data;
        let ax = h.arm_motor_axes[k];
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
    // The drive always has a motor; followers have one unless only couplings drive them.
    let followers = phys.gripper_followers.motors();
    for (k, g) in h.gripper.iter().enumerate() {
        if k > 0 && !followers {
            continue;
        }
        let data = &mut mb.link_mut(g.link).expect("gripper link").joint.data;
        data.set_motor_model(g.axis, MotorModel::AccelerationBased);
        data.set_motor(
            g.axis,
            g.mimic.value(open) as f32,
            0.0,
            phys.finger_kp as f32,
            phys.finger_kd as f32,
        );
        let force = phys.finger_max_force * g.mimic.multiplier.abs();
        data.set_motor_max_force(g.axis, force as f32);
    }
}

/// Centroid of a body as an f64 point.
pub fn body_point(world: &PhysicsWorld, h: RigidBodyHandle) -> Point3<f64> {
    Point3::from(vec_to_na(world.bodies[h].translation()))
}
