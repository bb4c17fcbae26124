//! The subcommands: parsed arguments ([`crate::cli`]) → library calls → what is printed
//! and the exit code (0 ok, 1 a regression `check` found, 2 a problem `robot` found, 130
//! an interrupted `check`); errors go back to `main` (exit 2, or 130 when interrupted).

pub mod check;
pub mod replay;
pub mod robot;
pub mod sweep;

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use crate::analysis::report::page::{build_report, default_output, write_page};
use crate::cli::{clips_count, parse_vec3, Cli, Command, PoseArgs, ReportArgs, RunArgs};
use crate::console::{say, say_line, warn_line};
use crate::error::{HarnessError, Result};
use crate::run::kind::{check_output, one_kind};
use crate::sweep::definition::holds_sweep;
use crate::sweep::merge::merge_sweep;
use crate::sweep::page::write_sweep_report;

/// Runs the subcommand `args` names (`run` when none): prints its output and returns the
/// exit code, or the error that stopped it.
pub fn dispatch(args: Cli) -> Result<ExitCode> {
    match args.command {
        Some(Command::Pose(p)) => {
            say_line(&pose_json(&p)?);
            Ok(ExitCode::SUCCESS)
        }
        Some(Command::Run(r)) => run(&r),
        Some(Command::Check(c)) => check::check_command(&c),
        Some(Command::Report(r)) => {
            let path = report(&r)?;
            say_line(&format!("wrote {}", path.display()));
            Ok(ExitCode::SUCCESS)
        }
        Some(Command::Merge(m)) if m.shards.iter().any(|d| holds_sweep(d)) => {
            let (def, rows) = merge_sweep(&m.out, &m.shards, m.force)?;
            say(&sweep::sweep_text(&def, &rows));
            say_line(&format!("wrote {}", m.out.join("sweep.csv").display()));
            Ok(ExitCode::SUCCESS)
        }
        Some(Command::Sweep(s)) => sweep::sweep_command(&s),
        Some(Command::Merge(m)) => {
            let summary = crate::run::shards::merge(&m.out, &m.shards, m.force)?;
            say(&summary.human());
            say_line(&format!("wrote {}", m.out.join("trials.csv").display()));
            Ok(ExitCode::SUCCESS)
        }
        Some(Command::Replay(r)) => replay::replay_command(&r),
        Some(Command::Robot(r)) => robot::robot_command(&r),
        None => run(&args.run),
    }
}

/// `run`: the trials, the summary on stdout and, with `--report`, the page (and with
/// `--clips N` the clips of its N worst trials). An interrupted run has written its
/// finished trials: their page is still written, then the interrupt is the error.
pub fn run(r: &RunArgs) -> Result<ExitCode> {
    let req = crate::cli::run_request(r)?;
    let clips = clips_count(r.clips)?;
    let _ = crate::run::runner::interrupt_flag();
    let result = crate::run::runner::run(&req);
    let summary_path = req.out.join("summary.json");
    let summary = match result {
        Ok(summary) => summary,
        Err(e @ HarnessError::Interrupted { .. }) => {
            // The finished trials are written: report what is there, then say interrupted.
            if r.report {
                match run_report(&req.out, clips) {
                    Ok(path) => {
                        warn_line(&format!("wrote {} (of the trials written)", path.display()))
                    }
                    Err(re) => warn_line(&format!("error: no report: {re}")),
                }
            }
            return Err(e);
        }
        Err(e) => return Err(e),
    };
    say(&summary.human());
    say_line(&format!(
        "wrote {} and {}",
        req.out.join("trials.csv").display(),
        summary_path.display()
    ));
    if r.report {
        say_line(&format!("wrote {}", run_report(&req.out, clips)?.display()));
    }
    Ok(ExitCode::SUCCESS)
}

/// `run --report [--clips N]`: writes `report.html` of the run in `out_dir` (finished or
/// interrupted), and the clips of its `clips` worst trials, into that folder; returns the
/// report's path.
pub fn run_report(out_dir: &Path, clips: usize) -> Result<PathBuf> {
    let out = out_dir.join("report.html");
    write_report_and_clips(&[out_dir.to_path_buf()], &out, clips)?;
    Ok(out)
}

/// Writes the report of `runs` to `out` with clips of the first `clips` worst trials of
/// each run (clips first, so that every link resolves once the page exists).
fn write_report_and_clips(runs: &[PathBuf], out: &Path, clips: usize) -> Result<()> {
    let (html, info) = build_report(runs, clips)?;
    for c in crate::view::clips::write_report_clips(&info, out)? {
        say_line(&format!("wrote {} ({} bytes)", c.path.display(), c.bytes));
    }
    write_page(&html, info, out)?;
    Ok(())
}

/// `report`: writes the HTML report (of a run, two runs, or a sweep) and returns its path.
pub fn report(a: &ReportArgs) -> Result<PathBuf> {
    let clips = clips_count(a.clips)?;
    let runs: Vec<PathBuf> = a.folder.iter().chain(&a.runs).cloned().collect();
    if runs.is_empty() || runs.len() > 2 {
        return Err(HarnessError::arg(
            "--run",
            "give one run or sweep folder, or two runs to compare",
        ));
    }
    runs.iter().try_for_each(|d| one_kind(d))?;
    let out = a
        .out
        .clone()
        .or_else(|| default_output(&runs))
        .expect("at least one folder");
    let reads: Vec<&Path> = runs.iter().map(PathBuf::as_path).collect();
    check_output("--out", &out, &reads)?;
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

/// The largest |coordinate| of `pose --center` and `--standoff`, m (1000 km: far past any
/// robot, and small enough that the seed's products stay finite).
pub const MAX_POSE_METRES: f64 = 1e6;

/// `pose`: the primary candidate as the JSON of SPEC §6.
pub fn pose_json(a: &PoseArgs) -> Result<String> {
    let c = parse_vec3("--center", &a.center)?;
    let ax = parse_vec3("--axis", &a.axis)?;
    if c.iter().any(|v| v.abs() > MAX_POSE_METRES) {
        return Err(HarnessError::arg(
            "--center",
            format!(
                "`{}`: each coordinate must be within ±{MAX_POSE_METRES:e} m",
                a.center
            ),
        ));
    }
    if a.standoff.abs() > MAX_POSE_METRES {
        return Err(HarnessError::arg(
            "--standoff",
            format!("`{:e}`: must be at most {MAX_POSE_METRES:e} m", a.standoff),
        ));
    }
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
    let finite = m.iter().chain(cand.position.iter()).all(|v| v.is_finite());
    if !finite || !cand.theta.is_finite() {
        return Err(HarnessError::arg(
            "--center",
            format!(
                "`{}`: the pose is not finite for this centre, axis and standoff",
                a.center
            ),
        ));
    }
    let v = serde_json::json!({
        "theta_min": cand.theta,
        "position": [cand.position.x, cand.position.y, cand.position.z],
        "rotation": rows,
    });
    Ok(serde_json::to_string(&v).expect("json"))
}
