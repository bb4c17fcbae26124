//! Numbers that would mean nothing are refused with one line naming the field, exit 2:
//! robustness tugs too short, too long or too far to run as named, a `<mimic>` that drives
//! a follower outside its own limits, baseline counts past their bound, a `report` of a run
//! folder whose `run.json` or rows were edited, and a `pose` whose numbers overflow.

mod common;
use common::*;

use std::path::Path;

fn run_set(sets: &[&str]) -> std::process::Output {
    let d = tempfile::tempdir().unwrap();
    let mut extra = vec!["--set", "robustness.enabled=true"];
    extra.extend(sets.iter().flat_map(|s| ["--set", *s]));
    run_two_kinematic(&scene("default.toml"), &d.path().join("out"), &extra)
}

fn robot_set(sets: &[&str]) -> std::process::Output {
    let mut args = vec!["robot", "--scene", "scenes/default.toml"];
    args.extend(["--set", "robustness.enabled=true"]);
    args.extend(sets.iter().flat_map(|s| ["--set", *s]));
    harness(&args)
}

#[test]
fn a_tug_of_a_nanosecond_is_refused() {
    let o = run_set(&["robustness.move_time=1e-9"]);
    assert_bad_input(&o, &["robustness.move_time", "0.02..=2"]);
    let o = robot_set(&["robustness.move_time=1e-9"]);
    assert_bad_input(&o, &["robustness.move_time"]);
}

#[test]
fn a_tug_of_thirty_years_is_refused() {
    let o = run_set(&["robustness.move_time=1e9"]);
    assert_bad_input(&o, &["robustness.move_time"]);
    let o = robot_set(&["robustness.move_time=1e9"]);
    assert_bad_input(&o, &["robustness.move_time"]);
}

#[test]
fn an_acceleration_no_arm_can_tug_is_refused() {
    let o = run_set(&["robustness.accelerations=[1e9]"]);
    assert_bad_input(&o, &["robustness.accelerations[0]", "at most 1000"]);
    // 100 m/s² for 0.25 s is a 1.08 m tug: refused, naming the distance.
    let o = run_set(&["robustness.accelerations=[5.0, 100.0]"]);
    assert_bad_input(&o, &["robustness.accelerations[1]", "1.083 m"]);
    let o = robot_set(&["robustness.accelerations=[1e9]"]);
    assert_bad_input(&o, &["robustness.accelerations[0]"]);
}

#[test]
fn a_tug_shorter_than_ten_physics_steps_is_refused() {
    let o = run_set(&["robustness.move_time=0.03", "physics.dt=0.005"]);
    assert_bad_input(&o, &["robustness.move_time", "physics steps"]);
}

/// The default scene with its URDF's `<mimic>` line replaced by `mimic`.
fn scene_with_mimic(dir: &Path, mimic: &str) -> std::path::PathBuf {
    let urdf = std::fs::read_to_string(scene("panda.urdf")).unwrap();
    let old = r#"<mimic joint="panda_finger_joint1" multiplier="1" offset="0"/>"#;
    assert!(urdf.contains(old));
    write(dir, "panda.urdf", &urdf.replace(old, mimic));
    let text = std::fs::read_to_string(scene("default.toml")).unwrap();
    write(dir, "scene.toml", &text)
}

