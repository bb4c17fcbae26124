//! Regression tests for URDF inputs found by fuzzing (fuzz/fuzz_targets/urdf_load.rs):
//! each must be a clear error, never a panic.

mod common;
use common::chain_config;

use std::path::Path;

use grasp_harness::robot::model::RobotConfig;
use grasp_harness::robot::model::RobotModel;
use grasp_harness::robot::urdf::parse_urdf;

fn cfg() -> RobotConfig {
    chain_config()
}

/// The test chain without its elbow j2 (the tests add their own).
fn links() -> String {
    format!("{}{}", common::CHAIN_LINKS, common::CHAIN_F2)
}

fn load(j2: &str) -> Result<RobotModel, String> {
    let text = format!("<robot name=\"r\">{}{j2}</robot>", links());
    let path = Path::new("/nonexistent/x.urdf");
    let urdf = parse_urdf(&text, path).map_err(|e| e.to_string())?;
    RobotModel::from_urdf(urdf, path, &cfg(), &common::chain_gripper()).map_err(|e| e.to_string())
}

const J2: &str = common::CHAIN_J2;

#[test]
fn the_well_formed_robot_loads() {
    let m = load(J2).expect("loads");
    assert_eq!(m.chain.len(), 3);
}

/// fuzz crash-02080f24: a joint whose parent is its own child left a link unreachable
/// from the root, and building the chain panicked.
#[test]
fn a_joint_joining_a_link_to_itself_is_an_error() {
    let err = load(&J2.replace("<parent link=\"l1\"/>", "<parent link=\"l2\"/>")).unwrap_err();
    assert!(err.contains("joins link `l2` to itself"), "{err}");
}

#[test]
fn a_link_with_two_parents_is_an_error() {
    let extra = J2.to_string()
        + &J2
            .replace("name=\"j2\"", "name=\"j3\"")
            .replace("<parent link=\"l1\"/>", "<parent link=\"base\"/>");
    let err = load(&extra).unwrap_err();
    assert!(err.contains("child of more than one joint"), "{err}");
}

