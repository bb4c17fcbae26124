//! Guards "merge verifies rows": each shard's rows must verify as exactly its trial range
//! (digest, indices, seed, count), the merged summary is recounted from rows (not summed
//! from shard summary.json), absurd shard counts and thread counts are refused without
//! allocating, --out may not be an input, and a failed merge leaves --out as it was.

mod common;
use common::*;

use std::path::{Path, PathBuf};

fn shards(d: &Path) -> Vec<PathBuf> {
    (0..3)
        .map(|i| {
            let s = d.join(format!("s{i}"));
            let sh = format!("{i}/3");
            let o = harness(&[
                "--mode",
                "kinematic",
                "--trials",
                "90",
                "--quiet",
                "--shard",
                &sh,
                "--out",
                s.to_str().unwrap(),
            ]);
            assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
            s
        })
        .collect()
}

fn merge(out: &Path, dirs: &[PathBuf], extra: &[&str]) -> std::process::Output {
    let mut a = vec!["merge", "--out", out.to_str().unwrap()];
    a.extend_from_slice(extra);
    a.extend(dirs.iter().map(|p| p.to_str().unwrap()));
    harness(&a)
}

fn json(p: &Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(p).unwrap()).unwrap()
}

#[test]
fn merge_recounts_rows_and_refuses_tampered_shards() {
    let d = tempfile::tempdir().unwrap();
    let s = shards(d.path());
    let good = d.path().join("good");
    assert_eq!(merge(&good, &s, &[]).status.code(), Some(0));
    // An edited shard summary.json does not change the merged counts.
    let sum = s[1].join("summary.json");
    let t = std::fs::read_to_string(&sum).unwrap();
    std::fs::write(&sum, t.replace("\"successes\": ", "\"successes\": 7")).unwrap();
    let again = d.path().join("again");
    assert_eq!(merge(&again, &s, &[]).status.code(), Some(0));
    let (a, b) = (
        json(&good.join("summary.json")),
        json(&again.join("summary.json")),
    );
    assert_eq!(a["successes"], b["successes"]);
    assert_eq!(a["outcomes"], b["outcomes"]);
    // --out among the inputs.
    assert_bad_input(&merge(&s[0], &s, &[]), &["shard folders"]);
    // An edited shard row: refused, and --out (holding a run, --force) is left as it was.
    let csv = s[2].join("trials.csv");
    let rows = std::fs::read_to_string(&csv).unwrap();
    std::fs::write(&csv, rows.replacen("\n61,", "\n62,", 1)).unwrap();
    let before = std::fs::read(good.join("trials.csv")).unwrap();
    assert_bad_input(&merge(&good, &s, &["--force"]), &["s2", "trials.csv"]);
    assert_eq!(before, std::fs::read(good.join("trials.csv")).unwrap());
    let names: Vec<String> = std::fs::read_dir(&good)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert!(!names.iter().any(|n| n.ends_with(".tmp")), "{names:?}");
    std::fs::write(&csv, rows).unwrap();
    // A forged shard count of 10^12: an error, not an allocation.
    for dir in &s {
        let rj = dir.join("run.json");
        let t = std::fs::read_to_string(&rj).unwrap();
        std::fs::write(&rj, t.replace("\"count\": 3", "\"count\": 1000000000000")).unwrap();
    }
    assert_bad_input(&merge(&d.path().join("huge"), &s, &[]), &["run.json"]);
}

#[test]
fn shard_and_thread_counts_are_bounded() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("x");
    let o = out.to_str().unwrap();
    let base = [
        "--mode",
        "kinematic",
        "--trials",
        "10",
        "--quiet",
        "--out",
        o,
    ];
    let with = |extra: &[&str]| harness(&[&base[..], extra].concat());
    assert_bad_input(
        &with(&["--shard", "0/1000000000000"]),
        &["--shard", "N <= trials"],
    );
    assert_bad_input(&with(&["--shard", "3/11"]), &["--shard"]);
    assert_bad_input(&with(&["--threads", "5000"]), &["--threads", "1024"]);
    assert_bad_input(&with(&["--threads", "0"]), &["--threads"]);
    assert_eq!(with(&["--shard", "9/10"]).status.code(), Some(0));
}
