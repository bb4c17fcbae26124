//! The grip obeys Coulomb's law for the force a user sets (issue 19): a parallel grip with
//! normal force F per pad holds a cylinder of mass m accelerated at a when
//! 2 μ F ≥ m (g + a). Nothing was tuned to this law, so it tests the physics, through the
//! command line (`grasp-harness sweep`), one deterministic cylinder per swept value:
//!
//! - the grip-force law: at each `physics.grip_force` F the masses are swept around
//!   m* = 2 μ F / (g + a), a the lift's peak acceleration; every mass up to 0.9 m* is lifted
//!   and held, every mass from 1.1 m* is dropped, the largest one held is within 10 % of m*,
//!   and the pads' normal force columns (from the contact solver) are within 5 % of F;
//! - the tug law: a vertical tug at 10 m/s² holds a cylinder of 2 μ F / (1.1 (g + a)) with
//!   less than 0.05 mm of creep, and lets one of 2 μ F / (0.9 (g + a)) slip.
//!
//! Both robots: the Panda (two prismatic fingers, the second a servo of the first) and the
//! UR5e with the Robotiq 2F-85 (needs ../shared; a linkage whose five followers are coupled to
//! `finger_joint`, the drive's torque F |dw/dθ| by virtual work).

mod common;
use common::*;

use std::path::Path;

use grasp_harness::robot::model::RobotModel;

/// Gravity of the scenes (physics.gravity), m/s².
const G: f64 = 9.81;
/// The cylinder of every trial: radius, height (m), on the x axis 0.5 m from the base.
const RADIUS: f64 = 0.03;
const HEIGHT: f64 = 0.14;
/// Peak acceleration of the shipped lift, a minimum-jerk move of 0.10 m in 1.0 s: 10/√3 · D/T².
const LIFT_ACCEL: f64 = 5.773_502_691_896_258 * 0.10;

/// The masses of a sweep, as fractions of the law's largest mass: coarse far from it, 5 %
/// steps across the ±10 % band.
const FRACTIONS: [f64; 9] = [0.5, 0.8, 0.9, 0.95, 1.0, 1.05, 1.1, 1.2, 1.4];

/// One swept value's trial.
#[derive(Debug)]
struct Trial {
    mass: f64,
    outcome: String,
    lift_dz: Option<f64>,
    pad_forces: [Option<f64>; 2],
    robust_held: Option<bool>,
    robust_creep_mm: Option<f64>,
}

/// The `--set` arguments for one deterministic cylinder with pad–cylinder friction exactly
/// `mu` (both colliders at `mu`, so any combine rule gives it) and grip force `force`.
fn sets(mu: f64, force: f64) -> Vec<String> {
    let mut sets: Vec<String> = [
        ("radius", RADIUS),
        ("height", HEIGHT),
        ("distance", 0.5),
        ("bearing_deg", 0.0),
    ]
    .iter()
    .map(|(field, v)| format!("cylinder.{field}={v}"))
    .collect();
    sets.push(format!("cylinder.friction={mu}"));
    sets.push(format!("physics.finger_friction={mu}"));
    sets.push(format!("physics.grip_force={force}"));
    sets
}

/// Runs `grasp-harness sweep --vary cylinder.mass=masses` (1 dynamic trial per value) on
/// `scene_file` with `sets` and `extra`; returns the trials in sweep order.
fn sweep(scene_file: &Path, masses: &[f64], sets: &[String], extra: &[&str]) -> Vec<Trial> {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("sweep");
    let list: Vec<String> = masses.iter().map(|v| format!("{v:.5}")).collect();
    let vary = format!("cylinder.mass={}", list.join(","));
    let mut args = vec![
        "sweep",
        "--quiet",
        "--trials",
        "1",
        "--mode",
        "dynamic",
        "--scene",
        scene_file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--vary",
        &vary,
    ];
    for s in sets.iter().map(String::as_str).chain(extra.iter().copied()) {
        args.extend(["--set", s]);
    }
    let o = harness(&args);
    assert_eq!(o.status.code(), Some(0), "sweep failed: {}", stderr(&o));
    let mut r = csv::Reader::from_path(out.join("sweep.csv")).unwrap();
    let h = r.headers().unwrap().clone();
    let col = |n: &str| h.iter().position(|x| x == n).unwrap();
    let (v, f) = (col("cylinder.mass"), col("folder"));
    r.records()
        .map(|x| {
            let x = x.unwrap();
            let mut t = csv::Reader::from_path(out.join(&x[f]).join("trials.csv")).unwrap();
            let th = t.headers().unwrap().clone();
            let row = t.records().next().unwrap().unwrap();
            let cell = |n: &str| &row[th.iter().position(|x| x == n).unwrap()];
            Trial {
                mass: x[v].parse().unwrap(),
                outcome: cell("outcome").to_string(),
                lift_dz: cell("lift_dz").parse().ok(),
                pad_forces: [
                    cell("pad1_force").parse().ok(),
                    cell("pad2_force").parse().ok(),
                ],
                robust_held: cell("robust_held").parse().ok(),
                robust_creep_mm: cell("robust_creep_mm").parse().ok(),
            }
        })
        .collect()
}

