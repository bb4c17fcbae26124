//! `grasp-harness robot`: the report of both scenes' robots (chain, DOF, gripper, widths,
//! skipped pairs), and problems as one `problem:` line each with exit 2, never a panic.

mod common;

use common::{harness, scene, stderr, stdout};

/// Runs `robot` on a scene with overrides.
fn robot(scene_file: &str, set: &[&str]) -> std::process::Output {
    let path = scene(scene_file);
    let mut args = vec!["robot", "--scene", path.to_str().unwrap()];
    for s in set {
        args.extend(["--set", s]);
    }
    harness(&args)
}

/// The width in mm on the `pads:` line after `label` (e.g. "open width").
fn width_mm(out: &str, label: &str) -> f64 {
    let line = out
        .lines()
        .find(|l| l.starts_with("pads:"))
        .expect("pads line");
    let rest = &line[line.find(label).expect(label) + label.len()..];
    rest.split_whitespace().next().unwrap().parse().unwrap()
}

/// The rows of the followers table: (name, multiplier, offset).
fn followers(out: &str) -> Vec<(String, f64, f64)> {
    out.lines()
        .skip_while(|l| !l.starts_with("followers"))
        .skip(2)
        .take_while(|l| l.starts_with("  "))
        .map(|l| {
            let c: Vec<&str> = l.split_whitespace().collect();
            (
                c[0].to_string(),
                c[2].parse().unwrap(),
                c[3].parse().unwrap(),
            )
        })
        .collect()
}

/// Asserts exit 2 with exactly one `problem:` line containing every needle, and no panic.
fn assert_one_problem(o: &std::process::Output, needles: &[&str]) {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(2), "exit code; stderr: {err}");
    assert!(!err.contains("panicked"), "panic: {err}");
    let lines: Vec<&str> = err.lines().filter(|l| !l.trim().is_empty()).collect();
    assert_eq!(lines.len(), 1, "expected one problem line: {err}");
    assert!(lines[0].starts_with("problem: "), "{err}");
    for n in needles {
        assert!(lines[0].contains(n), "problem lacks `{n}`: {err}");
    }
}

/// The default scene's TCP moved to the suggestion of `robot` (SPEC §1's TCP is 1 mm too
/// shallow for its largest cylinders, a problem of its own): tests of other problems use it.
const DEEP_TCP: &str = "robot.tcp_offset=[0.0,0.0,0.1074]";

#[test]
fn default_scene_report() {
    let o = robot("default.toml", &[]);
    let out = stdout(&o);
    // SPEC §1's TCP: radii above 34 mm meet the palm (and are no_candidate in every run).
    assert_one_problem(&o, &["the TCP is too shallow", "radius above 34.0 mm"]);
    let o = robot("default.toml", &[DEEP_TCP]);
    assert_eq!(o.status.code(), Some(0), "{}{out}", stderr(&o));
    assert!(stderr(&o).is_empty(), "{}", stderr(&o));
    for i in 1..=7 {
        let row = out
            .lines()
            .find(|l| l.trim_start().starts_with(&format!("arm {i} ")))
            .unwrap_or_else(|| panic!("arm joint {i}: {out}"));
        assert!(row.contains(&format!("panda_joint{i}")), "{row}");
        assert!(row.contains("revolute") && row.contains("deg"), "{row}");
    }
    assert!(out.contains("DOF: 7\n"), "{out}");
    assert!(out.contains("gripper drive: `panda_finger_joint1` prismatic"));
    let f = followers(&out);
    assert_eq!(f, vec![("panda_finger_joint2".to_string(), 1.0, 0.0)]);
    assert!((width_mm(&out, "open width") - 80.0).abs() <= 1.0, "{out}");
    assert!(width_mm(&out, "closed width").abs() <= 1.0, "{out}");
    assert!(out.contains("home TCP: position (0.3069, 0, 0.4853) m, z-axis (0, 0, -1)"));
    assert!(out.contains("total: 92 shapes"), "{out}");
}

#[test]
fn ur5e_2f85_report() {
    if common::shared().is_none() {
        return;
    }
    let o = robot("ur5e-2f85.toml", &[]);
    let out = stdout(&o);
    assert_eq!(o.status.code(), Some(0), "{}{out}", stderr(&o));
    assert!(out.contains("DOF: 6\n"), "{out}");
    assert!(!out.contains("arm 7"), "{out}");
    assert!(out.contains("gripper drive: `gripper_finger_joint` revolute"));
    let f = followers(&out);
    assert_eq!(f.len(), 5, "{out}");
    assert!(f
        .iter()
        .all(|(_, m, o)| (*m == 1.0 || *m == -1.0) && *o == 0.0));
    assert_eq!(f.iter().filter(|(_, m, _)| *m == -1.0).count(), 2, "{out}");
    assert!((width_mm(&out, "open width") - 86.0).abs() <= 2.0, "{out}");
    let skipped: usize = out
        .lines()
        .find(|l| l.starts_with("self-collision:"))
        .and_then(|l| l.split("; ").nth(1)?.split(' ').next()?.parse().ok())
        .expect("self-collision line");
    assert!(skipped > 0, "{out}");
    assert!(out.contains("  gripper_left_inner_finger_pad  gripper_right_inner_finger_pad\n"));
}

#[test]
fn tcp_far_outside_the_pads_is_a_problem() {
    let o = robot("default.toml", &["robot.tcp_offset=[0.0,0.0,0.5]"]);
    assert_one_problem(&o, &["TCP is not between the pads", "robot.tcp_offset"]);
    assert!(stdout(&o).contains("DOF: 7"), "the report is still printed");
}

#[test]
fn home_in_self_collision_is_a_problem() {
    let o = robot(
        "default.toml",
        &["robot.home=[0.0,0.0,0.0,-3.07,0.0,0.0,0.0]", DEEP_TCP],
    );
    assert_one_problem(
        &o,
        &["home is in self-collision", "`panda_link1`-`panda_hand`"],
    );
}

#[test]
fn home_outside_the_limits_is_the_loaders_message() {
    let home = "robot.home=[0.0,-0.785,0.0,0.5,0.0,1.571,0.785]";
    let o = robot("default.toml", &[home]);
    assert_one_problem(&o, &["robot.home[3] = 0.5 is outside joint `panda_joint4`"]);
    assert!(stdout(&o).is_empty(), "{}", stdout(&o));
}

#[test]
fn a_cylinder_wider_than_the_opening_is_a_problem() {
    let o = robot("default.toml", &["cylinder.radius.max=0.045"]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("problem: cylinder.radius.max: a cylinder of radius 0.045 (diameter 0.090 m) does not fit the open gripper"), "{err}");
    // ... and its depth is more than any TCP on the pads can give.
    assert!(
        err.contains("problem: the TCP is too shallow")
            && err.contains("no TCP on the pad faces clears it"),
        "{err}"
    );
}

#[test]
fn load_errors_stay_errors() {
    let o = robot("default.toml", &["gripper.drive_joint=nope"]);
    common::assert_bad_input(&o, &["gripper.drive_joint", "nope"]);
}
