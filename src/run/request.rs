//! A run request: what a caller may choose ([`RunOptions`]; the command line, `check`, a
//! sweep and a library caller each fill one in) and the checked request a run is made from
//! ([`RunRequest`]: the options checked, the output folder named, and the trials' context
//! built once from the loaded scene).

use std::path::PathBuf;

use crate::error::{HarnessError, Result};
use crate::run::control::RunControl;
use crate::run::inputs::{absolute, input_files};
use crate::run::record::Mode;
use crate::run::settings::{RunSettings, Shard};
use crate::run::summary::VERSION;
use crate::run::trial::TrialContext;
use crate::scene::LoadedScene;

/// The most worker threads a run accepts.
pub const MAX_THREADS: usize = 1024;

/// What a caller of a run may choose besides the scene.
///
/// ```
/// use grasp_harness::run::record::Mode;
/// use grasp_harness::run::request::RunOptions;
///
/// let opts = RunOptions { trials: 20, mode: Mode::Kinematic, ..RunOptions::default() };
/// assert!(opts.check().is_ok());
/// assert!(RunOptions { trials: 0, ..opts }.check().is_err());
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct RunOptions {
    /// Trials in the whole run (across shards), at least 1. Default 1000.
    pub trials: u64,
    /// Run seed: trial k's randomness depends only on (seed, k). Default 1.
    pub seed: u64,
    /// What a trial simulates. Default [`Mode::Dynamic`].
    pub mode: Mode,
    /// Worker threads, 1..=[`MAX_THREADS`]; `None` (the default): all cores. Results do not
    /// depend on it.
    pub threads: Option<usize>,
    /// Output folder; `None` (the default): `results/<scene>-<seed>-<trials>`, with
    /// `-kinematic` and `-shardIofN` appended ([`run_name`]).
    pub out: Option<PathBuf>,
    /// Run only this shard of the trials (its count at most `trials`). Default `None`.
    pub shard: Option<Shard>,
    /// Continue an interrupted run with the same settings in the folder. Default false.
    pub resume: bool,
    /// Start over in a folder that already holds a run. Default false.
    pub force: bool,
    /// Show progress on stderr. Default false.
    pub progress: bool,
    /// Made by `check`: a fresh start marks the folder as check's own
    /// ([`crate::run::files::CHECK_MARK`]), which a later `check` may overwrite; any other
    /// fresh start removes the mark. Default false.
    pub by_check: bool,
    /// Shown before the progress bar and in progress lines (a sweep's `value 3/15`).
    /// Default `None`.
    pub progress_label: Option<String>,
    /// The caller's stop flag and progress count ([`RunControl`]); `None` (the default):
    /// the run installs the SIGINT/SIGTERM handler and stops on a signal.
    pub control: Option<RunControl>,
}

impl Default for RunOptions {
    fn default() -> Self {
        RunOptions {
            trials: 1000,
            seed: 1,
            mode: Mode::Dynamic,
            threads: None,
            out: None,
            shard: None,
            resume: false,
            force: false,
            progress: false,
            by_check: false,
            progress_label: None,
            control: None,
        }
    }
}

impl RunOptions {
    /// Checks what does not depend on the scene, in this order: at least one trial, the
    /// thread count, a shard count of at most `trials`. Errors name the argument.
    pub fn check(&self) -> Result<()> {
        if self.trials == 0 {
            return Err(HarnessError::arg("--trials", "must be at least 1"));
        }
        if let Some(n) = self.threads.filter(|n| !(1..=MAX_THREADS).contains(n)) {
            return Err(HarnessError::arg(
                "--threads",
                format!("{n}: must be 1..={MAX_THREADS}"),
            ));
        }
        match self.shard {
            Some(s) if s.count > self.trials => Err(HarnessError::arg(
                "--shard",
                format!(
                    "{}: {} shards of a {}-trial run; need N <= trials (every shard holds a trial)",
                    s.label(),
                    s.count,
                    self.trials
                ),
            )),
            _ => Ok(()),
        }
    }

    /// The worker threads: the chosen number, or all cores (at most [`MAX_THREADS`]).
    pub fn thread_count(&self) -> usize {
        self.threads.unwrap_or_else(|| {
            std::thread::available_parallelism().map_or(1, |n| n.get().min(MAX_THREADS))
        })
    }
}