/// The sweep's table, one line per value, for the failure messages and `--nocapture`.
fn table(label: &str, law: f64, trials: &[Trial]) -> String {
    let mut s = format!("{label}: the law's largest mass {law:.4} kg\n  mass (kg)  x law  outcome   lift_dz   pad forces (N)\n");
    for t in trials {
        let dz = t.lift_dz.map_or("-".to_string(), |d| format!("{:+.4}", d));
        let f = |x: Option<f64>| x.map_or("-".to_string(), |x| format!("{x:.2}"));
        s.push_str(&format!(
            "  {:<9.4}  {:<5.3}  {:<8}  {dz:<8}  {} / {}\n",
            t.mass,
            t.mass / law,
            t.outcome,
            f(t.pad_forces[0]),
            f(t.pad_forces[1])
        ));
    }
    s
}

/// The grip-force law on a mass sweep around `law` = 2 μ F / (g + a) at grip force `force`.
fn assert_law(label: &str, law: f64, force: f64, trials: &[Trial]) {
    let t = table(label, law, trials);
    eprint!("{t}");
    for x in trials {
        let r = x.mass / law;
        if r <= 0.9 + 1e-9 {
            assert_eq!(
                x.outcome, "success",
                "{r:.3} × the law's mass is not held\n{t}"
            );
        }
        if r >= 1.1 - 1e-9 {
            assert_eq!(x.outcome, "dropped", "{r:.3} × the law's mass is held\n{t}");
        }
        if x.outcome == "success" {
            for f in x.pad_forces {
                let f = f.expect("a held cylinder has pad forces");
                assert!(
                    (f / force - 1.0).abs() <= 0.05,
                    "pad normal force {f:.3} N is not within 5 % of grip_force {force} N\n{t}"
                );
            }
        }
    }
    let held = trials
        .iter()
        .filter(|x| x.outcome == "success")
        .map(|x| x.mass)
        .fold(0.0, f64::max);
    assert!(
        (held / law - 1.0).abs() <= 0.1,
        "the largest mass held, {held:.4} kg, is {:.3} × the law's {law:.4} kg\n{t}",
        held / law
    );
}

/// Sweeps masses around 2 μ F / (g + a_lift) at each grip force and asserts the law.
fn grip_force_law(robot: &str, scene_file: &Path, cases: &[(f64, f64)]) {
    for &(force, mu) in cases {
        let law = 2.0 * mu * force / (G + LIFT_ACCEL);
        let masses: Vec<f64> = FRACTIONS.iter().map(|f| f * law).collect();
        let trials = sweep(scene_file, &masses, &sets(mu, force), &[]);
        assert_law(
            &format!("{robot}, F = {force} N, μ = {mu}"),
            law,
            force,
            &trials,
        );
    }
}

#[test]
fn the_panda_holds_what_its_grip_force_holds_by_coulomb() {
    grip_force_law(
        "Panda",
        &scene("default.toml"),
        &[(5.0, 0.3), (10.0, 0.3), (20.0, 0.3)],
    );
}

#[test]
fn the_2f85_holds_what_its_grip_force_holds_by_coulomb() {
    if shared().is_none() {
        return;
    }
    // 20 and 40 N are in the 2F-85's rated range (20-235 N); 10 N below it.
    grip_force_law(
        "UR5e + 2F-85",
        &scene("ur5e-2f85.toml"),
        &[(10.0, 0.3), (20.0, 0.3), (40.0, 0.15)],
    );
}

