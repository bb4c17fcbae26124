//! Helpers shared by the integration tests: the real binary, temp folders, ../shared.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The repository root.
pub fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// A scene file of the repository.
pub fn scene(name: &str) -> PathBuf {
    repo().join("scenes").join(name)
}

/// Runs the real `grasp-harness` binary.
pub fn harness(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_grasp-harness"))
        .args(args)
        .current_dir(repo())
        .output()
        .expect("run grasp-harness")
}

/// stderr as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// stdout as text.
pub fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// Asserts a bad-input failure: exit code 2, one `error:` line naming `needles`, no panic.
pub fn assert_bad_input(o: &Output, needles: &[&str]) {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(2), "exit code; stderr: {err}");
    assert!(
        !err.contains("panicked") && !err.contains("RUST_BACKTRACE"),
        "panic text: {err}"
    );
    let lines: Vec<&str> = err.lines().filter(|l| !l.trim().is_empty()).collect();
    assert_eq!(lines.len(), 1, "expected one line, got: {err}");
    assert!(lines[0].starts_with("error: "), "{err}");
    for n in needles {
        assert!(err.contains(n), "message lacks `{n}`: {err}");
    }
}

/// `../shared` next to the repository, or None with a printed reason. With
/// `GRASP_REQUIRE_SHARED=1` (set by .ci/run) its absence fails the test instead.
pub fn shared() -> Option<PathBuf> {
    let p = repo().join("../shared");
    if p.join("robots/franka_panda/panda.urdf").is_file() {
        return Some(p.canonicalize().unwrap_or(p));
    }
    if std::env::var("GRASP_REQUIRE_SHARED").is_ok_and(|v| v == "1") {
        panic!("../shared/robots/franka_panda/panda.urdf is missing, and GRASP_REQUIRE_SHARED=1 requires it");
    }
    eprintln!("SKIPPED: ../shared/robots/franka_panda/panda.urdf not found next to the repository (a user's clone)");
    None
}

/// Writes `text` as a file in `dir` and returns its path.
pub fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).expect("write test file");
    p
}

/// The default scene's text with its URDF path made absolute (so it can live in a temp dir).
pub fn default_scene_text() -> String {
    let text = std::fs::read_to_string(scene("default.toml")).expect("default scene");
    text.replace(
        "urdf = \"panda.urdf\"",
        &format!("urdf = \"{}\"", scene("panda.urdf").display()),
    )
}

/// The robot section for the small test chains (and the fuzz seed, fuzz/seeds/urdf_load):
/// arm joints j1, j2, TCP on l2 (the gripper: [`chain_gripper`]).
pub fn chain_config() -> grasp_harness::robot::model::RobotConfig {
    grasp_harness::robot::model::RobotConfig {
        urdf: "x.urdf".into(),
        arm_joints: vec!["j1".into(), "j2".into()],
        tcp_link: "l2".into(),
        tcp_offset: [0.0, 0.0, 0.1],
        tcp_rpy: [0.0; 3],
        base_xyz: [0.0; 3],
        base_rpy: [0.0; 3],
        home: Some(vec![0.0, 0.0].into()),
        home_deg: None,
        srdf: None,
        package_paths: Vec::new(),
        mesh_collision: Default::default(),
    }
}

/// The small test chain without its elbow j2 and its second finger f2: base -j1- l1, l2 -f1- l3
/// (a pad), and l4 (the other pad). Tests add `CHAIN_J2` and `CHAIN_F2`, or their own
/// variants of them, to make the robot of `chain_config()` and `chain_gripper()`.
pub const CHAIN_LINKS: &str = r#"
  <link name="base"><collision><geometry><box size="0.1 0.1 0.1"/></geometry></collision></link>
  <link name="l1"><collision><geometry><capsule radius="0.02" length="0.2"/></geometry></collision></link>
  <link name="l2"><collision><geometry><sphere radius="0.02"/></geometry></collision></link>
  <link name="l3"><collision><geometry><box size="0.01 0.01 0.02"/></geometry></collision></link>
  <link name="l4"><collision><geometry><cylinder radius="0.01" length="0.02"/></geometry></collision></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><origin xyz="0 0 0.1"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="10" velocity="1"/></joint>
  <joint name="f1" type="prismatic"><parent link="l2"/><child link="l3"/><origin xyz="0 0 0.05"/><axis xyz="0 1 0"/><limit lower="0" upper="0.04" effort="10" velocity="1"/></joint>
"#;

/// The test chain's elbow: l1 -j2- l2.
#[allow(dead_code)]
pub const CHAIN_J2: &str = r#"<joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="0 0 0.2" rpy="1.57 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="10" velocity="1"/></joint>"#;

/// The test chain's second finger: l2 -f2- l4, mimicking f1.
#[allow(dead_code)]
pub const CHAIN_F2: &str = r#"<joint name="f2" type="prismatic"><parent link="l2"/><child link="l4"/><origin xyz="0 0 0.05"/><axis xyz="0 -1 0"/><limit lower="0" upper="0.04" effort="10" velocity="1"/><mimic joint="f1"/></joint>"#;

/// The gripper of the small test chains: drive f1 (f2 mimics it), pads l3 and l4.
pub fn chain_gripper() -> grasp_harness::robot::gripper::GripperConfig {
    grasp_harness::robot::gripper::GripperConfig {
        urdf: None,
        mount_link: None,
        mount_xyz: [0.0; 3],
        mount_rpy: [0.0; 3],
        prefix: "gripper_".into(),
        drive_joint: "f1".into(),
        open: 0.01,
        closed: 0.0,
        pad_links: vec!["l3".into(), "l4".into()],
    }
}

/// Runs two kinematic trials of `scene` into `out`, with `extra` arguments appended.
pub fn run_two_kinematic(scene: &Path, out: &Path, extra: &[&str]) -> Output {
    let mut args = vec![
        "run",
        "--mode",
        "kinematic",
        "--trials",
        "2",
        "--quiet",
        "--scene",
        scene.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    harness(&args)
}

pub mod browser;

/// Runs the real `grasp-harness` binary with `dir` as the working directory.
pub fn harness_in(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_grasp-harness"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("run grasp-harness")
}

/// A temporary folder holding a copy of the repository's `scenes/` (scene files and the
/// URDF they name, relative paths kept).
pub fn scenes_copy() -> tempfile::TempDir {
    let t = tempfile::tempdir().expect("temp dir");
    std::fs::create_dir(t.path().join("scenes")).unwrap();
    for e in std::fs::read_dir(repo().join("scenes")).unwrap() {
        let e = e.unwrap();
        std::fs::copy(e.path(), t.path().join("scenes").join(e.file_name())).unwrap();
    }
    t
}

/// Asserts exit code 0.
pub fn assert_ok(o: &Output) {
    assert_eq!(o.status.code(), Some(0), "stderr: {}", stderr(o));
}
