//! Builds the Rapier world of one dynamic trial (table, cylinder, arm, in that order) from
//! the arm, the cylinder and a [`WorldSpec`].
//! Pose conversions go through [`crate::geometry`], the one nalgebra ↔ glam border.

use nalgebra::{Isometry3, Point3, Translation3};
use rapier3d::math::Vector;
use rapier3d::prelude::{
    ActiveHooks, CoefficientCombineRule, ColliderBuilder, ColliderHandle, FrictionModel, Group,
    IntegrationParameters, InteractionGroups, InteractionTestMode, PhysicsWorld, RigidBodyBuilder,
    RigidBodyHandle, SpringCoefficients,
};
use rapier3d_urdf::UrdfRobot;

use crate::geometry::cylinder_rotation;
use crate::grasp::sampling::{Cylinder, TableConfig};
use crate::sim::arm::PreparedArm;
use crate::sim::articulation::{self, ArmHandles};
use crate::sim::grip::{GripCommand, GripDrive};
use crate::sim::settings::{FrictionCombine, FrictionModelSetting, PhysicsSettings};

/// Pose and vector conversions at the nalgebra ↔ Rapier border (from [`crate::geometry`]).
pub use crate::geometry::{
    from_pose as pose_to_iso, from_vector as vec_to_na, to_pose as iso_to_pose,
};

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
        num_internal_stabilization_iterations: phys.stabilization_iterations,
        friction_in_bias_pass: phys.friction_in_bias_pass,
        contact_recycling: phys.contact_recycling,
        max_ccd_substeps: phys.ccd_substeps,
        friction_model: match phys.friction_model {
            FrictionModelSetting::Coulomb => FrictionModel::Coulomb,
            FrictionModelSetting::Simplified => FrictionModel::Simplified,
        },
        contact_softness: soft,
        static_contact_softness: soft,
        // The kinematic arm's gripper is on impulse joints: warm-started, its servos hold.
        warmstart_joints: std::env::var("WSJ").is_err(),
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
/// puts the arm at `home` with the gripper drive open (its followers at their mimic
/// values), and aims every motor at that pose.
pub fn build(
    arm: &PreparedArm,
    cyl: &Cylinder,
    spec: &WorldSpec,
    home: &[f64],
    grip: &GripDrive,
) -> TrialWorld {
    let open = grip.open();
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
    let robot = robot_colliders(arm, phys, rule);
    let arm_handles = articulation::insert(&mut world, arm, robot, phys, home, open);
    let mut state = Vec::new();
    articulation::gripper_state(&world, &arm_handles, &mut state);
    let drives = grip.drives(&arm.gripper_mimics(), &state, GripCommand::Open);
    articulation::write_gripper(&mut world, &arm_handles, &drives);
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
    // The pads' friction anchors act through the contact hook of the cylinder's pairs.
    let hooks = if phys.pad_stiction {
        ActiveHooks::MODIFY_SOLVER_CONTACTS
    } else {
        ActiveHooks::empty()
    };
    let collider = world.colliders.insert_with_parent(
        cylinder_shape(cyl, phys.cylinder_prism_sides)
            .active_hooks(hooks)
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

/// The arm's links weightless (gravity compensated), their colliders with the settings'
/// friction, meeting only the table and the cylinder.
fn robot_colliders(
    arm: &PreparedArm,
    phys: &PhysicsSettings,
    rule: CoefficientCombineRule,
) -> UrdfRobot {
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
    robot
}

/// Centroid of a body as an f64 point.
pub fn body_point(world: &PhysicsWorld, h: RigidBodyHandle) -> Point3<f64> {
    Point3::from(vec_to_na(world.bodies[h].translation()))
}
