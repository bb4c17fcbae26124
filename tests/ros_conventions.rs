//! ROS users' files and names: an unknown link or joint names the nearest ones ("did you
//! mean"), a `.xacro` file is a one-line error with the `xacro` command to run,
//! `package://` also searches `ROS_PACKAGE_PATH`, `home_deg`, and `robot.srdf` (its
//! `disable_collisions` pairs skipped and listed, its `group_state` poses as `home`).
//! Broken or ROS-style copies of the robots are written at test time into temp folders.

mod common;
use common::*;

/// `robot` on `scene` with `set` overrides.
fn robot(scene: &std::path::Path, set: &[&str]) -> std::process::Output {
    let mut args = vec!["robot", "--scene", scene.to_str().unwrap()];
    for s in set {
        args.extend(["--set", s]);
    }
    harness(&args)
}

#[test]
fn an_unknown_name_says_did_you_mean_and_lists_the_names() {
    let o = robot(&scene("default.toml"), &["robot.tcp_link=hand"]);
    assert_bad_input(
        &o,
        &[
            "robot.tcp_link: no link `hand` in the URDF; did you mean `panda_hand`?",
            "(it has 11 links: panda_link0,",
        ],
    );
    let o = robot(
        &scene("default.toml"),
        &["gripper.pad_links=[\"left_finger\",\"panda_rightfinger\"]"],
    );
    assert_bad_input(
        &o,
        &["no link `left_finger`", "did you mean `panda_leftfinger`?"],
    );
    let o = robot(
        &scene("default.toml"),
        &["gripper.drive_joint=finger_joint1"],
    );
    assert_bad_input(&o, &["did you mean `panda_finger_joint1`?"]);
    if shared().is_none() {
        return;
    }
    let ur = scene("ur5e-2f85.toml");
    let joints = "robot.arm_joints=[\"shoulder_pan_joint\",\"shoulder_lift_joint\",\"elbow_joint\",\"wrist_1_joint\",\"wrist_2_joint\",\"wrist3_joint\"]";
    let o = robot(&ur, &[joints]);
    // 22 joints: the first 12 listed, then how many more.
    assert_bad_input(
        &o,
        &[
            "no joint `wrist3_joint`",
            "did you mean `wrist_3_joint`?",
            "it has 22 joints:",
            "… and 10 more)",
        ],
    );
    // The gripper's links carry the prefix: the words in another order are found.
    let o = robot(&ur, &["robot.tcp_link=base_link_gripper"]);
    assert_bad_input(&o, &["did you mean `gripper_base_link`?"]);
    let o = robot(&ur, &["gripper.mount_link=flange0"]);
    assert_bad_input(
        &o,
        &["gripper.mount_link: no link `flange0` in the arm URDF; did you mean `flange`?"],
    );
}

/// A scene in `dir` extending the repository's default scene, its `[robot]` replaced by
/// `robot` (which names its own `urdf`) when given, else `extra` merged into it.
fn panda_scene(dir: &std::path::Path, name: &str, robot: &str) -> std::path::PathBuf {
    let text = format!(
        "extends = \"{}\"\nname = \"{name}\"\n[robot]\n{robot}\n",
        scene("default.toml").display()
    );
    write(dir, &format!("{name}.toml"), &text)
}

/// The default scene's robot section with `urdf` and `home_line` (one of `home = ...`,
/// `home_deg = ...`) and any `extra` lines.
fn panda_robot(urdf: &std::path::Path, home_line: &str, extra: &str) -> String {
    format!(
        "urdf = \"{}\"\narm_joints = [\"panda_joint1\", \"panda_joint2\", \"panda_joint3\", \"panda_joint4\", \"panda_joint5\", \"panda_joint6\", \"panda_joint7\"]\ntcp_link = \"panda_hand\"\ntcp_offset = [0.0, 0.0, 0.105]\n{home_line}\n{extra}",
        urdf.display()
    )
}

const DEFAULT_HOME: &str = "home = [0.0, -0.7853981633974483, 0.0, -2.356194490192345, 0.0, 1.5707963267948966, 0.7853981633974483]";

/// The `home TCP:` line of a report.
fn home_tcp(out: &str) -> String {
    out.lines()
        .find(|l| l.starts_with("home TCP:"))
        .unwrap_or_else(|| panic!("no home TCP line: {out}"))
        .to_string()
}

