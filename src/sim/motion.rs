//! The joint-space motion of a grasp (SPEC §2.4): the phase durations, and the plan of an
//! accepted candidate as IK waypoints along straight TCP lines.

use nalgebra::{Isometry3, Translation3, Vector3};
use serde::{Deserialize, Serialize};

use crate::grasp::candidates::AcceptedGrasp;
use crate::grasp::sampling::Cylinder;
use crate::robot::ik::{self, IkParams};
use crate::robot::model::RobotModel;
use crate::sim::robust::{plan_tugs, RobustConfig, Tug};
use crate::stop::{Stop, Stopped};
use crate::validate::{at_most, non_negative, positive};

/// Motion phases (SPEC §2.4), seconds, and the lift height.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MotionConfig {
    /// Home → pre-grasp, joint space, seconds.
    pub pregrasp: f64,
    /// Pre-grasp → grasp along ee_z, straight TCP line, seconds.
    pub approach: f64,
    /// Fingers close, force-limited, seconds.
    pub close: f64,
    /// Lift TCP in world z, seconds.
    pub lift: f64,
    /// Hold, seconds.
    pub hold: f64,
    /// Lift height, metres.
    pub lift_height: f64,
    /// Joint waypoints (IK solves) along each straight TCP line.
    pub line_waypoints: usize,
}

/// Most IK waypoints a straight TCP line may have (`motion.line_waypoints`): each is an IK
/// solve in every dynamic trial.
pub const MAX_LINE_WAYPOINTS: usize = 1000;

impl MotionConfig {
    /// Checks the durations, the lift height and the waypoint count (2..=[`MAX_LINE_WAYPOINTS`]);
    /// messages name `motion.*`.
    pub fn validate(&self) -> Result<(), String> {
        positive("motion.pregrasp", self.pregrasp)?;
        positive("motion.approach", self.approach)?;
        positive("motion.close", self.close)?;
        non_negative("motion.lift", self.lift)?;
        non_negative("motion.hold", self.hold)?;
        non_negative("motion.lift_height", self.lift_height)?;
        if self.line_waypoints < 2 {
            return Err(format!(
                "motion.line_waypoints: must be >= 2, got {}",
                self.line_waypoints
            ));
        }
        at_most(
            "motion.line_waypoints",
            self.line_waypoints as u64,
            MAX_LINE_WAYPOINTS as u64,
        )
    }
}

/// The joint-space motion of one trial, computed by the caller's IK.
#[derive(Clone, Debug)]
pub struct MotionPlan {
    /// Home configuration (one value per arm joint).
    pub home: Vec<f64>,
    /// Gripper drive value when open (0.04 m per finger for the Panda).
    pub gripper_open: f64,
    /// Gripper drive value when closed on nothing.
    pub gripper_closed: f64,
    /// IK solution at the pre-grasp pose.
    pub pregrasp: Vec<f64>,
    /// Joint waypoints equally spaced in time over the approach; first = pre-grasp, last = grasp.
    pub approach: Vec<Vec<f64>>,
    /// Joint waypoints equally spaced in time over the lift; first = grasp, last = lifted.
    pub lift: Vec<Vec<f64>>,
    /// The pre-grasp TCP pose, target of the reach check.
    pub pregrasp_tcp: Isometry3<f64>,
    /// The robustness tugs after the hold (none when `[robustness]` is off).
    pub robust: RobustPlan,
}

/// The tugs of a trial with the timing and loss rule they are run with.
#[derive(Clone, Debug, Default)]
pub struct RobustPlan {
    /// The tugs, in order.
    pub tugs: Vec<Tug>,
    /// Duration of each half of a tug, s.
    pub move_time: f64,
    /// Slip (m) at which the cylinder counts as lost.
    pub slip_limit: f64,
}

/// Minimum-jerk time scaling s(τ) = 10τ³ − 15τ⁴ + 6τ⁵ and ds/dτ, τ clamped to [0, 1]
/// (Flash & Hogan 1985): zero velocity and acceleration at both ends of a move. The one
/// time scaling of the joint-space pre-grasp move and of the waypoints along straight lines.
/// `s` is evaluated as t²·t·(10 − 15t + 6t²) (the controller's order); the waypoints used
/// t·t·t·(10 − 15t + 6·t·t), which is bit-identical at the shipped 21 waypoints per line.
pub fn min_jerk(tau: f64) -> (f64, f64) {
    let t = tau.clamp(0.0, 1.0);
    let t2 = t * t;
    let s = t2 * t * (10.0 - 15.0 * t + 6.0 * t2);
    let ds = 30.0 * t2 * (1.0 - 2.0 * t + t2);
    (s, ds)
}

/// A straight TCP line: its two ends, the joint solution at the start and, if known, at
/// the end.
#[derive(Clone, Copy, Debug)]
pub struct Line<'a> {
    /// TCP pose at the start.
    pub from: &'a Isometry3<f64>,
    /// TCP pose at the end.
    pub to: &'a Isometry3<f64>,
    /// Joint solution at `from`: the first waypoint.
    pub q_from: &'a [f64],
    /// Joint solution at `to`, the last waypoint when given (else solved by IK).
    pub q_to: Option<&'a [f64]>,
}

