//! Every value read from a URDF is checked when it is loaded: a non-finite or out-of-range
//! joint origin, axis, limit, inertial or collision size, a zero mesh scale, and a collision
//! mesh that is unreadable, empty, garbage, NaN-filled or flat is an error naming the file,
//! the link or joint and the element, never a panic or NaN kinematics. Visual elements are
//! never used and never rejected.

mod common;
use common::*;

use grasp_harness::robot::model::{RobotConfig, RobotModel};
use grasp_harness::robot::urdf::parse_urdf;

fn cfg() -> RobotConfig {
    chain_config()
}

const ROBOT: &str = r#"<robot name="r">
  <link name="base"><collision><geometry><box size="0.1 0.1 0.1"/></geometry></collision></link>
  <link name="l1"><inertial><origin xyz="0 0 0.1" rpy="0 0 0"/><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
    <visual><geometry><sphere radius="0.02"/></geometry></visual>
    <collision><origin xyz="0 0 0.1" rpy="0 0 0"/><geometry><capsule radius="0.02" length="0.2"/></geometry></collision>
    <collision><geometry><mesh filename="good.obj" scale="1 1 1"/></geometry></collision></link>
  <link name="l2"><collision><geometry><sphere radius="0.02"/></geometry></collision></link>
  <link name="l3"><collision><geometry><box size="0.01 0.01 0.02"/></geometry></collision></link>
  <link name="l4"><collision><geometry><cylinder radius="0.01" length="0.02"/></geometry></collision></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><origin xyz="0 0 0.1" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="10" velocity="1"/><dynamics damping="0.1" friction="0"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="0 0 0.2" rpy="1.57 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="10" velocity="1"/></joint>
  <joint name="f1" type="prismatic"><parent link="l2"/><child link="l3"/><origin xyz="0 0 0.05"/><axis xyz="0 1 0"/><limit lower="0" upper="0.04" effort="10" velocity="1"/></joint>
  <joint name="f2" type="prismatic"><parent link="l2"/><child link="l4"/><origin xyz="0 0 0.05"/><axis xyz="0 -1 0"/><limit lower="0" upper="0.04" effort="10" velocity="1"/><mimic joint="f1"/></joint>
</robot>"#;

const CUBE: &str =
    "v 0 0 0\nv 0.02 0 0\nv 0 0.02 0\nv 0 0 0.02\nv 0.02 0.02 0.02\nf 1 2 3\nf 1 2 4\n";

/// Loads `ROBOT` with `edits` (each `(from, to)` replaced once, and `from` must occur)
/// from a temp folder holding the mesh files `meshes`.
fn load(edits: &[(&str, &str)], meshes: &[(&str, &[u8])]) -> Result<RobotModel, String> {
    let d = tempfile::tempdir().unwrap();
    std::fs::write(d.path().join("good.obj"), CUBE).unwrap();
    for (name, bytes) in meshes {
        std::fs::write(d.path().join(name), bytes).unwrap();
    }
    let mut text = ROBOT.to_string();
    for (from, to) in edits {
        assert!(text.contains(from), "fixture lacks `{from}`");
        text = text.replacen(from, to, 1);
    }
    let path = d.path().join("x.urdf");
    let urdf = parse_urdf(&text, &path).map_err(|e| e.to_string())?;
    RobotModel::from_urdf(urdf, &path, &cfg(), &common::chain_gripper()).map_err(|e| e.to_string())
}

/// The edit is an error whose one line names the URDF file and every needle.
fn rejected(edits: &[(&str, &str)], meshes: &[(&str, &[u8])], needles: &[&str]) {
    let e = load(edits, meshes).expect_err("must be rejected");
    assert!(!e.contains('\n'), "one line: {e}");
    assert!(e.contains("x.urdf"), "names the file: {e}");
    for n in needles {
        assert!(e.contains(n), "message lacks `{n}`: {e}");
    }
}

const J1_ORIGIN: &str = r#"<origin xyz="0 0 0.1" rpy="0 0 0"/><axis"#;
const J1_LIMIT: &str = r#"<limit lower="-1" upper="1" effort="10" velocity="1"/><dynamics"#;
const INERTIA: &str = r#"ixx="0.01""#;

