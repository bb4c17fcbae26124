//! `merge`: checks that shard folders are all the shards of one run, verifies each shard's
//! rows ([`verify_complete`]), and writes the merged run — `trials.csv` byte-identical to
//! an unsharded run's, its summary recounted from the rows — through temporary files
//! renamed into place only once all are written.

use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};

use crate::error::{FolderProblem, HarnessError, Result, ShardsProblem};
use crate::run::csv::csv_header;
use crate::run::files::{read_json, temp_path, write_json_temp, RunFolder, RUN_JSON, SUMMARY_JSON};
use crate::run::inputs::absolute;
use crate::run::lock::FolderLock;
use crate::run::progress::RowsDigest;
use crate::run::settings::{RunSettings, Shard};
use crate::run::summary::Summary;
use crate::run::verify::verify_complete;

/// One shard folder as read for merging: its `run.json` and `summary.json`.
struct ShardDir {
    settings: RunSettings,
    summary: Summary,
    dir: PathBuf,
}

/// Merges the shard folders `dirs` into `out` (it and the shards locked meanwhile: a shard
/// a process still runs is refused by name). Returns the summary.
///
/// Refuses an `--out` that is one of the shard folders `dirs` (a run's or a sweep's merge).
pub fn out_not_a_shard(out: &Path, dirs: &[PathBuf]) -> Result<()> {
    let out_abs = absolute(out);
    match dirs.iter().find(|d| absolute(d) == out_abs) {
        Some(d) => Err(HarnessError::arg(
            "--out",
            format!(
                "{} is one of the shard folders; merge into another folder",
                d.display()
            ),
        )),
        None => Ok(()),
    }
}

/// Refuses shards of different runs, of different shard counts, given twice, missing, or
/// whose rows do not verify as exactly their trials; an `out` that is one of the shard
/// folders; and an `out` that already holds a run (unless `force`). On failure `out` is
/// left as it was.
pub fn merge(out: &Path, dirs: &[PathBuf], force: bool) -> Result<Summary> {
    if dirs.is_empty() {
        return Err(HarnessError::arg(
            "SHARD_DIR",
            "give at least one shard folder",
        ));
    }
    out_not_a_shard(out, dirs)?;
    crate::run::kind::not_a_sweep(out)?;
    dirs.iter()
        .try_for_each(|d| crate::run::kind::one_kind(d))?;
    let _shard_locks = FolderLock::take_all(dirs)?;
    let _lock = FolderLock::take(out)?;
    let shards = read_shards(dirs)?;
    let base = check_one_run(&shards)?;
    let folder = RunFolder::new(out);
    if folder.holds_run() && !force {
        return Err(HarnessError::Folder {
            dir: out.to_path_buf(),
            problem: FolderProblem::MergeTarget { what: "run" },
        });
    }
    let mut temps: Vec<(PathBuf, PathBuf)> = Vec::new();
    let result = write_temps(&shards, &base, &folder, &mut temps).and_then(|summary| {
        for (tmp, dest) in &temps {
            std::fs::rename(tmp, dest).map_err(|e| HarnessError::io(dest, "renaming", e))?;
        }
        Ok(summary)
    });
    if result.is_err() {
        for (tmp, _) in &temps {
            let _ = std::fs::remove_file(tmp);
        }
    }
    result
}

/// Writes the merged `trials.csv`, `progress.json`, `run.json` and `summary.json` as
/// temporary files, pushing each (temporary, destination) pair onto `temps` as it is
/// created. Returns the merged summary, counted from the rows.
fn write_temps(
    shards: &[ShardDir],
    base: &RunSettings,
    folder: &RunFolder,
    temps: &mut Vec<(PathBuf, PathBuf)>,
) -> Result<Summary> {
    let tmp = temp_path(&folder.csv);
    temps.push((tmp.clone(), folder.csv.clone()));
    let mut file =
        std::fs::File::create(&tmp).map_err(|e| HarnessError::io(&tmp, "creating", e))?;
    let header = csv_header();
    let mut digest = RowsDigest::of(&header, 0);
    let mut tally = base.empty_tally()?;
    let mut wall = 0.0;
    file.write_all(&header)
        .map_err(|e| HarnessError::io(&tmp, "writing", e))?;
    let mut ordered: Vec<&ShardDir> = shards.iter().collect();
    ordered.sort_by_key(|s| s.settings.shard.map(|x| x.index));
    for s in ordered {
        let range = s.settings.shard.expect("checked").range(base.trials);
        let v = verify_complete(&RunFolder::new(&s.dir), base.seed, range)?;
        let rows = &v.bytes[header.len()..];
        file.write_all(rows)
            .map_err(|e| HarnessError::io(&tmp, "writing", e))?;
        digest.add(rows, v.records.len() as u64);
        v.records.iter().for_each(|r| tally.add(r));
        wall += s.summary.wall_seconds;
    }
    file.sync_all()
        .map_err(|e| HarnessError::io(&tmp, "syncing", e))?;
    let mut summary = shards[0].summary.clone();
    summary.shard = None;
    summary.set_tally(&tally);
    summary.complete = tally.trials == base.trials;
    summary.set_timing(wall, tally.trials);
    let progress = write_json_temp(&folder.progress_json, &digest.kept());
    temps.push((progress?, folder.progress_json.clone()));
    temps.push((
        write_json_temp(&folder.run_json, base)?,
        folder.run_json.clone(),
    ));
    let sum = write_json_temp(&folder.summary_json, &summary)?;
    temps.push((sum, folder.summary_json.clone()));
    Ok(summary)
}

