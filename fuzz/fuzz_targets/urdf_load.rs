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
    };
    let gripper = grasp_harness::robot::gripper::GripperConfig {
        urdf: None,
        mount_link: None,
        mount_xyz: [0.0; 3],
        mount_rpy: [0.0; 3],
        prefix: "gripper_".into(),
        drive_joint: "f1".into(),
        open: 0.01,
        closed: 0.0,
        pad_links: vec!["l3".into(), "l4".into()],
    };
    let model = grasp_harness::robot::model::RobotModel::from_urdf(urdf, path, &cfg, &gripper);
    if let Ok(mut model) = model {
        model.skip_touching_gripper_pairs(0.005);
        let _ = model.tcp_pose(&model.home);
        let _ = model.link_poses(&model.home, model.gripper.open);
        let _ = model.tcp_jacobian(&model.home);
    }
});
