//! `check`: the regression gate's command end to end — which baseline entries to judge,
//! their runs (made now, or a finished run folder), the paired verdicts
//! ([`crate::analysis::gate`]) printed, and the report; or with `--write` the runs recorded
//! as baseline entries.
//!
//! A run is started in one place, `launch`, from [`RunOptions`] and a [`RunRequest`]: the
//! whole run of an entry, or one look of a sequential check as a shard of the entry's
//! trials (look k of K is shard k−1/K, so its trials are exactly those between look k−1 and
//! look k).

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use crate::analysis::gate::baseline::{settings_sha256, Baseline, Entry, Recipe};
use crate::analysis::gate::sequential::{Design, Look, Seen, Step};
use crate::analysis::gate::text::{reports, Context};
use crate::analysis::gate::verdict::{check_alpha, check_min_rate, Judge, Pairs, Verdict};
use crate::analysis::report::page::write_report;
use crate::cli::{default_scene, CheckArgs};
use crate::console::{say, say_line, warn_line};
use crate::error::{HarnessError, Result};
use crate::outcome::Outcome;
use crate::run::files::{read_json, RunFolder};
use crate::run::finished::finished_run;
use crate::run::kind::check_output;
use crate::run::lock::FolderLock;
use crate::run::record::Mode;
use crate::run::request::{RunOptions, RunRequest};
use crate::run::runner::run_locked;
use crate::run::settings::{RunSettings, Shard};
use crate::run::verify::verify_complete;
use crate::scene;

/// `check` as a command: its exit code (0 pass, 1 regression); an interrupted check has no
/// verdict and no `--resume`: a line says so, exit 130.
pub fn check_command(a: &CheckArgs) -> Result<ExitCode> {
    match check(a) {
        Ok(code) => Ok(ExitCode::from(code)),
        Err(HarnessError::Interrupted { done, total }) => {
            warn_line(&format!("interrupted: check stopped after {done} of {total} trials, no verdict; run the check again"));
            Ok(ExitCode::from(130))
        }
        Err(e) => Err(e),
    }
}

/// `check`: returns the exit code (0 pass, 1 regression) or an error (exit 2).
///
/// `--alpha` and `--min-rate` are validated before anything is read or run.
pub fn check(a: &CheckArgs) -> Result<u8> {
    check_levels(a)?;
    report_path_allowed(a, &[])?;
    if a.write {
        return write(a);
    }
    let judged = judge_all(a)?;
    let texts: Vec<(Verdict, String)> = judged
        .iter()
        .map(|j| (j.verdict.clone(), j.text.clone()))
        .collect();
    say(&reports(&texts));
    if let (Some(file), [one]) = (&a.report, &judged[..]) {
        let mut runs: Vec<PathBuf> = a.baseline_run.iter().cloned().collect();
        runs.push(one.folders[0].1.clone());
        // Again now that the judged run exists: its folder's own files are refused too.
        let judged_dirs: Vec<&Path> = runs.iter().map(PathBuf::as_path).collect();
        report_path_allowed(a, &judged_dirs)?;
        write_report(&runs, file)?;
        say_line(&format!("report: {}", file.display()));
    }
    Ok(u8::from(judged.iter().any(|j| j.verdict.regression)))
}

/// `check` as data (without `--write` and `--report`, which are ignored): each judged
/// entry's verdict and the text `check` prints for it, in the order `check` prints them.
pub fn verdicts(a: &CheckArgs) -> Result<Vec<(Verdict, String)>> {
    check_levels(a)?;
    Ok(judge_all(a)?
        .into_iter()
        .map(|j| (j.verdict, j.text))
        .collect())
}

/// `--alpha` and `--min-rate`, validated before anything is read or run.
fn check_levels(a: &CheckArgs) -> Result<()> {
    check_alpha(a.alpha).map_err(|m| HarnessError::arg("--alpha", m))?;
    if let Some(r) = a.min_rate {
        check_min_rate(r).map_err(|m| HarnessError::arg("--min-rate", m))?;
    }
    Ok(())
}

