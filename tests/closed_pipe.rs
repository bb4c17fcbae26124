//! A closed stdout (`grasp-harness … | head -1`) is neither a panic nor a lost exit code:
//! run, merge and check finish, and check's verdict still sets the exit status. An
//! interrupted `check` says it has no verdict (it has no `--resume`).

mod common;
use common::*;

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Runs the binary with its stdout a pipe whose reading end is closed at once.
fn with_closed_stdout(args: &[&str]) -> (Option<i32>, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_grasp-harness"))
        .args(args)
        .current_dir(repo())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start grasp-harness");
    drop(child.stdout.take());
    let o = child.wait_with_output().unwrap();
    (
        o.status.code(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

fn no_panic(err: &str) {
    assert!(
        !err.contains("panicked") && !err.contains("Broken pipe"),
        "stderr: {err}"
    );
}

#[test]
fn run_and_merge_finish_with_stdout_closed() {
    let d = tempfile::tempdir().unwrap();
    let out = |n: &str| d.path().join(n).to_str().unwrap().to_string();
    for (i, shard) in ["0/2", "1/2"].iter().enumerate() {
        let dir = out(&format!("s{i}"));
        let (code, err) = with_closed_stdout(&[
            "run",
            "--mode",
            "kinematic",
            "--trials",
            "40",
            "--quiet",
            "--shard",
            shard,
            "--out",
            &dir,
        ]);
        assert_eq!(code, Some(0), "{err}");
        no_panic(&err);
    }
    let (code, err) = with_closed_stdout(&["merge", "--out", &out("all"), &out("s0"), &out("s1")]);
    assert_eq!(code, Some(0), "{err}");
    no_panic(&err);
}

#[test]
fn check_keeps_its_exit_code_with_stdout_closed() {
    let d = tempfile::tempdir().unwrap();
    let base = repo().join("results/baseline.json");
    let base = base.to_str().unwrap();
    let ok_out = d.path().join("ok");
    let (code, err) = with_closed_stdout(&[
        "check",
        "--baseline",
        base,
        "--mode",
        "kinematic",
        "--quiet",
        "--out",
        ok_out.to_str().unwrap(),
    ]);
    assert_eq!(code, Some(0), "{err}");
    no_panic(&err);
    // A 5 cm clearance margin rejects most candidates: a regression, exit 1.
    let bad_out = d.path().join("bad");
    let (code, err) = with_closed_stdout(&[
        "check",
        "--baseline",
        base,
        "--mode",
        "kinematic",
        "--quiet",
        "--set",
        "acceptance.margin=0.05",
        "--out",
        bad_out.to_str().unwrap(),
    ]);
    assert_eq!(code, Some(1), "{err}");
    no_panic(&err);
}

#[test]
fn an_interrupted_check_has_no_verdict_and_no_resume_advice() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("check");
    let base = repo().join("results/baseline.json");
    let child = Command::new(env!("CARGO_BIN_EXE_grasp-harness"))
        .args([
            "check",
            "--baseline",
            base.to_str().unwrap(),
            "--scene",
            "scenes/default.toml",
            "--mode",
            "dynamic",
            "--quiet",
        ])
        .args(["--threads", "1", "--out", out.to_str().unwrap()])
        .current_dir(repo())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let csv = out.join("trials.csv");
    let start = Instant::now();
    while std::fs::read_to_string(&csv).map_or(0, |t| t.lines().count()) < 3 {
        assert!(
            start.elapsed() < Duration::from_secs(120),
            "no rows appeared"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    let st = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(st.success());
    let o = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(130), "{err}");
    assert!(err.contains("no verdict"), "{err}");
    assert!(!err.contains("--resume"), "{err}");
}
