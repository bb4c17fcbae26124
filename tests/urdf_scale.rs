//! Loading a URDF is not pathological in its size: a chain of 20 000 links (boxes joined
//! by revolute joints, two of them driven) parses, indexes and builds its model in about
//! linear time. `LONG_CHAIN_LINKS=100000` runs the same load at another size (for timing
//! with `/usr/bin/time -v`).

mod common;

use std::fmt::Write;
use std::path::Path;
use std::time::Instant;

use grasp_harness::robot::model::{RobotConfig, RobotModel};
use grasp_harness::robot::urdf::parse_urdf;

/// A chain `c0 → c1 → … → c{n-1}` of boxes (revolute joints `j1…`), with two prismatic
/// fingers on the last link.
fn chain_urdf(n: usize) -> String {
    let mut t = String::from("<robot name=\"chain\">\n");
    let link = |t: &mut String, name: &str| {
        writeln!(t, "<link name=\"{name}\"><collision><geometry><box size=\"0.01 0.01 0.01\"/></geometry></collision></link>").unwrap();
    };
    for i in 0..n {
        link(&mut t, &format!("c{i}"));
    }
    for i in 1..n {
        writeln!(t, "<joint name=\"j{i}\" type=\"revolute\"><parent link=\"c{}\"/><child link=\"c{i}\"/><origin xyz=\"0 0 0.01\"/><axis xyz=\"0 0 1\"/><limit lower=\"-1\" upper=\"1\" effort=\"10\" velocity=\"1\"/></joint>", i - 1).unwrap();
    }
    for (f, y) in [("f1", "1"), ("f2", "-1")] {
        link(&mut t, &format!("{f}_link"));
        writeln!(t, "<joint name=\"{f}\" type=\"prismatic\"><parent link=\"c{}\"/><child link=\"{f}_link\"/><axis xyz=\"0 {y} 0\"/><limit lower=\"0\" upper=\"0.04\" effort=\"10\" velocity=\"1\"/>{}</joint>", n - 1, if f == "f2" { "<mimic joint=\"f1\"/>" } else { "" }).unwrap();
    }
    t.push_str("</robot>\n");
    t
}

fn cfg(n: usize) -> RobotConfig {
    RobotConfig {
        urdf: "chain.urdf".into(),
        arm_joints: vec!["j1".into(), "j2".into()],
        tcp_link: format!("c{}", n - 1),
        tcp_offset: [0.0; 3],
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

fn gripper() -> grasp_harness::robot::gripper::GripperConfig {
    grasp_harness::robot::gripper::GripperConfig {
        pad_links: vec!["f1_link".into(), "f2_link".into()],
        ..common::chain_gripper()
    }
}

#[test]
fn a_20000_link_chain_loads_without_pathological_cost() {
    let n = std::env::var("LONG_CHAIN_LINKS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(20_000);
    let text = chain_urdf(n);
    let path = Path::new("/nonexistent/chain.urdf");
    let start = Instant::now();
    let urdf = parse_urdf(&text, path).expect("parses");
    let parsed = start.elapsed();
    let m = RobotModel::from_urdf(urdf, path, &cfg(n), &gripper()).expect("loads");
    eprintln!(
        "{n} links: parse {:.2} s, model {:.2} s",
        parsed.as_secs_f64(),
        (start.elapsed() - parsed).as_secs_f64()
    );
    assert_eq!(m.links.len(), n + 2);
    assert_eq!(m.chain.len(), n);
    assert_eq!(m.dof(), 2);
}