/// Judges the `--run` folder, or runs and judges the entries the arguments select.
fn judge_all(a: &CheckArgs) -> Result<Vec<Judged>> {
    let b = Baseline::read(&a.baseline)?;
    let judged = match &a.run {
        Some(dir) => vec![judge_folder(a, &b, dir)?],
        None => {
            let scene = a
                .scene
                .as_ref()
                .map(|p| scene_name(p, &a.set))
                .transpose()?;
            let entries = b.select(scene.as_deref(), a.mode.map(Mode::as_str))?;
            if a.report.is_some() && entries.len() > 1 {
                return Err(HarnessError::arg(
                    "--report",
                    format!(
                        "{} entries are judged; pick one with --scene and --mode",
                        entries.len()
                    ),
                ));
            }
            let many = entries.len() > 1;
            entries
                .into_iter()
                .map(|e| judge_entry(a, e, many))
                .collect::<Result<Vec<_>>>()?
        }
    };
    Ok(judged)
}

/// Refuses a `--report` file that would replace the baseline, a run's or a sweep's own
/// file, or an input of the runs read ([`check_output`]).
fn report_path_allowed(a: &CheckArgs, judged: &[&Path]) -> Result<()> {
    let Some(file) = &a.report else {
        return Ok(());
    };
    let mut reads: Vec<&Path> = vec![a.baseline.as_path()];
    reads.extend(judged);
    reads.extend(a.run.as_deref());
    reads.extend(a.baseline_run.as_deref());
    reads.extend(a.out.as_deref());
    check_output("--report", file, &reads)
}

/// One judged entry: its verdict, its report and the run folders of its trials.
struct Judged {
    verdict: Verdict,
    text: String,
    folders: Vec<(u64, PathBuf)>,
}

/// `check --run DIR`: judges the finished whole run in `dir` against its entry.
fn judge_folder(a: &CheckArgs, b: &Baseline, dir: &Path) -> Result<Judged> {
    // The folder stays locked while it is judged: nothing rewrites it under the verdict.
    let _lock = FolderLock::take_existing(dir)?;
    let run = finished_run(dir)?;
    let e = b.entry(&run.settings.scene, run.settings.mode.as_str())?;
    judged(
        a,
        e,
        (&run.settings, &run.outcomes),
        None,
        vec![(0, dir.to_path_buf())],
    )
}

/// Runs entry `e` now (whole, or look by look with `--sequential`) and judges it.
fn judge_entry(a: &CheckArgs, e: &Entry, many: bool) -> Result<Judged> {
    let recipe = e.recipe();
    let out = out_dir(a, &recipe, many);
    if a.sequential {
        return judge_sequential(a, e, &recipe, &out);
    }
    let _lock = launch(a, &recipe, &out, None)?;
    let run = finished_run(&out)?;
    judged(a, e, (&run.settings, &run.outcomes), None, vec![(0, out)])
}

/// The verdict and report of entry `e` on the outcomes `run` holds (with `--sequential`,
/// those of the looks run, and the decision of the last).
fn judged(
    a: &CheckArgs,
    e: &Entry,
    (s, outcomes): (&RunSettings, &[Outcome]),
    look: Option<Look>,
    folders: Vec<(u64, PathBuf)>,
) -> Result<Judged> {
    if s.seed != e.seed || s.trials != e.trials {
        return Err(HarnessError::NotEntryTrials {
            dir: folders[0].1.clone(),
            seed: s.seed,
            trials: s.trials,
            entry: format!("{}/{}", e.scene, e.mode),
            entry_seed: e.seed,
            entry_trials: e.trials,
        });
    }
    let base = e.trial_outcomes()?;
    let verdict = Judge {
        entry: format!("{}/{}", e.scene, e.mode),
        base: &base,
        new: outcomes,
        alpha: a.alpha,
        min_rate: a.min_rate,
        look,
    }
    .verdict()?;
    let mut changes = e.changes(s)?;
    if changes.is_empty() && settings_sha256(s) != e.settings_sha256 {
        changes.push("input files: changed (the settings digest differs)".to_string());
    }
    let text = verdict.report(&Context {
        changes: &changes,
        folders: &folders,
    });
    Ok(Judged {
        verdict,
        text,
        folders,
    })
}

