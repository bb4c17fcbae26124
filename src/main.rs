//! `grasp-harness`: arguments → library call → exit code (0 ok, 1 regression, 2 error, 130 interrupted).

use std::process::ExitCode;

use clap::Parser;
use grasp_harness::cli::{self, Cli, Command};
use grasp_harness::console::{say, say_line, warn_line};
use grasp_harness::error::HarnessError;
use grasp_harness::sweep::definition::holds_sweep;
use grasp_harness::sweep::merge::merge_sweep;

fn main() -> ExitCode {
    let args = Cli::parse();
    match dispatch(args) {
        Ok(code) => code,
        Err(HarnessError::Interrupted { done, total }) => {
            warn_line(&format!(
                "interrupted: {done} of {total} trials written; continue with --resume"
            ));
            ExitCode::from(130)
        }
        Err(e) => {
            warn_line(&format!("error: {e}"));
            ExitCode::from(2)
        }
    }
}

fn dispatch(args: Cli) -> Result<ExitCode, HarnessError> {
    match args.command {
        Some(Command::Pose(p)) => {
            say_line(&cli::pose_json(&p)?);
            Ok(ExitCode::SUCCESS)
        }
        Some(Command::Run(r)) => run(&r),
        Some(Command::Check(c)) => match cli::check(&c) {
            Ok(code) => Ok(ExitCode::from(code)),
            // `check` has no --resume: an interrupted check simply has no verdict.
            Err(HarnessError::Interrupted { done, total }) => {
                warn_line(&format!("interrupted: check stopped after {done} of {total} trials, no verdict; run the check again"));
                Ok(ExitCode::from(130))
            }
            Err(e) => Err(e),
        },
        Some(Command::Report(r)) => {
            let path = cli::report(&r)?;
            say_line(&format!("wrote {}", path.display()));
            Ok(ExitCode::SUCCESS)
        }
        Some(Command::Merge(m)) if m.shards.iter().any(|d| holds_sweep(d)) => {
            let (def, rows) = merge_sweep(&m.out, &m.shards, m.force)?;
            say(&cli::sweep_text(&def, &rows));
            say_line(&format!("wrote {}", m.out.join("sweep.csv").display()));
            Ok(ExitCode::SUCCESS)
        }
        Some(Command::Sweep(s)) => {
            let done = cli::sweep(&s)?;
            say(&cli::sweep_text(&done.def, &done.rows));
            say_line(&format!("wrote {}", done.dir.join("sweep.csv").display()));
            if s.run.report {
                say_line(&format!("wrote {}", done.dir.join("report.html").display()));
            }
            Ok(ExitCode::SUCCESS)
        }
        Some(Command::Merge(m)) => {
            let summary = grasp_harness::run::shards::merge(&m.out, &m.shards, m.force)?;
            say(&summary.human());
            say_line(&format!("wrote {}", m.out.join("trials.csv").display()));
            Ok(ExitCode::SUCCESS)
        }
        Some(Command::Replay(r)) => {
            if let Some(path) = &r.view {
                grasp_harness::view::clips::check_clip_path(&r.run, path)?;
            }
            let rep = grasp_harness::run::replay::replay(
                &r.run,
                r.trial,
                r.trajectory.as_deref(),
                r.view.is_some(),
            )?;
            say(&rep.text);
            if let Some(path) = &r.view {
                let c = grasp_harness::view::clips::write_replayed(&rep, &r.run, r.trial, path)?;
                say_line(&format!(
                    "clip: {} bytes written to {} in {:.2} s",
                    c.bytes,
                    path.display(),
                    c.seconds
                ));
            }
            if rep.reproduced {
                Ok(ExitCode::SUCCESS)
            } else {
                Err(HarnessError::Run(format!(
                    "replay of trial {} differs from the recorded row",
                    r.trial
                )))
            }
        }
        Some(Command::Robot(r)) => {
            let rep = cli::robot(&r)?;
            say(&rep.text);
            for p in &rep.problems {
                warn_line(&format!("problem: {p}"));
            }
            Ok(match rep.problems.len() {
                0 => ExitCode::SUCCESS,
                _ => ExitCode::from(2),
            })
        }
        None => run(&args.run),
    }
}

fn run(r: &cli::RunArgs) -> Result<ExitCode, HarnessError> {
    let (cfg, ctx) = cli::prepare_run(r)?;
    let _ = grasp_harness::run::runner::interrupt_flag();
    let result = grasp_harness::run::runner::run(&cfg, &ctx);
    let summary_path = cfg.out.join("summary.json");
    let summary = match result {
        Ok(summary) => summary,
        Err(e @ HarnessError::Interrupted { .. }) => {
            // The finished trials are written: report what is there, then say interrupted.
            if r.report {
                match cli::run_report(&cfg.out, r.clips.unwrap_or(0)) {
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
        cfg.out.join("trials.csv").display(),
        summary_path.display()
    ));
    if r.report {
        say_line(&format!(
            "wrote {}",
            cli::run_report(&cfg.out, r.clips.unwrap_or(0))?.display()
        ));
    }
    Ok(ExitCode::SUCCESS)
}