#[test]
fn a_xacro_file_is_one_line_with_the_command_to_run() {
    let d = tempfile::tempdir().unwrap();
    let urdf = std::fs::read_to_string(scene("panda.urdf")).unwrap();
    let xacro = urdf.replacen(
        "<robot name=\"panda\"",
        "<robot xmlns:xacro=\"http://www.ros.org/wiki/xacro\" name=\"panda\"><xacro:arg name=\"hand\" default=\"true\"/",
        1,
    );
    assert_ne!(xacro, urdf, "the Panda's root element");
    // By its name, and by its markup under a .urdf name.
    for file in ["panda.urdf.xacro", "macro.urdf"] {
        let x = write(d.path(), file, &xacro);
        let s = panda_scene(d.path(), "x", &panda_robot(&x, DEFAULT_HOME, ""));
        let o = robot(&s, &[]);
        let out = d.path().join(if file == "macro.urdf" {
            "macro.urdf"
        } else {
            "panda.urdf"
        });
        assert_bad_input(
            &o,
            &[
                "this is a xacro file (ROS macros), not a plain URDF",
                &format!("`xacro {} > {}`", x.display(), out.display()),
                "robot.urdf or gripper.urdf",
            ],
        );
    }
    // An SRDF too.
    let x = write(
        d.path(),
        "panda.srdf.xacro",
        "<robot xmlns:xacro=\"http://www.ros.org/wiki/xacro\"/>",
    );
    let s = panda_scene(
        d.path(),
        "y",
        &panda_robot(
            &scene("panda.urdf"),
            DEFAULT_HOME,
            &format!("srdf = \"{}\"", x.display()),
        ),
    );
    assert_bad_input(
        &robot(&s, &[]),
        &["robot.srdf: this is a xacro file", "panda.srdf`"],
    );
}

#[test]
fn home_deg_is_home_in_degrees() {
    let d = tempfile::tempdir().unwrap();
    let deg = panda_scene(
        d.path(),
        "deg",
        &panda_robot(
            &scene("panda.urdf"),
            "home_deg = [0, -45, 0, -135, 0, 90, 45]",
            "",
        ),
    );
    let a = stdout(&robot(&scene("default.toml"), &[]));
    let b = stdout(&robot(&deg, &[]));
    assert_eq!(home_tcp(&a), home_tcp(&b));
    assert!(b.contains("-2.3562 rad (-135 deg)"), "{b}");
    // Both is an error, and so is a value outside the limits, named in degrees.
    let both = panda_scene(
        d.path(),
        "both",
        &panda_robot(
            &scene("panda.urdf"),
            DEFAULT_HOME,
            "home_deg = [0, -45, 0, -135, 0, 90, 45]",
        ),
    );
    assert_bad_input(
        &robot(&both, &[]),
        &["robot.home and robot.home_deg: give one of them"],
    );
    let out = panda_scene(
        d.path(),
        "out",
        &panda_robot(
            &scene("panda.urdf"),
            "home_deg = [0, -45, 0, 30, 0, 90, 45]",
            "",
        ),
    );
    let o = robot(&out, &[]);
    let err = stderr(&o);
    assert!(
        err.contains("robot.home[3] = 0.5235") && err.contains("(robot.home_deg[3] = 30)"),
        "{err}"
    );
    // A child scene giving home_deg replaces its parent's home.
    let child = write(
        d.path(),
        "child.toml",
        &format!(
            "extends = \"{}\"\nname = \"child\"\n[robot]\nhome_deg = [0, -45, 0, -135, 0, 90, 45]\n",
            scene("default.toml").display()
        ),
    );
    assert_eq!(home_tcp(&stdout(&robot(&child, &[]))), home_tcp(&a));
}

/// `robot` with `ROS_PACKAGE_PATH` set to `ros` (or removed).
fn robot_env(scene: &std::path::Path, ros: Option<&std::path::Path>) -> std::process::Output {
    let mut c = std::process::Command::new(env!("CARGO_BIN_EXE_grasp-harness"));
    c.args(["robot", "--scene", scene.to_str().unwrap()])
        .current_dir(repo());
    match ros {
        Some(p) => c.env("ROS_PACKAGE_PATH", format!("/nonexistent:{}", p.display())),
        None => c.env_remove("ROS_PACKAGE_PATH"),
    };
    c.output().unwrap()
}