/// `check --sequential` of entry `e`: runs look after look into `out/look-KofN` until the
/// design ([`Design`]) decides, then removes the folders of later looks a previous check
/// left there.
fn judge_sequential(a: &CheckArgs, e: &Entry, recipe: &Recipe, out: &Path) -> Result<Judged> {
    let base = e.trial_outcomes()?;
    let design = Design::new(e.successes, e.trials, a.alpha);
    let count = design.looks.len() as u64;
    let mut run = design.start();
    let mut outcomes: Vec<Outcome> = Vec::new();
    let mut folders = Vec::new();
    let mut settings: Option<RunSettings> = None;
    for index in 0..count {
        let shard = Shard { index, count };
        let dir = look_dir(out, index, count);
        let _lock = launch(a, recipe, &dir, Some(shard))?;
        let rows = verify_complete(&RunFolder::new(&dir), e.seed, shard.range(e.trials))?;
        folders.push((shard.range(e.trials).start, dir.clone()));
        outcomes.extend(rows.records.iter().map(|r| r.outcome));
        if settings.is_none() {
            settings = Some(read_json(&RunFolder::new(&dir).run_json)?);
        }
        let p = Pairs::of(&base, &outcomes);
        let look = run.look(Seen {
            trials: outcomes.len() as u64,
            b: p.b,
            c: p.c,
        });
        if look.step != Step::Continue {
            remove_later_looks(out, index + 1, count)?;
            let s = settings.expect("read at the first look");
            return judged(a, e, (&s, &outcomes), Some(look), folders);
        }
    }
    unreachable!("the last look always decides")
}

/// `out/look-KofN` (K 1-based): the folder of look `index + 1` of `count`.
fn look_dir(out: &Path, index: u64, count: u64) -> PathBuf {
    out.join(format!("look-{}of{count}", index + 1))
}

/// Removes the run folders of looks `from + 1 …` that a previous sequential check made in
/// `out` (marked as check's own); a folder holding anything else is left alone.
fn remove_later_looks(out: &Path, from: u64, count: u64) -> Result<()> {
    for index in from..count {
        let f = RunFolder::new(&look_dir(out, index, count));
        if !f.check_mark.exists() {
            continue;
        }
        let _lock = FolderLock::take_existing(&f.dir)?;
        for p in [
            &f.csv,
            &f.run_json,
            &f.summary_json,
            &f.progress_json,
            &f.check_mark,
        ] {
            if p.exists() {
                std::fs::remove_file(p)
                    .map_err(|e| HarnessError::io(p, "removing a later look's file", e))?;
            }
        }
    }
    Ok(())
}

/// `check --write`: runs and records entries, then writes the baseline file once.
///
/// Which: with `--run DIR` that run; with `--scene` or `--mode` (or no baseline file yet)
/// that scene (default: the default scene) in that mode (default: dynamic), keeping the
/// file's other entries; otherwise every entry the file has, format 1 or 2, each with its
/// seed, trials and overrides (`--seed` and `--trials` replace them): the one command that
/// regenerates a baseline.
fn write(a: &CheckArgs) -> Result<u8> {
    // The baseline file is an output here: never a run's or a sweep's own file.
    let reads: Vec<&Path> = a.run.iter().map(PathBuf::as_path).collect();
    check_output("--baseline", &a.baseline, &reads)?;
    let all = a.run.is_none() && a.scene.is_none() && a.mode.is_none() && a.baseline.exists();
    let mut b = if a.baseline.exists() && !all {
        Baseline::read(&a.baseline)?
    } else {
        Baseline::new()
    };
    let mut runs: Vec<(PathBuf, FolderLock)> = Vec::new();
    match &a.run {
        Some(dir) => runs.push((dir.clone(), FolderLock::take_existing(dir)?)),
        None => {
            let recipes = recipes_to_write(a, &b, all)?;
            let many = recipes.len() > 1;
            for r in &recipes {
                let out = out_dir(a, r, many);
                let lock = launch(a, r, &out, None)?;
                runs.push((out, lock));
            }
        }
    }
    let mut lines = Vec::new();
    for (dir, _lock) in &runs {
        let run = finished_run(dir)?;
        let e = Entry::from_run(&run.settings, &run.summary, &run.outcomes)?;
        lines.push(format!(
            "recorded baseline for scene {} ({}): {}/{} successes, seed {}, in {}",
            e.scene,
            e.mode,
            e.successes,
            e.trials,
            e.seed,
            a.baseline.display()
        ));
        b.upsert(e);
    }
    b.write(&a.baseline)?;
    lines.iter().for_each(|l| say_line(l));
    Ok(0)
}

