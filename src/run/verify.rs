//! Verifies the rows of a run folder's `trials.csv` against `progress.json` and the run
//! they claim to be: the recorded prefix hashes to the recorded SHA-256, and every row is
//! trial `start + i` of this run's seed, no more than the run (or shard) has. The one check
//! used by `--resume`, `merge` and `check`.

use std::ops::Range;

use crate::error::{HarnessError, Result};
use crate::run::csv::{check_header, parse_rows, whole_len};
use crate::run::files::{read_json, RunFolder};
use crate::run::progress::{sha256_hex, Kept};
use crate::run::record::TrialRecord;

/// The rows of a `trials.csv` that passed [`verify_rows`].
pub struct VerifiedRows {
    /// The rows covered by the recorded digest, in trial order.
    pub records: Vec<TrialRecord>,
    /// Their bytes, header included (what the digest covers).
    pub bytes: Vec<u8>,
    /// Whole rows after them, in sequence but not covered by the digest (written before a
    /// kill could record them); a resume cuts and recomputes them.
    pub unrecorded: usize,
    /// Whether any byte (unrecorded rows or a torn line) follows the digest-covered rows.
    pub trailing: bool,
}

/// Verifies the `trials.csv` of `folder` as rows of trials `range` of a run with `seed`.
/// Every refusal is one line naming `trials.csv` and what is wrong.
pub fn verify_rows(folder: &RunFolder, seed: u64, range: Range<u64>) -> Result<VerifiedRows> {
    let csv = &folder.csv;
    let bad = |what: String| HarnessError::corrupt(csv, what);
    let kept: Kept = read_json(&folder.progress_json).map_err(|e| {
        bad(format!(
            "cannot be verified: no readable {} ({e})",
            folder.progress_json.display()
        ))
    })?;
    let mut bytes = crate::read::bytes(csv, crate::read::TABLE_LIMIT, "tables")
        .map_err(|e| HarnessError::io(csv, "reading", e))?;
    let whole = whole_len(&bytes);
    check_header(csv, &bytes[..whole])?;
    let len = usize::try_from(kept.bytes).unwrap_or(usize::MAX);
    if len > whole {
        return Err(bad(format!(
            "holds fewer bytes than the {} rows recorded in progress.json (rows lost or file cut)",
            kept.rows
        )));
    }
    if sha256_hex(&bytes[..len]) != kept.sha256 {
        return Err(bad(format!(
            "its first {} rows do not match the SHA-256 recorded in progress.json (rows edited, reordered or replaced)",
            kept.rows
        )));
    }
    let records = parse_rows(csv, &bytes[..len], true, 0)?;
    if records.len() as u64 != kept.rows {
        return Err(bad(format!(
            "holds {} rows where progress.json records {}",
            records.len(),
            kept.rows
        )));
    }
    let tail = parse_rows(csv, &bytes[len..whole], false, records.len())?;
    check_sequence(records.iter().chain(&tail), seed, range).map_err(bad)?;
    let trailing = bytes.len() > len;
    bytes.truncate(len);
    Ok(VerifiedRows {
        records,
        bytes,
        unrecorded: tail.len(),
        trailing,
    })
}

/// Verifies that `folder` holds exactly the rows of trials `range` (see [`verify_rows`]),
/// all recorded and nothing after them; returns them.
pub fn verify_complete(folder: &RunFolder, seed: u64, range: Range<u64>) -> Result<VerifiedRows> {
    let want = range.end - range.start;
    let v = verify_rows(folder, seed, range)?;
    let bad = |what: String| HarnessError::corrupt(&folder.csv, what);
    if v.trailing {
        return Err(bad(format!(
            "{} rows (or a torn line) after the {} recorded in progress.json: an interrupted run; finish it with --resume",
            v.unrecorded,
            v.records.len()
        )));
    }
    if (v.records.len() as u64) < want {
        return Err(bad(format!(
            "incomplete: {} of {want} trials; finish it with --resume",
            v.records.len()
        )));
    }
    Ok(v)
}

/// Checks that `rows` are trials `range.start, range.start + 1, …` of `seed`, at most all of
/// `range`; the error says which row is wrong and how.
fn check_sequence<'a>(
    rows: impl Iterator<Item = &'a TrialRecord>,
    seed: u64,
    range: Range<u64>,
) -> std::result::Result<(), String> {
    let want = range.end - range.start;
    let mut n = 0u64;
    for r in rows {
        let expected = range.start + n;
        n += 1;
        if n > want {
            return Err(format!(
                "holds more rows than the {want} trials {}..{} of this run (row {n} is trial {})",
                range.start, range.end, r.trial
            ));
        }
        if r.trial != expected {
            return Err(format!(
                "row {n} is trial {}, expected trial {expected}: rows are not the trials of this run in order",
                r.trial
            ));
        }
        if r.seed != seed {
            return Err(format!(
                "row {n} (trial {}) has seed {}, but this run's seed is {seed}: rows of another run",
                r.trial, r.seed
            ));
        }
    }
    Ok(())
}
