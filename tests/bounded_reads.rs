//! Every file the harness reads has a size limit, checked before reading (a regular file's
//! size) and while reading (a device or pipe that never ends): `/dev/zero` or `/dev/urandom`
//! as a scene, a baseline or a run's `run.json` gives a one-line error at once, not gigabytes
//! of memory.

mod common;
use common::*;

use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

/// Runs the harness, killing it (and failing) if it has not ended within 20 s.
fn harness_within(args: &[&str]) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_grasp-harness"))
        .args(args)
        .current_dir(repo())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("run grasp-harness");
    let start = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > Duration::from_secs(20) {
            child.kill().unwrap();
            child.wait().unwrap();
            panic!(
                "`grasp-harness {}` still running after 20 s",
                args.join(" ")
            );
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    child.wait_with_output().unwrap()
}

#[test]
fn dev_zero_as_a_scene() {
    let o = harness_within(&["run", "--scene", "/dev/zero", "--trials", "1", "--quiet"]);
    assert_bad_input(&o, &["/dev/zero", "64 MiB limit"]);
}

#[test]
fn dev_urandom_as_a_scene() {
    let o = harness_within(&["run", "--scene", "/dev/urandom", "--trials", "1", "--quiet"]);
    assert_bad_input(&o, &["/dev/urandom", "64 MiB limit"]);
}

#[test]
fn dev_zero_as_a_scene_parent() {
    let d = tempfile::tempdir().unwrap();
    let s = write(
        d.path(),
        "child.toml",
        "extends = \"/dev/zero\"\nname = \"child\"\n",
    );
    let o = harness_within(&["run", "--scene", s.to_str().unwrap(), "--quiet"]);
    assert_bad_input(&o, &["/dev/zero", "64 MiB limit"]);
}

#[test]
fn dev_zero_as_a_baseline() {
    let o = harness_within(&["check", "--baseline", "/dev/zero"]);
    assert_bad_input(&o, &["/dev/zero", "64 MiB limit"]);
}

#[test]
fn a_huge_regular_scene_is_refused_before_it_is_read() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join("huge.toml");
    let f = std::fs::File::create(&p).unwrap();
    f.set_len(100 << 30).unwrap(); // sparse: 100 GiB of zeros on no disk
    let o = harness_within(&["run", "--scene", p.to_str().unwrap(), "--quiet"]);
    assert_bad_input(&o, &["huge.toml", "64 MiB limit"]);
}

#[test]
fn run_json_a_symlink_to_dev_zero() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("run");
    let o = run_two_kinematic(&scene("default.toml"), &out, &[]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let run_json = out.join("run.json");
    std::fs::remove_file(&run_json).unwrap();
    std::os::unix::fs::symlink("/dev/zero", &run_json).unwrap();
    let dir = out.to_str().unwrap();
    let o = harness_within(&["replay", "--run", dir, "--trial", "0"]);
    assert_bad_input(&o, &["run.json", "64 MiB limit"]);
    let o = harness_within(&["report", dir]);
    assert_bad_input(&o, &["run.json"]);
}

#[test]
fn progress_json_a_symlink_to_dev_zero_on_resume() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("run");
    let o = run_two_kinematic(&scene("default.toml"), &out, &[]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let p = out.join("progress.json");
    std::fs::remove_file(&p).unwrap();
    std::os::unix::fs::symlink("/dev/zero", &p).unwrap();
    let o = run_two_kinematic(&scene("default.toml"), &out, &["--resume"]);
    assert_bad_input(&o, &["progress.json", "64 MiB limit"]);
}