/// The entries `check --write` (without `--run`) records: with `all`, every entry of the
/// file; otherwise the one `--scene` and `--mode` name, with the seed and trials of
/// `--seed`/`--trials`, else of its entry in `b`, else the defaults.
fn recipes_to_write(a: &CheckArgs, b: &Baseline, all: bool) -> Result<Vec<Recipe>> {
    if all {
        let mut recipes = Baseline::recipes(&a.baseline)?;
        for r in &mut recipes {
            r.seed = a.seed.unwrap_or(r.seed);
            r.trials = a.trials.unwrap_or(r.trials);
        }
        if !recipes.is_empty() {
            return Ok(recipes);
        }
    }
    let scene_path = a.scene.clone().unwrap_or_else(default_scene);
    let name = scene_name(&scene_path, &a.set)?;
    let mode = a.mode.unwrap_or(Mode::Dynamic);
    let old = b.entry(&name, mode.as_str()).ok();
    // The defaults of a run (RunOptions) when neither the arguments nor an entry say.
    let default = RunOptions::default();
    Ok(vec![Recipe {
        scene: name,
        scene_file: scene_path.display().to_string(),
        mode: mode.as_str().to_string(),
        seed: a.seed.or(old.map(|e| e.seed)).unwrap_or(default.seed),
        trials: a.trials.or(old.map(|e| e.trials)).unwrap_or(default.trials),
        overrides: Vec::new(),
    }])
}

/// The name of the scene at `path` (with `set` applied, as a run loads it).
fn scene_name(path: &Path, set: &[String]) -> Result<String> {
    Ok(scene::load(path, set)?.scene.name)
}

/// The run folder of `r`: `--out` (with several entries, `--out/<scene>-<mode>`), by
/// default `results/check-<scene>-<mode>`.
fn out_dir(a: &CheckArgs, r: &Recipe, many: bool) -> PathBuf {
    let name = format!("{}-{}", r.scene, r.mode);
    match &a.out {
        Some(d) if many => d.join(name),
        Some(d) => d.clone(),
        None => PathBuf::from("results").join(format!("check-{name}")),
    }
}

/// Starts the run of recipe `r` (one `shard` of it, if given) into `out` and returns the
/// folder's lock, held while the run is judged: `--scene` or the recipe's scene file, the
/// recipe's overrides then `--set`, its seed, trials and mode. A folder holding a run a
/// previous check made is overwritten; one holding any other run is refused unless
/// `--force`.
fn launch(a: &CheckArgs, r: &Recipe, out: &Path, shard: Option<Shard>) -> Result<FolderLock> {
    let scene_path = a
        .scene
        .clone()
        .unwrap_or_else(|| PathBuf::from(&r.scene_file));
    if !scene_path.is_file() {
        return Err(HarnessError::EntrySceneMissing {
            entry: format!("{}/{}", r.scene, r.mode),
            file: scene_path,
        });
    }
    let mode = r.run_mode()?;
    let set: Vec<String> = r.overrides.iter().chain(&a.set).cloned().collect();
    let opts = RunOptions {
        trials: r.trials,
        seed: r.seed,
        mode,
        threads: a.threads,
        out: Some(out.to_path_buf()),
        shard,
        force: true,
        progress: !a.quiet,
        by_check: true,
        control: a.control.clone(),
        ..RunOptions::default()
    };
    // The options first, as `run` checks them: a bad --threads is named before the scene.
    opts.check()?;
    let req = RunRequest::new(scene::load(&scene_path, &set)?, opts)?;
    let lock = FolderLock::take(out)?;
    let folder = RunFolder::new(out);
    if folder.holds_run() && !folder.check_mark.exists() && !a.force {
        return Err(HarnessError::NotCheckRun {
            dir: out.to_path_buf(),
        });
    }
    run_locked(&req, &lock)?;
    Ok(lock)
}
