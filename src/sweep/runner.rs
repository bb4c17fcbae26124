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
use crate::error::{FolderProblem, HarnessError, Result, SweepProblem};
use crate::run::files::{read_json, write_json_atomic, RunFolder};
use crate::run::kind::remove_run_files;
use crate::run::lock::FolderLock;
use crate::run::request::{RunOptions, RunRequest};
use crate::run::runner::run;
use crate::run::settings::RunSettings;
use crate::run::summary::Summary;
use crate::scene;
use crate::sweep::definition::{
    holds_sweep, read_def, Point, SweepDef, SWEEP_CSV, SWEEP_JSON, VALUES_DIR,
};
use crate::sweep::table::{build_table, write_csv, SweepRow};

/// A sweep to run: its definition, the scene file every point loads, its folder and the
/// run options every point shares.
#[derive(Debug, Clone)]
pub struct SweepRun {
    /// The definition (`sweep.json`).
    pub def: SweepDef,
    /// The scene file (the definition's `scene_file`).
    pub scene: PathBuf,
    /// The sweep folder.
    pub dir: PathBuf,
    /// The run options of every point: `resume` and `force` apply to the sweep folder and
    /// every point's run, `progress` also shows a line as each point starts and finishes;
    /// the sweep sets each point's folder and progress label.
    pub run: RunOptions,
}

impl SweepRun {
    /// The run of point `p`: the scene with the definition's overrides and the point's
    /// values, in its folder under the sweep folder, labelled `value I/N`.
    pub fn point_request(&self, p: &Point) -> Result<RunRequest> {
        let def = &self.def;
        let loaded = scene::load(&self.scene, &def.overrides_of(p))?;
        let opts = RunOptions {
            out: Some(def.folder_of(&self.dir, p)),
            progress_label: Some(format!("value {}/{}", p.index + 1, def.points_len())),
            ..self.run.clone()
        };
        RunRequest::new(loaded, opts)
    }
}

/// Runs every point of the sweep and writes `sweep.csv`; returns its rows.
///
/// An interrupt is [`HarnessError::Interrupted`] with the trials written over all values.
pub fn run_sweep(sweep: &SweepRun) -> Result<Vec<SweepRow>> {
    let _lock = FolderLock::take(&sweep.dir)?;
    let opened = SweepRun {
        def: open_sweep(&sweep.def, &sweep.dir, &sweep.run)?,
        ..sweep.clone()
    };
    let sweep = &opened;
    let (def, opts) = (&sweep.def, &sweep.run);
    let points = def.points();
    let per_value = def.range().end - def.range().start;
    let total = per_value * points.len() as u64;
    for p in &points {
        let done_before = per_value * p.index as u64;
        match run_point(sweep, p) {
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
    let rows = build_table(def, &sweep.dir)?;
    write_csv(def, &sweep.dir, &rows)?;
    Ok(rows)
}

/// Checks the sweep folder against `def` and records the definition the sweep runs: a
/// resume needs the same definition (as parsed: the recorded one is kept, with the new
/// reference) in a folder holding only a sweep; a fresh start refuses a folder holding a
/// sweep or a run unless `force` (then the old `values/` and any run's files are
/// removed: a folder is one kind). Removes an old `sweep.csv` either way.
fn open_sweep(def: &SweepDef, dir: &Path, opts: &RunOptions) -> Result<SweepDef> {
    let json = dir.join(SWEEP_JSON);
    let mut def = def.clone();
    if opts.resume && !holds_sweep(dir) && RunFolder::new(dir).holds_run() {
        return Err(HarnessError::Folder {
            dir: dir.to_path_buf(),
            problem: FolderProblem::IsRun,
        });
    }
    if holds_sweep(dir) && opts.resume {
        let old = read_def(dir)?;
        let d = old.differences(&def);
        if !d.is_empty() {
            return Err(HarnessError::Sweep {
                dir: dir.to_path_buf(),
                problem: SweepProblem::Differs { differences: d },
            });
        }
        def = SweepDef {
            reference: def.reference,
            ..old
        };
    } else if holds_sweep(dir) || RunFolder::new(dir).holds_run() {
        if !opts.force {
            let what = if holds_sweep(dir) { "sweep" } else { "run" };
            return Err(HarnessError::Sweep {
                dir: dir.to_path_buf(),
                problem: SweepProblem::Holds { what },
            });
        }
        remove_old(dir)?;
        remove_run_files(dir)?;
    }
    let csv = dir.join(SWEEP_CSV);
    if csv.exists() {
        std::fs::remove_file(&csv).map_err(|e| HarnessError::io(&csv, "removing old file", e))?;
    }
    write_json_atomic(&json, &def)?;
    Ok(def)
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
fn run_point(sweep: &SweepRun, p: &Point) -> Result<Summary> {
    let def = &sweep.def;
    let req = sweep.point_request(p)?;
    if req.resume {
        if let Some(s) = finished_same(&req)? {
            return Ok(s);
        }
    }
    if req.progress {
        warn_line(&format!(
            "sweep: value {}/{} ({}) -> {}",
            p.index + 1,
            def.points_len(),
            def.label(p),
            req.out.display()
        ));
    }
    run(&req)
}

/// The summary of the finished run in `req.out` if it was made with `req`'s settings
/// (its rows are verified when `sweep.csv` is counted).
fn finished_same(req: &RunRequest) -> Result<Option<Summary>> {
    let folder = RunFolder::new(&req.out);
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
    let same = old.differences(&req.settings()?).is_empty();
    Ok((summary.complete && same).then_some(summary))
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
