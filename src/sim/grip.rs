//! The gripper as a force-controlled drive (what a Franka Hand's `grasp` or a Robotiq's
//! force setting does): the fingers close at `physics.finger_speed` until the pads stall on
//! the object, then squeeze with `physics.grip_force`, the normal force of each pad in N,
//! for any gripper.
//!
//! The drive's effort follows from the linkage by virtual work: turning the drive by dθ
//! moves the pads apart by dw (each by dw/2 against its force F), so the motors together
//! must do F dw of work, τ dθ = F |dw/dθ| dθ, at the actual width. With every joint j that
//! has a motor pushing with τ₀ |m_j| (m_j its `<mimic>` multiplier, 1 for the drive),
//! τ₀ Σ m_j² = F |dw/dθ|. For the Panda (two fingers, each moving one pad, both with motors)
//! this is F per finger; for the 2F-85 driven by its `finger_joint` alone, τ = F |dw/dθ(θ)|.
//!
//! Closing is a velocity-mode motor (no stiffness, a damping that makes it a hard velocity
//! target) whose force limit is that effort: it moves at the set speed while nothing resists,
//! and once the pads stall the limit is what it pushes with. A position-mode motor with the
//! same limit (the earlier drive) asks only stiffness × mass × distance to its target once the
//! pads stop short of it, a few newtons, whatever the limit.

use rapier3d::dynamics::Multibody;
use rapier3d::prelude::{ColliderHandle, JointAxis, PhysicsWorld};

use crate::robot::gripper::Mimic;
use crate::robot::model::RobotModel;
use crate::sim::arm::PreparedArm;
use crate::sim::contact;
use crate::sim::settings::{FollowerDrive, PhysicsSettings};

/// Damping (1/s, acceleration-based) of the velocity-mode closing motor: its constraint
/// softness is 1/(dt · damping), 0.24 % at dt = 1/240, so it is a hard velocity target. A
/// softer one (1e4) squeezed with 13 N of 20 on the Panda: the limit is reached only when
/// the target cannot be met within the step.
pub const CLOSE_DAMPING: f64 = 1.0e5;

/// Share of a `servo` follower's lag from its mimic value of the drive's actual position that
/// its (hard, velocity-mode) motor takes back per step. A position-mode motor instead, even at
/// the arm's stiffness 1e5, asked only a few newtons once the pads stalled: the cylinder
/// pushed the Panda's second finger 13 mm open.
pub const SERVO_RATE: f64 = 0.2;

/// A `servo` follower's force limit, in multiples of its share of the grip effort: it
/// carries the squeeze of its pad and what the tugs add.
pub const SERVO_FORCE_FACTOR: f64 = 4.0;

/// Samples of the drive's range in the width table of a linkage gripper.
const WIDTH_SAMPLES: usize = 65;

/// How the pad-to-pad width w changes with the drive value θ, |dw/dθ| (m/m or m/rad).
#[derive(Clone, Debug, PartialEq)]
pub enum WidthSlope {
    /// Pads on prismatic joints moving them apart along one line: a constant slope.
    Constant(f64),
    /// A linkage: |dw/dθ| sampled at equally spaced drive values from `start` by `step`
    /// (central differences of the model's pad-to-pad distance, arm at home).
    Table {
        /// The first drive value.
        start: f64,
        /// The spacing of the samples (signed: from open towards closed).
        step: f64,
        /// |dw/dθ| at each sample.
        slope: Vec<f64>,
    },
}

