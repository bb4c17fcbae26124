//! The `trials.csv` format: its header line, its rows, and reading it back under the
//! torn-tail rule (only whole, newline-terminated rows count; a torn last line is ignored).
//!
//! The header comes from [`TrialRecord`]'s field names, so a file whose header differs is
//! refused as written by another harness version.

use std::path::Path;

use crate::error::{HarnessError, Result};
use crate::run::record::TrialRecord;

/// The CSV header line of `trials.csv`, with its newline.
pub fn csv_header() -> Vec<u8> {
    let mut w = ::csv::Writer::from_writer(Vec::new());
    // Serialize a dummy record only to get the header from the struct's field names.
    let mut rec = crate::run::record::base_record(
        0,
        0,
        &crate::grasp::sampling::Cylinder {
            center: nalgebra::Point3::origin(),
            axis: nalgebra::Vector3::z_axis(),
            radius: 0.0,
            height: 0.0,
            mass: 0.0,
            held: false,
        },
        &crate::grasp::candidates::SweepResult {
            accepted: None,
            tried: 0,
            rejections: [0; 5],
            log: Vec::new(),
        },
    );
    rec.unstable_reason = None;
    w.serialize(&rec).expect("in-memory CSV");
    let bytes = w.into_inner().expect("in-memory CSV");
    let end = bytes.iter().position(|b| *b == b'\n').expect("header line") + 1;
    bytes[..end].to_vec()
}

/// Serialises records as CSV rows (no header), each ending in a newline.
pub fn csv_rows(records: &[TrialRecord]) -> Vec<u8> {
    let mut w = ::csv::WriterBuilder::new()
        .has_headers(false)
        .from_writer(Vec::new());
    for r in records {
        w.serialize(r).expect("in-memory CSV");
    }
    w.into_inner().expect("in-memory CSV")
}

/// Reads the complete rows of a `trials.csv`, returning the records and the byte length
/// of the whole rows, header included (a torn last line is excluded).
///
/// Refuses a file whose header is not [`csv_header`] and a whole row that does not parse.
pub fn read_rows(path: &Path) -> Result<(Vec<TrialRecord>, u64)> {
    let bytes = crate::read::bytes(path, crate::read::TABLE_LIMIT, "tables")
        .map_err(|e| HarnessError::io(path, "reading", e))?;
    let whole = whole_len(&bytes);
    check_header(path, &bytes[..whole])?;
    Ok((parse_rows(path, &bytes[..whole], true, 0)?, whole as u64))
}

/// The length of the whole (newline-terminated) lines of `bytes`.
pub fn whole_len(bytes: &[u8]) -> usize {
    bytes.iter().rposition(|b| *b == b'\n').map_or(0, |p| p + 1)
}

/// Refuses `bytes` (of the file `path`) unless they start with [`csv_header`].
pub fn check_header(path: &Path, bytes: &[u8]) -> Result<()> {
    let header = csv_header();
    if bytes.len() < header.len() || bytes[..header.len()] != header[..] {
        return Err(HarnessError::corrupt(
            path,
            "not a trials.csv of this harness version (header differs)",
        ));
    }
    Ok(())
}

/// Parses whole rows `bytes` of the file `path` (after a header line if `header`); errors
/// number rows from `first_row + 1`.
pub fn parse_rows(
    path: &Path,
    bytes: &[u8],
    header: bool,
    first_row: usize,
) -> Result<Vec<TrialRecord>> {
    let mut rdr = ::csv::ReaderBuilder::new()
        .has_headers(header)
        .from_reader(bytes);
    let mut out = Vec::new();
    for (i, r) in rdr.deserialize::<TrialRecord>().enumerate() {
        out.push(
            r.map_err(|e| HarnessError::corrupt(path, format!("row {}: {e}", first_row + i + 1)))?,
        );
    }
    Ok(out)
}
