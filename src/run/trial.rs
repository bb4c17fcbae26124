//! One trial end to end: sample → candidate sweep (IK + clearance) → [dynamics] → a
//! [`TrialRecord`] with exactly one [`Outcome`].

use crate::error::Result;
use crate::grasp::sampling::{sample_cylinder, trial_rng, Cylinder};
use crate::grasp::seed::GraspCandidate;
use crate::grasp::sweep::{sweep, SweepResult};
use crate::outcome::Outcome;
use crate::robot::ik::IkSolution;
use crate::robot::model::RobotModel;
use crate::run::record::{base_record, Mode, TrialRecord};
use crate::scene::Scene;
use crate::sim::arm::PreparedArm;
use crate::sim::motion::{self, MotionConfig};
use crate::sim::settings::PhysicsSettings;
use crate::sim::simulate::{simulate, DynOutcome, DynamicResult, StepSample, Thresholds};

/// Everything one trial computed.
pub struct TrialDetail {
    /// The CSV row.
    pub record: TrialRecord,
    /// The candidate sweep.
    pub sweep: SweepResult,
    /// The sampled cylinder.
    pub cylinder: Cylinder,
    /// The physics result (dynamic mode with an accepted candidate).
    pub dynamic: Option<DynamicResult>,
}

/// Everything a trial needs that does not change between trials.
pub struct TrialContext {
    /// The scene.
    pub scene: Scene,
    /// The robot.
    pub robot: RobotModel,
    /// Mode of the run.
    pub mode: Mode,
    /// Run seed.
    pub seed: u64,
    /// Physics for dynamic trials (None in kinematic mode).
    pub dynamics: Option<DynamicsContext>,
}

/// Physics that does not change between trials: the prepared arm and the settings.
pub struct DynamicsContext {
    /// The arm as Rapier bodies and colliders, instantiated per trial.
    pub arm: PreparedArm,
    /// Physics settings (from the scene's `[physics]`, `[table]`, `[cylinder]`).
    pub physics: PhysicsSettings,
    /// Phase durations (from `[motion]`).
    pub motion: MotionConfig,
    /// Outcome thresholds (from `[outcome]`).
    pub thresholds: Thresholds,
}

impl DynamicsContext {
    /// Prepares the arm for Rapier from the robot model and the scene.
    pub fn new(robot: &RobotModel, scene: &Scene) -> Result<Self> {
        let arm = PreparedArm::new(robot)?;
        Ok(DynamicsContext {
            arm,
            physics: scene.physics.clone(),
            motion: scene.motion.clone(),
            thresholds: scene.outcome.clone(),
        })
    }

    /// Simulates the grasp and fills the dynamic columns and the outcome of `rec`.
    #[allow(clippy::too_many_arguments)]
    pub fn simulate_into(
        &self,
        robot: &RobotModel,
        scene: &Scene,
        cyl: &Cylinder,
        cand: &GraspCandidate,
        pre: &IkSolution,
        grasp: &IkSolution,
        rec: &mut TrialRecord,
        trace: Option<&mut dyn FnMut(&StepSample)>,
    ) -> DynamicResult {
        let plan = motion::plan(robot, &scene.motion, &scene.ik, cand, cyl, pre, grasp);
        let res = simulate(
            &self.arm,
            cyl,
            &self.physics,
            &self.motion,
            &plan,
            &self.thresholds,
            trace,
        );
        rec.reach_err = res.reach_err;
        rec.reach_rot_err = res.reach_rot_err_deg;
        rec.cyl_shift_before_close = res.cyl_shift_before_close;
        rec.cyl_tilt_before_close = res.cyl_tilt_before_close_deg;
        rec.contacts_after_close = res.contacts_after_close;
        rec.contacts_after_hold = res.contacts_after_hold;
        rec.lift_dz = res.lift_dz;
        rec.finger_gap_after_hold = res.finger_gap_after_hold;
        rec.sim_steps = Some(res.sim_steps);
        rec.outcome = match &res.outcome {
            DynOutcome::Success => Outcome::Success,
            DynOutcome::Unreached => Outcome::Unreached,
            DynOutcome::Knocked => Outcome::Knocked,
            DynOutcome::Missed => Outcome::Missed,
            DynOutcome::Dropped => Outcome::Dropped,
            DynOutcome::Unstable(why) => {
                rec.unstable_reason = Some(why.replace(['\n', '\r'], " "));
                Outcome::Unstable
            }
        };
        res
    }
}

impl TrialContext {
    /// Runs trial `trial`; never panics on its own (the runner still catches panics).
    pub fn run(&self, trial: u64) -> TrialRecord {
        self.run_detailed(trial, None).record
    }

    /// Runs trial `trial` and returns everything it computed (for `replay`), calling
    /// `trace` after every physics step.
    pub fn run_detailed(
        &self,
        trial: u64,
        trace: Option<&mut dyn FnMut(&StepSample)>,
    ) -> TrialDetail {
        let mut rng = trial_rng(self.seed, trial);
        let cylinder = sample_cylinder(&self.scene.cylinder, &mut rng);
        let sweep = sweep(&self.robot, &self.scene.sweep_config(), &cylinder, &mut rng);
        let mut record = base_record(self.seed, trial, &cylinder, &sweep);
        let mut dynamic = None;
        match (&sweep.accepted, self.mode, &self.dynamics) {
            (None, _, _) => record.outcome = Outcome::NoCandidate,
            (Some(_), Mode::Kinematic, _) | (Some(_), Mode::Dynamic, None) => {
                record.outcome = Outcome::Success
            }
            (Some((cand, pre, grasp)), Mode::Dynamic, Some(dynx)) => {
                dynamic = Some(dynx.simulate_into(
                    &self.robot,
                    &self.scene,
                    &cylinder,
                    cand,
                    pre,
                    grasp,
                    &mut record,
                    trace,
                ));
            }
        }
        TrialDetail {
            record,
            sweep,
            cylinder,
            dynamic,
        }
    }

    /// The record of a trial whose computation panicked: outcome `unstable`.
    pub fn panicked(&self, trial: u64, message: &str) -> TrialRecord {
        let mut rng = trial_rng(self.seed, trial);
        let cyl = sample_cylinder(&self.scene.cylinder, &mut rng);
        let sw = SweepResult {
            accepted: None,
            tried: 0,
            rejections: [0; 5],
            log: Vec::new(),
        };
        let mut rec = base_record(self.seed, trial, &cyl, &sw);
        rec.outcome = Outcome::Unstable;
        rec.unstable_reason = Some(format!("panic: {}", message.replace(['\n', '\r'], " ")));
        rec
    }
}
