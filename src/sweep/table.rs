//! `sweep.csv`: one row per value of a finished sweep, counted from each value's verified
//! rows — trials, successes, the rate with its Wilson 95% interval, every outcome — and the
//! value paired trial by trial against the reference value: trials that went
//! success → failure (b) and failure → success (c), and the exact McNemar p-value
//! ([`mcnemar_exact`]).
//!
//! Pairing is sound because every value ran the same trial indices with the same seed, so
//! trial k of each value started from the same trial RNG; the rows are verified against
//! each value's `progress.json` and its trial range before they are paired.

use std::path::Path;

use crate::analysis::stats::{discordant_pairs, mcnemar_exact};
use crate::analysis::stats::{wilson, Z95};
use crate::error::{HarnessError, Result, SweepProblem};
use crate::outcome::Outcome;
use crate::run::files::{read_json, RunFolder};
use crate::run::record::TrialRecord;
use crate::run::settings::RunSettings;
use crate::run::verify::verify_complete;
use crate::sweep::definition::{Point, SweepDef, SWEEP_CSV};

/// One row of `sweep.csv`.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepRow {
    /// The point's index in sweep order.
    pub value: usize,
    /// The value of each varied field.
    pub values: Vec<String>,
    /// The run folder, relative to the sweep folder.
    pub folder: String,
    /// Trials (of the shard, for a sharded sweep).
    pub trials: u64,
    /// Successful trials.
    pub successes: u64,
    /// successes / trials.
    pub rate: f64,
    /// Wilson 95% interval of the rate.
    pub wilson95: [f64; 2],
    /// Trials per outcome, in [`Outcome::ALL`] order.
    pub outcomes: Vec<u64>,
    /// Index of the reference point the pairs are counted against.
    pub reference: usize,
    /// Trials that succeed at the reference and fail here (b).
    pub success_to_failure: u64,
    /// Trials that fail at the reference and succeed here (c).
    pub failure_to_success: u64,
    /// Exact two-sided McNemar p-value of b against c.
    pub mcnemar_p: f64,
}

/// The rows of the finished sweep `def` in `dir`, paired against `def.reference`.
///
/// Refuses a value folder whose `run.json` is not the value's run of this sweep (seed,
/// trials, mode, shard) or whose rows do not verify as exactly its trials.
pub fn build_table(def: &SweepDef, dir: &Path) -> Result<Vec<SweepRow>> {
    let points = def.points();
    let reference = successes_of(def, dir, reference_point(def, &points)?)?.0;
    points
        .iter()
        .map(|p| {
            let (success, outcomes) = successes_of(def, dir, p)?;
            Ok(row(def, dir, p, &reference, &success, outcomes))
        })
        .collect()
}

/// The reference point of `def` among `points` (an error, not a panic, when a definition
/// read back names one past the last: [`SweepDef::verify`] refuses it first).
fn reference_point<'a>(def: &SweepDef, points: &'a [Point]) -> Result<&'a Point> {
    points.get(def.reference).ok_or_else(|| {
        HarnessError::corrupt(
            crate::sweep::definition::SWEEP_JSON,
            format!(
                "reference: {} is past the last of the {} points",
                def.reference,
                points.len()
            ),
        )
    })
}

/// The row of point `p` from its per-trial successes and outcome counts.
fn row(
    def: &SweepDef,
    dir: &Path,
    p: &Point,
    reference: &[bool],
    success: &[bool],
    outcomes: Vec<u64>,
) -> SweepRow {
    let (b, c) = discordant_pairs(reference.iter().copied().zip(success.iter().copied()));
    let trials = success.len() as u64;
    let successes = success.iter().filter(|&&s| s).count() as u64;
    let folder = def.folder_of(dir, p);
    let rel = folder.strip_prefix(dir).unwrap_or(&folder);
    SweepRow {
        value: p.index,
        values: p.values.clone(),
        folder: rel.to_string_lossy().replace('\\', "/"),
        trials,
        successes,
        rate: crate::analysis::stats::rate(successes, trials),
        wilson95: wilson(successes, trials, Z95),
        outcomes,
        reference: def.reference,
        success_to_failure: b,
        failure_to_success: c,
        mcnemar_p: mcnemar_exact(b, c),
    }
}

/// Point `p`'s verified rows, in trial order.
pub fn records_of(def: &SweepDef, dir: &Path, p: &Point) -> Result<Vec<TrialRecord>> {
    let folder = RunFolder::new(&def.folder_of(dir, p));
    let settings: RunSettings = read_json(&folder.run_json)?;
    let ours = settings.seed == def.seed
        && settings.trials == def.trials
        && settings.mode == def.mode
        && settings.shard == def.shard
        && settings.overrides == def.overrides_of(p);
    if !ours {
        return Err(HarnessError::Sweep {
            dir: folder.dir.clone(),
            problem: SweepProblem::ForeignValue {
                index: p.index,
                point: def.label(p),
            },
        });
    }
    Ok(verify_complete(&folder, def.seed, def.range())?.records)
}