impl WidthSlope {
    /// The slope of `model`'s gripper with every follower moving with the drive
    /// (`drive_alone` false) or with the drive moving alone: `Constant` for prismatic pads
    /// along one line (`linear`: the multipliers' sum, or the drive's own 1), else sampled
    /// from open to closed.
    pub fn of(model: &RobotModel, linear: bool, drive_alone: bool) -> Self {
        let g = &model.gripper;
        if linear {
            return WidthSlope::Constant(match drive_alone {
                true => 1.0,
                false => g.joints.iter().map(|j| j.mimic.multiplier.abs()).sum(),
            });
        }
        let n = WIDTH_SAMPLES;
        let step = (g.closed - g.open) / (n - 1) as f64;
        let h = 0.5 * step;
        let width = |at: f64, shift: f64| match drive_alone {
            true => model.pad_distance_drive_shifted(&model.home, at, shift),
            false => model.pad_distance(&model.home, at + shift),
        };
        let slope = (0..n)
            .map(|i| {
                let at = g.open + step * i as f64;
                ((width(at, h) - width(at, -h)) / step).abs()
            })
            .collect();
        WidthSlope::Table {
            start: g.open,
            step,
            slope,
        }
    }

    /// |dw/dθ| at drive value `g` (linear between samples, the end values beyond them).
    pub fn at(&self, g: f64) -> f64 {
        match self {
            WidthSlope::Constant(s) => *s,
            WidthSlope::Table { start, step, slope } => {
                let x = ((g - start) / step).clamp(0.0, (slope.len() - 1) as f64);
                let k = (x.floor() as usize).min(slope.len() - 2);
                let f = x - k as f64;
                slope[k] + f * (slope[k + 1] - slope[k])
            }
        }
    }
}

/// The effort τ₀ per unit |multiplier| that makes the motors squeeze each pad with `force`
/// N at drive value `g`: τ₀ = F |dw/dθ| / Σ m_j² over the joints that push (`multipliers`).
pub fn unit_effort(force: f64, slope: &WidthSlope, g: f64, multipliers: &[f64]) -> f64 {
    let sum: f64 = multipliers.iter().map(|m| m * m).sum();
    if sum > 0.0 {
        force * slope.at(g) / sum
    } else {
        0.0
    }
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

/// What the gripper is told to do.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum GripCommand {
    /// Hold the drive at its open value (position mode).
    Open,
    /// Close at the set speed until the pads stall, then squeeze with the grip force; hold
    /// at the closed value once the drive reaches it (nothing between the pads).
    Grasp,
}

/// The gripper drive of a trial: its open and closed values, the grip force and speed, the
/// gains that hold it open, how the followers move and the width slope that sets the effort.
#[derive(Clone, Debug)]
pub struct GripDrive<'a> {
    /// |dw/dθ| of the joints that push (the whole linkage, or the drive alone for `servo`).
    slope: &'a WidthSlope,
    open: f64,
    closed: f64,
    force: f64,
    speed: f64,
    kp: f64,
    kd: f64,
    dt: f64,
    followers: FollowerDrive,
}

impl<'a> GripDrive<'a> {
    /// The drive of `arm`'s gripper moving from `open` to `closed`.
    pub fn new(arm: &'a PreparedArm, open: f64, closed: f64, phys: &PhysicsSettings) -> Self {
        let followers = phys.gripper_followers;
        GripDrive {
            slope: match followers {
                FollowerDrive::Servo => &arm.drive_slope,
                _ => &arm.width_slope,
            },
            open,
            closed,
            force: phys.grip_force,
            speed: phys.finger_speed,
            kp: phys.finger_kp,
            kd: phys.finger_kd,
            dt: phys.dt,
            followers,
        }
    }

    /// The drive value when open.
    pub fn open(&self) -> f64 {
        self.open
    }

    /// Whether gripper joint `k` (0 = the drive) has a motor.
    pub fn has_motor(&self, k: usize) -> bool {
        k == 0 || self.followers.motors()
    }

    /// Whether gripper joint `k` pushes with a share of the grip effort (the drive, and
    /// followers with force-limited motors of their own).
    fn pushes(&self, k: usize) -> bool {
        k == 0
            || matches!(
                self.followers,
                FollowerDrive::Motors | FollowerDrive::CouplingAndMotors
            )
    }

