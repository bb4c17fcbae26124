//! Turns the motion plan and phase durations into joint motor targets (position plus
//! velocity feed-forward) and writes them into the arm's multibody joint motors.

use rapier3d::prelude::PhysicsWorld;

use crate::robot::gripper::Mimic;
use crate::sim::articulation::{self, ArmHandles, JointRef};
use crate::sim::grip::{GripCommand, GripDrive};
use crate::sim::motion::{MotionConfig, MotionPlan};
use crate::sim::path::min_jerk;

/// The phases of one trial, in order.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Phase {
    /// Home -> pre-grasp, joint space, minimum jerk.
    Pregrasp,
    /// Pre-grasp -> grasp along the plan's approach waypoints.
    Approach,
    /// Fingers close at the settings' finger speed, force-limited.
    Close,
    /// Grasp -> lifted along the plan's lift waypoints.
    Lift,
    /// Stay at the last lift waypoint.
    Hold,
    /// The robustness tugs after a successful hold: out and back along each direction.
    Robust,
}

impl Phase {
    /// The phase's name as written in traces.
    pub fn name(self) -> &'static str {
        match self {
            Phase::Pregrasp => "pregrasp",
            Phase::Approach => "approach",
            Phase::Close => "close",
            Phase::Lift => "lift",
            Phase::Hold => "hold",
            Phase::Robust => "robust",
        }
    }

    /// The duration of this phase (the tugs' from the plan).
    pub fn duration(self, dur: &MotionConfig, plan: &MotionPlan) -> f64 {
        match self {
            Phase::Pregrasp => dur.pregrasp,
            Phase::Approach => dur.approach,
            Phase::Close => dur.close,
            Phase::Lift => dur.lift,
            Phase::Hold => dur.hold,
            Phase::Robust => 2.0 * plan.robust.move_time * plan.robust.tugs.len() as f64,
        }
    }
}

/// Minimum-jerk joint-space move from `a` to `b` over `duration`, evaluated at `t`.
pub fn min_jerk_move(a: &[f64], b: &[f64], t: f64, duration: f64, out: &mut JointRef) {
    let (s, ds) = min_jerk(t / duration);
    out.q.clear();
    out.qd.clear();
    for (x, y) in a.iter().zip(b) {
        out.q.push(x + s * (y - x));
        out.qd.push(ds / duration * (y - x));
    }
}

/// Piecewise-linear interpolation of waypoints equally spaced in time over `duration`,
/// with the segment's velocity as feed-forward. `t ≥ duration` holds the last waypoint.
pub fn waypoints(wps: &[Vec<f64>], t: f64, duration: f64, out: &mut JointRef) {
    out.q.clear();
    out.qd.clear();
    let n = wps.len();
    if n == 1 || t >= duration {
        out.q.extend_from_slice(&wps[n - 1]);
        out.qd.resize(out.q.len(), 0.0);
        return;
    }
    let seg = duration / (n - 1) as f64;
    let x = (t.max(0.0) / seg).min((n - 1) as f64);
    // A time on a waypoint (t = k·seg in floating point) starts segment k: rounded down to
    // k − 1 with f ≈ 1 it would feed forward the previous segment's velocity for a step.
    let x = if (x - x.round()).abs() < 1e-9 {
        x.round()
    } else {
        x
    };
    let k = (x.floor() as usize).min(n - 2);
    let f = x - k as f64;
    for (a, b) in wps[k].iter().zip(&wps[k + 1]) {
        out.q.push(a + f * (b - a));
        out.qd.push((b - a) / seg);
    }
}

/// Arm targets and the gripper's command for the phase at time `t` since the phase began.
pub struct Controller<'a> {
    plan: &'a MotionPlan,
    dur: &'a MotionConfig,
}

impl<'a> Controller<'a> {
    /// A controller for this plan.
    pub fn new(plan: &'a MotionPlan, dur: &'a MotionConfig) -> Self {
        Controller { plan, dur }
    }

    /// Arm reference at phase time `t`.
    pub fn arm(&self, phase: Phase, t: f64, out: &mut JointRef) {
        let p = self.plan;
        match phase {
            Phase::Pregrasp => min_jerk_move(&p.home, &p.pregrasp, t, self.dur.pregrasp, out),
            Phase::Approach => waypoints(&p.approach, t, self.dur.approach, out),
            Phase::Close => waypoints(&p.approach[p.approach.len() - 1..], 0.0, 1.0, out),
            Phase::Lift => waypoints(&p.lift, t, self.dur.lift, out),
            Phase::Hold => waypoints(&p.lift[p.lift.len() - 1..], 0.0, 1.0, out),
            Phase::Robust => self.tug(t, out),
        }
    }

    /// Index of the tug running at robust-phase time `t` (past the end: the last).
    pub fn tug_index(&self, t: f64) -> usize {
        let r = &self.plan.robust;
        ((t / (2.0 * r.move_time)) as usize).min(r.tugs.len().saturating_sub(1))
    }

    /// The tug at robust-phase time `t`: along its straight line out, then back to the
    /// lifted configuration; after the last tug, hold there.
    fn tug(&self, t: f64, out: &mut JointRef) {
        let r = &self.plan.robust;
        let k = self.tug_index(t);
        let local = t - 2.0 * r.move_time * k as f64;
        let tug = &r.tugs[k];
        if local < r.move_time {
            waypoints(&tug.out, local, r.move_time, out);
        } else {
            waypoints(&tug.back, local - r.move_time, r.move_time, out);
        }
    }

    /// What the gripper does in `phase`: held open until the close phase, then grasping.
    pub fn grip(&self, phase: Phase) -> GripCommand {
        match phase {
            Phase::Pregrasp | Phase::Approach => GripCommand::Open,
            Phase::Close | Phase::Lift | Phase::Hold | Phase::Robust => GripCommand::Grasp,
        }
    }
}

/// Moves the arm towards its reference for the next step of length `step` (motor targets
/// `r`, or a kinematic arm to `end`, the reference at the step's end) and drives the gripper
/// for `cmd` from its state now (`mimics`: how its joints follow the drive; `state`: a buffer).
#[allow(clippy::too_many_arguments)]
pub fn apply(
    world: &mut PhysicsWorld,
    h: &ArmHandles,
    r: &JointRef,
    end: &[f64],
    step: f64,
    grip: &GripDrive,
    mimics: &[Mimic],
    state: &mut Vec<(f64, f64)>,
    cmd: GripCommand,
) {
    articulation::drive_arm(world, h, r, end, step);
    articulation::gripper_state(world, h, state);
    let drives = grip.drives(mimics, state, cmd);
    articulation::write_gripper(world, h, &drives);
}
