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
    /// Joint waypoints (IK solves) along each straight TCP line; 0: one per physics step
    /// (the shipped scenes), so the joint reference follows the line's minimum-jerk profile
    /// without the velocity steps of linear interpolation between sparse waypoints.
    pub line_waypoints: usize,
}

/// Most IK waypoints a straight TCP line may have when set (`motion.line_waypoints`): each
/// is an IK solve in every dynamic trial.
pub const MAX_LINE_WAYPOINTS: usize = 1000;

impl MotionConfig {
    /// Waypoints along a straight line of `duration` s at physics step `dt`.
    pub fn waypoints_over(&self, duration: f64, dt: f64) -> usize {
        match self.line_waypoints {
            0 => ((duration / dt).round() as usize).max(1) + 1,
            n => n,
        }
    }

    /// Checks the durations, the lift height and the waypoint count (2..=[`MAX_LINE_WAYPOINTS`]);
    /// messages name `motion.*`.
    pub fn validate(&self) -> Result<(), String> {
        positive("motion.pregrasp", self.pregrasp)?;
        positive("motion.approach", self.approach)?;
        positive("motion.close", self.close)?;
        non_negative("motion.lift", self.lift)?;
        non_negative("motion.hold", self.hold)?;
        non_negative("motion.lift_height", self.lift_height)?;
        if self.line_waypoints == 1 {
            return Err(
                "motion.line_waypoints: must be 0 (one per physics step) or >= 2, got 1".into(),
            );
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
    /// The tugs to run, in order.
    pub tugs: Vec<Tug>,
    /// Planned tugs left out because the arm cannot follow their straight line.
    pub not_done: usize,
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

/// IK residuals of every waypoint along a straight TCP line (m, rad): the scene's 1 mm
/// acceptance tolerance would let the reference jump by up to 1 mm from one waypoint to the
/// next, 57 m/s² at one waypoint per 1/240 s step; at 1 µm a tug's measured peak TCP
/// acceleration is within a few per cent of the nominal.
pub const PATH_POS_TOL: f64 = 1e-6;
/// See [`PATH_POS_TOL`].
pub const PATH_ROT_TOL: f64 = 1e-6;

/// The IK settings of path following: the scene's, with the path tolerances.
pub fn path_ik(ik: &IkParams) -> IkParams {
    IkParams {
        pos_tol: PATH_POS_TOL,
        rot_tol: PATH_ROT_TOL,
        ..ik.clone()
    }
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

/// IK solutions along `line` (same orientation at both ends): `n` waypoints equally spaced
/// in time with min-jerk spacing along the line, each solve warm-started from the last solved
/// one, to the path tolerances ([`path_ik`]) or, failing that, to `ik`'s own. The first is
/// `line.q_from`, the last `line.q_to` when given; `None` where the solve failed. `Err(Stopped)` once `stop` is requested (checked per waypoint and inside each
/// solve).
pub fn solve_line(
    robot: &RobotModel,
    n: usize,
    ik: &IkParams,
    line: Line,
    stop: Stop,
) -> Result<Vec<Option<Vec<f64>>>, Stopped> {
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
        // The path tolerance first; where the arm cannot get that close (next to a
        // singularity or a joint limit), the scene's acceptance tolerance.
        let solved = ik::solve_warm(robot, &target, &prev, &path_ik(ik), stop)
            .or_else(|_| ik::solve_warm(robot, &target, &prev, ik, stop));
        stop.check()?;
        match solved {
            Ok(sol) => {
                prev = sol.q.clone();
                out.push(Some(sol.q));
            }
            Err(_) => out.push(None),
        }
    }
    Ok(out)
}

/// `n` joint waypoints along `line` ([`solve_line`]); a waypoint that does not solve is
/// interpolated in joint space between its neighbours' solutions.
pub fn line_waypoints(
    robot: &RobotModel,
    n: usize,
    ik: &IkParams,
    line: Line,
    stop: Stop,
) -> Result<Vec<Vec<f64>>, Stopped> {
    Ok(fill_gaps(solve_line(robot, n, ik, line, stop)?))
}

/// The waypoints of [`solve_line`] with each unsolved one interpolated in joint space between
/// its solved neighbours (the last solved one where none follows).
fn fill_gaps(out: Vec<Option<Vec<f64>>>) -> Vec<Vec<f64>> {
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
    filled
}

/// The approach's waypoints from the pre-grasp pose to the grasp pose (`ends`), and the
/// joint solution it ends on, where the lift starts.
///
/// Solved backwards first, from the candidate's grasp solution (the one its clearance was
/// checked at, where the fingers close) out to the pre-grasp pose, and run forwards: the
/// pre-grasp move then aims at its first waypoint. Solved forwards from the pre-grasp
/// solution, the line may stay on another branch of a redundant arm than the grasp solution
/// and end against joint limits, from which the lift has no solution (5 of 1000 default
/// trials parked at the grasp; joining the grasp solution in the last step instead swung the
/// arm through the cylinder). Where the backward line does not solve all the way (7 of 300
/// free-axis trials) the forward one is taken; where neither does (4 of those 7), a
/// joint-space minimum-jerk move between the two solutions (filling the forward line's gaps
/// and joining the grasp solution at its end made the kinematic arm jump in the last step and
/// throw the cylinder at 100 m/s).
fn approach_waypoints(
    robot: &RobotModel,
    n: usize,
    ik: &IkParams,
    accepted: &AcceptedGrasp,
    [pre_tcp, grasp_tcp]: [&Isometry3<f64>; 2],
    stop: Stop,
) -> Result<(Vec<Vec<f64>>, Vec<f64>), Stopped> {
    let back = Line {
        from: grasp_tcp,
        to: pre_tcp,
        q_from: &accepted.grasp.q,
        q_to: None,
    };
    let back = solve_line(robot, n, ik, back, stop)?;
    if back.iter().any(Option::is_none) {
        let forward = Line {
            from: pre_tcp,
            to: grasp_tcp,
            q_from: &accepted.pre.q,
            q_to: None,
        };
        let solved = solve_line(robot, n, ik, forward, stop)?;
        if solved.iter().all(Option::is_some) {
            let forward = fill_gaps(solved);
            let end = forward.last().expect("a waypoint").clone();
            return Ok((forward, end));
        }
        // Neither line solves all the way: a joint-space minimum-jerk move from the
        // pre-grasp solution to the grasp solution (no straight TCP line, but no jump).
        let (pre, grasp) = (&accepted.pre.q, &accepted.grasp.q);
        let joined = (0..n)
            .map(|i| {
                let (s, _) = min_jerk(i as f64 / (n - 1).max(1) as f64);
                pre.iter()
                    .zip(grasp)
                    .map(|(a, b)| a + s * (b - a))
                    .collect()
            })
            .collect();
        return Ok((joined, accepted.grasp.q.clone()));
    }
    let mut approach = fill_gaps(back);
    approach.reverse();
    Ok((approach, accepted.grasp.q.clone()))
}

/// The scene sections a motion plan reads, borrowed from the scene, and the physics step.
#[derive(Clone, Copy, Debug)]
pub struct PlanConfig<'a> {
    /// Phase durations, lift height and waypoints (`[motion]`).
    pub motion: &'a MotionConfig,
    /// The tugs after the hold (`[robustness]`).
    pub robustness: &'a RobustConfig,
    /// The IK solver of the waypoints (`[ik]`; lines and tugs use [`path_ik`] of it).
    pub ik: &'a IkParams,
    /// The physics step (`physics.dt`): tugs have a waypoint per step, and lines too when
    /// `motion.line_waypoints` is 0.
    pub dt: f64,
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
        dt,
    } = *cfg;
    let cand = &accepted.candidate;
    let pre_tcp = Isometry3::from_parts(cand.position.coords.into(), cand.rotation.into());
    let grasp_tcp = Isometry3::from_parts(cyl.center.coords.into(), cand.rotation.into());
    let n = motion.waypoints_over(motion.approach, dt);
    let (approach, grasped) =
        approach_waypoints(robot, n, ik, accepted, [&pre_tcp, &grasp_tcp], stop)?;
    let lift_tcp = Translation3::from(Vector3::z() * motion.lift_height) * grasp_tcp;
    let lift = Line {
        from: &grasp_tcp,
        to: &lift_tcp,
        q_from: &grasped,
        q_to: None,
    };
    let lift = line_waypoints(
        robot,
        motion.waypoints_over(motion.lift, dt),
        ik,
        lift,
        stop,
    )?;
    let lifted_q = lift.last().expect("a waypoint");
    let tugs = if cyl.held {
        Default::default()
    } else {
        plan_tugs(robot, robust, ik, &lift_tcp, lifted_q, dt, stop)?
    };
    Ok(MotionPlan {
        robust: RobustPlan {
            tugs: tugs.run,
            not_done: tugs.not_done,
            move_time: robust.move_time,
            slip_limit: robust.slip_limit,
        },
        home: robot.home.clone(),
        gripper_open: robot.gripper.open,
        gripper_closed: robot.gripper.closed,
        pregrasp: approach[0].clone(),
        approach,
        lift,
        pregrasp_tcp: pre_tcp,
    })
}
