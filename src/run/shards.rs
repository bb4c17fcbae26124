//! `merge`: checks that shard folders belong to one run and writes the merged run, whose
//! `trials.csv` is byte-identical to an unsharded run's.

use std::io::Write;
use std::path::{Path, PathBuf};

use crate::error::{HarnessError, Result};
use crate::run::csv::{csv_header, read_rows};
use crate::run::files::{
    read_json, write_json_atomic, RunFolder, RUN_JSON, SUMMARY_JSON, TRIALS_CSV,
};
use crate::run::runner::{RunSettings, Shard};
use crate::run::summary::{Summary, Tally};

/// One shard folder as read for merging: its `run.json` and `summary.json`.
struct ShardDir {
    settings: RunSettings,
    summary: Summary,
    dir: PathBuf,
}

/// Merges the shard folders `dirs` into `out`. Returns the merged summary.
///
/// Refuses shards of different runs, of different shard counts, given twice, incomplete or
/// missing, a shard whose rows are not its trials in order or disagree with its
/// `summary.json`, and an `out` that already holds a run (unless `force`).
pub fn merge(out: &Path, dirs: &[PathBuf], force: bool) -> Result<Summary> {
    if dirs.is_empty() {
        return Err(HarnessError::arg(
            "SHARD_DIR",
            "give at least one shard folder",
        ));
    }
    let shards = read_shards(dirs)?;
    let base = check_one_run(&shards)?;

    let folder = RunFolder::new(out);
    folder.create_dir()?;
    if folder.holds_run() && !force {
        return Err(HarnessError::Run(format!(
            "{}: already holds a run; use --force to overwrite",
            out.display()
        )));
    }
    let (tally, wall) = concatenate(&shards, &folder)?;
    let mut summary = shards[0].summary.clone();
    summary.shard = None;
    summary.set_tally(&tally);
    summary.complete = tally.trials == base.trials;
    summary.set_timing(wall, tally.trials);
    write_json_atomic(&folder.run_json, &base)?;
    write_json_atomic(&folder.summary_json, &summary)?;
    Ok(summary)
}

/// Reads the `run.json` and `summary.json` of every shard folder, in the order given.
fn read_shards(dirs: &[PathBuf]) -> Result<Vec<ShardDir>> {
    dirs.iter()
        .map(|d| {
            Ok(ShardDir {
                settings: read_json(&d.join(RUN_JSON))?,
                summary: read_json(&d.join(SUMMARY_JSON))?,
                dir: d.clone(),
            })
        })
        .collect()
}

/// Checks that `shards` (at least one) are all the complete shards of one run, each once.
/// Returns that run's settings without a shard.
fn check_one_run(shards: &[ShardDir]) -> Result<RunSettings> {
    let first = &shards[0];
    let count = first.settings.shard.map(|s| s.count).ok_or_else(|| {
        HarnessError::Run(format!(
            "{}: is not a shard (run without --shard)",
            first.dir.display()
        ))
    })?;
    let mut base = first.settings.clone();
    base.shard = None;
    let mut seen: Vec<Option<&Path>> = vec![None; count as usize];
    for s in shards {
        let sh = check_shard(s, &base, count, &first.dir)?;
        if let Some(prev) = seen[sh.index as usize] {
            return Err(HarnessError::Run(format!(
                "shard {} given twice: {} and {}",
                sh.label(),
                prev.display(),
                s.dir.display()
            )));
        }
        if !s.summary.complete {
            return Err(HarnessError::Run(format!(
                "{}: shard {} is incomplete ({} trials written); finish it with --resume",
                s.dir.display(),
                sh.label(),
                s.summary.trials
            )));
        }
        seen[sh.index as usize] = Some(&s.dir);
    }
    let missing: Vec<String> = seen
        .iter()
        .enumerate()
        .filter(|(_, s)| s.is_none())
        .map(|(i, _)| format!("{i}/{count}"))
        .collect();
    if !missing.is_empty() {
        return Err(HarnessError::Run(format!(
            "missing shard(s): {}",
            missing.join(", ")
        )));
    }
    Ok(base)
}

