//! Command-line arguments (clap) → validated configurations, and the subcommands.
// The `///` docs of the argument structs are clap's `--help` text, where `<scene>` and the
// like are placeholders a user reads, not HTML.
#![allow(rustdoc::invalid_html_tags)]

use std::path::{Path, PathBuf};

use clap::{Args, Parser, Subcommand};

use crate::analysis::gate::baseline::{Baseline, Entry};
use crate::analysis::gate::counts::Counts;
use crate::analysis::gate::verdict::{check_alpha, check_min_rate, compare, DEFAULT_ALPHA};
use crate::analysis::report::page::{default_output, write_report};
use crate::error::{HarnessError, Result};
use crate::robot::inspect::{inspect, RobotReport};
use crate::robot::model::{is_home_outside_limits, RobotModel};
use crate::run::files::RunFolder;
use crate::run::finished::finished_run;
use crate::run::lock::FolderLock;
use crate::run::record::Mode;
use crate::run::runner::{run_locked, RunConfig, Shard};
use crate::run::trial::TrialContext;
use crate::scene;
use crate::sim::arm::PreparedArm;
use crate::sweep::definition::{holds_sweep, Point, SweepDef};
use crate::sweep::page::write_sweep_report;
use crate::sweep::runner::{run_sweep, SweepOptions};
use crate::sweep::table::SweepRow;
use crate::sweep::values::parse_vary;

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
Compare a run's success rate against a committed baseline (the CI regression gate).

Rule: a regression iff the one-sided Fisher exact test of H1 \"the new success rate is lower
than the baseline's\" gives p < --alpha (default 0.01), or the new rate is below --min-rate
(if given). The report prints both rates with Wilson 95% intervals, the p-value, every
changed setting (old -> new) and the outcomes whose share grew.

With --run DIR the finished whole run in DIR is judged (not a shard: merge shards first);
its counts come from its trials.csv, verified against its progress.json digest, and its
recorded input files must be unchanged. Otherwise the scene (--scene, --mode, --set) is
run now with the baseline entry's trial count and seed into --out; a folder there holding
a run that check made (marked .check-run, e.g. the previous gate) is overwritten, one
holding any other run is refused unless --force. With --write the run (given or made now) is recorded
as the baseline entry for its scene and mode instead.

Exit codes: 0 no regression, 1 regression, 2 error (corrupt baseline, no entry for this
scene and mode, bad arguments).";

/// Options of `check`.
#[derive(Debug, Args)]
pub struct CheckArgs {
    /// Baseline file (e.g. results/baseline.json).
    #[arg(long, value_name = "FILE")]
    pub baseline: PathBuf,
    /// Judge this finished run folder instead of running now.
    #[arg(long, value_name = "DIR")]
    pub run: Option<PathBuf>,
    /// Scene file for a run made now. Default: scenes/default.toml of this repository.
    #[arg(long, value_name = "PATH", conflicts_with = "run")]
    pub scene: Option<PathBuf>,
    /// Mode for a run made now.
    #[arg(long, value_enum, default_value_t = Mode::Dynamic, conflicts_with = "run")]
    pub mode: Mode,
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
    /// Output folder of a run made now (default: `results/check-<scene>-<mode>`); a run a
    /// previous check made there is overwritten, any other run is refused without --force.
    #[arg(
        long,
        value_name = "DIR",
        conflicts_with = "run",
        help = "Output folder of a run made now (default: results/check-<scene>-<mode>); a run a previous check made there is overwritten, any other run is refused without --force"
    )]
    pub out: Option<PathBuf>,
    /// Overwrite an --out folder that holds a run check did not make.
    #[arg(long, conflicts_with = "run")]
    pub force: bool,
    /// Significance level of the one-sided test.
    #[arg(long, default_value_t = DEFAULT_ALPHA, value_name = "A")]
    pub alpha: f64,
    /// Also fail if the new success rate is below this (0..1).
    #[arg(long, value_name = "R")]
    pub min_rate: Option<f64>,
    /// Record the run as the baseline entry for its scene and mode (review the diff!).
    #[arg(long)]
    pub write: bool,
    /// Trials of a run made with --write (default: the existing entry's, else 1000).
    #[arg(long, value_name = "N", requires = "write")]
    pub trials: Option<u64>,
    /// Seed of a run made with --write (default: the existing entry's, else 1).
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
}

