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
