//! The physics settings of dynamic trials (the scene's `[physics]` section) and their checks.

use serde::{Deserialize, Serialize};

use crate::validate::{in_range, non_negative, positive};

/// Rapier's friction model.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum FrictionModelSetting {
    /// One Coulomb cone per contact point.
    Coulomb,
    /// Rapier's default since 0.29: one friction constraint per manifold plus a twist constraint.
    Simplified,
}

/// How two colliders' friction coefficients combine.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum FrictionCombine {
    /// (a + b) / 2 (Rapier's default).
    Average,
    /// min(a, b).
    Min,
    /// a · b.
    Multiply,
    /// max(a, b).
    Max,
    /// √(a · b).
    GeometricMean,
}

/// How the `<mimic>` followers of the gripper's drive move in the physics.
#[derive(Copy, Clone, Debug, Default, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum FollowerDrive {
    /// A multibody DoF coupling to the drive and a motor of their own aimed at the mimic
    /// value (the default; what the Panda's second finger always had).
    #[default]
    CouplingAndMotors,
    /// Only the coupling: the drive's motor moves the whole linkage.
    Coupling,
    /// Only their own motors, aimed at the mimic value: no constraint ties them.
    Motors,
}

impl FollowerDrive {
    /// Whether followers are coupled to the drive.
    pub fn couples(self) -> bool {
        self != FollowerDrive::Motors
    }

    /// Whether followers have their own motors.
    pub fn motors(self) -> bool {
        self != FollowerDrive::Coupling
    }
}

