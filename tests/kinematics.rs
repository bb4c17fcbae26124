//! Forward kinematics of the project's Panda against the real third-party Panda, and IK
//! solve-back: FK(IK(pose)) residuals within the SPEC tolerances.

mod common;
use common::*;

use grasp_harness::robot::ik::{self, IkFailureKind, IkParams};
use grasp_harness::robot::model::RobotModel;
use grasp_harness::scene;
use grasp_harness::stop::Stop;
use nalgebra::Isometry3;
use rand::{Rng, SeedableRng};

fn default_robot() -> RobotModel {
    let s = scene::load(&scene("default.toml"), &[]).unwrap();
    RobotModel::load(&s.robot_files(), &s.scene.robot, &s.scene.gripper).unwrap()
}

fn random_q(r: &RobotModel, rng: &mut impl Rng, inset: f64) -> Vec<f64> {
    r.arm_limits
        .iter()
        .map(|l| rng.random_range(l.lower + inset..=l.upper - inset))
        .collect()
}

#[test]
fn project_panda_matches_the_real_panda_fk() {
    let Some(shared) = shared() else { return };
    let ours = default_robot();
    let loaded = scene::load(&scene("default.toml"), &[]).unwrap();
    let mut cfg = loaded.scene.robot.clone();
    cfg.tcp_link = "panda_grasptarget".into();
    cfg.tcp_offset = [0.0; 3];
    let files = grasp_harness::robot::model::RobotFiles {
        arm: shared.join("robots/franka_panda/panda.urdf"),
        gripper: None,
        package_paths: Vec::new(),
        srdf: None,
    };
    let theirs = RobotModel::load(&files, &cfg, &loaded.scene.gripper).unwrap();
    // The real URDF's OBJ meshes became convex hulls: geometry loaded, none dropped.
    for name in [
        "panda_link0",
        "panda_link3",
        "panda_hand",
        "panda_leftfinger",
    ] {
        let l = theirs.links.iter().find(|l| l.name == name).unwrap();
        assert!(!l.shapes.is_empty(), "{name} lost its mesh collider");
    }
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(42);
    let mut configs = vec![ours.home.clone()];
    for _ in 0..100 {
        configs.push(random_q(&ours, &mut rng, 0.0));
    }
    let mut worst: f64 = 0.0;
    for q in &configs {
        let a = ours.tcp_pose(q);
        let b = theirs.tcp_pose(q);
        let dp = (a.translation.vector - b.translation.vector).norm();
        let dr = a.rotation.angle_to(&b.rotation);
        worst = worst.max(dp);
        assert!(
            dp < 1e-6 && dr < 1e-6,
            "q = {q:?}: TCP differs by {dp} m, {dr} rad"
        );
    }
    eprintln!(
        "max TCP deviation over {} configurations: {worst:e} m",
        configs.len()
    );
}

#[test]
fn home_tcp_is_where_franka_says() {
    // Pinned from the real third-party URDF's panda_grasptarget at home (x = 0.3069 m,
    // z = 0.4853 m): a regression pin on how the chain and the TCP offset compose.
    let r = default_robot();
    let tcp = r.tcp_pose(&r.home);
    let t = tcp.translation.vector;
    assert!(
        (t.x - 0.306_890_6).abs() < 1e-6 && t.y.abs() < 1e-9 && (t.z - 0.485_282_1).abs() < 1e-6,
        "{t:?}"
    );
    // Hand z points straight down at home.
    let z = tcp.rotation * nalgebra::Vector3::z();
    assert!((z + nalgebra::Vector3::z()).norm() < 1e-9, "{z:?}");
}

#[test]
fn ik_solves_back_to_random_configurations() {
    let r = default_robot();
    let p = IkParams::default();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    let mut solved = 0;
    let n = 200;
    for _ in 0..n {
        let q = random_q(&r, &mut rng, 0.2);
        let target = r.tcp_pose(&q);
        if let Ok(sol) = ik::solve(&r, &target, &r.home, &p, &mut rng, Stop::NEVER) {
            solved += 1;
            let (dp, dr) = ik::residuals(&r, &sol.q, &target);
            assert!(
                dp <= p.pos_tol && dr <= p.rot_tol,
                "FK(IK) residual {dp} m {dr} rad"
            );
            assert!(
                (dp - sol.pos_err).abs() < 1e-9,
                "reported residual is the real one"
            );
            assert!(r.within_limits(&sol.q));
        }
    }
    // Every target is reachable by construction; restarts must find nearly all.
    assert!(solved as f64 >= 0.95 * n as f64, "solved {solved}/{n}");
}

#[test]
fn ik_from_the_answer_takes_no_iterations() {
    let r = default_robot();
    let q = vec![0.3, -0.2, 0.1, -2.0, 0.2, 1.8, 0.5];
    let target = r.tcp_pose(&q);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    let sol = ik::solve(&r, &target, &q, &IkParams::default(), &mut rng, Stop::NEVER).unwrap();
    assert_eq!(sol.iterations, 0);
    assert_eq!(sol.q, q);
}

#[test]
fn unreachable_target_fails_with_its_residual() {
    let r = default_robot();
    let target = Isometry3::translation(2.0, 0.0, 0.5);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    let f = ik::solve(
        &r,
        &target,
        &r.home,
        &IkParams::default(),
        &mut rng,
        Stop::NEVER,
    )
    .unwrap_err();
    assert_eq!(f.kind, IkFailureKind::NotConverged);
    assert!(
        f.pos_err > 0.8,
        "the arm reaches about 0.86 m from the shoulder; residual {}",
        f.pos_err
    );
    assert!(f.iterations > 0);
}

#[test]
fn jacobian_matches_finite_differences() {
    let r = default_robot();
    let q = vec![0.1, -0.5, 0.3, -1.8, 0.4, 1.2, -0.3];
    let (tcp, j) = r.tcp_jacobian(&q);
    let h = 1e-7;
    for i in 0..7 {
        let mut qh = q.clone();
        qh[i] += h;
        let t2 = r.tcp_pose(&qh);
        let lin = (t2.translation.vector - tcp.translation.vector) / h;
        let ang = (t2.rotation * tcp.rotation.inverse()).scaled_axis() / h;
        for k in 0..3 {
            assert!((j[(k, i)] - lin[k]).abs() < 1e-5, "J lin [{k},{i}]");
            assert!((j[(k + 3, i)] - ang[k]).abs() < 1e-5, "J ang [{k},{i}]");
        }
    }
}
