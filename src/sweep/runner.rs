//! Runs a sweep: each point of the grid as a normal run ([`crate::run::runner::run`]) in
//! its own run folder under the sweep folder, one after another (each run uses all the
//! threads), then `sweep.csv`.
//!
//! The sweep folder is locked for the whole sweep and records the definition first
//! (`sweep.json`). `--resume` refuses a different definition, skips values whose run is
//! finished with the same settings and resumes the others with the run machinery, so an
//! interrupted sweep ends with the bytes an uninterrupted one writes. `sweep.csv` is
//! removed when a sweep starts or resumes and written only once every value is finished.

use std::path::{Path, PathBuf};

use crate::console::warn_line;
use crate::error::{HarnessError, Result};
use crate::run::files::{read_json, write_json_atomic, RunFolder};
use crate::run::lock::FolderLock;
use crate::run::runner::{run, settings_of, RunConfig};
use crate::run::settings::RunSettings;
use crate::run::summary::Summary;
use crate::run::trial::TrialContext;
use crate::sweep::definition::{holds_sweep, Point, SweepDef, SWEEP_CSV, SWEEP_JSON, VALUES_DIR};
use crate::sweep::table::{build_table, write_csv, SweepRow};

/// How to run a sweep (the options that are not its definition).
#[derive(Debug, Clone)]
pub struct SweepOptions {
    /// The sweep folder.
    pub dir: PathBuf,
    /// Continue an interrupted sweep with the same definition.
    pub resume: bool,
    /// Start over in a folder that holds a sweep (its `values/` is removed).
    pub force: bool,
    /// Lines on stderr as values start and finish.
    pub progress: bool,
}

/// The run of one point, made by the caller (the command line) from the sweep's run options:
/// its [`RunConfig`] (with `out`, `resume`, `force` set by the sweep) and trial context.
pub type Prepare<'a> = dyn Fn(&Point) -> Result<(RunConfig, TrialContext)> + 'a;

/// Runs every point of `def` and writes `sweep.csv`; returns its rows.
///
/// An interrupt is [`HarnessError::Interrupted`] with the trials written over all values.
pub fn run_sweep(def: &SweepDef, opts: &SweepOptions, prepare: &Prepare) -> Result<Vec<SweepRow>> {
    let _lock = FolderLock::take(&opts.dir)?;
    open_sweep(def, opts)?;
    let points = def.points();
    let per_value = def.range().end - def.range().start;
    let total = per_value * points.len() as u64;
    for p in &points {
        let done_before = per_value * p.index as u64;
        match run_point(def, opts, prepare, p) {
            Ok(s) => {
                if opts.progress {
                    warn_line(&finished_line(def, p, &s, done_before + per_value, total));
                }
            }
            Err(HarnessError::Interrupted { done, .. }) => {
                return Err(HarnessError::Interrupted {
                    done: done_before + done,
                    total,
                })
            }
            Err(e) => return Err(e),
        }
    }
    let rows = build_table(def, &opts.dir)?;
    write_csv(def, &opts.dir, &rows)?;
    Ok(rows)
}

/// Checks the sweep folder against `def` and records `def`: a resume needs the same
/// definition; a fresh start refuses a folder holding a sweep or a run unless `force`
/// (then the old `values/` is removed). Removes an old `sweep.csv` either way.
fn open_sweep(def: &SweepDef, opts: &SweepOptions) -> Result<()> {
    let dir = &opts.dir;
    let json = dir.join(SWEEP_JSON);
    if holds_sweep(dir) && opts.resume {
        let old: SweepDef = read_json(&json)?;
        let d = old.differences(def);
        if !d.is_empty() {
            return Err(HarnessError::Run(format!(
                "{}: holds a sweep with a different definition ({}); --resume needs the same --vary, scene, --set, seed, trials, mode and shard, or use --force to start over",
                dir.display(),
                d.join(", ")
            )));
        }
    } else if holds_sweep(dir) || RunFolder::new(dir).holds_run() {
        if !opts.force {
            return Err(HarnessError::Run(format!(
                "{}: already holds a {}; use --resume to continue it (same definition) or --force to start over",
                dir.display(),
                if holds_sweep(dir) { "sweep" } else { "run" }
            )));
        }
        remove_old(dir)?;
    }
    let csv = dir.join(SWEEP_CSV);
    if csv.exists() {
        std::fs::remove_file(&csv).map_err(|e| HarnessError::io(&csv, "removing old file", e))?;
    }
    write_json_atomic(&json, def)
}

/// `--force`: removes the old sweep's `values/` folder (the value runs of the old grid).
fn remove_old(dir: &Path) -> Result<()> {
    let values = dir.join(VALUES_DIR);
    if values.is_dir() {
        std::fs::remove_dir_all(&values)
            .map_err(|e| HarnessError::io(&values, "removing old values", e))?;
    }
    Ok(())
}

/// Runs point `p` (or, resuming, keeps its finished run) and returns its summary.
fn run_point(def: &SweepDef, opts: &SweepOptions, prepare: &Prepare, p: &Point) -> Result<Summary> {
    let (mut cfg, ctx) = prepare(p)?;
    cfg.out = def.folder_of(&opts.dir, p);
    cfg.resume = opts.resume;
    cfg.force = opts.force;
    cfg.progress_label = Some(format!("value {}/{}", p.index + 1, def.points_len()));
    if opts.resume {
        if let Some(s) = finished_same(&cfg, &ctx)? {
            return Ok(s);
        }
    }
    if opts.progress {
        warn_line(&format!(
            "sweep: value {}/{} ({}) -> {}",
            p.index + 1,
            def.points_len(),
            def.label(p),
            cfg.out.display()
        ));
    }
    run(&cfg, &ctx)
}

/// The summary of the finished run in `cfg.out` if it was made with `cfg`'s settings
/// (its rows are verified when `sweep.csv` is counted).
fn finished_same(cfg: &RunConfig, ctx: &TrialContext) -> Result<Option<Summary>> {
    let folder = RunFolder::new(&cfg.out);
    if !folder.run_json.is_file() || !folder.summary_json.is_file() {
        return Ok(None);
    }
    let old: RunSettings = match read_json(&folder.run_json) {
        Ok(s) => s,
        Err(_) => return Ok(None),
    };
    let summary: Summary = match read_json(&folder.summary_json) {
        Ok(s) => s,
        Err(_) => return Ok(None),
    };
    Ok((summary.complete && old == settings_of(cfg, ctx)?).then_some(summary))
}

/// The stderr line of a finished value.
fn finished_line(def: &SweepDef, p: &Point, s: &Summary, done: u64, total: u64) -> String {
    format!(
        "sweep: value {}/{} done ({}): {}/{} successes ({:.1}%); {done}/{total} trials of the sweep done",
        p.index + 1,
        def.points_len(),
        def.label(p),
        s.successes,
        s.trials,
        100.0 * s.success_rate
    )
}