/// Everything tunable in the physics of a trial (the scene's `[physics]` section).
///
/// The table geometry and the cylinder/table friction are not part of it: the world is
/// built from the scene's `[table]` and `cylinder.friction` (see [`crate::sim::world::WorldSpec`]).
/// The defaults ([`Default`]) are the default scene's; `docs/settings.md` lists them with
/// every shipped scene's other values (generated and checked by `tests/settings_table.rs`).
#[derive(Clone, Debug, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct PhysicsSettings {
    /// Time step (s). 1/240 (SPEC §1): the motors and contacts were tuned at this rate.
    pub dt: f64,
    /// Gravity magnitude (m/s², along −z). Acts on the cylinder only: the arm links are
    /// gravity-compensated, as the real Panda controller compensates gravity.
    pub gravity: f64,
    /// Rapier solver iterations (substeps) per step, 1..=100. One, with 4 PGS iterations,
    /// agreed with 2 × 1 on all of 200 default trials at 1.3× less cost (1 × 1 dropped 5
    /// of 155 grasps).
    pub solver_iterations: usize,
    /// Rapier internal PGS iterations per substep, 1..=100 (Rapier's default is 1); cheap
    /// next to a substep.
    pub internal_pgs_iterations: usize,
    /// Rapier CCD substeps, 0..=100; 0 switches CCD off: nothing in a grasp moves fast
    /// enough to tunnel, and Rapier's CCD of the arm links cost a quarter of each step.
    pub ccd_substeps: usize,
    /// Rapier contact recycling. Off: with it on, contacts went stale, fingers stopped 5 mm
    /// short or sank 4 mm in, and grasps missed.
    pub contact_recycling: bool,
    /// Friction model. Coulomb cones, one per contact point: Rapier's default since 0.29 is
    /// `simplified`, and grasping wants the cones (multibody contacts use them anyway).
    pub friction_model: FrictionModelSetting,
    /// How the friction coefficients of a collider pair combine (Rapier's default is
    /// `average`).
    pub friction_combine: FrictionCombine,
    /// Friction coefficient of the finger colliders (SPEC §1; the cylinder's and the
    /// table's are in their sections).
    pub finger_friction: f64,
    /// Friction coefficient of the other arm colliders, like the fingers'.
    pub arm_friction: f64,
    /// Contact spring natural frequency (Hz), all contacts. Stiffer than Rapier's 30: at
    /// 20 N a finger sinks 0.3 mm into the cylinder (0.8 mm at 60 Hz, about 2 mm at 30 Hz).
    pub contact_natural_frequency: f64,
    /// Contact spring damping ratio: 1 is critically damped (Rapier's 10 is for piles).
    pub contact_damping_ratio: f64,
    /// Cylinder collider: 0 = Rapier's exact cylinder; n ≥ 3 = convex n-sided prism with
    /// circumradius = radius, a face towards −z. Upright cylinders use the exact one: an
    /// upright 32-gon prism creeps 1–11 mm on the table untouched, the exact cylinder stays
    /// within 0.04 mm. Lying scenes use 32: Rapier 0.36 makes an exact lying cylinder roll off
    /// by itself (2.6 cm in 1 s), a prism rests on a face (< 0.05 mm in 1 s); its inscribed
    /// radius is 0.5 % smaller.
    pub cylinder_prism_sides: usize,
    /// Cylinder angular damping (1/s). Rapier has no rolling friction: this keeps a lying
    /// cylinder from rolling away on solver noise.
    pub cylinder_angular_damping: f64,
    /// Cylinder linear damping (1/s): none, so the cylinder falls and slides freely.
    pub cylinder_linear_damping: f64,
    /// Arm joint motor stiffness (1/s², acceleration-based): sub-mm tracking (0.35.2 made
    /// motors more compliant, kp = 1e3 left millimetre errors).
    pub arm_kp: f64,
    /// Arm joint motor damping (1/s, acceleration-based): about 2√kp, critically damped.
    pub arm_kd: f64,
    /// Scale on the URDF `limit.effort` used as each arm motor's max force/torque.
    pub arm_effort_scale: f64,
    /// Finger motor stiffness (1/s², acceleration-based).
    pub finger_kp: f64,
    /// Finger motor damping (1/s, acceleration-based): 2√kp.
    pub finger_kd: f64,
    /// Force limit of each finger motor (N; for a revolute drive the torque, N·m): the Panda
    /// URDF effort limit. It is a limit, not the grip: the acceleration-based PD motor asks for
    /// only about 4.9 N once the pads touch a 60 mm cylinder (docs/coulomb.md).
    pub finger_max_force: f64,
    /// Finger closing speed of the target (m/s; rad/s for a revolute drive): the Panda
    /// gripper's speed class, fast enough to close 4 cm in 0.4 s, slow enough not to bat the
    /// cylinder.
    pub finger_speed: f64,
    /// How the gripper's `<mimic>` followers follow the drive (optional; default
    /// `coupling_and_motors`). The finger_* motor settings are the drive's, in its units
    /// (N and m/s for a prismatic drive, N·m and rad/s for a revolute one); a follower's
    /// motor force is finger_max_force × |multiplier|.
    #[serde(default)]
    pub gripper_followers: FollowerDrive,
    /// Free-space step (optional; default 8): before the fingers close, while every arm
    /// collider is farther than `free_space_clearance` from the cylinder and cannot reach
    /// the table, the arm tracks its reference and the cylinder rests (see
    /// [`crate::sim::free_space`]), one physics step covers up to this many `dt`, and never
    /// more than 1/30 s (the longest step measured). Contact is always simulated at `dt`; 1
    /// steps everything at `dt`.
    #[serde(default = "default_free_space_steps")]
    pub free_space_steps: usize,
    /// Distance (m) from the cylinder inside which every step is `dt`, plus what the arm
    /// covers in 0.05 s at its speed there (optional; default 0.05).
    #[serde(default = "default_free_space_clearance")]
    pub free_space_clearance: f64,
    /// Runaway bound on any checked body's linear speed (m/s): faster is `unstable`;
    /// nothing in a grasp moves that fast.
    pub max_body_speed: f64,
    /// Runaway bound on any checked body's angular speed (rad/s): faster is `unstable`.
    pub max_body_angular_speed: f64,
    /// Runaway bound on the distance of any checked body from the origin (m): farther has
    /// left the world, `unstable`.
    pub world_radius: f64,
}

