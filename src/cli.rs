//! Command-line arguments (clap) and what they map to: run options and a run request
//! (the subcommands that use them are in [`crate::commands`]).
// The `///` docs of the argument structs are clap's `--help` text, where `<scene>` and the
// like are placeholders a user reads, not HTML.
#![allow(rustdoc::invalid_html_tags)]

use std::path::{Path, PathBuf};

use clap::{Args, Parser, Subcommand};

use crate::analysis::gate::verdict::DEFAULT_ALPHA;
use crate::error::{HarnessError, Result};
use crate::run::control::RunControl;
use crate::run::record::Mode;
use crate::run::request::{RunOptions, RunRequest};
use crate::run::settings::Shard;
use crate::scene;

const ABOUT: &str = "Tests robot grasps of randomized cylinders in Rapier physics simulation.";

const LONG_ABOUT: &str = "\
Tests robot grasps of randomized cylinders in Rapier physics simulation.

Each trial samples a cylinder from the scene's distributions, computes the seed's grasp
candidates (the closest point on a circle around the cylinder to the robot base, then a
sweep of 11 angles and 5 radii), solves IK, checks clearance with parry, and (in dynamic
mode) drives the arm with Rapier's joint motors through pre-grasp, approach, close, lift
and hold. Results: trials.csv (one row per trial) and summary.json in the output folder,
and a readable summary on the terminal.

`run` is the default subcommand: `grasp-harness --trials 1000` runs the default scene.

Exit codes: 0 success, 1 a `check` that found a regression, 2 bad input, a problem
`robot` found, or any other error, 130 interrupted (after writing the finished trials).";

/// The command line.
#[derive(Debug, Parser)]
#[command(name = "grasp-harness", version, about = ABOUT, long_about = LONG_ABOUT)]
#[command(args_conflicts_with_subcommands = true)]
pub struct Cli {
    /// Subcommand (default: run).
    #[command(subcommand)]
    pub command: Option<Command>,
    /// Options of the default `run` subcommand.
    #[command(flatten)]
    pub run: RunArgs,
}

/// Subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run trials of a scene (the default).
    Run(RunArgs),
    /// Print the seed's primary grasp candidate for a cylinder as JSON.
    Pose(PoseArgs),
    /// Compare a run's success rate against a committed baseline (the CI regression gate).
    #[command(long_about = CHECK_ABOUT)]
    Check(CheckArgs),
    /// Write a self-contained HTML report (inline SVG plots) of one run, or two side by side.
    Report(ReportArgs),
    /// Merge the shard folders of one run (made with --shard I/N) into one run folder.
    Merge(MergeArgs),
    /// Re-run one trial of a finished run, print a phase-by-phase account, verify the row.
    Replay(ReplayArgs),
    /// Run the scene once per value of one or more fields (a grid), paired on the same trials.
    #[command(long_about = SWEEP_ABOUT)]
    Sweep(SweepArgs),
    /// Print the scene's robot as a run loads it (chain, home TCP, gripper, colliders,
    /// self-collision pairs); each problem found is a `problem:` line on stderr (exit 2).
    Robot(RobotArgs),
}

const CHECK_ABOUT: &str = "\
Compare a build against a committed baseline on the same trials (the CI regression gate).

The baseline file holds, per scene and mode, each trial's outcome. check reruns exactly
those trials (same scene file, overrides, seed and trial count; plus any --set) and pairs
them: b trials went success -> failure, c failure -> success. Rule: a regression iff the
one-sided exact McNemar test gives p = P[Bin(b + c, 1/2) >= b] < --alpha (default 0.01), or
the new rate is below --min-rate (if given). The report prints b, c, p, the smallest drop
the gate catches with 80% power, the trials that turned into failures with their replay
commands, the outcomes that grew and every changed setting (old -> new).

Without --scene and --mode every entry of the baseline is checked, in one verdict table;
--scene and --mode pick entries. --sequential runs the trials in 8 looks and stops as soon
as the verdict is settled (alpha spending; passes once the loss is bounded below what the
gate can see), at most all of the entry's trials; look k runs into OUT/look-kof8.