#[test]
fn the_fixture_loads() {
    let m = load(&[], &[]).expect("loads");
    let l1 = m.links.iter().find(|l| l.name == "l1").unwrap();
    assert_eq!(l1.shapes.len(), 2, "capsule and mesh");
}

#[test]
fn joint_origins_axes_and_limits_must_be_finite_and_ordered() {
    let j = "joint `j1`";
    for (to, needle) in [
        (
            r#"<origin xyz="NaN 0 0.1" rpy="0 0 0"/><axis"#,
            "<origin xyz>",
        ),
        (
            r#"<origin xyz="0 0 0.1" rpy="0 inf 0"/><axis"#,
            "<origin rpy>",
        ),
    ] {
        rejected(&[(J1_ORIGIN, to)], &[], &[j, needle]);
    }
    rejected(
        &[(
            r#"<axis xyz="0 0 1"/><limit lower="-1""#,
            r#"<axis xyz="NaN 0 1"/><limit lower="-1""#,
        )],
        &[],
        &[j, "<axis xyz>"],
    );
    for (to, needle) in [
        (
            r#"<limit lower="NaN" upper="1" effort="10" velocity="1"/><dynamics"#,
            "<limit lower>",
        ),
        (
            r#"<limit lower="1" upper="-1" effort="10" velocity="1"/><dynamics"#,
            "lower 1 is above upper -1",
        ),
        (
            r#"<limit lower="-1" upper="1" effort="-10" velocity="1"/><dynamics"#,
            "<limit effort>",
        ),
        (
            r#"<limit lower="-1" upper="1" effort="inf" velocity="1"/><dynamics"#,
            "<limit effort>",
        ),
        (
            r#"<limit lower="-1" upper="1" effort="10" velocity="NaN"/><dynamics"#,
            "<limit velocity>",
        ),
    ] {
        rejected(&[(J1_LIMIT, to)], &[], &[j, needle]);
    }
    rejected(
        &[(r#"damping="0.1""#, r#"damping="-0.1""#)],
        &[],
        &[j, "<dynamics damping>"],
    );
}

#[test]
fn inertials_must_be_finite_with_a_non_negative_mass_and_diagonal() {
    let l = "link `l1`";
    rejected(
        &[(r#"<mass value="1"/>"#, r#"<mass value="-1"/>"#)],
        &[],
        &[l, "<inertial mass>"],
    );
    rejected(
        &[(r#"<mass value="1"/>"#, r#"<mass value="NaN"/>"#)],
        &[],
        &[l, "<inertial mass>"],
    );
    rejected(&[(INERTIA, r#"ixx="NaN""#)], &[], &[l, "<inertia ixx>"]);
    rejected(
        &[(r#"ixy="0""#, r#"ixy="inf""#)],
        &[],
        &[l, "<inertia ixy>"],
    );
    rejected(
        &[(INERTIA, r#"ixx="-0.01""#)],
        &[],
        &[l, "<inertia ixx>", "mass > 0"],
    );
    rejected(
        &[(
            r#"<inertial><origin xyz="0 0 0.1""#,
            r#"<inertial><origin xyz="0 NaN 0.1""#,
        )],
        &[],
        &[l, "<inertial> <origin xyz>"],
    );
}

#[test]
fn collision_sizes_must_be_finite_and_positive() {
    for (from, to, link, needle) in [
        (
            r#"<box size="0.1 0.1 0.1"/>"#,
            r#"<box size="0.1 -0.1 0.1"/>"#,
            "base",
            "<box size>",
        ),
        (
            r#"<box size="0.1 0.1 0.1"/>"#,
            r#"<box size="0 0 0"/>"#,
            "base",
            "<box size>",
        ),
        (
            r#"<box size="0.1 0.1 0.1"/>"#,
            r#"<box size="NaN 0.1 0.1"/>"#,
            "base",
            "<box size>",
        ),
        (
            r#"<cylinder radius="0.01""#,
            r#"<cylinder radius="-0.01""#,
            "l4",
            "<cylinder radius>",
        ),
        (
            r#"length="0.02"/>"#,
            r#"length="0"/>"#,
            "l4",
            "<cylinder length>",
        ),
        (
            r#"<capsule radius="0.02""#,
            r#"<capsule radius="inf""#,
            "l1",
            "<capsule radius>",
        ),
        (
            r#"length="0.2"/>"#,
            r#"length="-0.2"/>"#,
            "l1",
            "<capsule length>",
        ),
        (
            r#"<link name="l2"><collision><geometry><sphere radius="0.02"/>"#,
            r#"<link name="l2"><collision><geometry><sphere radius="NaN"/>"#,
            "l2",
            "<sphere radius>",
        ),
        (
            r#"<collision><origin xyz="0 0 0.1" rpy="0 0 0"/>"#,
            r#"<collision><origin xyz="0 0 0.1" rpy="NaN 0 0"/>"#,
            "l1",
            "<collision> #0 <origin rpy>",
        ),
    ] {
        rejected(&[(from, to)], &[], &[&format!("link `{link}`"), needle]);
    }
}

#[test]
fn mesh_scales_must_be_finite_and_non_zero() {
    for scale in ["0 1 1", "1 NaN 1", "1 1 inf"] {
        let to = format!(r#"scale="{scale}""#);
        rejected(
            &[(r#"scale="1 1 1""#, &to)],
            &[],
            &["link `l1`", "<collision> #1", "good.obj", "scale"],
        );
    }
    // A mirroring (negative) scale is a real mesh.
    load(&[(r#"scale="1 1 1""#, r#"scale="-1 1 1""#)], &[]).expect("mirrored mesh loads");
}

#[test]
fn every_collision_mesh_yields_a_solid_shape_even_beside_other_colliders() {
    // l1 also has a capsule: a bad mesh must not hide behind it.
    let cases: [(&str, &[u8], &str); 6] = [
        ("empty.obj", b"", "no vertices"),
        ("garbage.obj", b"\x00\xffnot a mesh at all\n", "no vertices"),
        (
            "words.obj",
            b"v 0 0 zero\nv 1 0 0\nv 0 1 0\nv 0 0 1\n",
            "line 1",
        ),
        (
            "nan.obj",
            b"v 0 0 0\nv NaN 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\n",
            "line 2",
        ),
        (
            "flat.obj",
            b"v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 3\nf 2 3 4\n",
            "link `l1`",
        ),
        (
            "mesh.stl",
            b"solid nothing\nendsolid\n",
            "the mesh has no faces",
        ),
    ];
    for (name, bytes, needle) in cases {
        rejected(
            &[("good.obj", name)],
            &[(name, bytes)],
            &["link `l1`", "<collision> #1", name, needle],
        );
    }
}

#[test]
fn a_missing_collision_mesh_is_an_error_but_visual_elements_are_never_checked() {
    rejected(
        &[("good.obj", "gone.obj")],
        &[],
        &["link `l1`", "gone.obj", "not found"],
    );
    let visual = r#"<visual><geometry><sphere radius="0.02"/></geometry></visual>"#;
    for bad in [
        r#"<visual><geometry><sphere radius="-1"/></geometry></visual>"#,
        r#"<visual><origin xyz="NaN 0 0"/><geometry><cylinder radius="-1" length="0"/></geometry></visual>"#,
        r#"<visual><geometry><mesh filename="nowhere.dae" scale="0 0 0"/></geometry></visual>"#,
    ] {
        load(&[(visual, bad)], &[]).unwrap_or_else(|e| panic!("{bad}: {e}"));
    }
}

#[test]
fn the_cli_names_a_negative_cylinder_radius_in_one_line() {
    // A negative cylinder radius used to panic inside parry.
    let d = tempfile::tempdir().unwrap();
    let panda = std::fs::read_to_string(scene("panda.urdf")).unwrap();
    let at = panda
        .find("<cylinder radius=\"")
        .expect("the Panda has cylinders");
    let broken = format!("{}<cylinder radius=\"-{}", &panda[..at], &panda[at + 18..]);
    let urdf = write(d.path(), "robot.urdf", &broken);
    let t = default_scene_text();
    let start = t.find("urdf = \"").unwrap();
    let end = start + t[start..].find('\n').unwrap();
    let text = format!("{}urdf = \"{}\"{}", &t[..start], urdf.display(), &t[end..]);
    let s = write(d.path(), "scene.toml", &text);
    let out = d.path().join("out");
    let o = harness(&[
        "run",
        "--mode",
        "kinematic",
        "--trials",
        "1",
        "--quiet",
        "--scene",
        s.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_bad_input(
        &o,
        &[
            "robot.urdf",
            "<cylinder radius>",
            "must be a finite number > 0",
        ],
    );
}