/// Reads the `run.json` and `summary.json` of every shard folder, in the order given.
fn read_shards(dirs: &[PathBuf]) -> Result<Vec<ShardDir>> {
    dirs.iter()
        .map(|d| {
            let settings = read_json(&d.join(RUN_JSON))?;
            if !d.join(SUMMARY_JSON).exists() {
                return Err(HarnessError::Folder {
                    dir: d.clone(),
                    problem: FolderProblem::UnfinishedShard {
                        missing: SUMMARY_JSON.into(),
                    },
                });
            }
            Ok(ShardDir {
                settings,
                summary: read_json(&d.join(SUMMARY_JSON))?,
                dir: d.clone(),
            })
        })
        .collect()
}

/// Checks that `shards` (at least one) are all the shards of one run, each once. Returns
/// that run's settings without a shard. Nothing is allocated per shard of the count.
fn check_one_run(shards: &[ShardDir]) -> Result<RunSettings> {
    let first = &shards[0];
    let count = first.settings.shard.map(|s| s.count).ok_or_else(|| {
        HarnessError::Shards(ShardsProblem::NotAShard {
            dir: first.dir.clone(),
            whole: true,
        })
    })?;
    let mut base = first.settings.clone();
    base.shard = None;
    let mut seen: BTreeMap<u64, &Path> = BTreeMap::new();
    for s in shards {
        let sh = check_shard(s, &base, count, &first.dir)?;
        if let Some(prev) = seen.insert(sh.index, &s.dir) {
            return Err(HarnessError::Shards(ShardsProblem::Twice {
                shard: sh.label(),
                first: prev.to_path_buf(),
                second: s.dir.clone(),
            }));
        }
    }
    let missing: Vec<String> = (0..count)
        .filter(|i| !seen.contains_key(i))
        .take(10)
        .map(|i| format!("{i}/{count}"))
        .collect();
    if !missing.is_empty() {
        let more = count - seen.len() as u64 - missing.len() as u64;
        return Err(HarnessError::Shards(ShardsProblem::Missing {
            missing,
            more,
        }));
    }
    Ok(base)
}

/// Checks that shard `s` is a shard of `count` parts (at most one per trial) of the run
/// `base` (the settings of the first shard folder, `first_dir`, without its shard).
/// Returns its shard.
fn check_shard(s: &ShardDir, base: &RunSettings, count: u64, first_dir: &Path) -> Result<Shard> {
    let mut unsharded = s.settings.clone();
    unsharded.shard = None;
    if unsharded != *base {
        return Err(HarnessError::Shards(ShardsProblem::OtherRun {
            dir: s.dir.clone(),
            first: first_dir.to_path_buf(),
        }));
    }
    let sh = s.settings.shard.ok_or_else(|| {
        HarnessError::Shards(ShardsProblem::NotAShard {
            dir: s.dir.clone(),
            whole: false,
        })
    })?;
    if sh.count != count {
        return Err(HarnessError::Shards(ShardsProblem::Parts {
            dir: s.dir.clone(),
            count: sh.count,
            others: count,
        }));
    }
    if sh.index >= sh.count || sh.count > base.trials {
        return Err(HarnessError::Shards(ShardsProblem::Invalid {
            file: s.dir.join(RUN_JSON),
            shard: sh.label(),
            trials: base.trials,
        }));
    }
    Ok(sh)
}