With --run DIR the finished whole run in DIR is judged (not a shard: merge shards first;
it must have the entry's seed and trials); its outcomes come from its trials.csv, verified
against its progress.json digest, and its recorded input files must be unchanged.
Otherwise runs go into --out (default results/check-<scene>-<mode>; with several entries
--out/<scene>-<mode>); a folder there holding a run that check made (marked .check-run) is
overwritten, one holding any other run is refused unless --force.

--write records runs as baseline entries instead: with --scene/--mode one entry (default
the default scene, dynamic); without them every entry the file has, with its seed, trials
and overrides: `check --baseline results/baseline.json --write` regenerates the whole file,
also from the old counts-only format.

Exit codes: 0 no regression, 1 regression, 2 error (corrupt or old-format baseline, no
entry for this scene and mode, bad arguments).";

/// Options of `check`.
#[derive(Debug, Args)]
pub struct CheckArgs {
    /// Baseline file (e.g. results/baseline.json).
    #[arg(long, value_name = "FILE")]
    pub baseline: PathBuf,
    /// Judge this finished run folder instead of running now.
    #[arg(long, value_name = "DIR")]
    pub run: Option<PathBuf>,
    /// Check only the entries of this scene, run from this file (default: every entry, each
    /// from its recorded scene file); with --write, the scene to record (default:
    /// scenes/default.toml).
    #[arg(long, value_name = "PATH", conflicts_with = "run")]
    pub scene: Option<PathBuf>,
    /// Check only the entries of this mode (default: every mode); with --write, the mode to
    /// record (default: dynamic).
    #[arg(long, value_enum, conflicts_with = "run")]
    pub mode: Option<Mode>,
    /// Stop as soon as the verdict is settled: the trials in 8 looks, at most all of them.
    #[arg(long, conflicts_with_all = ["run", "write", "report"])]
    pub sequential: bool,
    /// Scene overrides for a run made now (repeatable), e.g. --set physics.finger_friction=0.2.
    #[arg(
        long = "set",
        value_name = "SECTION.FIELD=VALUE",
        conflicts_with = "run"
    )]
    pub set: Vec<String>,
    /// Worker threads for a run made now (1..=1024, default: all cores).
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,
    /// Output folder of a run made now (default: `results/check-<scene>-<mode>`; with
    /// several entries `DIR/<scene>-<mode>`); a run a previous check made there is
    /// overwritten, any other run is refused without --force.
    #[arg(
        long,
        value_name = "DIR",
        conflicts_with = "run",
        help = "Output folder of a run made now (default: results/check-<scene>-<mode>; with several entries DIR/<scene>-<mode>); a run a previous check made there is overwritten, any other run is refused without --force"
    )]
    pub out: Option<PathBuf>,
    /// Overwrite an --out folder that holds a run check did not make.
    #[arg(long, conflicts_with = "run")]
    pub force: bool,
    /// Significance level of the one-sided test.
    #[arg(long, default_value_t = DEFAULT_ALPHA, value_name = "A", allow_hyphen_values = true)]
    pub alpha: f64,
    /// Also fail if the new success rate is below this (0..1).
    #[arg(long, value_name = "R", allow_hyphen_values = true)]
    pub min_rate: Option<f64>,
    /// Record the runs as baseline entries (without --scene/--mode: every entry of the file,
    /// re-run with its seed and trials); review the diff!
    #[arg(long)]
    pub write: bool,
    /// Trials of runs made with --write (default: the existing entry's, else 1000).
    #[arg(long, value_name = "N", requires = "write")]
    pub trials: Option<u64>,
    /// Seed of runs made with --write (default: the existing entry's, else 1).
    #[arg(long, value_name = "S", requires = "write")]
    pub seed: Option<u64>,
    /// No progress lines.
    #[arg(long)]
    pub quiet: bool,
    /// Write an HTML report of the judged run (with the baseline run beside it when its
    /// folder is given with --baseline-run) to FILE.
    #[arg(long, value_name = "FILE")]
    pub report: Option<PathBuf>,
    /// The baseline's run folder, for the side-by-side report.
    #[arg(long, value_name = "DIR", requires = "report")]
    pub baseline_run: Option<PathBuf>,
    /// Not an argument: a library caller's control of the runs made now
    /// ([`RunOptions::control`]).
    #[arg(skip)]
    pub control: Option<RunControl>,
}

/// Options of `report`.
#[derive(Debug, Args)]
pub struct ReportArgs {
    /// A run folder or a sweep folder (the same as one --run).
    #[arg(value_name = "DIR")]
    pub folder: Option<PathBuf>,
    /// A run folder (or a sweep folder); give it twice (baseline, then change) to overlay two runs.
    #[arg(long = "run", value_name = "DIR")]
    pub runs: Vec<PathBuf>,
    /// Output file (default: the first run's folder/report.html).
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// Also write 3-D clips (replay --view) of the first N rows of each worst-trials table
    /// into clips/ beside the report, linked from the table (N <= 20); for a sweep, of the
    /// first N trials of every value whose outcome differs from the reference value's.
    #[arg(long, value_name = "N")]
    pub clips: Option<usize>,
}

/// The most clips a report writes per run: the rows of its worst-trials table.
pub const MAX_CLIPS: usize = crate::analysis::report::data::WORST_TRIALS;

