//! Guards issue 24's read-back class for sweeps: a finished sweep's `sweep.json` edited
//! (reference past the last point, an empty or missing value list, a shard index past its
//! count, a shard count of 1e12, 1e12 trials) gives one line naming the file and field in
//! `report` and `merge` — no panic, no abort on a huge allocation; a failed sweep merge
//! leaves `--out` as it was, so the re-merge works; merging a shard another process still
//! runs (a real second `grasp-harness`) says it is in use, and an unfinished one says so;
//! so does merging a run shard still being written.

mod common;
use common::*;

use std::path::Path;
use std::process::{Command, Stdio};

const KIN: [&str; 5] = ["--trials", "4", "--mode", "kinematic", "--quiet"];
const VARY: [&str; 2] = ["--vary", "cylinder.friction=0.4,0.6"];

fn sweep(d: &Path, out: &str, extra: &[&str]) {
    let mut a = vec!["sweep", VARY[0], VARY[1], "--out", out];
    a.extend_from_slice(&KIN);
    a.extend_from_slice(extra);
    assert_ok(&harness_in(d, &a));
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        let dest = to.join(e.file_name());
        if e.path().is_dir() {
            copy_dir(&e.path(), &dest);
        } else {
            std::fs::copy(e.path(), dest).unwrap();
        }
    }
}

/// A copy `to` of the sweep folder `from` with `edit` applied to its `sweep.json`.
fn edited(d: &Path, from: &str, to: &str, edit: impl Fn(&mut serde_json::Value)) {
    copy_dir(&d.join(from), &d.join(to));
    let p = d.join(to).join("sweep.json");
    let mut v: serde_json::Value = serde_json::from_slice(&std::fs::read(&p).unwrap()).unwrap();
    edit(&mut v);
    std::fs::write(&p, serde_json::to_vec(&v).unwrap()).unwrap();
}

#[test]
fn an_edited_sweep_json_is_one_line_in_report_and_merge() {
    let t = scenes_copy();
    let d = t.path();
    sweep(d, "s", &[]);
    sweep(d, "sh0", &["--shard", "0/2"]);
    sweep(d, "sh1", &["--shard", "1/2"]);
    let big = 1_000_000_000_000u64;
    edited(d, "s", "e1", |v| v["reference"] = 99.into());
    edited(d, "s", "e2", |v| {
        v["vary"][0]["values"] = serde_json::json!([])
    });
    edited(d, "s", "e3", |v| v["vary"] = serde_json::json!([]));
    edited(d, "s", "e4", |v| {
        v["vary"][0]["values"] = serde_json::json!(["0.4", "4e-1"])
    });
    edited(d, "s", "e5", |v| v["trials"] = big.into());
    for (dir, needles) in [
        (
            "e1",
            [
                "e1/sweep.json",
                "reference: 99 is past the last of the 2 points",
            ],
        ),
        ("e2", ["e2/sweep.json", "vary[0].values: 0 values"]),
        ("e3", ["e3/sweep.json", "vary: no varied field"]),
        ("e4", ["e4/sweep.json", "value `4e-1` is given twice"]),
        ("e5", ["e5", "holds another run than value 0"]),
    ] {
        assert_bad_input(&harness_in(d, &["report", dir]), &needles);
    }
    edited(d, "sh1", "x1", |v| {
        v["shard"] = serde_json::json!({"index": 5, "count": 2})
    });
    edited(d, "sh1", "x2", |v| {
        v["shard"] = serde_json::json!({"index": 1, "count": big})
    });
    edited(d, "sh0", "x3", |v| {
        v["shard"] = serde_json::json!({"index": 0, "count": big});
        v["trials"] = big.into();
    });
    edited(d, "sh0", "x4", |v| v["reference"] = 7.into());
    for (shards, needles) in [
        (
            ["sh0", "x1"],
            ["x1/sweep.json", "shard: 5/2 of a 4-trial sweep"],
        ),
        (["sh0", "x2"], ["x2/sweep.json", "shard: 1/1000000000000"]),
        (
            ["x3", "sh1"],
            ["sh1", "another sweep (trials 1000000000000 vs 4)"],
        ),
        (
            ["x4", "sh1"],
            ["x4/sweep.json", "reference: 7 is past the last"],
        ),
    ] {
        let o = harness_in(d, &["merge", "--out", "m", shards[0], shards[1]]);
        assert_bad_input(&o, &needles);
        assert!(!d.join("m/sweep.json").exists() && !d.join("m/values").exists());
    }
}

