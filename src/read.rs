//! Bounded file reads: every file the harness reads whole goes through here, so a huge file,
//! `/dev/zero` or `/dev/urandom` gives an error at once instead of filling the memory.
//!
//! The size is checked twice: before reading (the file's metadata, for regular files) and
//! while reading (at most `limit + 1` bytes are taken, for devices, pipes and files that grow).

use std::io::Read;
use std::path::Path;

/// The most a text file may hold: scenes and their `extends` parents, URDF, SRDF, `run.json`,
/// `summary.json`, `progress.json`, a baseline, `sweep.json` (64 MiB).
pub const TEXT_LIMIT: u64 = 64 << 20;
/// The most a mesh file (STL, OBJ) or another input file digested for `run.json` may hold
/// (512 MiB: a 1M-triangle binary STL is 50 MB, ASCII about 250 MB).
pub const MESH_LIMIT: u64 = 512 << 20;
/// The most a table read whole (`trials.csv`, `sweep.csv`) may hold (4 GiB, about 20 million
/// trials).
pub const TABLE_LIMIT: u64 = 4 << 30;

/// A size in the unit a user reads best: `64 MiB`, `4 GiB`.
fn size(limit: u64) -> String {
    if limit >= 1 << 30 && limit.is_multiple_of(1 << 30) {
        format!("{} GiB", limit >> 30)
    } else {
        format!("{} MiB", limit >> 20)
    }
}

fn too_large(limit: u64, what: &str) -> std::io::Error {
    std::io::Error::new(
        std::io::ErrorKind::InvalidData,
        format!(
            "larger than the {} limit for {what} (or not a regular file that ends)",
            size(limit)
        ),
    )
}

/// Reads at most `limit` bytes of `path`; a larger file (or one that does not end) is an
/// `InvalidData` error naming the limit and `what` the file is (e.g. "text files").
pub fn bytes(path: &Path, limit: u64, what: &str) -> std::io::Result<Vec<u8>> {
    let file = std::fs::File::open(path)?;
    let meta = file.metadata()?;
    if meta.is_dir() {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            "is a folder, not a file",
        ));
    }
    if meta.is_file() && meta.len() > limit {
        return Err(too_large(limit, what));
    }
    let mut out = Vec::with_capacity(if meta.is_file() {
        meta.len() as usize
    } else {
        0
    });
    file.take(limit + 1).read_to_end(&mut out)?;
    if out.len() as u64 > limit {
        return Err(too_large(limit, what));
    }
    Ok(out)
}

/// Reads a UTF-8 text file of at most [`TEXT_LIMIT`] bytes.
pub fn text(path: &Path) -> std::io::Result<String> {
    let b = bytes(path, TEXT_LIMIT, "text files")?;
    String::from_utf8(b).map_err(|_| {
        std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            "stream did not contain valid UTF-8",
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dev_zero_is_refused_at_the_limit() {
        let e = bytes(Path::new("/dev/zero"), 1 << 20, "tests").unwrap_err();
        assert!(e.to_string().contains("1 MiB limit for tests"), "{e}");
    }

    #[test]
    fn a_regular_file_over_the_limit_is_refused_before_reading() {
        let dir = std::env::temp_dir().join(format!("read-limit-{}", std::process::id()));
        std::fs::write(&dir, vec![b'a'; 2 << 20]).unwrap();
        assert!(bytes(&dir, 1 << 20, "tests").is_err());
        assert_eq!(bytes(&dir, 2 << 20, "tests").unwrap().len(), 2 << 20);
        std::fs::remove_file(&dir).unwrap();
    }
}