#[test]
fn package_uris_are_also_found_in_ros_package_path() {
    let Some(shared) = shared() else {
        return;
    };
    // Franka's URDF as a ROS package would name its meshes: package://franka_description/...,
    // the package a symlink in a workspace folder, the URDF outside it.
    let d = tempfile::tempdir().unwrap();
    let ws = d.path().join("ws");
    std::fs::create_dir_all(&ws).unwrap();
    std::os::unix::fs::symlink(
        shared.join("robots/franka_panda"),
        ws.join("franka_description"),
    )
    .unwrap();
    let text = std::fs::read_to_string(shared.join("robots/franka_panda/panda.urdf")).unwrap();
    let text = text.replace("package://meshes/", "package://franka_description/meshes/");
    let urdf = write(d.path(), "panda.urdf", &text);
    let s = panda_scene(d.path(), "ros", &panda_robot(&urdf, DEFAULT_HOME, ""));
    let o = robot_env(&s, None);
    assert_bad_input(
        &o,
        &[
            "mesh `package://franka_description/meshes/collision/link0.obj` not found",
            "also looked for in robot.package_paths and ROS_PACKAGE_PATH",
        ],
    );
    let o = robot_env(&s, Some(&ws));
    let err = stderr(&o);
    assert!(!err.contains("error:"), "{err}");
    assert!(
        stdout(&o).contains("panda_link0        1"),
        "{}",
        stdout(&o)
    );
}

/// An SRDF as MoveIt's setup assistant writes one.
fn srdf(pairs: &[(&str, &str)], states: &str) -> String {
    let mut s = String::from("<?xml version=\"1.0\"?>\n<robot name=\"r\">\n  <group name=\"arm\"><chain base_link=\"panda_link0\" tip_link=\"panda_hand\"/></group>\n");
    s.push_str(states);
    for (a, b) in pairs {
        s.push_str(&format!(
            "  <disable_collisions link1=\"{a}\" link2=\"{b}\" reason=\"Never\"/>\n"
        ));
    }
    s.push_str("</robot>\n");
    s
}