/// `check`: returns the exit code (0 pass, 1 regression) or an error (exit 2).
///
/// `--alpha` and `--min-rate` are validated before anything is read or run.
pub fn check(a: &CheckArgs) -> Result<u8> {
    check_alpha(a.alpha).map_err(|m| HarnessError::arg("--alpha", m))?;
    if let Some(r) = a.min_rate {
        check_min_rate(r).map_err(|m| HarnessError::arg("--min-rate", m))?;
    }
    let existing = if a.baseline.exists() {
        Some(Baseline::read(&a.baseline)?)
    } else if a.write {
        None
    } else {
        return Err(HarnessError::io(
            &a.baseline,
            "reading baseline",
            std::io::Error::from(std::io::ErrorKind::NotFound),
        ));
    };
    // The folder stays locked while it is judged: nothing rewrites it under the verdict.
    let (run_dir, _lock) = match &a.run {
        Some(d) => (d.clone(), FolderLock::take_existing(d)?),
        None => check_run_now(a, existing.as_ref())?,
    };
    let (settings, summary) = finished_run(&run_dir)?;
    if a.write {
        let mut b = existing.unwrap_or_default();
        b.upsert(Entry::from_run(&settings, &summary)?);
        b.write(&a.baseline)?;
        crate::console::say_line(&format!(
            "recorded baseline for scene {} ({}): {}/{} successes, seed {}, in {}",
            settings.scene,
            settings.mode.as_str(),
            summary.successes,
            summary.trials,
            settings.seed,
            a.baseline.display()
        ));
        return Ok(0);
    }
    let b = existing.expect("read above");
    let entry = b.entry(&settings.scene, settings.mode.as_str())?;
    let counts = Counts::from_summary(&summary)?;
    let verdict = compare(entry, &counts, a.alpha, a.min_rate)?;
    let changes = entry.changes(&settings)?;
    crate::console::say(&verdict.report(&changes));
    if let Some(file) = &a.report {
        let mut runs: Vec<PathBuf> = a.baseline_run.iter().cloned().collect();
        runs.push(run_dir.clone());
        write_report(&runs, file)?;
        crate::console::say_line(&format!("report: {}", file.display()));
    }
    Ok(verdict.exit_code() as u8)
}