/// A vertical tug at 10 m/s² (`[robustness]`, one tug, lost when the cylinder slips 2 mm in
/// the pads) on the cylinders 1.1 and 0.9 times inside the law at grip force `force`.
fn tug_law(robot: &str, scene_file: &Path, force: f64, mu: f64) {
    let a = 10.0;
    let limit = 2.0 * mu * force / (G + a);
    let masses = [limit / 1.1, limit / 0.9];
    let extra = [
        "robustness.enabled=true",
        "robustness.directions=[[0.0, 0.0, 1.0]]",
        "robustness.accelerations=[10.0]",
        "robustness.slip_limit=0.002",
    ];
    let trials = sweep(scene_file, &masses, &sets(mu, force), &extra);
    let t = table(
        &format!("{robot} pulled up at {a} m/s², F = {force} N, μ = {mu}"),
        limit,
        &trials,
    );
    eprint!("{t}");
    for x in &trials {
        eprintln!(
            "  mass {:.4}: held {:?}, creep {:?} mm",
            x.mass, x.robust_held, x.robust_creep_mm
        );
    }
    let (hold, slip) = (&trials[0], &trials[1]);
    assert_eq!(hold.outcome, "success", "{t}");
    assert_eq!(
        hold.robust_held,
        Some(true),
        "1.1 × inside the law: not held\n{t}"
    );
    let creep = hold.robust_creep_mm.expect("a tugged trial has its creep");
    assert!(
        creep <= 0.05,
        "held, but crept {creep:.4} mm in one tug (> 0.05)\n{t}"
    );
    assert_eq!(
        slip.outcome, "success",
        "0.9 ×: the lift itself must hold\n{t}"
    );
    assert_eq!(
        slip.robust_held,
        Some(false),
        "0.9 × inside the law: still held\n{t}"
    );
}

#[test]
fn the_panda_holds_a_tug_inside_the_law_and_lets_one_outside_it_slip() {
    tug_law("Panda", &scene("default.toml"), 20.0, 0.3);
}

#[test]
fn the_2f85_holds_a_tug_inside_the_law_and_lets_one_outside_it_slip() {
    if shared().is_none() {
        return;
    }
    tug_law("UR5e + 2F-85", &scene("ur5e-2f85.toml"), 20.0, 0.3);
}

/// The 2F-85's drive angle θ where the pads are `width` apart (arm at home), and dw/dθ there
/// (m/rad, negative: closing narrows the pads), by bisection and a central difference.
fn width_slope(model: &RobotModel, width: f64) -> (f64, f64) {
    let w = |g: f64| model.pad_distance(&model.home, g);
    let (mut lo, mut hi) = (model.gripper.open, model.gripper.closed);
    assert!(
        w(lo) > width && w(hi) < width,
        "{width} m is not in the gripper's range"
    );
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if w(mid) > width {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let theta = 0.5 * (lo + hi);
    let h = 1e-4;
    (theta, (w(theta + h) - w(theta - h)) / (2.0 * h))
}

fn ur5e_model() -> RobotModel {
    let s = grasp_harness::scene::load(&scene("ur5e-2f85.toml"), &[]).unwrap();
    RobotModel::load(&s.robot_files(), &s.scene.robot, &s.scene.gripper).unwrap()
}

/// The premises of τ = F |dw/dθ| on the 2F-85 at a 60 mm grip: each pad moves along the
/// closing direction (TCP y) by dw/2 per dθ without turning, and not along the TCP's x, the
/// direction of the weight in the side grasps of these trials (ee_x = world −z), so the
/// friction forces that carry the weight do (almost) no virtual work on the drive.
#[test]
fn the_2f85_pads_close_parallel_by_half_the_width_each() {
    if shared().is_none() {
        return;
    }
    let model = ur5e_model();
    let (theta, slope) = width_slope(&model, 2.0 * RADIUS);
    let tcp = model.tcp_pose(&model.home);
    let pad =
        |g: f64, k: usize| tcp.inverse() * model.link_poses(&model.home, g)[model.gripper.pads[k]];
    let h = 1e-4;
    for k in 0..2 {
        let (a, b) = (pad(theta - h, k), pad(theta + h, k));
        let v = (b.translation.vector - a.translation.vector) / (2.0 * h);
        let turn = (b.rotation * a.rotation.inverse()).angle() / (2.0 * h);
        eprintln!(
            "2F-85 pad {k} at θ = {theta:.4} rad (w = 60 mm): d(pad)/dθ = ({:+.5}, {:+.5}, {:+.5}) m/rad \
             in the TCP frame, turning {turn:.2e} rad/rad; dw/dθ = {slope:+.5} m/rad",
            v.x, v.y, v.z
        );
        // At the threshold each pad carries m g / 2 along x, so this motion adds at most
        // m g · |dx/dθ| per pad to the drive torque, a share 2 μ |dx/dθ| / |dw/dθ| of τ*
        // (dx/dθ = ±4e-5 m/rad: the vendor's linkage is not quite planar; the two pads
        // move oppositely, so their shares even cancel).
        assert!(
            4.0 * v.x.abs() / slope.abs() < 0.01,
            "pad {k} moves along the weight: {v:?}"
        );
        assert!(turn < 1e-6, "pad {k} turns as the drive turns: {turn}");
        assert!(
            (v.y.abs() - slope.abs() / 2.0).abs() < 0.01 * slope.abs(),
            "pad {k} closes by {} m/rad, not dw/dθ / 2 = {}",
            v.y.abs(),
            slope.abs() / 2.0
        );
    }
}
