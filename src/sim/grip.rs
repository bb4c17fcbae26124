//! The gripper as a force-controlled drive (what a Franka Hand's `grasp` or a Robotiq's
//! force setting does): the fingers close at `physics.finger_speed` until the pads stall on
//! the object, then squeeze with `physics.grip_force`, the normal force of each pad in N,
//! for any gripper.
//!
//! The drive's effort follows from the linkage by virtual work: turning the drive by dθ
//! moves the pads apart by dw (each by dw/2 against its force F), so the joints that push
//! must together do F dw of work, τ dθ = F |dw/dθ| dθ, at the actual width. With every joint
//! j that pushes with τ₀ |m_j| (m_j its `<mimic>` multiplier, 1 for the drive),
//! τ₀ Σ m_j² = F |dw/dθ|. With `servo` followers (the default) the drive alone pushes, and a
//! follower held at its mimic value of the drive is a wall for it, so dw/dθ is the width's
//! change with the drive moving alone: F for the Panda's first finger; for the 2F-85's
//! `finger_joint`, F times the left pad's motion per radian.
//!
//! Each joint is driven through Rapier's multibody joint dynamics, not a motor constraint
//! (see [`JointDrive`]): closing is the effort as a generalized force with a viscous damping
//! whose force at the closing speed equals it, so the drive closes at that speed while nothing
//! resists and, once the pads stall, pushes with exactly the effort; holding (open, or closed on
//! nothing) and a servo follower are implicit joint springs. A velocity motor with that force
//! limit reached it only while the solver's contact and motor rows converged, and Rapier 0.36
//! cannot solve a motor next to the kinematic arm's joints at all; a position motor asks only
//! stiffness × mass × distance once the pads stop short of its target, a few newtons.

use rapier3d::prelude::{ColliderHandle, PhysicsWorld};

use crate::robot::gripper::Mimic;
use crate::robot::width::WidthSlope;
use crate::sim::arm::PreparedArm;
use crate::sim::contact;
use crate::sim::settings::{FollowerDrive, PhysicsSettings};

/// How far from its rest value (m or rad) a holding spring pushes with the whole grip effort:
/// the stiffness of the gripper held open, and of it closed on nothing.
pub const HOLD_LAG: f64 = 1.0e-3;

/// How far (m or rad) a `servo` follower lags its mimic value of the drive's actual position
/// when it carries the whole grip effort: its spring's stiffness (implicit, so stable at any
/// stiffness). A velocity-mode motor instead would be a second constraint the solver shares
/// the squeeze with.
pub const SERVO_LAG: f64 = 1.0e-4;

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

    /// How the gripper joints (`mimics` and their `state`, value and rate, drive first) are
    /// driven for `cmd` in the next step, with the efforts that give the grip force at the
    /// drive's current value.
    pub fn drives(
        &self,
        mimics: &[Mimic],
        state: &[(f64, f64)],
        cmd: GripCommand,
    ) -> Vec<JointDrive> {
        let (theta, _) = state[0];
        let dir = if self.closed < self.open { -1.0 } else { 1.0 };
        let closing = cmd == GripCommand::Grasp && (self.closed - theta) * dir > 0.0;
        let hold = match cmd {
            GripCommand::Open => self.open,
            GripCommand::Grasp => self.closed,
        };
        let pushing: Vec<f64> = (mimics.iter().enumerate())
            .filter(|&(k, _)| self.pushes(k))
            .map(|(_, m)| m.multiplier)
            .collect();
        let unit = unit_effort(self.force, self.slope, theta, &pushing);
        // Viscous damping whose force at the closing speed is the effort: the drive closes
        // at that speed while nothing resists, and squeezes with the effort once it stalls.
        let damping = unit / self.speed;
        (mimics.iter().enumerate())
            .map(|(k, mimic)| {
                let m = mimic.multiplier;
                let spring = |rest: f64, lag: f64| JointDrive {
                    stiffness: unit * m.abs() / lag,
                    rest,
                    damping,
                    effort: 0.0,
                };
                if !self.has_motor(k) {
                    JointDrive::NONE
                } else if !self.pushes(k) {
                    // A servo follower: a stiff spring at its mimic value of where the drive is.
                    spring(mimic.value(theta), SERVO_LAG)
                } else if closing {
                    JointDrive {
                        effort: dir * unit * m,
                        damping,
                        ..JointDrive::NONE
                    }
                } else {
                    spring(mimic.value(hold), HOLD_LAG)
                }
            })
            .collect()
    }
}

/// How one gripper joint is driven for a step: an implicit joint spring and damping (Rapier
/// integrates both implicitly, stable at any stiffness) and an explicit effort.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointDrive {
    /// Spring stiffness (N/m or N·m/rad).
    pub stiffness: f64,
    /// The spring's rest value (m or rad).
    pub rest: f64,
    /// Damping (N·s/m or N·m·s/rad).
    pub damping: f64,
    /// Generalized force along the joint (N or N·m).
    pub effort: f64,
}

impl JointDrive {
    /// Nothing: a free joint.
    pub const NONE: JointDrive = JointDrive {
        stiffness: 0.0,
        rest: 0.0,
        damping: 0.0,
        effort: 0.0,
    };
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