#[test]
fn srdf_pairs_are_skipped_and_listed_and_its_poses_name_home() {
    let d = tempfile::tempdir().unwrap();
    let ready = "  <group_state name=\"ready\" group=\"arm\">\n    <joint name=\"panda_joint1\" value=\"0\"/><joint name=\"panda_joint2\" value=\"-0.7853981633974483\"/><joint name=\"panda_joint3\" value=\"0\"/><joint name=\"panda_joint4\" value=\"-2.356194490192345\"/><joint name=\"panda_joint5\" value=\"0\"/><joint name=\"panda_joint6\" value=\"1.5707963267948966\"/><joint name=\"panda_joint7\" value=\"0.7853981633974483\"/>\n  </group_state>\n  <group_state name=\"folded\" group=\"arm\">\n    <joint name=\"panda_joint1\" value=\"0\"/><joint name=\"panda_joint2\" value=\"0\"/><joint name=\"panda_joint3\" value=\"0\"/><joint name=\"panda_joint4\" value=\"-3.07\"/><joint name=\"panda_joint5\" value=\"0\"/><joint name=\"panda_joint6\" value=\"0\"/><joint name=\"panda_joint7\" value=\"0\"/>\n  </group_state>\n";
    let file = write(
        d.path(),
        "panda.srdf",
        &srdf(
            &[
                ("panda_link1", "panda_hand"),
                ("panda_link0", "panda_link1"),
            ],
            ready,
        ),
    );
    let with = |home: &str| {
        panda_robot(
            &scene("panda.urdf"),
            home,
            &format!("srdf = \"{}\"", file.display()),
        )
    };
    // home = "ready": the default home, from the SRDF.
    let s = panda_scene(d.path(), "ready", &with("home = \"ready\""));
    let o = robot(&s, &["robot.tcp_offset=[0.0,0.0,0.1074]"]);
    let out = stdout(&o);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert_eq!(
        home_tcp(&out),
        home_tcp(&stdout(&robot(
            &scene("default.toml"),
            &["robot.tcp_offset=[0.0,0.0,0.1074]"]
        )))
    );
    // The pairs the SRDF disables are listed and not checked (the adjacent panda_link0 -
    // panda_link1 never was: 41 checked pairs without the SRDF, 40 with it).
    assert!(
        out.contains("2 pairs disabled by robot.srdf (disable_collisions), never checked:\n  panda_link1  panda_hand\n  panda_link0  panda_link1\n"),
        "{out}"
    );
    assert!(out.contains("self-collision: 40 pairs checked;"), "{out}");
    // The folded home is in self-collision without an SRDF ...
    let s = panda_scene(
        d.path(),
        "nosrdf",
        &panda_robot(
            &scene("panda.urdf"),
            "home = [0.0, 0.0, 0.0, -3.07, 0.0, 0.0, 0.0]",
            "",
        ),
    );
    let o = robot(&s, &["robot.tcp_offset=[0.0,0.0,0.1074]"]);
    let err = stderr(&o);
    let line = err
        .lines()
        .find_map(|l| l.strip_prefix("problem: home is in self-collision: "))
        .unwrap_or_else(|| panic!("{err}"));
    let pairs: Vec<(String, String)> = line
        .split(" closer than")
        .next()
        .unwrap()
        .split(", ")
        .map(|p| {
            let (a, b) = p.split_once("`-`").unwrap();
            (
                a.trim_matches('`').to_string(),
                b.trim_matches('`').to_string(),
            )
        })
        .collect();
    assert!(pairs.len() >= 2, "{line}");
    assert!(
        pairs.contains(&("panda_link1".into(), "panda_hand".into())),
        "{line}"
    );
    // ... and not with an SRDF that disables those pairs, as named home "folded".
    let refs: Vec<(&str, &str)> = pairs
        .iter()
        .map(|(a, b)| (a.as_str(), b.as_str()))
        .collect();
    let all = write(d.path(), "all.srdf", &srdf(&refs, ready));
    let s = panda_scene(
        d.path(),
        "folded",
        &panda_robot(
            &scene("panda.urdf"),
            "home = \"folded\"",
            &format!("srdf = \"{}\"", all.display()),
        ),
    );
    let o = robot(&s, &["robot.tcp_offset=[0.0,0.0,0.1074]"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(
        stdout(&o).contains(&format!("{} pairs disabled by robot.srdf", pairs.len())),
        "{}",
        stdout(&o)
    );
    // A state that is not there, or a pair naming an unknown link: did you mean.
    let s = panda_scene(d.path(), "redy", &with("home = \"redy\""));
    assert_bad_input(
        &robot(&s, &[]),
        &["no group_state `redy`", "did you mean `ready`?"],
    );
    let bad = write(d.path(), "bad.srdf", &srdf(&[("panda_link1", "hand")], ""));
    let s = panda_scene(
        d.path(),
        "bad",
        &panda_robot(
            &scene("panda.urdf"),
            DEFAULT_HOME,
            &format!("srdf = \"{}\"", bad.display()),
        ),
    );
    assert_bad_input(
        &robot(&s, &[]),
        &[
            "link2=\"hand\"",
            "no link `hand`",
            "did you mean `panda_hand`?",
        ],
    );
    // Without robot.srdf a named home is an error that says so.
    let s = panda_scene(
        d.path(),
        "none",
        &panda_robot(&scene("panda.urdf"), "home = \"ready\"", ""),
    );
    assert_bad_input(
        &robot(&s, &[]),
        &["robot.home = \"ready\" names an SRDF group_state, but robot.srdf is not set"],
    );
    // A run records the SRDF among its inputs.
    let s = panda_scene(d.path(), "ready", &with("home = \"ready\""));
    let runs = d.path().join("run");
    let o = run_two_kinematic(&s, &runs, &[]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let run = std::fs::read_to_string(runs.join("run.json")).unwrap();
    assert!(run.contains("panda.srdf"), "{run}");
}

#[test]
fn an_srdf_for_the_gripper_alone_names_its_links_without_the_prefix() {
    if shared().is_none() {
        return;
    }
    let d = tempfile::tempdir().unwrap();
    let file = write(
        d.path(),
        "robotiq.srdf",
        &srdf(
            &[
                ("left_outer_finger", "right_outer_finger"),
                ("wrist_3_link", "gripper_left_outer_finger"),
            ],
            "",
        ),
    );
    let s = write(
        d.path(),
        "ur.toml",
        &format!(
            "extends = \"{}\"\nname = \"ur\"\n[robot]\nsrdf = \"{}\"\n",
            scene("ur5e-2f85.toml").display(),
            file.display()
        ),
    );
    let o = robot(&s, &[]);
    let out = stdout(&o);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(out.contains("2 pairs disabled by robot.srdf (disable_collisions), never checked:\n  gripper_left_outer_finger  gripper_right_outer_finger\n  wrist_3_link               gripper_left_outer_finger\n"), "{out}");
}