/// `n` joint waypoints along `line` (same orientation at both ends), equally spaced in time
/// with min-jerk spacing along the line, each IK solve warm-started from the previous one.
/// The first waypoint is `line.q_from`, the last `line.q_to` when given. A waypoint that
/// does not solve is interpolated in joint space between its neighbours' solutions.
/// `Err(Stopped)` once `stop` is requested (checked per waypoint and inside each solve).
pub fn line_waypoints(
    robot: &RobotModel,
    n: usize,
    ik: &IkParams,
    line: Line,
    stop: Stop,
) -> Result<Vec<Vec<f64>>, Stopped> {
    let Line {
        from,
        to,
        q_from,
        q_to,
    } = line;
    let mut out: Vec<Option<Vec<f64>>> = Vec::with_capacity(n);
    out.push(Some(q_from.to_vec()));
    let mut prev = q_from.to_vec();
    for i in 1..n {
        if i == n - 1 {
            if let Some(q) = q_to {
                out.push(Some(q.to_vec()));
                break;
            }
        }
        let (s, _) = min_jerk(i as f64 / (n - 1) as f64);
        let p = from.translation.vector.lerp(&to.translation.vector, s);
        let target =
            Isometry3::from_parts(Translation3::from(p), from.rotation.slerp(&to.rotation, s));
        let solved = ik::solve_warm(robot, &target, &prev, ik, stop);
        stop.check()?;
        match solved {
            Ok(sol) => {
                prev = sol.q.clone();
                out.push(Some(sol.q));
            }
            Err(_) => out.push(None),
        }
    }
    // Fill unsolved waypoints by joint interpolation between solved neighbours.
    let solved: Vec<usize> = (0..out.len()).filter(|&i| out[i].is_some()).collect();
    let mut filled = Vec::with_capacity(out.len());
    for i in 0..out.len() {
        if let Some(q) = &out[i] {
            filled.push(q.clone());
            continue;
        }
        let lo = *solved
            .iter()
            .rev()
            .find(|&&k| k < i)
            .expect("first is solved");
        let hi = solved.iter().find(|&&k| k > i).copied();
        let a = out[lo].as_ref().expect("solved");
        let q = match hi {
            Some(hi) => {
                let b = out[hi].as_ref().expect("solved");
                let t = (i - lo) as f64 / (hi - lo) as f64;
                a.iter().zip(b).map(|(x, y)| x + t * (y - x)).collect()
            }
            None => a.clone(),
        };
        filled.push(q);
    }
    Ok(filled)
}

/// The scene sections a motion plan reads, borrowed from the scene.
#[derive(Clone, Copy, Debug)]
pub struct PlanConfig<'a> {
    /// Phase durations, lift height and waypoints (`[motion]`).
    pub motion: &'a MotionConfig,
    /// The tugs after the hold (`[robustness]`).
    pub robustness: &'a RobustConfig,
    /// The IK solver of the waypoints (`[ik]`).
    pub ik: &'a IkParams,
}

/// The motion plan of an accepted grasp: home → pre-grasp → straight approach to the
/// grasp → straight lift by `motion.lift_height` in world z → the robustness tugs, if on.
/// `Err(Stopped)` once `stop` is requested.
pub fn plan(
    robot: &RobotModel,
    cfg: &PlanConfig,
    accepted: &AcceptedGrasp,
    cyl: &Cylinder,
    stop: Stop,
) -> Result<MotionPlan, Stopped> {
    let PlanConfig {
        motion,
        robustness: robust,
        ik,
    } = *cfg;
    let AcceptedGrasp {
        candidate: cand,
        pre,
        grasp,
    } = accepted;
    let pre_tcp = Isometry3::from_parts(cand.position.coords.into(), cand.rotation.into());
    let grasp_tcp = Isometry3::from_parts(cyl.center.coords.into(), cand.rotation.into());
    let approach = Line {
        from: &pre_tcp,
        to: &grasp_tcp,
        q_from: &pre.q,
        q_to: Some(&grasp.q),
    };
    let approach = line_waypoints(robot, motion.line_waypoints, ik, approach, stop)?;
    let lift_tcp = Translation3::from(Vector3::z() * motion.lift_height) * grasp_tcp;
    let lift = Line {
        from: &grasp_tcp,
        to: &lift_tcp,
        q_from: &grasp.q,
        q_to: None,
    };
    let lift = line_waypoints(robot, motion.line_waypoints, ik, lift, stop)?;
    let lifted_q = lift.last().expect("a waypoint");
    let tugs = if cyl.held {
        Vec::new()
    } else {
        plan_tugs(robot, robust, ik, &lift_tcp, lifted_q, stop)?
    };
    Ok(MotionPlan {
        robust: RobustPlan {
            tugs,
            move_time: robust.move_time,
            slip_limit: robust.slip_limit,
        },
        home: robot.home.clone(),
        gripper_open: robot.gripper.open,
        gripper_closed: robot.gripper.closed,
        pregrasp: pre.q.clone(),
        approach,
        lift,
        pregrasp_tcp: pre_tcp,
    })
}