fn default_free_space_steps() -> usize {
    8
}

fn default_free_space_clearance() -> f64 {
    0.05
}

impl Default for PhysicsSettings {
    fn default() -> Self {
        PhysicsSettings {
            dt: 1.0 / 240.0,
            gravity: 9.81,
            solver_iterations: 1,
            internal_pgs_iterations: 4,
            ccd_substeps: 0,
            contact_recycling: false,
            friction_model: FrictionModelSetting::Coulomb,
            friction_combine: FrictionCombine::Average,
            finger_friction: 0.9,
            arm_friction: 0.9,
            contact_natural_frequency: 100.0,
            contact_damping_ratio: 1.0,
            cylinder_prism_sides: 0,
            cylinder_angular_damping: 1.0,
            cylinder_linear_damping: 0.0,
            arm_kp: 1.0e5,
            arm_kd: 632.0,
            arm_effort_scale: 1.0,
            finger_kp: 1.0e4,
            finger_kd: 200.0,
            finger_max_force: 20.0,
            finger_speed: 0.1,
            gripper_followers: FollowerDrive::CouplingAndMotors,
            free_space_steps: default_free_space_steps(),
            free_space_clearance: default_free_space_clearance(),
            max_body_speed: 20.0,
            max_body_angular_speed: 200.0,
            world_radius: 5.0,
        }
    }
}

impl PhysicsSettings {
    /// Checks every field; the error names the first bad field (`physics.*`) and what was
    /// expected, in the words of [`crate::validate`].
    pub fn validate(&self) -> Result<(), String> {
        let pos = |name: &str, v: f64| positive(&format!("physics.{name}"), v);
        let nonneg = |name: &str, v: f64| non_negative(&format!("physics.{name}"), v);
        let range = |name: &str, v: usize, lo: usize, hi: usize| {
            in_range(&format!("physics.{name}"), v as u64, lo as u64, hi as u64)
        };
        pos("dt", self.dt)?;
        if self.dt > 0.05 {
            return Err(format!(
                "physics.dt: must be at most 0.05 s, got {}",
                self.dt
            ));
        }
        nonneg("gravity", self.gravity)?;
        range("solver_iterations", self.solver_iterations, 1, 100)?;
        range(
            "internal_pgs_iterations",
            self.internal_pgs_iterations,
            1,
            100,
        )?;
        range("ccd_substeps", self.ccd_substeps, 0, 100)?;
        range("free_space_steps", self.free_space_steps, 1, 100)
            .map_err(|m| format!("{m} (1: every step is dt)"))?;
        pos("free_space_clearance", self.free_space_clearance)?;
        nonneg("finger_friction", self.finger_friction)?;
        nonneg("arm_friction", self.arm_friction)?;
        pos("contact_natural_frequency", self.contact_natural_frequency)?;
        nonneg("contact_damping_ratio", self.contact_damping_ratio)?;
        if matches!(self.cylinder_prism_sides, 1 | 2) || self.cylinder_prism_sides > 256 {
            return Err(format!(
                "physics.cylinder_prism_sides: must be 0 (exact) or 3..=256, got {}",
                self.cylinder_prism_sides
            ));
        }
        nonneg("cylinder_angular_damping", self.cylinder_angular_damping)?;
        nonneg("cylinder_linear_damping", self.cylinder_linear_damping)?;
        pos("arm_kp", self.arm_kp)?;
        nonneg("arm_kd", self.arm_kd)?;
        pos("arm_effort_scale", self.arm_effort_scale)?;
        pos("finger_kp", self.finger_kp)?;
        nonneg("finger_kd", self.finger_kd)?;
        pos("finger_max_force", self.finger_max_force)?;
        pos("finger_speed", self.finger_speed)?;
        pos("max_body_speed", self.max_body_speed)?;
        pos("max_body_angular_speed", self.max_body_angular_speed)?;
        pos("world_radius", self.world_radius)?;
        Ok(())
    }
}