/// The run of a `check` without `--run`: the scene run now with the baseline entry's trial
/// count and seed (or, with `--write`, the given or previous ones). Returns its folder,
/// still locked.
fn check_run_now(a: &CheckArgs, existing: Option<&Baseline>) -> Result<(PathBuf, FolderLock)> {
    let scene_path = a.scene.clone().unwrap_or_else(default_scene);
    let loaded = scene::load(&scene_path, &a.set)?;
    let (trials, seed) = if a.write {
        let entry = existing.and_then(|b| b.entry(&loaded.scene.name, a.mode.as_str()).ok());
        (
            a.trials.or(entry.map(|e| e.trials)).unwrap_or(1000),
            a.seed.or(entry.map(|e| e.seed)).unwrap_or(1),
        )
    } else {
        let b = existing.expect("read by check");
        let e = b.entry(&loaded.scene.name, a.mode.as_str())?;
        (e.trials, e.seed)
    };
    let out = a.out.clone().unwrap_or_else(|| {
        PathBuf::from("results").join(format!("check-{}-{}", loaded.scene.name, a.mode.as_str()))
    });
    let args = RunArgs {
        scene: Some(scene_path),
        trials,
        seed,
        mode: a.mode,
        threads: a.threads,
        out: Some(out.clone()),
        shard: None,
        resume: false,
        force: true,
        set: a.set.clone(),
        quiet: a.quiet,
        report: false,
        clips: None,
    };
    let (mut cfg, ctx) = prepare_run(&args)?;
    cfg.by_check = true;
    let lock = FolderLock::take(&out)?;
    let folder = RunFolder::new(&out);
    if folder.holds_run() && !folder.check_mark.exists() && !a.force {
        return Err(HarnessError::Run(format!(
            "{}: already holds a run not made by check; check overwrites only its own runs: use --force or another --out",
            out.display()
        )));
    }
    run_locked(&cfg, &ctx, &lock)?;
    Ok((out, lock))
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

/// Checks `--clips N`.
fn check_clips(n: Option<usize>) -> Result<usize> {
    match n {
        Some(n) if n > MAX_CLIPS => Err(HarnessError::arg(
            "--clips",
            format!("{n}: at most {MAX_CLIPS} (the rows of the worst-trials table)"),
        )),
        n => Ok(n.unwrap_or(0)),
    }
}

/// Writes the report of `runs` to `out` with clips of the first `clips` worst trials of
/// each run (clips first, so that every link resolves once the page exists).
fn write_report_and_clips(runs: &[PathBuf], out: &Path, clips: usize) -> Result<()> {
    let (html, info) = crate::analysis::report::page::build_report(runs, clips)?;
    for c in crate::view::clips::write_report_clips(&info, out)? {
        crate::console::say_line(&format!("wrote {} ({} bytes)", c.path.display(), c.bytes));
    }
    crate::analysis::report::page::write_page(&html, info, out)?;
    Ok(())
}

/// `report`: writes the HTML report (of a run, two runs, or a sweep) and returns its path.
pub fn report(a: &ReportArgs) -> Result<PathBuf> {
    let clips = check_clips(a.clips)?;
    let runs: Vec<PathBuf> = a.folder.iter().chain(&a.runs).cloned().collect();
    if runs.is_empty() || runs.len() > 2 {
        return Err(HarnessError::arg(
            "--run",
            "give one run or sweep folder, or two runs to compare",
        ));
    }
    let out = a
        .out
        .clone()
        .or_else(|| default_output(&runs))
        .expect("at least one folder");
    if let Some(d) = runs.iter().find(|d| holds_sweep(d)) {
        if runs.len() > 1 {
            return Err(HarnessError::arg(
                "--run",
                format!("{} is a sweep folder: give it alone", d.display()),
            ));
        }
        write_sweep_report(d, &out, clips)?;
    } else {
        write_report_and_clips(&runs, &out, clips)?;
    }
    Ok(out)
}

/// `run --report [--clips N]`: writes `report.html` of the run in `out_dir` (finished or
/// interrupted), and the clips of its `clips` worst trials, into that folder; returns the
/// report's path.
pub fn run_report(out_dir: &Path, clips: usize) -> Result<PathBuf> {
    let out = out_dir.join("report.html");
    write_report_and_clips(&[out_dir.to_path_buf()], &out, clips)?;
    Ok(out)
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
}

/// `robot`: loads the scene's robot exactly as a run does (the same errors, exit 2) and
/// inspects it. The two loader checks a user comes here to diagnose are problems in the
/// report instead of errors: a home outside the joint limits (the loader's message, the
/// only problem then) and a largest cylinder wider than the opening.
pub fn robot(a: &RobotArgs) -> Result<RobotReport> {
    let loaded = scene::load(&a.scene.clone().unwrap_or_else(default_scene), &a.set)?;
    let s = &loaded.scene;
    let mut model = match RobotModel::load(&loaded.robot_files(), &s.robot, &s.gripper) {
        Ok(m) => m,
        Err(e) if is_home_outside_limits(&e) => {
            return Ok(RobotReport {
                text: String::new(),
                problems: vec![e.to_string()],
            })
        }
        Err(e) => return Err(e),
    };
    model.skip_touching_gripper_pairs(s.acceptance.margin);
    // The physics arm's own checks, as a (default, dynamic) run makes them.
    PreparedArm::new(&model)?;
    let mut report = inspect(&model, s.acceptance.margin);
    if let Err(m) = scene::check_opening(s, model.gripper.opening) {
        report.problems.push(m);
    }
    Ok(report)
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

/// The most worker threads a run accepts (`--threads`).
pub const MAX_THREADS: usize = 1024;

/// Validates run arguments into a run configuration and the trial context.
pub fn prepare_run(a: &RunArgs) -> Result<(RunConfig, TrialContext)> {
    check_clips(a.clips)?;
    if a.trials == 0 {
        return Err(HarnessError::arg("--trials", "must be at least 1"));
    }
    let threads = match a.threads {
        Some(n) if !(1..=MAX_THREADS).contains(&n) => {
            return Err(HarnessError::arg(
                "--threads",
                format!("{n}: must be 1..={MAX_THREADS}"),
            ))
        }
        Some(n) => n,
        None => std::thread::available_parallelism().map_or(1, |n| n.get().min(MAX_THREADS)),
    };
    let shard = a.shard.as_deref().map(Shard::parse).transpose()?;
    if let Some(s) = shard {
        if s.count > a.trials {
            return Err(HarnessError::arg(
                "--shard",
                format!(
                    "{}: {} shards of a {}-trial run; need N <= trials (every shard holds a trial)",
                    s.label(),
                    s.count,
                    a.trials
                ),
            ));
        }
    }
    let scene_path = a.scene.clone().unwrap_or_else(default_scene);
    let loaded = scene::load(&scene_path, &a.set)?;
    let ctx = TrialContext::new(&loaded, a.mode, a.seed)?;
    let out = a.out.clone().unwrap_or_else(|| {
        let mut name = format!("{}-{}-{}", loaded.scene.name, a.seed, a.trials);
        if a.mode == Mode::Kinematic {
            name.push_str("-kinematic");
        }
        if let Some(s) = shard {
            name.push_str(&format!("-shard{}of{}", s.index, s.count));
        }
        PathBuf::from("results").join(name)
    });
    let cfg = RunConfig {
        scene: loaded,
        trials: a.trials,
        seed: a.seed,
        mode: a.mode,
        threads,
        out,
        shard,
        resume: a.resume,
        force: a.force,
        progress: !a.quiet,
        by_check: false,
        progress_label: None,
    };
    Ok((cfg, ctx))
}

/// `pose`: the primary candidate as the JSON of SPEC §6.
pub fn pose_json(a: &PoseArgs) -> Result<String> {
    let c = parse_vec3("--center", &a.center)?;
    let ax = parse_vec3("--axis", &a.axis)?;
    let cand = crate::grasp::seed::primary_pose(c.into(), ax.into(), a.standoff).map_err(|e| {
        let arg = match e {
            crate::grasp::seed::GraspMathError::BadAxis(_) => "--axis",
            crate::grasp::seed::GraspMathError::BadCenter(_) => "--center",
            crate::grasp::seed::GraspMathError::BadStandoff(_) => "--standoff",
        };
        HarnessError::arg(arg, e.to_string())
    })?;
    let m = cand.rotation.matrix();
    let rows: Vec<[f64; 3]> = (0..3).map(|r| [m[(r, 0)], m[(r, 1)], m[(r, 2)]]).collect();
    let v = serde_json::json!({
        "theta_min": cand.theta,
        "position": [cand.position.x, cand.position.y, cand.position.z],
        "rotation": rows,
    });
    Ok(serde_json::to_string(&v).expect("json"))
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
merges the shards of a sweep. --report writes OUT/report.html.";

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

/// A finished sweep: its definition, folder and table.
pub struct SweepDone {
    /// The definition.
    pub def: SweepDef,
    /// The sweep folder.
    pub dir: PathBuf,
    /// The rows of `sweep.csv`.
    pub rows: Vec<SweepRow>,
}

/// `sweep`: checks every value, runs them, writes `sweep.csv` (and with `--report` the page).
pub fn sweep(a: &SweepArgs) -> Result<SweepDone> {
    let vary = a
        .vary
        .iter()
        .map(|v| parse_vary(v))
        .collect::<Result<Vec<_>>>()?;
    let (base, _) = prepare_run(&a.run)?;
    let run = (a.run.seed, a.run.trials, a.run.mode, base.shard);
    let scene_file = base.scene.path.display().to_string();
    let mut def = SweepDef::new(scene_file, a.run.set.clone(), vary, run)?;
    def.reference = reference_index(&def, a.reference.as_deref())?;
    let prepare = |p: &Point| prepare_point(a, &def, p);
    check_points(a, &def, &prepare)?;
    let dir = a.run.out.clone().unwrap_or_else(|| sweep_dir(&base, &def));
    let opts = SweepOptions {
        dir: dir.clone(),
        resume: a.run.resume,
        force: a.run.force,
        progress: !a.run.quiet,
    };
    let rows = run_sweep(&def, &opts, &prepare)?;
    if a.run.report {
        write_sweep_report(&dir, &dir.join("report.html"), a.run.clips.unwrap_or(0))?;
    }
    Ok(SweepDone { def, dir, rows })
}

/// The run of point `p`: the sweep's run options with the point's overrides after `--set`.
fn prepare_point(a: &SweepArgs, def: &SweepDef, p: &Point) -> Result<(RunConfig, TrialContext)> {
    let mut args = a.run.clone();
    args.set = def.overrides_of(p);
    args.out = Some(PathBuf::from("."));
    prepare_run(&args)
}

/// Loads every value of every field alone, then every point, before any run starts; an
/// error names the `--vary` argument, the field and the value.
fn check_points(
    a: &SweepArgs,
    def: &SweepDef,
    prepare: &dyn Fn(&Point) -> Result<(RunConfig, TrialContext)>,
) -> Result<()> {
    let scene_path = a.run.scene.clone().unwrap_or_else(default_scene);
    for (arg, v) in a.vary.iter().zip(&def.vary) {
        for x in &v.values {
            let mut set = a.run.set.clone();
            set.push(v.set(x));
            scene::load(&scene_path, &set).map_err(|e| {
                HarnessError::arg(
                    "--vary",
                    format!("`{arg}`: value `{x}` of field `{}`: {}", v.field, inner(&e)),
                )
            })?;
        }
    }
    for p in def.points() {
        prepare(&p).map_err(|e| {
            HarnessError::arg(
                "--vary",
                format!(
                    "{}: the point {}: {}",
                    a.vary.join(" "),
                    def.label(&p),
                    inner(&e)
                ),
            )
        })?;
    }
    Ok(())
}

/// The message of a scene or `--set` error without its file or argument prefix.
fn inner(e: &HarnessError) -> String {
    match e {
        HarnessError::Scene { message, .. } | HarnessError::Arg { message, .. } => message.clone(),
        other => other.to_string(),
    }
}

/// The index of the point `--reference` names (default 0): one value per field,
/// comma-separated, each equal as text or as a number to the point's value.
fn reference_index(def: &SweepDef, reference: Option<&str>) -> Result<usize> {
    let Some(r) = reference else { return Ok(0) };
    let parts: Vec<&str> = if def.vary.len() == 1 {
        vec![r.trim()]
    } else {
        r.split(',').map(str::trim).collect()
    };
    let same = |x: &str, y: &str| {
        x == y || matches!((x.parse::<f64>(), y.parse::<f64>()), (Ok(a), Ok(b)) if a == b)
    };
    let found = def.points().into_iter().find(|p| {
        p.values.len() == parts.len() && p.values.iter().zip(&parts).all(|(v, q)| same(v, q))
    });
    found.map(|p| p.index).ok_or_else(|| {
        let fields: Vec<&str> = def.vary.iter().map(|v| v.field.as_str()).collect();
        HarnessError::arg(
            "--reference",
            format!(
                "`{r}`: not a point of the sweep; give one value of each of {} (comma-separated), e.g. {}",
                fields.join(", "),
                def.points()[0].values.join(",")
            ),
        )
    })
}

/// `results/sweep-<scene>-<seed>-<trials>` (`-kinematic`, `-shardIofN` appended).
fn sweep_dir(base: &RunConfig, def: &SweepDef) -> PathBuf {
    let mut name = format!(
        "sweep-{}-{}-{}",
        base.scene.scene.name, def.seed, def.trials
    );
    if def.mode == Mode::Kinematic {
        name.push_str("-kinematic");
    }
    if let Some(s) = def.shard {
        name.push_str(&format!("-shard{}of{}", s.index, s.count));
    }
    PathBuf::from("results").join(name)
}

/// The terminal table of a sweep: per value its field values, successes, rate with Wilson
/// interval, and the paired counts and McNemar p against the reference.
pub fn sweep_text(def: &SweepDef, rows: &[SweepRow]) -> String {
    use crate::analysis::format::{p_value, pct};
    let fields: Vec<&str> = def.vary.iter().map(|v| v.field.as_str()).collect();
    let mut s = format!(
        "sweep of {} | {} values x {} trials | seed {} | paired against value {}\n",
        fields.join(" x "),
        rows.len(),
        rows.first().map_or(0, |r| r.trials),
        def.seed,
        def.reference
    );
    for r in rows {
        s.push_str(&format!(
            "{:>4}  {:<24} {:>6}/{:<6} {:>6} ({}-{})  s->f {:>5}  f->s {:>5}  p {}\n",
            r.value,
            r.values.join(","),
            r.successes,
            r.trials,
            pct(r.rate),
            pct(r.wilson95[0]),
            pct(r.wilson95[1]),
            r.success_to_failure,
            r.failure_to_success,
            p_value(r.mcnemar_p)
        ));
    }
    s
}
