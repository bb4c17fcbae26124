//! Every bad input gets exit code 2 and one line naming the culprit and what was expected.
//! Each case is its own test so a regression names the exact input.

mod common;
use common::*;

/// Writes the default scene with `edit` applied into a temp dir and runs it in kinematic mode.
fn run_edited(
    edit: impl Fn(String) -> String,
    extra: &[&str],
) -> (std::process::Output, tempfile::TempDir) {
    let dir = tempfile::tempdir().unwrap();
    let text = edit(default_scene_text());
    let path = write(dir.path(), "scene.toml", &text);
    let out = dir.path().join("out");
    (run_two_kinematic(&path, &out, extra), dir)
}

fn replace(from: &'static str, to: &'static str) -> impl Fn(String) -> String {
    move |t: String| {
        assert!(
            t.contains(from),
            "test edit target `{from}` not in the default scene"
        );
        t.replacen(from, to, 1)
    }
}

#[test]
fn missing_scene_file() {
    let o = harness(&[
        "run",
        "--scene",
        "scenes/no-such-scene.toml",
        "--trials",
        "1",
    ]);
    assert_bad_input(&o, &["scenes/no-such-scene.toml", "reading scene"]);
}

/// 1-based line of the first `needle` in the default scene.
fn line_of(needle: &str) -> usize {
    let t = default_scene_text();
    t[..t.find(needle).unwrap()].matches('\n').count() + 1
}

#[test]
fn toml_syntax_error_names_line_and_column() {
    let (o, _d) = run_edited(replace("friction = 0.9\n", "friction = = 0.9\n"), &[]);
    let want = format!("line {}, column 12", line_of("friction = 0.9\n"));
    assert_bad_input(&o, &["scene.toml", &want]);
}

#[test]
fn unknown_field() {
    let (o, _d) = run_edited(
        replace("friction = 0.9\n", "friction = 0.9\nfrction = 0.8\n"),
        &[],
    );
    let want = format!("line {}, column 1", line_of("friction = 0.9\n") + 1);
    assert_bad_input(&o, &["scene.toml", "unknown field `frction`", &want]);
}

#[test]
fn wrong_type() {
    let (o, _d) = run_edited(replace("lift_height = 0.10", "lift_height = \"ten\""), &[]);
    assert_bad_input(&o, &["scene.toml", "motion.lift_height", "invalid type"]);
}

#[test]
fn nan_value() {
    let (o, _d) = run_edited(replace("standoff = 0.25", "standoff = nan"), &[]);
    assert_bad_input(&o, &["scene.toml", "sweep.standoff", "finite"]);
}

#[test]
fn infinite_value() {
    let (o, _d) = run_edited(
        replace(
            "mass = { min = 0.10, max = 0.40 }",
            "mass = { min = 0.10, max = inf }",
        ),
        &[],
    );
    assert_bad_input(&o, &["scene.toml", "cylinder.mass", "finite"]);
}

#[test]
fn negative_radius() {
    let (o, _d) = run_edited(
        replace("radius = { min = 0.020,", "radius = { min = -0.020,"),
        &[],
    );
    assert_bad_input(&o, &["scene.toml", "cylinder.radius.min", "> 0"]);
}

#[test]
fn min_greater_than_max() {
    let (o, _d) = run_edited(
        replace(
            "height = { min = 0.08, max = 0.18 }",
            "height = { min = 0.20, max = 0.18 }",
        ),
        &[],
    );
    assert_bad_input(
        &o,
        &[
            "scene.toml",
            "cylinder.height",
            "min (0.2) must not exceed max (0.18)",
        ],
    );
}

#[test]
fn cylinder_wider_than_the_gripper() {
    let (o, _d) = run_edited(replace("max = 0.035 }", "max = 0.045 }"), &[]);
    assert_bad_input(
        &o,
        &[
            "scene.toml",
            "cylinder.radius.max",
            "does not fit the open gripper",
        ],
    );
}

#[test]
fn non_positive_standoff() {
    let (o, _d) = run_edited(replace("standoff = 0.25", "standoff = 0.0"), &[]);
    assert_bad_input(&o, &["scene.toml", "sweep.standoff", "> 0"]);
}

#[test]
fn empty_radius_list() {
    let (o, _d) = run_edited(
        replace("radii = [0.30, 0.20, 0.35, 0.15, 0.40]", "radii = []"),
        &[],
    );
    assert_bad_input(&o, &["scene.toml", "sweep.radii", "at least one radius"]);
}

#[test]
fn missing_urdf() {
    let (o, _d) = run_edited(
        |t| {
            let start = t.find("urdf = \"").unwrap();
            let end = start + t[start..].find('\n').unwrap();
            format!("{}urdf = \"nowhere.urdf\"{}", &t[..start], &t[end..])
        },
        &[],
    );
    assert_bad_input(&o, &["nowhere.urdf", "reading URDF"]);
}

fn with_urdf(dir: &std::path::Path, urdf_text: &str) -> String {
    let p = write(dir, "robot.urdf", urdf_text);
    let t = default_scene_text();
    let start = t.find("urdf = \"").unwrap();
    let end = start + t[start..].find('\n').unwrap();
    format!("{}urdf = \"{}\"{}", &t[..start], p.display(), &t[end..])
}

