//! `merge` of a sharded sweep: the shard folders of one sweep (each made with the same
//! `--vary` and run options and `--shard I/N`) become one sweep folder, every value merged
//! by the run machinery ([`crate::run::shards::merge`]: rows verified, `trials.csv`
//! byte-identical to an unsharded run), then `sweep.json` without a shard and `sweep.csv`.

use std::path::{Path, PathBuf};

use crate::error::{FolderProblem, HarnessError, Result, ShardsProblem};
use crate::run::files::{read_json, write_json_atomic};
use crate::run::lock::FolderLock;
use crate::run::shards::merge;
use crate::sweep::definition::{holds_sweep, SweepDef, SWEEP_JSON};
use crate::sweep::table::{build_table, write_csv, SweepRow};

/// Merges the sweep shard folders `dirs` into `out`; returns the merged definition and rows.
///
/// Refuses folders of different sweeps, a missing or repeated shard, and an `out` that
/// already holds a sweep or run (unless `force`).
pub fn merge_sweep(out: &Path, dirs: &[PathBuf], force: bool) -> Result<(SweepDef, Vec<SweepRow>)> {
    let defs = dirs
        .iter()
        .map(|d| read_json::<SweepDef>(&d.join(SWEEP_JSON)))
        .collect::<Result<Vec<_>>>()?;
    let def = one_sweep(dirs, &defs)?;
    let _lock = FolderLock::take(out)?;
    if holds_sweep(out) && !force {
        return Err(HarnessError::Folder {
            dir: out.to_path_buf(),
            problem: FolderProblem::MergeTarget { what: "sweep" },
        });
    }
    for p in def.points() {
        let shards: Vec<PathBuf> = dirs.iter().map(|d| def.folder_of(d, &p)).collect();
        merge(&def.folder_of(out, &p), &shards, force)?;
    }
    write_json_atomic(&out.join(SWEEP_JSON), &def)?;
    let rows = build_table(&def, out)?;
    write_csv(&def, out, &rows)?;
    Ok((def, rows))
}

/// The merged definition of the shards' definitions `defs`: all shards `0..N` of one sweep.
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
    let mut seen = vec![false; count as usize];
    for (d, def) in dirs.iter().zip(defs) {
        let mut unsharded = def.clone();
        let shard = unsharded.shard.take();
        let diff = base.differences(&unsharded);
        if !diff.is_empty() {
            return Err(not(d, format!("another sweep ({})", diff.join(", "))));
        }
        match shard {
            Some(s) if s.count == count && !seen[s.index as usize] => seen[s.index as usize] = true,
            Some(s) => {
                return Err(not(
                    d,
                    format!("shard {} repeated or of another count", s.label()),
                ))
            }
            None => return Err(not(d, "is a whole sweep, not a shard".into())),
        }
    }
    if let Some(i) = seen.iter().position(|s| !s) {
        return Err(HarnessError::Shards(ShardsProblem::SweepShardMissing {
            index: i as u64,
            count,
        }));
    }
    Ok(base)
}
