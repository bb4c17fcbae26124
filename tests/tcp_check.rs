//! `grasp-harness robot` checks the TCP against the seed's grasp frame: the pads must close
//! along TCP y with TCP z out of the gripper (a TCP turned 90° or 180° is a problem naming
//! the `robot.tcp_rpy` that fixes it), and the palm must lie farther from the cylinder's axis
//! than `cylinder.radius.max + acceptance.margin` (a TCP 1 cm short of the pads' middle is a
//! problem naming the `robot.tcp_offset` that clears it). For the Panda, the UR5e + 2F-85 and
//! a 2F-85 mounted turned 90° under a flange TCP, the suggested TCP it prints, pasted into
//! the scene, passes `robot` and runs.

mod common;
use common::*;

use std::path::{Path, PathBuf};

/// `robot` on `scene` with `set` overrides: (exit code, stdout, problem lines).
fn robot(scene: &Path, set: &[&str]) -> (Option<i32>, String, Vec<String>) {
    let mut args = vec!["robot", "--scene", scene.to_str().unwrap()];
    for s in set {
        args.extend(["--set", s]);
    }
    let o = harness(&args);
    let err = stderr(&o);
    assert!(
        !err.contains("panicked") && !err.contains("error:"),
        "{err}"
    );
    let problems = err
        .lines()
        .filter_map(|l| l.strip_prefix("problem: "))
        .map(String::from)
        .collect();
    (o.status.code(), stdout(&o), problems)
}

/// The suggested `tcp_offset = [...]` and `tcp_rpy = [...]` lines of a report.
fn suggestion(out: &str) -> [String; 2] {
    let mut lines = out.lines().skip_while(|l| !l.starts_with("suggested TCP"));
    lines.next().expect("a suggested TCP section");
    let offset = lines.next().unwrap().trim().to_string();
    let rpy = lines.next().unwrap().trim().to_string();
    assert!(offset.starts_with("tcp_offset = ["), "{out}");
    assert!(rpy.starts_with("tcp_rpy = ["), "{out}");
    [offset, rpy]
}

/// A scene in `dir` that extends `parent` with `robot_lines` (and `gripper_lines`) set.
fn variant(
    dir: &Path,
    name: &str,
    parent: &Path,
    robot_lines: &[String],
    gripper: &str,
) -> PathBuf {
    let text = format!(
        "extends = \"{}\"\nname = \"{name}\"\n[robot]\n{}\n{gripper}",
        parent.display(),
        robot_lines.join("\n")
    );
    write(dir, &format!("{name}.toml"), &text)
}

/// The problem of `problems` containing `needle`, which must be there.
fn problem<'a>(problems: &'a [String], needle: &str) -> &'a str {
    problems
        .iter()
        .find(|p| p.contains(needle))
        .unwrap_or_else(|| panic!("no problem with `{needle}`: {problems:?}"))
}

/// The offset along TCP z of the pad-face midpoint (the suggestion before moving out).
fn face_midpoint_z(out: &str) -> f64 {
    let [offset, _] = suggestion(out);
    let moved: f64 = out
        .lines()
        .find(|l| l.starts_with("suggested TCP"))
        .and_then(|l| l.split("moved out ").nth(1))
        .and_then(|r| r.split(' ').next())
        .map_or(0.0, |mm| mm.parse::<f64>().unwrap() / 1000.0);
    let z: f64 = offset
        .trim_end_matches(']')
        .rsplit(", ")
        .next()
        .unwrap()
        .parse()
        .unwrap();
    z - moved
}

