//! The physics passes a law it did not see (issue 14): a parallel grip holds a cylinder of
//! mass m against gravity when 2 μ F ≥ m g (μ the pad–cylinder friction, F the grip force
//! per pad). Tested through `grasp-harness sweep`: one deterministic cylinder, the grip
//! setting swept around the law's threshold, 1 trial per value; the smallest value that
//! lifts and holds must be within 10 % of the law, every value below 0.9 × the law must slip
//! and every value above 1.1 × must hold.
//!
//! - Panda: `physics.finger_max_force` is the force limit of each finger's prismatic motor,
//!   so F = finger_max_force and F* = m g / (2 μ).
//! - UR5e + Robotiq 2F-85 (needs ../shared): `physics.finger_max_force` is the torque τ on
//!   the revolute `finger_joint`, whose coupling alone drives the linkage. By virtual work
//!   (the pads move apart by dw when the drive turns by dθ, each by dw/2 against F):
//!   τ = F |dw/dθ|, so τ* = m g / (2 μ) · |dw/dθ| at the θ where the pad-to-pad width w(θ)
//!   (`RobotModel::pad_distance`) equals the cylinder's diameter.

mod common;
use common::*;

use std::path::Path;

use grasp_harness::robot::model::RobotModel;

/// Gravity of the scenes (physics.gravity), m/s².
const G: f64 = 9.81;
/// The cylinder of every trial: radius, height (m), on the x axis 0.5 m from the base.
const RADIUS: f64 = 0.03;
const HEIGHT: f64 = 0.14;

/// The grip values of a sweep, as fractions of the law's threshold: coarse far from it,
/// 2.5 % steps across the ±10 % band. At most 1.4 ×: the Panda's finger motor is
/// acceleration-based, and on a 60 mm cylinder its PD term asks for no more than about 4.9 N
/// (finger mass 0.015 kg × finger_kp 1e4 × 0.03 m from `closed`), so above that
/// finger_max_force no longer sets the grip (rows identical from 4.9 N to 20 N).
const FRACTIONS: [f64; 13] = [
    0.5, 0.8, 0.9, 0.95, 0.975, 1.0, 1.025, 1.05, 1.075, 1.1, 1.15, 1.25, 1.4,
];

/// The law's grip force per pad at the hold threshold, N.
fn threshold_force(m: f64, mu: f64) -> f64 {
    m * G / (2.0 * mu)
}

/// One swept value's trial.
#[derive(Debug)]
struct Trial {
    value: f64,
    outcome: String,
    lift_dz: Option<f64>,
    /// `robust_held`, with `[robustness]` on.
    robust_held: Option<bool>,
}

/// The `--set` arguments that make the scene one deterministic cylinder of mass `m` with
/// pad–cylinder friction exactly `mu` (both colliders at `mu`, so any combine rule gives it).
fn cylinder_sets(m: f64, mu: f64) -> Vec<String> {
    let mut sets = Vec::new();
    for (field, v) in [
        ("radius", RADIUS),
        ("height", HEIGHT),
        ("mass", m),
        ("distance", 0.5),
        ("bearing_deg", 0.0),
    ] {
        sets.push(format!("cylinder.{field}.min={v}"));
        sets.push(format!("cylinder.{field}.max={v}"));
    }
    sets.push(format!("cylinder.friction={mu}"));
    sets.push(format!("physics.finger_friction={mu}"));
    sets
}

