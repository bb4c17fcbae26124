//! One row of `trials.csv` ([`TrialRecord`]) and the run [`Mode`]: the columns that explain
//! each outcome and replay each trial (SPEC §4).

use serde::{Deserialize, Serialize};

use crate::grasp::sampling::Cylinder;
use crate::grasp::sweep::SweepResult;
use crate::outcome::Outcome;

/// What a run simulates (SPEC §5).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum Mode {
    /// Sample, sweep and solve only: the reachability of the seed's fallback sweep.
    Kinematic,
    /// The whole simulated grasp.
    Dynamic,
}

impl Mode {
    /// The name used in files.
    pub fn as_str(self) -> &'static str {
        match self {
            Mode::Kinematic => "kinematic",
            Mode::Dynamic => "dynamic",
        }
    }
}

/// One row of `trials.csv` (SPEC §4 column order; extra columns follow the SPEC's).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrialRecord {
    /// Trial index.
    pub trial: u64,
    /// Run seed.
    pub seed: u64,
    /// Centroid x, metres.
    pub cyl_x: f64,
    /// Centroid y, metres.
    pub cyl_y: f64,
    /// Centroid z, metres.
    pub cyl_z: f64,
    /// Axis x.
    pub axis_x: f64,
    /// Axis y.
    pub axis_y: f64,
    /// Axis z.
    pub axis_z: f64,
    /// Radius, metres.
    pub radius: f64,
    /// Height, metres.
    pub height: f64,
    /// Mass, kilograms.
    pub mass: f64,
    /// Accepted candidate index 0–16, −1 for none.
    pub candidate: i32,
    /// `primary`, `angle`, `radius` or `none`.
    pub candidate_kind: String,
    /// θ of the accepted candidate, radians.
    pub theta: Option<f64>,
    /// Standoff of the accepted candidate, metres.
    pub standoff: Option<f64>,
    /// Candidates tried (accepted one included).
    pub candidates_tried: u32,
    /// Rejections for IK non-convergence.
    pub reject_ik: u32,
    /// Rejections for converging only outside the joint limits.
    pub reject_limits: u32,
    /// Rejections for table clearance.
    pub reject_table: u32,
    /// Rejections for cylinder clearance.
    pub reject_cylinder: u32,
    /// Rejections for self-collision.
    pub reject_self: u32,
    /// IK iterations of the accepted candidate (pre-grasp + grasp).
    pub ik_iterations: Option<u32>,
    /// Worse position residual of the two accepted solves, metres.
    pub ik_pos_err: Option<f64>,
    /// Worse rotation residual of the two accepted solves, radians.
    pub ik_rot_err: Option<f64>,
    /// TCP position error at the end of the pre-grasp move, metres.
    pub reach_err: Option<f64>,
    /// Cylinder centroid shift before closing, metres.
    pub cyl_shift_before_close: Option<f64>,
    /// Cylinder axis tilt before closing, degrees.
    pub cyl_tilt_before_close: Option<f64>,
    /// Fingers touching (≤ contact distance) after closing: 0, 1 or 2.
    pub contacts_after_close: Option<u8>,
    /// Fingers touching after the hold.
    pub contacts_after_hold: Option<u8>,
    /// Cylinder centroid rise at the end of the hold, metres.
    pub lift_dz: Option<f64>,
    /// The outcome.
    pub outcome: Outcome,
    /// Physics steps simulated.
    pub sim_steps: Option<u64>,
    /// TCP orientation error at the end of the pre-grasp move, degrees.
    pub reach_rot_err: Option<f64>,
    /// Distance between the finger joints' pads after the hold, metres.
    pub finger_gap_after_hold: Option<f64>,
    /// Why a trial was `unstable` (empty otherwise).
    pub unstable_reason: Option<String>,
}

/// The record fields known after the sweep.
pub fn base_record(seed: u64, trial: u64, cyl: &Cylinder, sw: &SweepResult) -> TrialRecord {
    let (candidate, kind, theta, standoff, iters, pe, re) = match &sw.accepted {
        Some((c, pre, grasp)) => (
            c.index as i32,
            c.kind.as_str().to_string(),
            Some(c.theta),
            Some(c.standoff),
            Some((pre.iterations + grasp.iterations) as u32),
            Some(pre.pos_err.max(grasp.pos_err)),
            Some(pre.rot_err.max(grasp.rot_err)),
        ),
        None => (-1, "none".to_string(), None, None, None, None, None),
    };
    TrialRecord {
        trial,
        seed,
        cyl_x: cyl.center.x,
        cyl_y: cyl.center.y,
        cyl_z: cyl.center.z,
        axis_x: cyl.axis.x,
        axis_y: cyl.axis.y,
        axis_z: cyl.axis.z,
        radius: cyl.radius,
        height: cyl.height,
        mass: cyl.mass,
        candidate,
        candidate_kind: kind,
        theta,
        standoff,
        candidates_tried: sw.tried,
        reject_ik: sw.rejections[0],
        reject_limits: sw.rejections[1],
        reject_table: sw.rejections[2],
        reject_cylinder: sw.rejections[3],
        reject_self: sw.rejections[4],
        ik_iterations: iters,
        ik_pos_err: pe,
        ik_rot_err: re,
        reach_err: None,
        cyl_shift_before_close: None,
        cyl_tilt_before_close: None,
        contacts_after_close: None,
        contacts_after_hold: None,
        lift_dz: None,
        outcome: Outcome::NoCandidate,
        sim_steps: None,
        reach_rot_err: None,
        finger_gap_after_hold: None,
        unstable_reason: None,
    }
}