    /// Writes the motors of the gripper joints (`joints`, drive first) for `cmd`, with the
    /// effort limits that give the grip force at the drive's current value.
    pub fn apply(&self, mb: &mut Multibody, joints: &[GripperAxis], cmd: GripCommand) {
        let Some(drive) = mb.link(joints[0].link) else {
            return;
        };
        let theta = drive.joint.coords()[joints[0].coord] as f64;
        let theta_dot = mb.joint_velocity(drive)[0] as f64;
        let dir = if self.closed < self.open { -1.0 } else { 1.0 };
        let closing = cmd == GripCommand::Grasp && (self.closed - theta) * dir > 0.0;
        let hold = match cmd {
            GripCommand::Open => self.open,
            GripCommand::Grasp => self.closed,
        };
        let pushing: Vec<f64> = (joints.iter().enumerate())
            .filter(|&(k, _)| self.pushes(k))
            .map(|(_, g)| g.mimic.multiplier)
            .collect();
        let unit = unit_effort(self.force, self.slope, theta, &pushing);
        for (k, g) in joints.iter().enumerate() {
            let Some(link) = mb.link_mut(g.link).filter(|_| self.has_motor(k)) else {
                continue;
            };
            let m = g.mimic.multiplier;
            let q_now = link.joint.coords()[g.coord] as f64;
            let data = &mut link.joint.data;
            let limit = if self.pushes(k) {
                1.0
            } else {
                SERVO_FORCE_FACTOR
            };
            if !self.pushes(k) {
                // A servo follower: a hard velocity target that moves with the drive and
                // takes back a share of its lag from the mimic value of where the drive is.
                let lag = g.mimic.value(theta) - q_now;
                let v = m * theta_dot + lag * SERVO_RATE / self.dt;
                data.set_motor(g.axis, 0.0, v as f32, 0.0, CLOSE_DAMPING as f32);
            } else if closing {
                let v = (dir * self.speed * m) as f32;
                data.set_motor(g.axis, 0.0, v, 0.0, CLOSE_DAMPING as f32);
            } else {
                let q = g.mimic.value(hold) as f32;
                data.set_motor(g.axis, q, 0.0, self.kp as f32, self.kd as f32);
            }
            data.set_motor_max_force(g.axis, (limit * unit * m.abs()) as f32);
        }
    }
}

/// The normal force (N) the cylinder's contacts with each pad carried over the last step:
/// the contact solver's normal impulses summed over the pad's colliders, over `dt`.
pub fn pad_forces(
    world: &PhysicsWorld,
    pads: &[Vec<ColliderHandle>; 2],
    cylinder: ColliderHandle,
    dt: f64,
) -> [f64; 2] {
    pads.each_ref().map(|pad| {
        let impulse: f64 = pad
            .iter()
            .map(|&c| contact::solver_impulse(world, c, cylinder).normal)
            .sum();
        impulse / dt
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_table_interpolates_and_clamps() {
        let s = WidthSlope::Table {
            start: 0.0,
            step: 0.5,
            slope: vec![1.0, 2.0, 4.0],
        };
        assert_eq!(s.at(0.25), 1.5);
        assert_eq!(s.at(0.75), 3.0);
        assert_eq!(s.at(-1.0), 1.0);
        assert_eq!(s.at(5.0), 4.0);
    }

    #[test]
    fn the_effort_is_shared_by_virtual_work() {
        // Two prismatic fingers with motors: w = w0 + q1 + q2, dw/dθ = 2, so F each.
        let two = WidthSlope::Constant(2.0);
        assert_eq!(unit_effort(20.0, &two, 0.0, &[1.0, 1.0]), 20.0);
        // The drive alone: all of F dw/dθ.
        assert_eq!(unit_effort(20.0, &two, 0.0, &[1.0]), 40.0);
        let link = WidthSlope::Constant(0.1);
        assert!((unit_effort(20.0, &link, 0.0, &[1.0]) - 2.0).abs() < 1e-12);
        assert!((unit_effort(20.0, &link, 0.0, &[1.0, -1.0]) - 1.0).abs() < 1e-12);
    }
}
