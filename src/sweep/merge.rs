//! `merge` of a sharded sweep: the shard folders of one sweep (each made with the same
//! `--vary` and run options and `--shard I/N`, each finished) become one sweep folder,
//! every value merged by the run machinery ([`crate::run::shards::merge`]: rows verified,
//! `trials.csv` byte-identical to an unsharded run), then `sweep.json` without a shard and
//! `sweep.csv`. Everything is written into a temporary folder beside `--out` and moved in
//! only once all of it is: a failed merge leaves `--out` as it was.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use crate::error::{FolderProblem, HarnessError, Result, ShardsProblem};
use crate::run::files::{write_json_atomic, RunFolder};
use crate::run::lock::FolderLock;
use crate::run::shards::{merge, out_not_a_shard};
use crate::sweep::definition::{holds_sweep, read_def, SweepDef, SWEEP_CSV, SWEEP_JSON};
use crate::sweep::table::{build_table, write_csv, SweepRow};

/// Merges the sweep shard folders `dirs` into `out`; returns the merged definition and rows.
///
/// Refuses folders of different sweeps, a missing or repeated shard, a shard still running
/// (locked) or unfinished (no `sweep.csv`), and an `out` that is one of the shards or
/// already holds a sweep or run (unless `force`: then all of it is replaced).
pub fn merge_sweep(out: &Path, dirs: &[PathBuf], force: bool) -> Result<(SweepDef, Vec<SweepRow>)> {
    out_not_a_shard(out, dirs)?;
    dirs.iter()
        .try_for_each(|d| crate::run::kind::one_kind(d))?;
    let _shard_locks = finished_shards(dirs)?;
    let defs = dirs
        .iter()
        .map(|d| read_def(d))
        .collect::<Result<Vec<_>>>()?;
    let def = one_sweep(dirs, &defs)?;
    let _lock = FolderLock::take(out)?;
    let held = if holds_sweep(out) {
        Some("sweep")
    } else {
        RunFolder::new(out).holds_run().then_some("run")
    };
    if let (Some(what), false) = (held, force) {
        return Err(HarnessError::Folder {
            dir: out.to_path_buf(),
            problem: FolderProblem::MergeTarget { what },
        });
    }
    let tmp = temp_folder(out);
    let merged = merge_into(&tmp, &def, dirs).and_then(|rows| move_in(&tmp, out).map(|()| rows));
    let _ = std::fs::remove_dir_all(&tmp);
    Ok((def, merged?))
}

/// Takes the lock of every shard folder (a shard a process still runs is refused by name)
/// and checks that each is finished (`sweep.csv` written); returns the locks, held while
/// the shards are merged.
fn finished_shards(dirs: &[PathBuf]) -> Result<Vec<FolderLock>> {
    let locks = FolderLock::take_all(dirs)?;
    if let Some(d) = dirs
        .iter()
        .find(|d| holds_sweep(d) && !d.join(SWEEP_CSV).is_file())
    {
        return Err(HarnessError::Folder {
            dir: d.clone(),
            problem: FolderProblem::UnfinishedShard {
                missing: SWEEP_CSV.into(),
            },
        });
    }
    Ok(locks)
}

/// The temporary folder a merge into `out` writes: `.NAME.merge-PID` beside it.
fn temp_folder(out: &Path) -> PathBuf {
    let name = out
        .file_name()
        .map_or("sweep".into(), |n| n.to_string_lossy());
    let name = format!(".{name}.merge-{}", std::process::id());
    match out.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.join(name),
        _ => PathBuf::from(name),
    }
}

/// Merges every value of `def` from the shard folders `dirs` into the empty folder `tmp`
/// and writes its `sweep.json` and `sweep.csv`; returns the rows.
fn merge_into(tmp: &Path, def: &SweepDef, dirs: &[PathBuf]) -> Result<Vec<SweepRow>> {
    if tmp.exists() {
        std::fs::remove_dir_all(tmp).map_err(|e| HarnessError::io(tmp, "removing", e))?;
    }
    std::fs::create_dir_all(tmp).map_err(|e| HarnessError::io(tmp, "creating", e))?;
    for p in def.points() {
        let shards: Vec<PathBuf> = dirs.iter().map(|d| def.folder_of(d, &p)).collect();
        merge(&def.folder_of(tmp, &p), &shards, false)?;
    }
    write_json_atomic(&tmp.join(SWEEP_JSON), def)?;
    let rows = build_table(def, tmp)?;
    write_csv(def, tmp, &rows)?;
    Ok(rows)
}

/// Replaces everything in `out` but its lock file with the entries of `tmp` (renamed).
fn move_in(tmp: &Path, out: &Path) -> Result<()> {
    let entries = |d: &Path| -> Result<Vec<PathBuf>> {
        let list = std::fs::read_dir(d).map_err(|e| HarnessError::io(d, "listing", e))?;
        Ok(list.filter_map(|e| e.ok().map(|e| e.path())).collect())
    };
    let lock = crate::run::files::LOCK_FILE;
    for old in entries(out)? {
        if old.file_name().is_some_and(|n| n == lock) {
            continue;
        }
        let removed = if old.is_dir() && !old.is_symlink() {
            std::fs::remove_dir_all(&old)
        } else {
            std::fs::remove_file(&old)
        };
        removed.map_err(|e| HarnessError::io(&old, "removing old file", e))?;
    }
    for new in entries(tmp)? {
        let dest = out.join(new.file_name().unwrap_or_default());
        std::fs::rename(&new, &dest).map_err(|e| HarnessError::io(&dest, "moving in", e))?;
    }
    Ok(())
}

/// The merged definition of the shards' definitions `defs` (each verified): all shards
/// `0..N` of one sweep. Nothing is allocated per shard of the count.
fn one_sweep(dirs: &[PathBuf], defs: &[SweepDef]) -> Result<SweepDef> {
    let not = |d: &Path, why: String| {
        HarnessError::Shards(ShardsProblem::OtherSweep {
            dir: d.to_path_buf(),
            why,
        })
    };
    let mut base = defs[0].clone();
    let count = base
        .shard
        .ok_or_else(|| not(&dirs[0], "is a whole sweep, not a shard".into()))?
        .count;
    base.shard = None;
    let mut seen = BTreeSet::new();
    for (d, def) in dirs.iter().zip(defs) {
        let mut unsharded = def.clone();
        let shard = unsharded.shard.take();
        let diff = base.differences(&unsharded);
        if !diff.is_empty() {
            return Err(not(d, format!("another sweep ({})", diff.join(", "))));
        }
        match shard {
            Some(s) if s.count == count && seen.insert(s.index) => {}
            Some(s) => {
                return Err(not(
                    d,
                    format!("shard {} repeated or of another count", s.label()),
                ))
            }
            None => return Err(not(d, "is a whole sweep, not a shard".into())),
        }
    }
    if let Some(i) = (0..count).find(|i| !seen.contains(i)) {
        return Err(HarnessError::Shards(ShardsProblem::SweepShardMissing {
            index: i,
            count,
        }));
    }
    Ok(base)
}
