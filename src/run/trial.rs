//! One trial end to end: sample → candidate sweep (IK + clearance) → dynamics (dynamic
//! mode) → a [`TrialRecord`] with exactly one [`Outcome`].

use crate::error::Result;
use crate::grasp::sampling::TableConfig;
use crate::grasp::sampling::{sample_cylinder, trial_rng, Cylinder};
use crate::grasp::seed::GraspCandidate;
use crate::grasp::sweep::{sweep, SweepResult};
use crate::outcome::Outcome;
use crate::robot::ik::IkSolution;
use crate::robot::model::RobotModel;
use crate::run::record::{base_record, Mode, TrialRecord};
use crate::scene::{LoadedScene, Scene};
use crate::sim::arm::PreparedArm;
use crate::sim::motion::{self, MotionConfig};
use crate::sim::settings::PhysicsSettings;
use crate::sim::simulate::{simulate, DynamicResult, StepSample, Thresholds};
use crate::sim::world::WorldSpec;
use crate::stop::{Stop, Stopped};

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
    /// Run seed.
    pub seed: u64,
    /// What the run simulates after the sweep; the run's [`Mode`] follows from it.
    pub physics: Physics,
}

/// What a trial simulates after the sweep: nothing (kinematic) or the grasp in Rapier.
pub enum Physics {
    /// Sample, sweep and solve only: an accepted candidate is a success.
    Kinematic,
    /// The whole simulated grasp.
    Dynamic(Box<DynamicsContext>),
}

/// Physics that does not change between trials: the prepared arm, the settings and the
/// surroundings the world is built from.
pub struct DynamicsContext {
    /// The arm as Rapier bodies and colliders, instantiated per trial.
    pub arm: PreparedArm,
    /// Physics settings (from the scene's `[physics]`).
    pub physics: PhysicsSettings,
    /// The table (from `[table]`).
    pub table: TableConfig,
    /// Friction coefficient of the cylinder (`cylinder.friction`).
    pub cylinder_friction: f64,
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
            table: scene.table.clone(),
            cylinder_friction: scene.cylinder.friction,
            motion: scene.motion.clone(),
            thresholds: scene.outcome.clone(),
        })
    }

    /// What each trial world is built from besides the arm and the cylinder.
    pub fn world_spec(&self) -> WorldSpec<'_> {
        WorldSpec {
            physics: &self.physics,
            table: &self.table,
            cylinder_friction: self.cylinder_friction,
        }
    }

    /// Simulates the grasp and fills the outcome, the unstable reason and the dynamic
    /// columns of `rec` (the one place a simulation result becomes record fields);
    /// `Err(Stopped)` once `stop` is requested (`rec` is then meaningless).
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
        stop: Stop,
    ) -> Result<DynamicResult, Stopped> {
        let plan = motion::plan(
            robot,
            &scene.motion,
            &scene.robustness,
            &scene.ik,
            cand,
            cyl,
            pre,
            grasp,
            stop,
        )?;
        let res = simulate(
            &self.arm,
            cyl,
            &self.world_spec(),
            &self.motion,
            &plan,
            &self.thresholds,
            trace,
            stop,
        )?;
        rec.outcome = res.outcome;
        rec.unstable_reason = res
            .unstable_reason
            .as_ref()
            .map(|why| why.replace(['\n', '\r'], " "));
        rec.dynamic = res.columns.clone();
        Ok(res)
    }
}

impl TrialContext {
    /// The context of a run of `loaded` in `mode` with `seed`: loads the robot and, in
    /// dynamic mode, prepares the arm for Rapier.
    pub fn new(loaded: &LoadedScene, mode: Mode, seed: u64) -> Result<Self> {
        let scene = &loaded.scene;
        let mut robot = RobotModel::load(&loaded.robot_files(), &scene.robot, &scene.gripper)?;
        robot.skip_touching_gripper_pairs(scene.acceptance.margin);
        crate::scene::check_opening(scene, robot.gripper.opening).map_err(|m| {
            crate::error::HarnessError::Scene {
                file: loaded.path.clone(),
                message: m,
            }
        })?;
        let physics = match mode {
            Mode::Kinematic => Physics::Kinematic,
            Mode::Dynamic => Physics::Dynamic(Box::new(DynamicsContext::new(&robot, scene)?)),
        };
        Ok(TrialContext {
            scene: scene.clone(),
            robot,
            seed,
            physics,
        })
    }

    /// The mode of the run: dynamic exactly when there is physics.
    pub fn mode(&self) -> Mode {
        match self.physics {
            Physics::Kinematic => Mode::Kinematic,
            Physics::Dynamic(_) => Mode::Dynamic,
        }
    }

    /// The physics of dynamic trials (`None` in kinematic mode).
    pub fn dynamics(&self) -> Option<&DynamicsContext> {
        match &self.physics {
            Physics::Kinematic => None,
            Physics::Dynamic(d) => Some(d),
        }
    }

    /// Runs trial `trial` to its end; never panics on its own (the runner still catches
    /// panics).
    pub fn run(&self, trial: u64) -> TrialRecord {
        self.run_detailed(trial, None).record
    }

    /// Runs trial `trial` unless `stop` is requested first: then `Err(Stopped)` within
    /// about a millisecond (a stopped trial has no record; a run writes only finished ones).
    pub fn run_until(&self, trial: u64, stop: Stop) -> Result<TrialRecord, Stopped> {
        Ok(self.detail(trial, None, stop)?.record)
    }

    /// Runs trial `trial` to its end and returns everything it computed (for `replay`),
    /// calling `trace` after every physics step.
    pub fn run_detailed(
        &self,
        trial: u64,
        trace: Option<&mut dyn FnMut(&StepSample)>,
    ) -> TrialDetail {
        self.detail(trial, trace, Stop::NEVER)
            .expect("a trial that is never stopped finishes")
    }

    /// Trial `trial`: sample, sweep and, in dynamic mode, simulate; checks `stop` throughout.
    fn detail(
        &self,
        trial: u64,
        trace: Option<&mut dyn FnMut(&StepSample)>,
        stop: Stop,
    ) -> Result<TrialDetail, Stopped> {
        let mut rng = trial_rng(self.seed, trial);
        let cylinder = sample_cylinder(&self.scene.cylinder, &mut rng);
        let cfg = self.scene.sweep_config();
        let sweep = sweep(&self.robot, &cfg, &cylinder, &mut rng, stop)?;
        let mut record = base_record(self.seed, trial, &cylinder, &sweep);
        let mut dynamic = None;
        match (&sweep.accepted, &self.physics) {
            (None, _) => record.outcome = Outcome::NoCandidate,
            (Some(_), Physics::Kinematic) => record.outcome = Outcome::Success,
            (Some((cand, pre, grasp)), Physics::Dynamic(dynx)) => {
                dynamic = Some(dynx.simulate_into(
                    &self.robot,
                    &self.scene,
                    &cylinder,
                    cand,
                    pre,
                    grasp,
                    &mut record,
                    trace,
                    stop,
                )?);
            }
        }
        let case = dynamic
            .as_ref()
            .map(|d| (&self.scene, &cylinder, &d.evidence));
        crate::run::culprit::fill(&mut record, &self.robot, &sweep, case);
        Ok(TrialDetail {
            record,
            sweep,
            cylinder,
            dynamic,
        })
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