#[test]
fn an_absurd_mimic_offset_or_multiplier_is_refused_naming_the_joint() {
    for m in [
        r#"<mimic joint="panda_finger_joint1" multiplier="1" offset="1e30"/>"#,
        r#"<mimic joint="panda_finger_joint1" multiplier="1e30" offset="0"/>"#,
        r#"<mimic joint="panda_finger_joint1" multiplier="-1" offset="0"/>"#,
    ] {
        let d = tempfile::tempdir().unwrap();
        let s = scene_with_mimic(d.path(), m);
        let o = run_two_kinematic(&s, &d.path().join("out"), &[]);
        assert_bad_input(
            &o,
            &["panda_finger_joint2", "<mimic>", "outside its own limits"],
        );
        let o = harness(&["robot", "--scene", s.to_str().unwrap()]);
        assert_bad_input(&o, &["panda_finger_joint2", "outside its own limits"]);
    }
    // A follower inside its limits over the drive's range still loads.
    let d = tempfile::tempdir().unwrap();
    let s = scene_with_mimic(
        d.path(),
        r#"<mimic joint="panda_finger_joint1" multiplier="0.5" offset="0.01"/>"#,
    );
    let o = run_two_kinematic(&s, &d.path().join("out"), &[]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
}

#[test]
fn baseline_counts_past_their_bound_are_refused() {
    let d = tempfile::tempdir().unwrap();
    let b = d.path().join("baseline.json");
    let out = d.path().join("base");
    let o = harness(&[
        "check",
        "--baseline",
        b.to_str().unwrap(),
        "--write",
        "--mode",
        "kinematic",
        "--trials",
        "20",
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let text = std::fs::read_to_string(&b).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    let e = &mut v["entries"][0];
    let huge = u64::MAX - 1;
    e["trials"] = huge.into();
    e["trial_range"] = serde_json::json!([0, huge]);
    e["successes"] = huge.into();
    std::fs::write(&b, serde_json::to_string_pretty(&v).unwrap()).unwrap();
    let o = harness(&[
        "check",
        "--baseline",
        b.to_str().unwrap(),
        "--run",
        out.to_str().unwrap(),
    ]);
    assert_bad_input(&o, &["baseline.json", "`trials`", "at most 1000000000"]);
}

/// A finished 2-trial kinematic run in `dir/run`.
fn finished_run(dir: &Path) -> std::path::PathBuf {
    let out = dir.join("run");
    let o = run_two_kinematic(&scene("default.toml"), &out, &[]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    out
}

#[test]
fn report_of_a_run_json_edited_to_zero_trials() {
    let d = tempfile::tempdir().unwrap();
    let run = finished_run(d.path());
    let p = run.join("run.json");
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&p).unwrap()).unwrap();
    v["trials"] = 0.into();
    std::fs::write(&p, serde_json::to_string(&v).unwrap()).unwrap();
    let html = d.path().join("r.html");
    let o = harness(&[
        "report",
        run.to_str().unwrap(),
        "--out",
        html.to_str().unwrap(),
    ]);
    assert_bad_input(&o, &["trials.csv", "more rows than the 0 trials"]);
    assert!(!html.exists());
}

#[test]
fn report_of_reversed_rows() {
    let d = tempfile::tempdir().unwrap();
    let run = finished_run(d.path());
    let p = run.join("trials.csv");
    let text = std::fs::read_to_string(&p).unwrap();
    let mut lines: Vec<&str> = text.lines().collect();
    lines[1..].reverse();
    std::fs::write(&p, lines.join("\n") + "\n").unwrap();
    let html = d.path().join("r.html");
    let o = harness(&[
        "report",
        run.to_str().unwrap(),
        "--out",
        html.to_str().unwrap(),
    ]);
    assert_bad_input(&o, &["trials.csv", "SHA-256"]);
}

#[test]
fn report_of_a_complete_summary_with_rows_cut() {
    let d = tempfile::tempdir().unwrap();
    let run = finished_run(d.path());
    // Rows and digest of a run cut to its first trial, summary still "complete".
    let p = run.join("trials.csv");
    let text = std::fs::read_to_string(&p).unwrap();
    let kept: String = text.lines().take(2).map(|l| format!("{l}\n")).collect();
    std::fs::write(&p, &kept).unwrap();
    let prog = run.join("progress.json");
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&prog).unwrap()).unwrap();
    v["rows"] = 1.into();
    v["bytes"] = kept.len().into();
    v["sha256"] = grasp_harness::run::progress::sha256_hex(kept.as_bytes()).into();
    std::fs::write(&prog, serde_json::to_string(&v).unwrap()).unwrap();
    let html = d.path().join("r.html");
    let o = harness(&[
        "report",
        run.to_str().unwrap(),
        "--out",
        html.to_str().unwrap(),
    ]);
    assert_bad_input(&o, &["trials.csv", "incomplete: 1 of 2"]);
}

#[test]
fn pose_far_away_is_refused_instead_of_nulls() {
    let o = harness(&[
        "pose",
        "--center",
        "1e308,1e308,0",
        "--axis",
        "0,0,1",
        "--standoff",
        "0.1",
    ]);
    assert_bad_input(&o, &["--center", "1e6"]);
    let o = harness(&[
        "pose",
        "--center",
        "0.5,0,0",
        "--axis",
        "0,0,1",
        "--standoff",
        "1e308",
    ]);
    assert_bad_input(&o, &["--standoff", "1e6"]);
    let o = harness(&[
        "pose",
        "--center",
        "1e5,-1e5,0.1",
        "--axis",
        "0,0,1",
        "--standoff",
        "0.1",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(!stdout(&o).contains("null"), "{}", stdout(&o));
}
