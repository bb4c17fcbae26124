//! The joint-space motion of a grasp (SPEC §2.4): the phase durations, and the plan of an
//! accepted candidate as IK waypoints along straight TCP lines.

use nalgebra::{Isometry3, Translation3, Vector3};
use serde::{Deserialize, Serialize};

use crate::grasp::candidates::AcceptedGrasp;
use crate::grasp::sampling::Cylinder;
use crate::robot::ik::IkParams;
use crate::robot::model::RobotModel;
use crate::sim::path::{fill_gaps, line_waypoints, min_jerk, solve_line, Line};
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
    /// The IK solver of the waypoints (`[ik]`; lines and tugs use [`crate::sim::path::path_ik`] of it).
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
