//! `merge`: checks that shard folders belong to one run and writes the merged run, whose
//! `trials.csv` is byte-identical to an unsharded run's.

use std::io::Write;
use std::path::{Path, PathBuf};

use crate::error::{HarnessError, Result};
use crate::run::csv::{csv_header, read_rows};
use crate::run::files::{read_json, write_json_atomic};
use crate::run::runner::RunSettings;
use crate::run::summary::{Summary, Tally};

/// Merges the shard folders `dirs` into `out`. Returns the merged summary.
pub fn merge(out: &Path, dirs: &[PathBuf], force: bool) -> Result<Summary> {
    if dirs.is_empty() {
        return Err(HarnessError::arg(
            "SHARD_DIR",
            "give at least one shard folder",
        ));
    }
    let mut shards: Vec<(RunSettings, Summary, PathBuf)> = Vec::new();
    for d in dirs {
        let settings: RunSettings = read_json(&d.join("run.json"))?;
        let summary: Summary = read_json(&d.join("summary.json"))?;
        shards.push((settings, summary, d.clone()));
    }
    let first = shards[0].0.clone();
    let count = first.shard.map(|s| s.count).ok_or_else(|| {
        HarnessError::Run(format!(
            "{}: is not a shard (run without --shard)",
            shards[0].2.display()
        ))
    })?;
    let mut base = first.clone();
    base.shard = None;
    let mut seen: Vec<Option<PathBuf>> = vec![None; count as usize];
    for (s, sum, d) in &shards {
        let mut unsharded = s.clone();
        unsharded.shard = None;
        if unsharded != base {
            return Err(HarnessError::Run(format!(
                "{}: belongs to another run than {} (scene, URDF, overrides, seed, trials, mode or harness version differ)",
                d.display(),
                shards[0].2.display()
            )));
        }
        let sh = s
            .shard
            .ok_or_else(|| HarnessError::Run(format!("{}: is not a shard", d.display())))?;
        if sh.count != count {
            return Err(HarnessError::Run(format!(
                "{}: shard of {} parts, others have {count}",
                d.display(),
                sh.count
            )));
        }
        if let Some(prev) = &seen[sh.index as usize] {
            return Err(HarnessError::Run(format!(
                "shard {} given twice: {} and {}",
                sh.label(),
                prev.display(),
                d.display()
            )));
        }
        if !sum.complete {
            return Err(HarnessError::Run(format!(
                "{}: shard {} is incomplete ({} trials written); finish it with --resume",
                d.display(),
                sh.label(),
                sum.trials
            )));
        }
        seen[sh.index as usize] = Some(d.clone());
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

    std::fs::create_dir_all(out).map_err(|e| HarnessError::io(out, "creating output folder", e))?;
    let csv_path = out.join("trials.csv");
    if (csv_path.exists() || out.join("run.json").exists()) && !force {
        return Err(HarnessError::Run(format!(
            "{}: already holds a run; use --force to overwrite",
            out.display()
        )));
    }
    let tmp = out.join("trials.csv.tmp");
    let mut file =
        std::fs::File::create(&tmp).map_err(|e| HarnessError::io(&tmp, "creating", e))?;
    file.write_all(&csv_header())
        .map_err(|e| HarnessError::io(&tmp, "writing", e))?;
    let mut tally: Option<Tally> = None;
    let mut wall = 0.0;
    let mut ordered: Vec<&(RunSettings, Summary, PathBuf)> = shards.iter().collect();
    ordered.sort_by_key(|(s, _, _)| s.shard.map(|x| x.index));
    for (s, sum, d) in ordered {
        let range = s.shard.expect("checked").range(s.trials);
        let path = d.join("trials.csv");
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
            .map_err(|e| HarnessError::io(&tmp, "writing", e))?;
        let mut recount = Tally::new(0);
        for r in &rows {
            recount.add(r);
        }
        let t = sum.tally();
        if recount
            .outcomes
            .iter()
            .any(|(k, v)| t.outcomes.get(k) != Some(v))
        {
            return Err(HarnessError::Run(format!(
                "{}: summary.json does not match its trials.csv",
                d.display()
            )));
        }
        match &mut tally {
            None => tally = Some(t),
            Some(all) => all.merge(&t),
        }
        wall += sum.wall_seconds;
    }
    file.sync_all()
        .map_err(|e| HarnessError::io(&tmp, "syncing", e))?;
    std::fs::rename(&tmp, &csv_path).map_err(|e| HarnessError::io(&csv_path, "renaming", e))?;
    let tally = tally.expect("at least one shard");
    let mut summary = shards[0].1.clone();
    summary.shard = None;
    summary.set_tally(&tally);
    summary.complete = tally.trials == base.trials;
    summary.wall_seconds = wall;
    summary.trials_per_second = if wall > 0.0 {
        tally.trials as f64 / wall
    } else {
        0.0
    };
    write_json_atomic(&out.join("run.json"), &base)?;
    write_json_atomic(&out.join("summary.json"), &summary)?;
    Ok(summary)
}
