//! Builds the Rapier world of one dynamic trial (table, cylinder, arm, in that order).
//! Pose conversions go through [`crate::geometry`], the one nalgebra ↔ glam border.

use nalgebra::{Isometry3, Point3, Translation3};
use rapier3d::math::Vector;
use rapier3d::prelude::{
    CoefficientCombineRule, ColliderBuilder, ColliderHandle, FrictionModel, Group,
    IntegrationParameters, InteractionGroups, InteractionTestMode, JointAxis, MotorModel,
    MultibodyJointHandle, PhysicsWorld, RigidBodyBuilder, RigidBodyHandle, SpringCoefficients,
};
use rapier3d_urdf::UrdfMultibodyOptions;

use crate::geometry::cylinder_rotation;
use crate::grasp::sampling::Cylinder;
use crate::sim::arm::PreparedArm;
use crate::sim::settings::{FrictionCombine, FrictionModelSetting, PhysicsSettings};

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
    /// Multibody link ids of the two finger joints.
    pub finger_links: [usize; 2],
    /// The rigid body whose pose times the prepared TCP offset is the TCP.
    pub tcp_body: RigidBodyHandle,
    /// Colliders of each finger link.
    pub finger_colliders: [Vec<ColliderHandle>; 2],
    /// Every arm rigid body, in link order (for runaway checks).
    pub bodies: Vec<RigidBodyHandle>,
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

