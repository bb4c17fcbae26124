//! Fuzzes the harness's URDF path: parsing, mesh resolution, the kinematic model built for
//! the scene's joint names, and forward kinematics at home.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let path = std::path::Path::new("/nonexistent/fuzz.urdf");
    let Ok(urdf) = grasp_harness::robot::urdf::parse_urdf(text, path) else { return };
    let cfg = grasp_harness::robot::model::RobotConfig {
        urdf: path.into(),
        arm_joints: vec!["j1".into(), "j2".into()],
        finger_joints: vec!["f1".into(), "f2".into()],
        finger_links: vec!["l3".into(), "l4".into()],
        tcp_link: "l2".into(),
        tcp_offset: [0.0, 0.0, 0.1],
        home: vec![0.0, 0.0],
        finger_open: 0.01,
        package_paths: Vec::new(),
        mesh_collision: Default::default(),
    };
    if let Ok(model) = grasp_harness::robot::model::RobotModel::from_urdf(urdf, path, &cfg) {
        let _ = model.tcp_pose(&model.home);
        let _ = model.link_poses(&model.home, model.finger_open);
        let _ = model.tcp_jacobian(&model.home);
    }
});
