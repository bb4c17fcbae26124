//! A second robot as its vendors ship it: the UR5e arm and the Robotiq 2F-85 gripper
//! (../shared/robots, two URDFs, a <mimic> linkage) run kinematic and dynamic trials from
//! scenes/ur5e-2f85.toml alone; successes are real lifts between both pads; runs are
//! deterministic across thread counts and replay exactly. Plus one test per robot mistake:
//! each is one `error:` line naming the field, exit 2.

mod common;
use common::*;

use std::path::Path;

use grasp_harness::robot::model::RobotModel;
use grasp_harness::robot::urdf::parse_urdf;

const UR: &str = "ur5e-2f85.toml";

fn run(scene_file: &str, out: &Path, extra: &[&str]) -> std::process::Output {
    let s = scene(scene_file);
    let mut args = vec!["run", "--quiet", "--scene", s.to_str().unwrap()];
    args.extend(["--out", out.to_str().unwrap()]);
    args.extend(extra);
    harness(&args)
}

/// (outcome, contacts_after_hold, lift_dz, finger_gap_after_hold, radius) of every row.
fn rows(dir: &Path) -> Vec<(String, String, String, String, f64)> {
    let mut r = csv::Reader::from_path(dir.join("trials.csv")).unwrap();
    let h = r.headers().unwrap().clone();
    let col = |n: &str| h.iter().position(|x| x == n).unwrap();
    let (o, c, l, g, rad) = (
        col("outcome"),
        col("contacts_after_hold"),
        col("lift_dz"),
        col("finger_gap_after_hold"),
        col("radius"),
    );
    r.records()
        .map(|x| {
            let x = x.unwrap();
            (
                x[o].to_string(),
                x[c].to_string(),
                x[l].to_string(),
                x[g].to_string(),
                x[rad].parse().unwrap(),
            )
        })
        .collect()
}