/// Builds the world: table, cylinder, arm (fixed order, so results are bit-deterministic),
/// puts the arm at `home` with fingers at `finger_open`, and aims every motor at that pose.
pub fn build(
    arm: &PreparedArm,
    cyl: &Cylinder,
    phys: &PhysicsSettings,
    home: &[f64],
    finger_open: f64,
) -> TrialWorld {
    let mut world = PhysicsWorld {
        gravity: Vector::new(0.0, 0.0, -phys.gravity as f32),
        integration_parameters: integration_parameters(phys),
        ..PhysicsWorld::default()
    };
    let rule = combine_rule(phys.friction_combine);

    // 1. Table: fixed cuboid, top face at z = 0.
    const ARM_GROUPS: InteractionGroups =
        InteractionGroups::new(Group::GROUP_1, Group::GROUP_2, InteractionTestMode::And);
    let half_t = 0.5 * phys.table_thickness;
    let table = world
        .bodies
        .insert(RigidBodyBuilder::fixed().translation(Vector::new(
            phys.table_center[0] as f32,
            phys.table_center[1] as f32,
            -half_t as f32,
        )));
    world.colliders.insert_with_parent(
        ColliderBuilder::cuboid(
            (0.5 * phys.table_size[0]) as f32,
            (0.5 * phys.table_size[1]) as f32,
            half_t as f32,
        )
        .friction(phys.table_friction as f32)
        .friction_combine_rule(rule),
        table,
        &mut world.bodies,
    );

    // 2. Cylinder: Rapier cylinders are y-up, rotate y onto the axis.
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
    let half_h = (0.5 * cyl.height) as f32;
    let shape = match phys.cylinder_prism_sides {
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
    };
    let cylinder_collider = world.colliders.insert_with_parent(
        shape
            .mass(cyl.mass as f32)
            .friction(phys.cylinder_friction as f32)
            .friction_combine_rule(rule),
        cylinder,
        &mut world.bodies,
    );

    // 3. Arm: a multibody, self-contacts off, links weightless (gravity compensated).
    let mut robot = arm.robot.clone();
    for (i, link) in robot.links.iter_mut().enumerate() {
        link.body.set_gravity_scale(0.0, false);
        let is_finger = arm.finger_link_ids.contains(&i);
        let mu = if is_finger {
            phys.finger_friction
        } else {
            phys.arm_friction
        };
        for c in &mut link.colliders {
            c.collider.set_friction(mu as f32);
            c.collider.set_friction_combine_rule(rule);
            // Arm colliders only meet the table and the cylinder: self-contacts are off, and
            // filtering by group keeps the many overlapping arm primitive pairs out of the
            // narrow phase altogether.
            c.collider.set_collision_groups(ARM_GROUPS);
        }
    }
    let handles = robot.insert_using_multibody_joints(
        &mut world.bodies,
        &mut world.colliders,
        &mut world.multibody_joints,
        UrdfMultibodyOptions::DISABLE_SELF_CONTACTS,
    );
    let joint_handle = |j: usize| {
        handles.joints[j]
            .joint
            .expect("arm joint inserted in multibody")
    };
    let mb_handle = joint_handle(arm.arm_joint_ids[0]);
    let link_of = |world: &PhysicsWorld, j: usize| {
        world
            .multibody_joints
            .get(joint_handle(j))
            .map(|(_, id)| id)
            .expect("joint in multibody")
    };
    let arm_links: Vec<usize> = arm
        .arm_joint_ids
        .iter()
        .map(|&j| link_of(&world, j))
        .collect();
    let finger_links = [
        link_of(&world, arm.finger_joint_ids[0]),
        link_of(&world, arm.finger_joint_ids[1]),
    ];
    let arm_axes: Vec<usize> = arm
        .arm_prismatic
        .iter()
        .map(|&p| if p { 0 } else { 3 })
        .collect();
    let arm_motor_axes: Vec<JointAxis> = arm
        .arm_prismatic
        .iter()
        .map(|&p| if p { JointAxis::LinX } else { JointAxis::AngX })
        .collect();
    let finger_colliders = [
        handles.links[arm.finger_link_ids[0]]
            .colliders
            .iter()
            .map(|c| c.handle)
            .collect(),
        handles.links[arm.finger_link_ids[1]]
            .colliders
            .iter()
            .map(|c| c.handle)
            .collect(),
    ];
    let tcp_body = handles.links[arm.tcp_link_id].body;
    let bodies: Vec<RigidBodyHandle> = handles.links.iter().map(|l| l.body).collect();

    // Home: joints were inserted at q = 0; write home, forward kinematics, bodies, motors.
    {
        let (mb, _) = world
            .multibody_joints
            .get_mut(mb_handle)
            .expect("arm multibody");
        mb.forward_kinematics(&world.bodies, false); // settle the root type and dof count
        let mut disp = vec![0.0f32; mb.ndofs()];
        for (k, &l) in arm_links.iter().enumerate() {
            let a = mb.link(l).expect("arm link").assembly_id();
            disp[a] = home[k] as f32;
        }
        for &l in &finger_links {
            let a = mb.link(l).expect("finger link").assembly_id();
            disp[a] = finger_open as f32;
        }
        mb.apply_displacements(&disp);
        mb.forward_kinematics(&world.bodies, false);
        mb.update_rigid_bodies(&mut world.bodies, true);
        mb.generalized_velocity_mut().fill(0.0);

        // Fingers: the second mirrors the first (URDF mimic, ignored by the loader).
        let l1 = mb.link(finger_links[0]).expect("finger");
        let l2 = mb.link(finger_links[1]).expect("finger");
        let coupling = rapier3d::dynamics::MultibodyDofCoupling {
            link1: l1.link_id(),
            dof1: 0,
            axis1: 0,
            link2: l2.link_id(),
            dof2: 0,
            axis2: 0,
            coeff: 1.0,
            offset: 0.0,
        };
        mb.add_dof_coupling(coupling);

        for (k, &l) in arm_links.iter().enumerate() {
            let data = &mut mb.link_mut(l).expect("arm link").joint.data;
            let ax = arm_motor_axes[k];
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
        for &l in &finger_links {
            let data = &mut mb.link_mut(l).expect("finger link").joint.data;
            data.set_motor_model(JointAxis::LinX, MotorModel::AccelerationBased);
            data.set_motor(
                JointAxis::LinX,
                finger_open as f32,
                0.0,
                phys.finger_kp as f32,
                phys.finger_kd as f32,
            );
            data.set_motor_max_force(JointAxis::LinX, phys.finger_max_force as f32);
        }
    }
    // Rigid bodies were moved by hand: zero their velocities too.
    for &b in &bodies {
        if let Some(rb) = world.bodies.get_mut(b) {
            rb.set_linvel(Vector::ZERO, false);
            rb.set_angvel(Vector::ZERO, false);
        }
    }

    TrialWorld {
        world,
        cylinder,
        cylinder_collider,
        arm: ArmHandles {
            multibody: mb_handle,
            arm_links,
            arm_axes,
            arm_motor_axes,
            finger_links,
            tcp_body,
            finger_colliders,
            bodies,
        },
    }
}

/// Centroid of a body as an f64 point.
pub fn body_point(world: &PhysicsWorld, h: RigidBodyHandle) -> Point3<f64> {
    Point3::from(vec_to_na(world.bodies[h].translation()))
}