#[test]
fn a_failed_sweep_merge_leaves_no_partial_out_and_the_re_merge_works() {
    let t = scenes_copy();
    let d = t.path();
    sweep(d, "s", &[]);
    sweep(d, "sh0", &["--shard", "0/2"]);
    sweep(d, "sh1", &["--shard", "1/2"]);
    copy_dir(&d.join("sh1"), &d.join("bad"));
    // The second value's rows lose their last line: value 0 merges, value 1 fails.
    let csv = d.join("bad/values/001_friction=0.6/trials.csv");
    let text = std::fs::read_to_string(&csv).unwrap();
    let cut = text.trim_end().rfind('\n').unwrap() + 1;
    std::fs::write(&csv, &text[..cut]).unwrap();
    let o = harness_in(d, &["merge", "--out", "m", "sh0", "bad"]);
    assert_bad_input(&o, &["001_friction=0.6/trials.csv"]);
    let left: Vec<_> = std::fs::read_dir(d.join("m"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n != ".lock")
        .collect();
    assert!(left.is_empty(), "partial merge left {left:?}");
    let temps: Vec<_> = std::fs::read_dir(d)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains(".merge-"))
        .collect();
    assert!(temps.is_empty(), "temporary folders left: {temps:?}");
    assert_ok(&harness_in(d, &["merge", "--out", "m", "sh0", "sh1"]));
    // The merged table is the unsharded sweep's, byte for byte.
    assert_eq!(
        std::fs::read(d.join("m/sweep.csv")).unwrap(),
        std::fs::read(d.join("s/sweep.csv")).unwrap()
    );
    // --force over the merged sweep works too (everything replaced in place).
    assert_ok(&harness_in(
        d,
        &["merge", "--out", "m", "--force", "sh0", "sh1"],
    ));
}

#[test]
fn merging_a_shard_that_still_runs_or_is_unfinished_says_so() {
    let t = scenes_copy();
    let d = t.path();
    sweep(d, "sh0", &["--shard", "0/2"]);
    // A real second process: the other shard of a dynamic sweep, one thread, many trials.
    let exe = env!("CARGO_BIN_EXE_grasp-harness");
    let mut child = Command::new(exe)
        .args([
            "sweep",
            VARY[0],
            VARY[1],
            "--trials",
            "2000",
            "--threads",
            "1",
        ])
        .args(["--shard", "1/2", "--out", "run1", "--quiet"])
        .current_dir(d)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let started = std::time::Instant::now();
    while !d.join("run1/values").is_dir() {
        assert!(started.elapsed().as_secs() < 60, "the shard did not start");
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    let o = harness_in(d, &["merge", "--out", "m", "sh0", "run1"]);
    let still = child.try_wait().unwrap().is_none();
    // Interrupt it (SIGINT: it writes its finished trials and exits).
    let _ = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status();
    child.wait().unwrap();
    assert!(still, "the shard finished before the merge ran");
    assert_bad_input(&o, &["run1: in use by another grasp-harness process"]);
    let o = harness_in(d, &["merge", "--out", "m", "sh0", "run1"]);
    assert_bad_input(&o, &["run1: is not a finished shard (sweep.csv missing)"]);
    assert!(!stderr(&o).contains("No such file"), "{}", stderr(&o));
}

#[test]
fn merging_a_run_shard_that_still_runs_says_it_is_in_use() {
    let t = scenes_copy();
    let d = t.path();
    let mut a = vec!["run", "--shard", "0/2", "--out", "a"];
    a.extend_from_slice(&KIN);
    assert_ok(&harness_in(d, &a));
    let exe = env!("CARGO_BIN_EXE_grasp-harness");
    let mut child = Command::new(exe)
        .args([
            "run",
            "--trials",
            "2000",
            "--threads",
            "1",
            "--shard",
            "1/2",
        ])
        .args(["--out", "b", "--quiet"])
        .current_dir(d)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let started = std::time::Instant::now();
    while !d.join("b/run.json").is_file() {
        assert!(started.elapsed().as_secs() < 60, "the shard did not start");
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    let o = harness_in(d, &["merge", "--out", "m", "a", "b"]);
    let still = child.try_wait().unwrap().is_none();
    let _ = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status();
    child.wait().unwrap();
    assert!(still, "the shard finished before the merge ran");
    assert_bad_input(&o, &["b: in use by another grasp-harness process"]);
    assert!(!d.join("m/trials.csv").exists());
}