/// The number of clips `--clips N` asks for (0 without it), at most [`MAX_CLIPS`].
pub fn clips_count(n: Option<usize>) -> Result<usize> {
    match n {
        Some(n) if n > MAX_CLIPS => Err(HarnessError::arg(
            "--clips",
            format!("{n}: at most {MAX_CLIPS} (the rows of the worst-trials table)"),
        )),
        n => Ok(n.unwrap_or(0)),
    }
}

/// Options of `merge`.
#[derive(Debug, Args)]
pub struct MergeArgs {
    /// Output folder of the merged run.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Overwrite an output folder that already holds a run.
    #[arg(long)]
    pub force: bool,
    /// The shard folders (all N shards of one run, any order).
    #[arg(value_name = "SHARD_DIR", required = true)]
    pub shards: Vec<PathBuf>,
}

/// Options of `replay`.
#[derive(Debug, Args)]
pub struct ReplayArgs {
    /// A run folder (with run.json and trials.csv).
    #[arg(long, value_name = "DIR")]
    pub run: PathBuf,
    /// The trial index to replay.
    #[arg(long, value_name = "K")]
    pub trial: u64,
    /// Write per-step joint positions, TCP pose, cylinder pose and finger contacts as CSV.
    #[arg(long, value_name = "FILE")]
    pub trajectory: Option<PathBuf>,
    /// Write a 3-D clip of the trial: one self-contained HTML file (three.js) that opens
    /// offline, at the frame where the outcome was decided. Never replaces a file that is
    /// not a clip.
    #[arg(long, value_name = "FILE")]
    pub view: Option<PathBuf>,
}

/// Options of `robot`.
#[derive(Debug, Args)]
pub struct RobotArgs {
    /// Scene file (TOML). Default: scenes/default.toml of this repository.
    #[arg(long, value_name = "PATH")]
    pub scene: Option<PathBuf>,
    /// Override a scene field by its dotted TOML path, as for `run` (repeatable).
    #[arg(long = "set", value_name = "SECTION.FIELD=VALUE")]
    pub set: Vec<String>,
    /// Also run the first N kinematic trials: the candidates' rejections counted by link
    /// and joint, and a warning when home or the path to the pre-grasp pose comes near the
    /// trials' cylinders.
    #[arg(long, value_name = "N")]
    pub preview: Option<u64>,
    /// Run seed of the preview's trials.
    #[arg(long, default_value_t = 1, value_name = "S")]
    pub seed: u64,
}

/// Options of `run`.
#[derive(Debug, Args, Clone)]
pub struct RunArgs {
    /// Scene file (TOML). Default: scenes/default.toml of this repository.
    #[arg(long, value_name = "PATH")]
    pub scene: Option<PathBuf>,
    /// Number of trials (in the whole run, across shards).
    #[arg(long, default_value_t = 1000, value_name = "N")]
    pub trials: u64,
    /// Run seed: trial k's randomness depends only on (seed, k).
    #[arg(long, default_value_t = 1, value_name = "S")]
    pub seed: u64,
    /// dynamic: the whole simulated grasp; kinematic: sample, sweep and IK only.
    #[arg(long, value_enum, default_value_t = Mode::Dynamic)]
    pub mode: Mode,
    /// Worker threads, 1..=1024 (default: all cores). Results do not depend on it.
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,
    /// Output folder (default: `results/<scene>-<seed>-<trials>`, with -kinematic appended in
    /// kinematic mode).
    #[arg(
        long,
        value_name = "DIR",
        help = "Output folder (default: results/<scene>-<seed>-<trials>, with -kinematic appended in kinematic mode)"
    )]
    pub out: Option<PathBuf>,
    /// Run only shard I of N (0-based, 0 <= I < N <= trials): trials [I*T/N, (I+1)*T/N).
    /// Merge shards with `merge`.
    #[arg(long, value_name = "I/N")]
    pub shard: Option<String>,
    /// Continue an interrupted run in the output folder (same settings only).
    #[arg(long)]
    pub resume: bool,
    /// Start over in an output folder that already holds a run.
    #[arg(long, conflicts_with = "resume")]
    pub force: bool,
    /// Override a scene field by its dotted TOML path, e.g. --set cylinder.friction=0.2 (repeatable).
    #[arg(long = "set", value_name = "SECTION.FIELD=VALUE")]
    pub set: Vec<String>,
    /// No progress bar or progress lines.
    #[arg(long)]
    pub quiet: bool,
    /// Also write report.html (plots of where and why grasps failed) into the output folder.
    #[arg(long)]
    pub report: bool,
    /// With --report: also write 3-D clips of the N worst trials into clips/ (N <= 20).
    #[arg(long, value_name = "N", requires = "report")]
    pub clips: Option<usize>,
    /// Not an argument: a library caller's control of the run ([`RunOptions::control`]).
    #[arg(skip)]
    pub control: Option<RunControl>,
}