#[test]
fn ur5e_with_2f85_runs_kinematic_trials() {
    if shared().is_none() {
        return;
    }
    let d = tempfile::tempdir().unwrap();
    let o = run(UR, d.path(), &["--mode", "kinematic", "--trials", "60"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let rows = rows(d.path());
    assert_eq!(rows.len(), 60);
    let ok = rows.iter().filter(|r| r.0 == "success").count();
    assert!(ok >= 40, "only {ok} of 60 reachable");
}

#[test]
fn ur5e_with_2f85_lifts_between_both_pads_deterministically() {
    if shared().is_none() {
        return;
    }
    let d = tempfile::tempdir().unwrap();
    let (one, two) = (d.path().join("t1"), d.path().join("t2"));
    let o = run(UR, &one, &["--trials", "8", "--threads", "1"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let o = run(UR, &two, &["--trials", "8", "--threads", "2"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let a = std::fs::read(one.join("trials.csv")).unwrap();
    assert_eq!(
        a,
        std::fs::read(two.join("trials.csv")).unwrap(),
        "thread count changed rows"
    );
    let rows = rows(&one);
    assert!(rows.iter().all(|r| r.0 != "unstable"), "{rows:?}");
    let successes: Vec<_> = rows.iter().filter(|r| r.0 == "success").collect();
    assert!(successes.len() >= 3, "{rows:?}");
    for (_, contacts, lift, gap, radius) in successes {
        assert_eq!(contacts, "2", "both pads touch after the hold");
        assert!(lift.parse::<f64>().unwrap() >= 0.08);
        // The pads hold the cylinder between them: their gap is its diameter, less the
        // contact's sink, and certainly not the open or closed gripper.
        let gap: f64 = gap.parse().unwrap();
        assert!(
            (gap - 2.0 * radius).abs() < 0.004,
            "gap {gap} for radius {radius}"
        );
    }
    let k = rows
        .iter()
        .position(|r| r.0 == "success")
        .unwrap()
        .to_string();
    let o = harness(&["replay", "--run", one.to_str().unwrap(), "--trial", &k]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(
        stdout(&o).contains("replay reproduces the recorded row exactly"),
        "{}",
        stdout(&o)
    );
}

fn run_with(scene_file: &str, sets: &[&str]) -> std::process::Output {
    let d = tempfile::tempdir().unwrap();
    let extra: Vec<&str> = sets.iter().flat_map(|s| ["--set", s]).collect();
    run_two_kinematic(&scene(scene_file), &d.path().join("out"), &extra)
}

#[test]
fn a_missing_mount_link_is_an_error() {
    if shared().is_none() {
        return;
    }
    let o = run_with(UR, &["gripper.mount_link=\"tool9\""]);
    assert_bad_input(&o, &["gripper.mount_link", "tool9", "ur5e.urdf"]);
}

#[test]
fn a_gripper_narrower_than_the_largest_cylinder_is_an_error() {
    if shared().is_none() {
        return;
    }
    // The 2F-85 opens 86 mm between its pads; a 90 mm cylinder cannot fit.
    let o = run_with(UR, &["cylinder.radius.max=0.045"]);
    assert_bad_input(&o, &["cylinder.radius.max", "does not fit", "0.086"]);
    let o = run_with("default.toml", &["cylinder.radius.max=0.041"]);
    assert_bad_input(&o, &["cylinder.radius.max", "does not fit", "0.080"]);
}

#[test]
fn an_arm_with_fewer_than_six_joints_is_an_error() {
    let o = run_with(
        "default.toml",
        &[
            r#"robot.arm_joints=["panda_joint1", "panda_joint2", "panda_joint3", "panda_joint4", "panda_joint5"]"#,
            "robot.home=[0.0, -0.78, 0.0, -2.35, 0.0]",
        ],
    );
    assert_bad_input(&o, &["robot.arm_joints", "at least 6", "got 5"]);
}

#[test]
fn a_pad_link_without_collision_geometry_is_an_error() {
    if shared().is_none() {
        return;
    }
    // The 2F-85's base_link is an empty frame.
    let o = run_with(
        UR,
        &[r#"gripper.pad_links=["left_inner_finger_pad", "base_link"]"#],
    );
    assert_bad_input(
        &o,
        &[
            "gripper.pad_links",
            "gripper_base_link",
            "no collision geometry",
        ],
    );
}

#[test]
fn the_shared_folder_missing_is_a_clear_error() {
    let d = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(scene(UR)).unwrap();
    // The scene extends default.toml, found beside it.
    write(d.path(), "default.toml", &default_scene_text());
    let s = write(d.path(), "ur.toml", &text);
    let o = run_two_kinematic(&s, &d.path().join("out"), &[]);
    assert_bad_input(&o, &["ur5e.urdf", "shared/robots"]);
}

fn load(f2: &str) -> Result<RobotModel, String> {
    let text = format!("<robot name=\"r\">{CHAIN_LINKS}{CHAIN_J2}{f2}</robot>");
    let path = Path::new("/nonexistent/x.urdf");
    let urdf = parse_urdf(&text, path).map_err(|e| e.to_string())?;
    RobotModel::from_urdf(urdf, path, &chain_config(), &chain_gripper()).map_err(|e| e.to_string())
}

fn f2(mimic: &str) -> String {
    format!(
        r#"<joint name="f2" type="prismatic"><parent link="l2"/><child link="l4"/><origin xyz="0 0 0.05"/><axis xyz="0 -1 0"/><limit lower="0" upper="0.04" effort="10" velocity="1"/>{mimic}</joint>"#
    )
}

#[test]
fn a_mimic_of_a_missing_joint_is_an_error() {
    let err = load(&f2(r#"<mimic joint="f9"/>"#)).unwrap_err();
    assert!(
        err.contains("`f2`") && err.contains("f9") && err.contains("names no joint"),
        "{err}"
    );
    assert!(!err.contains('\n'), "{err}");
}

#[test]
fn a_mimic_cycle_is_an_error() {
    // f2 follows f3, f3 follows f2: neither reaches the drive f1.
    let f3 = r#"<link name="l5"/><joint name="f3" type="revolute"><parent link="l2"/><child link="l5"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/><mimic joint="f2"/></joint>"#;
    let err = load(&(f2(r#"<mimic joint="f3"/>"#) + f3)).unwrap_err();
    assert!(err.contains("loops"), "{err}");
}

#[test]
fn mimic_multipliers_and_offsets_hold_in_forward_kinematics() {
    let m = load(&f2(
        r#"<mimic joint="f1" multiplier="-0.5" offset="0.03"/>"#,
    ))
    .unwrap();
    let [pa, pb] = m.gripper.pads;
    for g in [0.0, 0.01, 0.04] {
        let p = m.link_poses(&m.home, g);
        let l2 = p[m.links[pa].parent.unwrap()];
        let a = (l2.inverse() * p[pa]).translation.vector.y;
        let b = (l2.inverse() * p[pb]).translation.vector.y;
        assert!((a - g).abs() < 1e-12, "drive at {g}: {a}");
        assert!(
            (b + (-0.5 * g + 0.03)).abs() < 1e-12,
            "follower at {g}: {b}"
        );
    }
}

#[test]
fn a_pad_that_does_not_move_with_the_drive_is_an_error() {
    // f2 without <mimic> is not part of the gripper: its pad l4 never moves.
    let err = load(&f2("")).unwrap_err();
    assert!(
        err.contains("gripper.pad_links[1]") && err.contains("does not move"),
        "{err}"
    );
}

#[test]
fn a_moved_base_moves_kinematics_and_physics_together() {
    // The Panda 3 cm forward and turned 10 degrees: IK plans in the moved frame and the
    // physics arm stands there too, so trials reach their poses (no `unreached`).
    let d = tempfile::tempdir().unwrap();
    let o = run(
        "default.toml",
        d.path(),
        &[
            "--trials",
            "6",
            "--set",
            "robot.base_xyz=[0.03, 0.0, 0.0]",
            "--set",
            "robot.base_rpy=[0.0, 0.0, 0.1745]",
        ],
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let rows = rows(d.path());
    assert!(
        rows.iter().all(|r| r.0 != "unreached" && r.0 != "unstable"),
        "{rows:?}"
    );
    assert!(rows.iter().any(|r| r.0 == "success"), "{rows:?}");
    let s = grasp_harness::scene::load(&scene("default.toml"), &[]).unwrap();
    let mut moved = s.scene.robot.clone();
    moved.base_xyz = [0.03, 0.0, 0.0];
    let at = |cfg| {
        let m = RobotModel::load(&s.robot_files(), cfg, &s.scene.gripper).unwrap();
        m.tcp_pose(&m.home)
    };
    let shift = at(&moved).translation.vector - at(&s.scene.robot).translation.vector;
    assert!((shift - nalgebra::Vector3::new(0.03, 0.0, 0.0)).norm() < 1e-12);
}

#[test]
fn a_prefix_that_leaves_a_name_clash_is_an_error() {
    if shared().is_none() {
        return;
    }
    // Without a prefix the 2F-85's base_link is also the UR5e's.
    let o = run_with(UR, &["gripper.prefix=\"\""]);
    assert_bad_input(
        &o,
        &["gripper.prefix", "`base_link`", "choose another prefix"],
    );
}