#[test]
fn a_kinematic_loop_is_an_error() {
    // l1 -> l2 and l2 -> l1: no link but base is reachable from the root.
    let loop_j = J2.to_string()
        + &J2.replace("name=\"j2\"", "name=\"j1b\"").replace(
            "<parent link=\"l1\"/><child link=\"l2\"/>",
            "<parent link=\"l2\"/><child link=\"l1\"/>",
        );
    let err = load(&loop_j.replace(r#"<joint name="j1" "#, r#"<joint name="j1x" "#)).unwrap_err();
    assert!(
        err.contains("child of more than one joint") || err.contains("not connected"),
        "{err}"
    );
}

/// The physics arm's requirements are checked once, with the other checks, when the model
/// is built (not later when the Rapier arm is prepared).
#[test]
fn an_arm_joint_without_effort_is_an_error() {
    let err = load(&J2.replace("effort=\"10\"", "effort=\"0\"")).unwrap_err();
    assert!(err.contains("j2") && err.contains("limit.effort"), "{err}");
}

#[test]
fn a_revolute_drive_is_a_gripper_joint_too() {
    let text = format!(
        "<robot name=\"r\">{}{J2}</robot>",
        links().replace(
            "<joint name=\"f1\" type=\"prismatic\">",
            "<joint name=\"f1\" type=\"revolute\">"
        )
    );
    let path = Path::new("/nonexistent/x.urdf");
    let urdf = parse_urdf(&text, path).unwrap();
    // Linkage grippers (the 2F-85) are driven by a revolute joint: it loads, and its
    // <mimic> follower f2 stays a gripper joint.
    let m = RobotModel::from_urdf(urdf, path, &cfg(), &common::chain_gripper()).unwrap();
    let names: Vec<&str> = m.gripper.joints.iter().map(|j| j.name.as_str()).collect();
    assert_eq!(names, ["f1", "f2"]);
}

#[test]
fn a_joint_name_used_twice_is_an_error() {
    let twice = J2.to_string() + &J2.replace("<child link=\"l2\"/>", "<child link=\"l5\"/>");
    let err = load(&format!("<link name=\"l5\"/>{twice}")).unwrap_err();
    assert!(err.contains("joint `j2` is defined twice"), "{err}");
}

/// The committed fuzz seed (fuzz/seeds/urdf_load) loads with the fuzz target's names, so
/// the fuzzer's mutations reach the model instead of stopping at an unknown name.
#[test]
fn the_fuzz_seed_loads() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz/seeds/urdf_load/chain.urdf");
    let text = std::fs::read_to_string(&path).unwrap();
    let urdf = parse_urdf(&text, &path).unwrap();
    let model = RobotModel::from_urdf(urdf, &path, &cfg(), &common::chain_gripper()).unwrap();
    assert!(model.tcp_pose(&model.home).translation.vector.norm() > 0.1);
}

/// Found by fuzzing (urdf_load, 08:25): an attribute with an unbound namespace prefix made
/// urdf-rs's XML layer (RustyXML) panic while re-serialising; now a one-line error.
#[test]
fn an_unbound_namespace_prefix_is_an_error_not_a_panic() {
    let text = "xis xyz=\"0\x00\x00\x00\x00\x00\x00\x01? 1 0\"/><limit xmlns=\"-1\x00\x00\x00\x00\":miiZz=\"+\x00\x00\x00\x00\x00\x00\x00y=\x0a\x0a\x0a\x0a\x0a\x0a\x0a\x07\x0aR\x0a\x0a\x0a\x0a<oquot\x00C\x00\x00\x00\x00\x01? 1 0\"/>x=\"0r ";
    let path = Path::new("/nonexistent/x.urdf");
    let err = parse_urdf(text, path).unwrap_err().to_string();
    assert!(err.contains("malformed URDF"), "{err}");
    assert!(!err.contains('\n'), "one line: {err}");
}

#[test]
fn undeclared_tool_namespaces_are_declared_and_ignored() {
    // As the UR5e and the 2F-85 ship: `drake:` attributes and elements, never declared.
    let text = format!(
        "<robot name=\"r\">{}{}<drake:collision_filter_group name=\"g\"><drake:member link=\"l1\"/></drake:collision_filter_group></robot>",
        links(),
        J2.replace("velocity=\"1\"/>", "velocity=\"1\" drake:acceleration=\"2.5\"/>")
    );
    let path = Path::new("/nonexistent/x.urdf");
    let urdf = parse_urdf(&text, path).expect("parses");
    assert_eq!(urdf.joints.len(), 4);
    let m = RobotModel::from_urdf(urdf, path, &cfg(), &common::chain_gripper()).expect("loads");
    assert_eq!(m.chain.len(), 3);
}

#[test]
fn the_vendor_ur5e_and_2f85_files_parse() {
    let Some(shared) = common::shared() else {
        return;
    };
    for (file, joints) in [
        ("robots/ur5e/ur5e.urdf", 10),
        ("robots/robotiq_2f_85/urdf/robotiq_2f_85.urdf", 11),
    ] {
        let urdf = grasp_harness::robot::urdf::read_urdf(&shared.join(file))
            .unwrap_or_else(|e| panic!("{file}: {e}"));
        assert_eq!(urdf.joints.len(), joints, "{file}");
    }
}

/// fuzz crash-179fe9bd: a multi-byte character just before a `prefix:` in a tag name
/// (`<ěx:y/>`) made the prefix scan slice inside the character and panic.
#[test]
fn a_non_ascii_character_before_a_prefix_is_no_panic() {
    let path = Path::new("/nonexistent/x.urdf");
    for text in [
        "<robot name=\"r\"><ěx:y/></robot>",
        "<robot name=\"r\"><link name=\"a\"/><ě:y/>€x:z</robot>",
    ] {
        // Either a robot or a clear error; a panic fails the test.
        let _ = parse_urdf(text, path);
    }
    // Non-ASCII text elsewhere still lets an undeclared vendor prefix be declared and ignored.
    let text = format!(
        "<robot name=\"r\"><!-- ř -->{}{J2}<drake:x/></robot>",
        links()
    );
    assert!(
        parse_urdf(&text, path).is_ok(),
        "an unknown element is ignored"
    );
}