/// Runs `grasp-harness sweep --vary physics.finger_max_force=values` (1 dynamic trial per
/// value) on `scene_file` with the cylinder of (m, μ) and `extra` settings; returns the
/// trials in sweep order.
fn sweep(scene_file: &Path, m: f64, mu: f64, values: &[f64], extra: &[&str]) -> Vec<Trial> {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("sweep");
    let list: Vec<String> = values.iter().map(|v| format!("{v:.5}")).collect();
    let vary = format!("physics.finger_max_force={}", list.join(","));
    let sets: Vec<String> = cylinder_sets(m, mu)
        .into_iter()
        .chain(extra.iter().map(|s| s.to_string()))
        .collect();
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
    for s in &sets {
        args.extend(["--set", s]);
    }
    let o = harness(&args);
    assert_eq!(o.status.code(), Some(0), "sweep failed: {}", stderr(&o));
    let mut r = csv::Reader::from_path(out.join("sweep.csv")).unwrap();
    let h = r.headers().unwrap().clone();
    let col = |n: &str| h.iter().position(|x| x == n).unwrap();
    let (v, f) = (col("physics.finger_max_force"), col("folder"));
    r.records()
        .map(|x| {
            let x = x.unwrap();
            let mut t = csv::Reader::from_path(out.join(&x[f]).join("trials.csv")).unwrap();
            let th = t.headers().unwrap().clone();
            let tcol = |n: &str| th.iter().position(|x| x == n).unwrap();
            let row = t.records().next().unwrap().unwrap();
            Trial {
                value: x[v].parse().unwrap(),
                outcome: row[tcol("outcome")].to_string(),
                lift_dz: row[tcol("lift_dz")].parse().ok(),
                robust_held: row[tcol("robust_held")].parse().ok(),
            }
        })
        .collect()
}

/// The sweep's table, one line per value, for the failure messages and `--nocapture`.
fn table(label: &str, theory: f64, trials: &[Trial]) -> String {
    let mut s =
        format!("{label}: law threshold {theory:.4}\n  value     x law  outcome   lift_dz\n");
    for t in trials {
        let dz = t.lift_dz.map_or("-".to_string(), |d| format!("{:+.4}", d));
        s.push_str(&format!(
            "  {:<8.4}  {:<5.3}  {:<8}  {dz}\n",
            t.value,
            t.value / theory,
            t.outcome
        ));
    }
    s
}

/// Asserts the law on a sweep around `theory`: the first success within 10 %, every value
/// below 0.9 × fails, every value above 1.1 × succeeds. Returns the measured threshold.
fn assert_law(label: &str, theory: f64, trials: &[Trial]) -> f64 {
    let t = table(label, theory, trials);
    eprint!("{t}");
    let first = trials
        .iter()
        .find(|x| x.outcome == "success")
        .unwrap_or_else(|| panic!("no value holds the cylinder\n{t}"));
    let ratio = first.value / theory;
    assert!(
        (ratio - 1.0).abs() <= 0.1,
        "Coulomb's law 2 μ F ≥ m g: the measured threshold {:.4} is {:.3} × the law's {theory:.4}, \
         outside ±10 %\n{t}",
        first.value,
        ratio
    );
    for x in trials {
        let r = x.value / theory;
        if r < 0.9 - 1e-9 {
            assert_ne!(
                x.outcome, "success",
                "{:.4} is {r:.3} × the law's threshold and still holds the cylinder\n{t}",
                x.value
            );
        }
        if r > 1.1 + 1e-9 {
            assert_eq!(
                x.outcome, "success",
                "{:.4} is {r:.3} × the law's threshold and does not hold the cylinder\n{t}",
                x.value
            );
        }
    }
    first.value
}