/// Point `p`'s verified rows as success per trial (in trial order) and outcome counts.
fn successes_of(def: &SweepDef, dir: &Path, p: &Point) -> Result<(Vec<bool>, Vec<u64>)> {
    let mut outcomes = vec![0u64; Outcome::ALL.len()];
    let success = records_of(def, dir, p)?
        .iter()
        .map(|r| {
            let i = Outcome::ALL
                .iter()
                .position(|&o| o == r.outcome)
                .unwrap_or(0);
            outcomes[i] += 1;
            r.outcome == Outcome::Success
        })
        .collect();
    Ok((success, outcomes))
}

/// A trial whose outcome at a value differs from the reference value's.
#[derive(Debug, Clone, PartialEq)]
pub struct ChangedTrial {
    /// The value (point index).
    pub value: usize,
    /// The trial.
    pub trial: u64,
    /// Its outcome at the reference value.
    pub reference_outcome: Outcome,
    /// Its outcome at this value.
    pub outcome: Outcome,
}

/// For every value but the reference, its first `limit` trials whose outcome differs from
/// the reference value's, in value then trial order.
pub fn changed_trials(def: &SweepDef, dir: &Path, limit: usize) -> Result<Vec<ChangedTrial>> {
    let points = def.points();
    let reference = records_of(def, dir, reference_point(def, &points)?)?;
    let mut out = Vec::new();
    for p in points.iter().filter(|p| p.index != def.reference) {
        let rows = records_of(def, dir, p)?;
        let changed = reference
            .iter()
            .zip(&rows)
            .filter(|(a, b)| a.outcome != b.outcome)
            .take(limit)
            .map(|(a, b)| ChangedTrial {
                value: p.index,
                trial: b.trial,
                reference_outcome: a.outcome,
                outcome: b.outcome,
            });
        out.extend(changed);
    }
    Ok(out)
}

/// The header of `sweep.csv`: `value`, the varied fields' paths, `folder`, `trials`,
/// `successes`, `rate`, `wilson95_low`, `wilson95_high`, one column per outcome,
/// `reference`, `success_to_failure`, `failure_to_success`, `mcnemar_p`.
pub fn header(def: &SweepDef) -> Vec<String> {
    let mut h = vec!["value".to_string()];
    h.extend(def.vary.iter().map(|v| v.field.clone()));
    h.extend(
        [
            "folder",
            "trials",
            "successes",
            "rate",
            "wilson95_low",
            "wilson95_high",
        ]
        .map(String::from),
    );
    h.extend(Outcome::ALL.iter().map(|o| o.as_str().to_string()));
    h.extend(
        [
            "reference",
            "success_to_failure",
            "failure_to_success",
            "mcnemar_p",
        ]
        .map(String::from),
    );
    h
}

/// The CSV fields of `r`, in [`header`] order; fractions in the shortest text that reads
/// back exactly (`0.8`, `1.0`, `1.368e-48`).
fn fields(r: &SweepRow) -> Vec<String> {
    let mut f = vec![r.value.to_string()];
    f.extend(r.values.iter().cloned());
    f.push(r.folder.clone());
    f.extend([r.trials, r.successes].map(|n| n.to_string()));
    f.extend([r.rate, r.wilson95[0], r.wilson95[1]].map(|x| format!("{x:?}")));
    f.extend(r.outcomes.iter().map(u64::to_string));
    f.push(r.reference.to_string());
    f.extend([r.success_to_failure, r.failure_to_success].map(|n| n.to_string()));
    f.push(format!("{:?}", r.mcnemar_p));
    f
}

/// `sweep.csv` as bytes.
pub fn csv_bytes(def: &SweepDef, rows: &[SweepRow]) -> Vec<u8> {
    let mut w = ::csv::Writer::from_writer(Vec::new());
    w.write_record(header(def)).expect("in-memory CSV");
    for r in rows {
        w.write_record(fields(r)).expect("in-memory CSV");
    }
    w.into_inner().expect("in-memory CSV")
}

/// Writes `sweep.csv` into `dir` atomically (a temporary file, then renamed).
pub fn write_csv(def: &SweepDef, dir: &Path, rows: &[SweepRow]) -> Result<()> {
    let path = dir.join(SWEEP_CSV);
    let tmp = crate::run::files::temp_path(&path);
    std::fs::write(&tmp, csv_bytes(def, rows))
        .and_then(|_| std::fs::rename(&tmp, &path))
        .map_err(|e| {
            let _ = std::fs::remove_file(&tmp);
            HarnessError::io(&path, "writing", e)
        })
}