/// Pastes the suggestion of `scene`'s report into a variant scene: `robot` finds no problem
/// and kinematic trials succeed.
fn suggestion_passes(dir: &Path, name: &str, scene: &Path, gripper: &str, out: &str) {
    let lines = suggestion(out);
    let fixed = variant(dir, name, scene, &lines, gripper);
    let (code, out, problems) = robot(&fixed, &[]);
    assert_eq!(code, Some(0), "{problems:?}\n{out}");
    let runs = dir.join(format!("{name}-run"));
    let o = harness(&[
        "run",
        "--quiet",
        "--mode",
        "kinematic",
        "--trials",
        "20",
        "--scene",
        fixed.to_str().unwrap(),
        "--out",
        runs.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(runs.join("summary.json")).unwrap()).unwrap();
    let ok = summary["successes"].as_u64().unwrap();
    assert!(
        ok >= 12,
        "{name}: {ok} of 20 reachable with the suggested TCP"
    );
}

#[test]
fn panda_shallow_and_turned_tcps_are_problems_and_the_suggestion_passes() {
    let d = tempfile::tempdir().unwrap();
    let default = scene("default.toml");
    // As shipped, SPEC §1's TCP (panda_grasptarget) is 39 mm from the palm: radii above
    // 34 mm meet it, which is why every one of them is `no_candidate` in a run.
    let (code, out, problems) = robot(&default, &[]);
    assert_eq!(code, Some(2));
    let p = problem(&problems, "the TCP is too shallow");
    assert!(
        p.contains("`panda_hand` is 39.0 mm") && p.contains("radius above 34.0 mm"),
        "{p}"
    );
    assert!(p.contains("robot.tcp_offset = [0.0, 0.0, 0.107"), "{p}");
    let mid = face_midpoint_z(&out);
    assert!((mid - 0.105).abs() < 0.001, "pad-face midpoint {mid}");
    // 1 cm short of the pads' middle.
    let short = format!("robot.tcp_offset=[0.0,0.0,{}]", mid - 0.01);
    let (code, _, problems) = robot(&default, &[&short]);
    assert_eq!(code, Some(2));
    let p = problem(&problems, "the TCP is too shallow");
    assert!(p.contains("radius above 2"), "{p}");
    // Turned 90 degrees about z, then 180 degrees about x.
    for (name, rpy) in [
        ("z90", "[0.0, 0.0, 1.5707963267948966]"),
        ("x180", "[3.141592653589793, 0.0, 0.0]"),
    ] {
        let turned = variant(d.path(), name, &default, &[format!("tcp_rpy = {rpy}")], "");
        let (code, out, problems) = robot(&turned, &[]);
        assert_eq!(code, Some(2), "{out}");
        let p = problem(&problems, "the TCP is turned");
        assert!(p.contains("set robot.tcp_rpy = [0.0, 0.0, 0.0]"), "{p}");
        assert_eq!(problems.len(), 1, "{problems:?}");
        suggestion_passes(d.path(), &format!("{name}-fixed"), &turned, "", &out);
    }
    suggestion_passes(d.path(), "panda-fixed", &default, "", &out);
}

#[test]
fn ur5e_2f85_shallow_and_turned_tcps_are_problems_and_the_suggestion_passes() {
    if shared().is_none() {
        return;
    }
    let d = tempfile::tempdir().unwrap();
    let ur = scene("ur5e-2f85.toml");
    let (code, out, problems) = robot(&ur, &[]);
    assert_eq!(code, Some(0), "{problems:?}");
    let mid = face_midpoint_z(&out);
    let short = format!("robot.tcp_offset=[0.0,0.0,{}]", mid - 0.01);
    let (code, _, problems) = robot(&ur, &[&short]);
    assert_eq!(code, Some(2));
    let p = problem(&problems, "the TCP is too shallow");
    assert!(p.contains("clears it"), "{p}");
    // The 2F-85 closes along its own x: without the scene's 90 degree yaw the TCP is turned.
    let (code, out, problems) = robot(&ur, &["robot.tcp_rpy=[0.0,0.0,0.0]"]);
    assert_eq!(code, Some(2));
    let p = problem(&problems, "the TCP is turned");
    assert!(
        p.contains("the pads close along TCP x (90 deg from TCP y)"),
        "{p}"
    );
    assert!(p.contains("1.5707963267948966]"), "{p}");
    suggestion_passes(d.path(), "ur-fixed", &ur, "", &out);
}

#[test]
fn a_gripper_mounted_turned_under_a_flange_tcp_is_found_and_fixed() {
    if shared().is_none() {
        return;
    }
    let d = tempfile::tempdir().unwrap();
    let ur = scene("ur5e-2f85.toml");
    // The KUKA-style mistake: the TCP on the arm's flange (tool0) with the gripper's yaw, but
    // the gripper mounted turned 90 degrees on that flange.
    let robot_lines = [
        "tcp_link = \"tool0\"".to_string(),
        "tcp_rpy = [0.0, 0.0, 1.5707963267948966]".to_string(),
    ];
    let mount = "[gripper]\nmount_rpy = [0.0, 0.0, 1.5707963267948966]\n";
    let turned = variant(d.path(), "mounted", &ur, &robot_lines, mount);
    let (code, out, problems) = robot(&turned, &[]);
    assert_eq!(code, Some(2), "{out}");
    let p = problem(&problems, "the TCP is turned");
    assert!(p.contains("the pads close along TCP x"), "{p}");
    suggestion_passes(d.path(), "mounted-fixed", &turned, mount, &out);
}
