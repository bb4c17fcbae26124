//! Inputs that parse but would give numbers that mean nothing (cylinders off the table or
//! in mid-air, fingers that are one body) or unbounded work (a count past its documented
//! upper bound) are errors: exit 2 and one line naming the field.

mod common;
use common::*;

fn run_with(scene_file: &str, sets: &[&str]) -> std::process::Output {
    let d = tempfile::tempdir().unwrap();
    let extra: Vec<&str> = sets.iter().flat_map(|s| ["--set", s]).collect();
    run_two_kinematic(&scene(scene_file), &d.path().join("out"), &extra)
}

#[test]
fn table_moved_away_from_the_cylinders() {
    let o = run_with("default.toml", &["table.center=[2.0, 0.0]"]);
    assert_bad_input(
        &o,
        &["cylinder.distance", "beyond the table top", "table.center"],
    );
}

#[test]
fn placement_region_past_the_table_edge() {
    let o = run_with("default.toml", &["cylinder.distance.max=0.9"]);
    assert_bad_input(&o, &["cylinder.distance", "beyond the table top"]);
}

#[test]
fn lying_cylinders_count_their_length_on_the_table() {
    // Upright, radius 0.035 at y = 0.563 fits a 1.6 m table; lying, half a 0.18 m length
    // more does not fit a 1.2 m one.
    let ok = run_with("default.toml", &["table.size=[1.6, 1.2]"]);
    assert_eq!(ok.status.code(), Some(0), "{}", stderr(&ok));
    let o = run_with("lying.toml", &["table.size=[1.6, 1.2]"]);
    assert_bad_input(&o, &["beyond the table top"]);
}

#[test]
fn free_axis_cylinder_that_is_not_held() {
    let o = run_with("free-axis.toml", &["cylinder.held=false"]);
    assert_bad_input(&o, &["cylinder.held", "set held = true"]);
}

#[test]
fn free_axis_cylinder_reaching_into_the_table() {
    let o = run_with("free-axis.toml", &["cylinder.z.min=0.05"]);
    assert_bad_input(&o, &["cylinder.z.min", "into the table top"]);
}

#[test]
fn the_same_pad_link_twice() {
    let o = run_with(
        "default.toml",
        &[r#"gripper.pad_links=["panda_leftfinger", "panda_leftfinger"]"#],
    );
    assert_bad_input(&o, &["gripper.pad_links", "panda_leftfinger"]);
}

#[test]
fn the_same_arm_joint_twice() {
    let o = run_with(
        "default.toml",
        &[
            r#"robot.arm_joints=["panda_joint1", "panda_joint1", "panda_joint3", "panda_joint4", "panda_joint5", "panda_joint6", "panda_joint7"]"#,
        ],
    );
    assert_bad_input(&o, &["robot.arm_joints", "named twice"]);
}

#[test]
fn an_arm_joint_that_is_also_the_drive() {
    let o = run_with("default.toml", &[r#"gripper.drive_joint="panda_joint7""#]);
    assert_bad_input(
        &o,
        &["gripper.drive_joint", "panda_joint7", "robot.arm_joints"],
    );
}

#[test]
fn sweep_counts_have_an_upper_bound() {
    let o = run_with("default.toml", &["sweep.angle_count=10000000000"]);
    assert_bad_input(&o, &["sweep.angle_count", "at most 1000"]);
}

#[test]
fn line_waypoints_have_an_upper_bound() {
    let o = run_with("default.toml", &["motion.line_waypoints=1000000000000"]);
    assert_bad_input(&o, &["motion.line_waypoints", "at most 1000"]);
}

#[test]
fn a_time_step_that_would_run_a_trial_for_hours() {
    let o = run_with("default.toml", &["physics.dt=1e-9"]);
    assert_bad_input(&o, &["physics.dt", "steps", "1000000"]);
}

#[test]
fn ik_restarts_and_iterations_have_upper_bounds() {
    let o = run_with("default.toml", &["ik.restarts=1000000"]);
    assert_bad_input(&o, &["ik.restarts", "at most 1000"]);
    let o = run_with("default.toml", &["ik.max_iterations=1000000"]);
    assert_bad_input(&o, &["ik.max_iterations", "at most 10000"]);
    // The bounds themselves are allowed.
    let o = run_with(
        "default.toml",
        &["ik.restarts=1000", "ik.max_iterations=10000"],
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
}

#[test]
fn free_space_steps_are_bounded_and_the_clearance_positive() {
    let o = run_with("default.toml", &["physics.free_space_steps=0"]);
    assert_bad_input(&o, &["physics.free_space_steps", "1..=100"]);
    let o = run_with("default.toml", &["physics.free_space_steps=101"]);
    assert_bad_input(&o, &["physics.free_space_steps", "1..=100"]);
    let o = run_with("default.toml", &["physics.free_space_clearance=-0.01"]);
    assert_bad_input(&o, &["physics.free_space_clearance", "> 0"]);
}
