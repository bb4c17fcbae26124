//! `progress.json`: how many rows of `trials.csv` were written and the SHA-256 of those
//! kept bytes (header included), updated atomically after every appended chunk, so a
//! resume, merge or check can tell whole, unedited rows from anything else.

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

/// The recorded extent and digest of `trials.csv` (the contents of `progress.json`).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Kept {
    /// Data rows (header not counted).
    pub rows: u64,
    /// Bytes of the header and those rows.
    pub bytes: u64,
    /// SHA-256 of those bytes, lowercase hex.
    pub sha256: String,
}

/// A running SHA-256 over the bytes of `trials.csv` as they are written.
#[derive(Clone)]
pub struct RowsDigest {
    hasher: Sha256,
    rows: u64,
    bytes: u64,
}

impl RowsDigest {
    /// The digest of `bytes` holding `rows` rows (after the header).
    pub fn of(bytes: &[u8], rows: u64) -> Self {
        let mut d = RowsDigest {
            hasher: Sha256::new(),
            rows: 0,
            bytes: 0,
        };
        d.add(bytes, rows);
        d
    }

    /// Adds `bytes` holding `rows` more rows.
    pub fn add(&mut self, bytes: &[u8], rows: u64) {
        self.hasher.update(bytes);
        self.rows += rows;
        self.bytes += bytes.len() as u64;
    }

    /// What to record.
    pub fn kept(&self) -> Kept {
        Kept {
            rows: self.rows,
            bytes: self.bytes,
            sha256: hex(&self.hasher.clone().finalize()),
        }
    }
}

/// SHA-256 of `bytes`, lowercase hex.
pub fn sha256_hex(bytes: &[u8]) -> String {
    hex(&Sha256::digest(bytes))
}

fn hex(d: &[u8]) -> String {
    d.iter().map(|b| format!("{b:02x}")).collect()
}