#[test]
fn the_panda_holds_a_cylinder_from_m_g_over_2_mu_on() {
    for (m, mu) in PAIRS {
        let theory = threshold_force(m, mu);
        let values: Vec<f64> = FRACTIONS.iter().map(|f| f * theory).collect();
        let trials = sweep(&scene("default.toml"), m, mu, &values, &[]);
        // Below the threshold the cylinder slips out of the pads (it is not missed,
        // knocked or unreached: the pads did close on it).
        for x in trials.iter().filter(|x| x.value < 0.9 * theory) {
            assert_eq!(x.outcome, "dropped", "{x:?}");
        }
        assert_law(&format!("Panda, m = {m} kg, μ = {mu}"), theory, &trials);
    }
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

/// The law's drive torque at the hold threshold for the 2F-85: τ* = m g / (2 μ) · |dw/dθ|.
fn threshold_torque(model: &RobotModel, m: f64, mu: f64) -> f64 {
    let (_, slope) = width_slope(model, 2.0 * RADIUS);
    threshold_force(m, mu) * slope.abs()
}

/// The (m, μ) pairs of both robots' tests.
const PAIRS: [(f64, f64); 3] = [(0.3, 0.9), (0.3, 0.5), (0.6, 0.9)];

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

#[test]
fn the_2f85_holds_a_cylinder_from_its_virtual_work_torque_on() {
    if shared().is_none() {
        return;
    }
    let model = ur5e_model();
    for (m, mu) in PAIRS {
        let theory = threshold_torque(&model, m, mu);
        let values: Vec<f64> = FRACTIONS.iter().map(|f| f * theory).collect();
        // The linkage closes at a speed proportional to the drive torque (about 1.7 rad/s
        // per N·m), so at 0.08 N·m it needs 2 s to reach a 60 mm cylinder: the close phase
        // is 2.5 s instead of 0.5 s, or the low torques would be `missed`, not slips.
        let trials = sweep(
            &scene("ur5e-2f85.toml"),
            m,
            mu,
            &values,
            &["motion.close=2.5"],
        );
        for x in trials.iter().filter(|x| x.value < 0.9 * theory) {
            assert_eq!(x.outcome, "dropped", "{x:?}");
        }
        assert_law(
            &format!("UR5e + 2F-85, m = {m} kg, μ = {mu} (N·m)"),
            theory,
            &trials,
        );
    }
}

/// A sweep around `theory` with the robustness phase pulling the held cylinder straight up
/// at peak acceleration `a`, once; a trial counts as a success when the cylinder slipped
/// less than 2 mm in the pads during the tug (below the law it slides 2–10 mm in that one
/// tug, above 1.1 × the law under 0.5 mm).
fn vertical_pull(
    scene_file: &Path,
    m: f64,
    mu: f64,
    a: f64,
    theory: f64,
    extra: &[&str],
) -> Vec<Trial> {
    let values: Vec<f64> = FRACTIONS.iter().map(|f| f * theory).collect();
    let accel = format!("robustness.accelerations=[{a:.1}]");
    let mut sets = vec![
        "robustness.enabled=true",
        "robustness.directions=[[0.0, 0.0, 1.0]]",
        accel.as_str(),
        "robustness.slip_limit=0.002",
    ];
    sets.extend(extra);
    sweep(scene_file, m, mu, &values, &sets)
        .into_iter()
        .map(|t| Trial {
            outcome: match t.robust_held {
                Some(true) => "success".into(),
                Some(false) => "slipped".into(),
                None => format!("{} (not tugged)", t.outcome),
            },
            ..t
        })
        .collect()
}

/// Pulled up at a, the grip must carry m (g + a): F* = m (g + a) / (2 μ).
#[test]
fn the_panda_holds_a_vertical_pull_from_m_g_plus_a_over_2_mu_on() {
    for (m, mu, a) in [(0.3, 0.9, 5.0), (0.3, 0.9, 10.0), (0.3, 0.5, 2.0)] {
        let theory = m * (G + a) / (2.0 * mu);
        let trials = vertical_pull(&scene("default.toml"), m, mu, a, theory, &[]);
        let label = format!("Panda pulled up at {a} m/s², m = {m} kg, μ = {mu}");
        assert_law(&label, theory, &trials);
    }
}

/// The 2F-85 pulled up at a: τ* = m (g + a) / (2 μ) · |dw/dθ| (the static τ* × (g + a)/g).
#[test]
fn the_2f85_holds_a_vertical_pull_from_its_virtual_work_torque_on() {
    if shared().is_none() {
        return;
    }
    let model = ur5e_model();
    let (m, mu, a) = (0.3, 0.9, 5.0);
    let theory = threshold_torque(&model, m, mu) * (G + a) / G;
    let ur = scene("ur5e-2f85.toml");
    let trials = vertical_pull(&ur, m, mu, a, theory, &["motion.close=2.5"]);
    let label = format!("UR5e + 2F-85 pulled up at {a} m/s², m = {m} kg, μ = {mu} (N·m)");
    assert_law(&label, theory, &trials);
}