fn run_scene_text(dir: &tempfile::TempDir, text: &str) -> std::process::Output {
    let path = write(dir.path(), "scene.toml", text);
    let out = dir.path().join("out");
    harness(&[
        "run",
        "--mode",
        "kinematic",
        "--trials",
        "1",
        "--quiet",
        "--scene",
        path.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ])
}

#[test]
fn malformed_urdf_xml() {
    let d = tempfile::tempdir().unwrap();
    let text = with_urdf(d.path(), "<robot name=\"x\"><link name=\"a\"></robot>");
    let o = run_scene_text(&d, &text);
    assert_bad_input(&o, &["robot.urdf", "malformed URDF"]);
}

/// The shipped Panda with the hand's first collision geometry replaced by a mesh file.
fn panda_with_hand_mesh(filename: &str) -> String {
    let urdf = panda_text();
    let hand = urdf.find("<link name=\"panda_hand\"").unwrap();
    let geo = hand + urdf[hand..].find("<geometry>").unwrap() + "<geometry>".len();
    let geo_end = geo + urdf[geo..].find("</geometry>").unwrap();
    format!(
        "{}<mesh filename=\"{filename}\"/>{}",
        &urdf[..geo],
        &urdf[geo_end..]
    )
}

fn panda_text() -> String {
    std::fs::read_to_string(scene("panda.urdf")).unwrap()
}

#[test]
fn unknown_tcp_link() {
    let d = tempfile::tempdir().unwrap();
    let text = with_urdf(d.path(), &panda_text())
        .replace("tcp_link = \"panda_hand\"", "tcp_link = \"panda_palm\"");
    let o = run_scene_text(&d, &text);
    assert_bad_input(&o, &["robot.urdf", "robot.tcp_link", "panda_palm"]);
}

#[test]
fn unknown_arm_joint() {
    let d = tempfile::tempdir().unwrap();
    let text =
        with_urdf(d.path(), &panda_text()).replace("\"panda_joint7\"]", "\"panda_joint77\"]");
    let o = run_scene_text(&d, &text);
    assert_bad_input(&o, &["robot.urdf", "robot.arm_joints", "panda_joint77"]);
}

#[test]
fn unknown_drive_joint() {
    let d = tempfile::tempdir().unwrap();
    let text = with_urdf(d.path(), &panda_text()).replace(
        "drive_joint = \"panda_finger_joint1\"",
        "drive_joint = \"panda_finger_jointX\"",
    );
    let o = run_scene_text(&d, &text);
    assert_bad_input(
        &o,
        &["robot.urdf", "gripper.drive_joint", "panda_finger_jointX"],
    );
}

#[test]
fn missing_mesh_file() {
    let d = tempfile::tempdir().unwrap();
    // Replace the hand's first collision primitive by a mesh that does not exist.
    let broken = panda_with_hand_mesh("package://meshes/collision/hand.obj");
    let text = with_urdf(d.path(), &broken);
    let o = run_scene_text(&d, &text);
    assert_bad_input(
        &o,
        &[
            "robot.urdf",
            "panda_hand",
            "package://meshes/collision/hand.obj",
            "not found",
        ],
    );
}

#[test]
fn unsupported_collision_mesh_format() {
    let d = tempfile::tempdir().unwrap();
    // The 2F-85 ships Collada collision meshes next to its OBJ ones: a .dae is named, not
    // silently dropped geometry.
    std::fs::write(d.path().join("hand.dae"), "<COLLADA/>").unwrap();
    let broken = panda_with_hand_mesh("hand.dae");
    let text = with_urdf(d.path(), &broken);
    let o = run_scene_text(&d, &text);
    assert_bad_input(
        &o,
        &[
            "robot.urdf",
            "panda_hand",
            "hand.dae",
            "supported: .obj, .stl",
        ],
    );
}

#[test]
fn zero_trials() {
    let o = harness(&["run", "--trials", "0", "--mode", "kinematic"]);
    assert_bad_input(&o, &["--trials", "at least 1"]);
}

#[test]
fn bad_shard() {
    for s in ["4/4", "x/2", "1-2", "0/0"] {
        let o = harness(&["run", "--trials", "10", "--mode", "kinematic", "--shard", s]);
        assert_bad_input(&o, &["--shard", "I/N"]);
    }
}

#[test]
fn set_unknown_path() {
    let (o, _d) = run_edited(|t| t, &["--set", "cylinder.fricton=0.2"]);
    assert_bad_input(&o, &["--set", "cylinder.fricton", "no field"]);
}

#[test]
fn set_unknown_section() {
    let (o, _d) = run_edited(|t| t, &["--set", "cylnder.friction=0.2"]);
    assert_bad_input(&o, &["--set", "no section `cylnder`"]);
}

#[test]
fn set_wrong_type() {
    let (o, _d) = run_edited(|t| t, &["--set", "cylinder.friction=\"high\""]);
    assert_bad_input(&o, &["--set", "cylinder.friction", "expected a float"]);
}

#[test]
fn set_impossible_value_is_validated() {
    let (o, _d) = run_edited(|t| t, &["--set", "cylinder.radius.min=0.05"]);
    assert_bad_input(&o, &["cylinder.radius", "must not exceed"]);
}

#[test]
fn unwritable_output_folder() {
    let d = tempfile::tempdir().unwrap();
    let blocker = write(d.path(), "file", "not a folder");
    let out = blocker.join("out");
    let o = harness(&[
        "run",
        "--mode",
        "kinematic",
        "--trials",
        "1",
        "--quiet",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_bad_input(&o, &["out", "creating output folder"]);
}