/// The name of a run's default folder: `<scene>-<seed>-<trials>`, then `-kinematic` in
/// kinematic mode and `-shardIofN` for a shard (a sweep's is this name after `sweep-`).
pub fn run_name(scene: &str, seed: u64, trials: u64, mode: Mode, shard: Option<Shard>) -> String {
    let mut name = format!("{scene}-{seed}-{trials}");
    if mode == Mode::Kinematic {
        name.push_str("-kinematic");
    }
    if let Some(s) = shard {
        name.push_str(&format!("-shard{}of{}", s.index, s.count));
    }
    name
}

/// A checked run: the trials' context (the scene, robot, seed and mode, each once) and
/// how the run goes (trials, threads, folder, shard, resume or start over, progress).
///
/// ```
/// use grasp_harness::run::record::Mode;
/// use grasp_harness::run::request::{RunOptions, RunRequest};
///
/// let scene = grasp_harness::scene::load("scenes/default.toml".as_ref(), &[])?;
/// let opts = RunOptions {
///     trials: 10,
///     mode: Mode::Kinematic,
///     out: Some(std::env::temp_dir().join("grasp-harness-doc-run")),
///     force: true,
///     ..RunOptions::default()
/// };
/// let request = RunRequest::new(scene, opts)?;
/// let summary = grasp_harness::run::runner::run(&request)?;
/// assert_eq!(summary.trials, 10);
/// # Ok::<(), grasp_harness::error::HarnessError>(())
/// ```
pub struct RunRequest {
    /// What every trial needs: the scene, the robot, the seed and the mode.
    pub context: TrialContext,
    /// Trials in the whole run (across shards).
    pub trials: u64,
    /// Worker threads.
    pub threads: usize,
    /// Output folder.
    pub out: PathBuf,
    /// The shard of the trials this run makes, if any.
    pub shard: Option<Shard>,
    /// Continue an interrupted run.
    pub resume: bool,
    /// Overwrite an existing run.
    pub force: bool,
    /// Show progress on stderr.
    pub progress: bool,
    /// Made by `check` ([`RunOptions::by_check`]).
    pub by_check: bool,
    /// Shown with the progress ([`RunOptions::progress_label`]).
    pub progress_label: Option<String>,
    /// The caller's control of the run ([`RunOptions::control`]).
    pub control: Option<RunControl>,
}

impl RunRequest {
    /// Checks `opts` ([`RunOptions::check`]), builds the trials' context from `scene` (the
    /// robot loaded, the arm prepared for Rapier in dynamic mode) and names the output
    /// folder when `opts` does not.
    pub fn new(scene: LoadedScene, opts: RunOptions) -> Result<Self> {
        opts.check()?;
        let threads = opts.thread_count();
        let context = TrialContext::new(&scene, opts.mode, opts.seed)?;
        let out = opts.out.unwrap_or_else(|| {
            let name = run_name(&scene.name, opts.seed, opts.trials, opts.mode, opts.shard);
            PathBuf::from("results").join(name)
        });
        Ok(RunRequest {
            context,
            trials: opts.trials,
            threads,
            out,
            shard: opts.shard,
            resume: opts.resume,
            force: opts.force,
            progress: opts.progress,
            by_check: opts.by_check,
            progress_label: opts.progress_label,
            control: opts.control,
        })
    }

    /// The scene as loaded.
    pub fn scene(&self) -> &LoadedScene {
        &self.context.scene
    }

    /// Run seed.
    pub fn seed(&self) -> u64 {
        self.context.seed
    }

    /// Mode.
    pub fn mode(&self) -> Mode {
        self.context.mode()
    }

    /// The trial indices this run makes: its shard's, or all.
    pub fn range(&self) -> std::ops::Range<u64> {
        self.shard.map_or(0..self.trials, |s| s.range(self.trials))
    }

    /// What `run.json` records: the settings, with the text of the URDF the scene uses and
    /// the digests of the files the run reads (the meshes as the robot names them).
    pub fn settings(&self) -> Result<RunSettings> {
        let scene = self.scene();
        let urdf_path = scene.urdf_path();
        let urdf_text = crate::read::text(&urdf_path)
            .map_err(|e| HarnessError::io(&urdf_path, "reading URDF", e))?;
        Ok(RunSettings {
            harness_version: VERSION.to_string(),
            scene_file: scene.path.display().to_string(),
            scene: scene.name.clone(),
            scene_text: scene.text.clone(),
            inputs: input_files(&scene.path, &scene.robot_files(), &self.context.robot.urdf)?,
            urdf_text,
            scene_abs: absolute(&scene.path).display().to_string(),
            overrides: scene.overrides.clone(),
            seed: self.seed(),
            trials: self.trials,
            mode: self.mode(),
            shard: self.shard,
        })
    }
}