/// Checks that shard `s` is a shard of `count` parts of the run `base` (the settings of
/// the first shard folder, `first_dir`, without its shard). Returns its shard.
fn check_shard(s: &ShardDir, base: &RunSettings, count: u64, first_dir: &Path) -> Result<Shard> {
    let mut unsharded = s.settings.clone();
    unsharded.shard = None;
    if unsharded != *base {
        return Err(HarnessError::Run(format!(
            "{}: belongs to another run than {} (scene, URDF, overrides, seed, trials, mode or harness version differ)",
            s.dir.display(),
            first_dir.display()
        )));
    }
    let sh = s
        .settings
        .shard
        .ok_or_else(|| HarnessError::Run(format!("{}: is not a shard", s.dir.display())))?;
    if sh.count != count {
        return Err(HarnessError::Run(format!(
            "{}: shard of {} parts, others have {count}",
            s.dir.display(),
            sh.count
        )));
    }
    Ok(sh)
}

/// Writes the shards' rows in shard order under one header to the folder's `trials.csv`
/// (through `trials.csv.tmp`, renamed once complete). Returns the shards' summed tallies
/// and wall-clock seconds.
fn concatenate(shards: &[ShardDir], folder: &RunFolder) -> Result<(Tally, f64)> {
    let tmp = folder.dir.join("trials.csv.tmp");
    let mut file =
        std::fs::File::create(&tmp).map_err(|e| HarnessError::io(&tmp, "creating", e))?;
    file.write_all(&csv_header())
        .map_err(|e| HarnessError::io(&tmp, "writing", e))?;
    let mut tally: Option<Tally> = None;
    let mut wall = 0.0;
    let mut ordered: Vec<&ShardDir> = shards.iter().collect();
    ordered.sort_by_key(|s| s.settings.shard.map(|x| x.index));
    for s in ordered {
        let t = append_shard(&mut file, &tmp, s)?;
        match &mut tally {
            None => tally = Some(t),
            Some(all) => all.merge(&t),
        }
        wall += s.summary.wall_seconds;
    }
    file.sync_all()
        .map_err(|e| HarnessError::io(&tmp, "syncing", e))?;
    std::fs::rename(&tmp, &folder.csv).map_err(|e| HarnessError::io(&folder.csv, "renaming", e))?;
    Ok((tally.expect("at least one shard"), wall))
}

/// Appends the rows of shard `s` (without header) to `file` (at `tmp`), after checking they
/// are exactly its trials in order and that its `summary.json` outcome counts match them.
/// Returns the shard's tally from its `summary.json`.
fn append_shard(file: &mut std::fs::File, tmp: &Path, s: &ShardDir) -> Result<Tally> {
    let range = s.settings.shard.expect("checked").range(s.settings.trials);
    let path = s.dir.join(TRIALS_CSV);
    let (rows, whole) = read_rows(&path)?;
    let indices: Vec<u64> = rows.iter().map(|r| r.trial).collect();
    if indices != range.clone().collect::<Vec<_>>() {
        return Err(HarnessError::Run(format!(
            "{}: rows are not trials {}..{} in order (missing or repeated trials)",
            path.display(),
            range.start,
            range.end
        )));
    }
    let bytes = std::fs::read(&path).map_err(|e| HarnessError::io(&path, "reading", e))?;
    file.write_all(&bytes[csv_header().len()..whole as usize])
        .map_err(|e| HarnessError::io(tmp, "writing", e))?;
    let mut recount = Tally::new(0);
    for r in &rows {
        recount.add(r);
    }
    let t = s.summary.tally();
    if recount
        .outcomes
        .iter()
        .any(|(k, v)| t.outcomes.get(k) != Some(v))
    {
        return Err(HarnessError::Run(format!(
            "{}: summary.json does not match its trials.csv",
            s.dir.display()
        )));
    }
    Ok(t)
}