/// Options of `pose`.
#[derive(Debug, Args)]
pub struct PoseArgs {
    /// Cylinder centroid C as X,Y,Z (metres).
    #[arg(long, value_name = "X,Y,Z", allow_hyphen_values = true)]
    pub center: String,
    /// Cylinder axis A as X,Y,Z (normalised here; must be non-zero).
    #[arg(long, value_name = "X,Y,Z", allow_hyphen_values = true)]
    pub axis: String,
    /// Standoff radius r (metres, > 0).
    #[arg(long, value_name = "R", allow_hyphen_values = true)]
    pub standoff: f64,
}

/// Parses `X,Y,Z` into three finite numbers.
pub fn parse_vec3(arg: &str, s: &str) -> Result<[f64; 3]> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    let bad = || {
        HarnessError::arg(
            arg,
            format!("`{s}`: expected three comma-separated numbers X,Y,Z"),
        )
    };
    if parts.len() != 3 {
        return Err(bad());
    }
    let mut v = [0.0f64; 3];
    for (i, p) in parts.iter().enumerate() {
        v[i] = p.parse().map_err(|_| bad())?;
        if !v[i].is_finite() {
            return Err(HarnessError::arg(
                arg,
                format!("`{s}`: component {} is not finite", i + 1),
            ));
        }
    }
    Ok(v)
}

/// The default scene: `scenes/default.toml` in the working directory, else in this repository.
pub fn default_scene() -> PathBuf {
    let local = PathBuf::from("scenes/default.toml");
    if local.exists() {
        return local;
    }
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/default.toml")
}

/// The run options of `run` arguments (and of a sweep's shared ones), checked in the order
/// `--clips` (a report's, not a run option: checked before anything runs), `--trials`,
/// `--threads`, `--shard`.
pub fn run_options(a: &RunArgs) -> Result<RunOptions> {
    clips_count(a.clips)?;
    let mut opts = RunOptions {
        trials: a.trials,
        seed: a.seed,
        mode: a.mode,
        threads: a.threads,
        out: a.out.clone(),
        shard: None,
        resume: a.resume,
        force: a.force,
        progress: !a.quiet,
        by_check: false,
        progress_label: None,
        control: a.control.clone(),
    };
    // Checked once before --shard is parsed and once after: a bad --trials or --threads is
    // named before a bad --shard, as they are listed.
    opts.check()?;
    opts.shard = a.shard.as_deref().map(Shard::parse).transpose()?;
    opts.check()?;
    Ok(opts)
}

/// The run request of `run` arguments: the options checked, then the scene loaded with
/// its `--set` overrides.
pub fn run_request(a: &RunArgs) -> Result<RunRequest> {
    let opts = run_options(a)?;
    let scene_path = a.scene.clone().unwrap_or_else(default_scene);
    RunRequest::new(scene::load(&scene_path, &a.set)?, opts)
}

const SWEEP_ABOUT: &str = "\
Run the scene once per value of one or more fields, paired on the same trials.

--vary SECTION.FIELD=START:STOP:COUNT (COUNT >= 1 evenly spaced values, both ends included) or
--vary SECTION.FIELD=a,b,c (values as --set takes them) names any scene field by its dotted
path; two --vary make a grid (every combination, the first --vary outermost). Every value is a
normal run folder OUT/values/NNN_field=value (report, replay, check and --resume work on it),
all with the same seed: trial k of every value samples the same cylinder. Every value is
checked before any run starts.

OUT (default results/sweep-<scene>-<seed>-<trials>) holds sweep.json (the definition; --resume
refuses another), and once every value is finished sweep.csv: per value the trials, successes,
rate, Wilson 95% interval, every outcome, and paired against the reference value (the first,
or --reference) the trials that went success->failure and failure->success with the exact
McNemar p-value. --shard I/N runs shard I of every value; `merge --out DIR SHARD_SWEEP_DIR...`
merges the shards of a sweep. --report writes OUT/report.html; --report --clips N also
writes 3-D clips of each value's first N trials whose outcome differs from the reference's.";

/// Options of `sweep`.
#[derive(Debug, Args)]
pub struct SweepArgs {
    /// A scene field and its values: SECTION.FIELD=START:STOP:COUNT (inclusive) or
    /// SECTION.FIELD=a,b,c. Repeat for a grid (first outermost).
    #[arg(
        long = "vary",
        value_name = "SECTION.FIELD=VALUES",
        required = true,
        allow_hyphen_values = true
    )]
    pub vary: Vec<String>,
    /// The value the others are paired against (default: the first); for a grid one value
    /// per field, comma-separated, in --vary order.
    #[arg(long, value_name = "VALUE", allow_hyphen_values = true)]
    pub reference: Option<String>,
    /// The run options every value shares.
    #[command(flatten)]
    pub run: RunArgs,
}
