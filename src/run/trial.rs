//! One trial end to end: sample → candidate sweep (IK + clearance) → dynamics (dynamic
//! mode) → a [`TrialRecord`] with exactly one [`Outcome`].

use std::ops::Range;

use crate::error::Result;
use crate::grasp::candidates::{search, AcceptedGrasp, SweepResult};
use crate::grasp::sampling::{sample_cylinder, trial_rng, Cylinder};
use crate::outcome::Outcome;
use crate::robot::model::RobotModel;
use crate::run::record::{base_record, Mode, TrialRecord};
use crate::scene::{LoadedScene, Scene};
use crate::sim::arm::PreparedArm;
use crate::sim::motion;
use crate::sim::simulate::{simulate, DynamicResult, StepSample};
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
    /// The scene as loaded (its sections through `Deref`).
    pub scene: LoadedScene,
    /// The robot.
    pub robot: RobotModel,
    /// Run seed.
    pub seed: u64,
    /// What the run simulates after the sweep; the run's [`Mode`] follows from it.
    pub physics: Physics,
    /// The scene's `[fault]` ([`crate::run::fault`]); `None` when the scene sets none.
    pub fault: Option<Fault>,
}

/// A scene's `[fault]` as the trials see it: which trials are faulted and the scene they
/// are simulated with instead of the run's.
pub struct Fault {
    /// The faulted trials ([`crate::run::fault::FaultConfig::frictionless_trials`]).
    pub trials: Range<u64>,
    /// The scene with friction 0 on the fingers and the cylinder.
    pub scene: Box<Scene>,
}

/// What a trial simulates after the sweep: nothing (kinematic) or the grasp in Rapier.
pub enum Physics {
    /// Sample, sweep and solve only: an accepted candidate is a success.
    Kinematic,
    /// The whole simulated grasp, with the arm prepared as Rapier bodies and colliders
    /// (instantiated per trial); the settings are the scene's, borrowed per trial.
    Dynamic(Box<PreparedArm>),
}

/// `scene` as the trials of a `[fault]` see it: friction 0 on the fingers and the cylinder
/// ([`crate::run::fault::FaultConfig::frictionless_trials`]).
fn frictionless(scene: &Scene) -> Scene {
    let mut s = scene.clone();
    s.physics.finger_friction = 0.0;
    s.cylinder.friction = 0.0;
    s
}

impl TrialContext {
    /// The context of a run of `loaded` in `mode` with `seed`: loads the robot and, in
    /// dynamic mode, prepares the arm for Rapier.
    pub fn new(loaded: &LoadedScene, mode: Mode, seed: u64) -> Result<Self> {
        let mut robot = RobotModel::load(&loaded.robot_files(), &loaded.robot, &loaded.gripper)?;
        robot.skip_touching_gripper_pairs(loaded.acceptance.margin);
        crate::scene::check_opening(loaded, robot.gripper.opening).map_err(|m| {
            crate::error::HarnessError::Scene {
                file: loaded.path.clone(),
                message: m,
            }
        })?;
        let physics = match mode {
            Mode::Kinematic => Physics::Kinematic,
            Mode::Dynamic => Physics::Dynamic(Box::new(PreparedArm::new(&robot)?)),
        };
        let fault = match (loaded.fault.trials(), mode) {
            (None, _) => None,
            (Some(_), Mode::Kinematic) => {
                return Err(crate::error::HarnessError::Scene {
                    file: loaded.path.clone(),
                    message: "fault.frictionless_trials: acts on the physics of dynamic trials; a kinematic run has none (remove [fault] or use --mode dynamic)".into(),
                })
            }
            (Some(trials), Mode::Dynamic) => Some(Fault {
                trials,
                scene: Box::new(frictionless(loaded)),
            }),
        };
        Ok(TrialContext {
            scene: loaded.clone(),
            robot,
            seed,
            physics,
            fault,
        })
    }

    /// The mode of the run: dynamic exactly when there is physics.
    pub fn mode(&self) -> Mode {
        match self.physics {
            Physics::Kinematic => Mode::Kinematic,
            Physics::Dynamic(_) => Mode::Dynamic,
        }
    }

    /// The arm prepared for Rapier (`None` in kinematic mode).
    pub fn arm(&self) -> Option<&PreparedArm> {
        match &self.physics {
            Physics::Kinematic => None,
            Physics::Dynamic(arm) => Some(arm),
        }
    }

    /// The scene trial `trial` is simulated with: the run's, or for a trial of the scene's
    /// `[fault]` its frictionless copy.
    pub fn physics_scene(&self, trial: u64) -> &Scene {
        match &self.fault {
            Some(f) if f.trials.contains(&trial) => &f.scene,
            _ => &self.scene,
        }
    }

    /// Plans the motion of the accepted `grasp` of `cyl` and simulates it with `arm` and
    /// the settings of `scene` (the run's, or a faulted trial's: [`Self::physics_scene`]);
    /// `Err(Stopped)` once `stop` is requested.
    pub fn simulate(
        &self,
        scene: &Scene,
        arm: &PreparedArm,
        cyl: &Cylinder,
        grasp: &AcceptedGrasp,
        trace: Option<&mut dyn FnMut(&StepSample)>,
        stop: Stop,
    ) -> Result<DynamicResult, Stopped> {
        let plan = motion::plan(&self.robot, &scene.plan_config(), grasp, cyl, stop)?;
        simulate(arm, cyl, &scene.sim_config(), &plan, trace, stop)
    }

    /// Runs trial `trial` to its end; never panics on its own (the runner still catches
    /// panics). The same (scene, seed, trial) gives the same record, on any thread.
    ///
    /// ```
    /// use grasp_harness::run::{record::Mode, trial::TrialContext};
    ///
    /// let scene = grasp_harness::scene::load("scenes/default.toml".as_ref(), &[])?;
    /// let ctx = TrialContext::new(&scene, Mode::Kinematic, 1)?;
    /// let record = ctx.run(0);
    /// assert_eq!((record.trial, record.seed), (0, 1));
    /// assert_eq!(record.outcome, ctx.run(0).outcome);
    /// # Ok::<(), grasp_harness::error::HarnessError>(())
    /// ```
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
        let sweep = search(&self.robot, &cfg, &cylinder, &mut rng, stop)?;
        let mut record = base_record(self.seed, trial, &cylinder, &sweep);
        let mut dynamic = None;
        match (&sweep.accepted, &self.physics) {
            (None, _) => record.outcome = Outcome::NoCandidate,
            (Some(_), Physics::Kinematic) => record.outcome = Outcome::Success,
            (Some(grasp), Physics::Dynamic(arm)) => {
                let scene = self.physics_scene(trial);
                let res = self.simulate(scene, arm, &cylinder, grasp, trace, stop)?;
                set_dynamic(&mut record, &res);
                dynamic = Some(res);
            }
        }
        let case = dynamic
            .as_ref()
            .map(|d| (&self.scene.scene, &cylinder, &d.evidence));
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

/// Fills the outcome, the unstable reason and the dynamic columns of `rec` from a
/// simulation result (the one place a simulation result becomes record fields).
fn set_dynamic(rec: &mut TrialRecord, res: &DynamicResult) {
    rec.outcome = res.outcome;
    rec.unstable_reason = res
        .unstable_reason
        .as_ref()
        .map(|why| why.replace(['\n', '\r'], " "));
    rec.dynamic = res.columns.clone();
}
