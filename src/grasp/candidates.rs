//! The candidate search of one trial, the seed's "sweep" (SPEC §2.2–2.3): the seed's
//! candidates in order, each solved by IK and checked for clearance, until one is accepted.
//! (Not [`crate::sweep`], which sweeps scene fields over whole runs.)

use nalgebra::Isometry3;

use crate::grasp::acceptance::{AcceptanceConfig, Checker, Culprit, Obstacles, Rejection};
use crate::grasp::sampling::{Cylinder, TableConfig, TrialRng};
use crate::grasp::seed::{self, GraspCandidate, SweepParams};
use crate::robot::ik::{self, IkFailureKind, IkParams, IkSolution};
use crate::robot::model::RobotModel;
use crate::stop::{Stop, Stopped};

/// The scene sections a sweep reads.
#[derive(Clone, Copy, Debug)]
pub struct SweepConfig<'a> {
    /// The seed's candidates (eqs. 9–10).
    pub sweep: &'a SweepParams,
    /// The IK solver.
    pub ik: &'a IkParams,
    /// Clearance acceptance.
    pub acceptance: &'a AcceptanceConfig,
    /// The table, an obstacle.
    pub table: &'a TableConfig,
}

/// The accepted candidate of a sweep with its two IK solutions.
#[derive(Debug, Clone)]
pub struct AcceptedGrasp {
    /// The candidate (its index, kind, θ, standoff and pre-grasp pose).
    pub candidate: GraspCandidate,
    /// The IK solution at the pre-grasp pose (from home).
    pub pre: IkSolution,
    /// The IK solution at the grasp pose (warm-started from `pre`).
    pub grasp: IkSolution,
}

/// A candidate the sweep rejected, and why.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RejectedCandidate {
    /// The candidate's index (0–16 for the seed's sweep).
    pub index: usize,
    /// Why it was rejected.
    pub reason: Rejection,
    /// Where: the link or pair too near, or the joint outside its limits (None when IK
    /// found no solution at all).
    pub culprit: Option<Culprit>,
}

/// The result of the candidate sweep.
#[derive(Debug, Clone)]
pub struct SweepResult {
    /// The accepted candidate, if any.
    pub accepted: Option<AcceptedGrasp>,
    /// Candidates tried.
    pub tried: u32,
    /// Rejections by reason, in [`Rejection::ALL`] order.
    pub rejections: [u32; 5],
    /// Each rejected candidate, in order (for replay).
    pub log: Vec<RejectedCandidate>,
}

fn reject_of(f: ik::IkFailure) -> (Rejection, Option<Culprit>) {
    match f.kind {
        IkFailureKind::NotConverged => (Rejection::Ik, None),
        IkFailureKind::Limits => (Rejection::Limits, f.outside.map(Culprit::Joint)),
    }
}

/// SPEC §2.2–2.3: candidates in order, each solved for pre-grasp then grasp (warm-started)
/// and checked for clearance at both; the first that passes is accepted. `Err(Stopped)`
/// once `stop` is requested (checked after each candidate and inside each IK solve).
pub fn search(
    robot: &RobotModel,
    cfg: &SweepConfig,
    cyl: &Cylinder,
    rng: &mut TrialRng,
    stop: Stop,
) -> Result<SweepResult, Stopped> {
    let mut out = SweepResult {
        accepted: None,
        tried: 0,
        rejections: [0; 5],
        log: Vec::new(),
    };
    let Ok(cands) = candidates_from_base(robot, cyl, cfg.sweep) else {
        return Ok(out);
    };
    let checker = Checker::new(robot, cfg.acceptance.margin, cfg.acceptance.self_collision);
    let obs = Obstacles::new(cfg.table, cyl);
    let open = robot.gripper.open;
    for cand in cands {
        out.tried += 1;
        let pre_target = Isometry3::from_parts(cand.position.coords.into(), cand.rotation.into());
        let grasp_target = Isometry3::from_parts(cyl.center.coords.into(), cand.rotation.into());
        let verdict = (|| {
            let pre =
                ik::solve(robot, &pre_target, &robot.home, cfg.ik, rng, stop).map_err(reject_of)?;
            if let Some((r, c)) = checker.first_failure(&pre.q, open, &obs) {
                return Err((r, Some(c)));
            }
            let grasp =
                ik::solve(robot, &grasp_target, &pre.q, cfg.ik, rng, stop).map_err(reject_of)?;
            if let Some((r, c)) = checker.first_failure(&grasp.q, open, &obs) {
                return Err((r, Some(c)));
            }
            Ok((pre, grasp))
        })();
        // A solve cut short by a stop looks like a failure: never record it.
        stop.check()?;
        match verdict {
            Ok((pre, grasp)) => {
                out.accepted = Some(AcceptedGrasp {
                    candidate: cand,
                    pre,
                    grasp,
                });
                return Ok(out);
            }
            Err((r, culprit)) => {
                let i = Rejection::ALL.iter().position(|x| *x == r).expect("listed");
                out.rejections[i] += 1;
                out.log.push(RejectedCandidate {
                    index: cand.index,
                    reason: r,
                    culprit,
                });
            }
        }
    }
    Ok(out)
}

/// The seed's candidates with "the robot base" at the robot's base position (eq. 2's
/// closest point is measured from it): computed about the base, then moved back.
fn candidates_from_base(
    robot: &RobotModel,
    cyl: &Cylinder,
    sweep: &seed::SweepParams,
) -> Result<Vec<seed::GraspCandidate>, seed::GraspMathError> {
    let Some(base) = &robot.base else {
        return seed::candidates(cyl.center, cyl.axis.into_inner(), sweep);
    };
    let shift = base.translation.vector;
    let mut cands = seed::candidates(cyl.center - shift, cyl.axis.into_inner(), sweep)?;
    for c in &mut cands {
        c.position += shift;
    }
    Ok(cands)
}
