//! The robustness phase after the hold (`[robustness]`): off by default and then absent
//! from the rows; on, every success is tugged and gets its slip, held flag and largest
//! survived acceleration, while the outcome stays the hold's; harder tugs lose more grasps;
//! a bad section is one error line.

mod common;
use common::*;

use std::path::Path;

fn run(out: &Path, extra: &[&str]) -> std::process::Output {
    let mut args = vec![
        "run",
        "--quiet",
        "--trials",
        "6",
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend(extra);
    harness(&args)
}

/// (outcome, robust_slip_mm, robust_held, robust_max_accel) per row.
fn rows(dir: &Path) -> Vec<[String; 4]> {
    let mut r = csv::Reader::from_path(dir.join("trials.csv")).unwrap();
    let h = r.headers().unwrap().clone();
    let col = |n: &str| h.iter().position(|x| x == n).unwrap();
    let cols = [
        col("outcome"),
        col("robust_slip_mm"),
        col("robust_held"),
        col("robust_max_accel"),
    ];
    r.records()
        .map(|x| {
            let x = x.unwrap();
            cols.map(|c| x[c].to_string())
        })
        .collect()
}

#[test]
fn tugs_measure_successes_and_leave_outcomes_alone() {
    let d = tempfile::tempdir().unwrap();
    let (off, on) = (d.path().join("off"), d.path().join("on"));
    assert_eq!(run(&off, &[]).status.code(), Some(0));
    let o = run(&on, &["--set", "robustness.enabled=true"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let (off, on) = (rows(&off), rows(&on));
    assert!(off.iter().all(|r| r[1..].iter().all(|c| c.is_empty())));
    for (a, b) in off.iter().zip(&on) {
        assert_eq!(a[0], b[0], "the tugs must not change the outcome");
        let tugged = !b[1].is_empty();
        assert_eq!(tugged, b[0] == "success", "{b:?}");
        if tugged {
            assert!(b[2] == "true" || b[2] == "false");
            let slip: f64 = b[1].parse().unwrap();
            let held = b[2] == "true";
            // Held means it never slipped past the limit (10 mm in the default section).
            assert!(!held || slip <= 10.0, "{b:?}");
            let max: f64 = b[3].parse().unwrap();
            assert!([0.0, 5.0, 10.0, 20.0].contains(&max), "{b:?}");
            assert!(!held || max == 20.0, "held through every tug: {b:?}");
        }
    }
    assert!(on.iter().any(|r| r[0] == "success"));
}

/// One column of every row, by name.
fn column(dir: &Path, name: &str) -> Vec<String> {
    let mut r = csv::Reader::from_path(dir.join("trials.csv")).unwrap();
    let c = r.headers().unwrap().iter().position(|x| x == name).unwrap();
    r.records().map(|x| x.unwrap()[c].to_string()).collect()
}

/// Harder tugs lose grasps by slipping, not by being skipped: at 60 m/s² over 0.1 s every
/// tug is short enough to reach; with pad and cylinder friction 0.3 the 20 N grip carries
/// 2 × 0.3 × 20 = 12 N, less than m (g + a) for m > 0.17 kg, so the grasps that the gentle
/// tugs keep are lost by slip past the limit (and none is kept past its heaviest tug).
#[test]
fn harder_tugs_lose_more_grasps() {
    let d = tempfile::tempdir().unwrap();
    let held = |name: &str, accel: &str| {
        let out = d.path().join(name);
        let set = format!("robustness.accelerations=[{accel}]");
        let o = run(
            &out,
            &[
                "--set",
                "robustness.enabled=true",
                "--set",
                "robustness.move_time=0.1",
                "--set",
                "physics.finger_friction=0.3",
                "--set",
                "cylinder.friction=0.3",
                "--set",
                &set,
            ],
        );
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        let not_done = column(&out, "robust_not_done");
        assert!(
            not_done.iter().all(|n| n.is_empty() || n == "0"),
            "every 0.1 s tug is within reach: {not_done:?}"
        );
        let rows = rows(&out);
        let tugged = rows.iter().filter(|r| !r[1].is_empty()).count();
        let held = rows.iter().filter(|r| r[2] == "true").count();
        let slipped = rows
            .iter()
            .filter(|r| r[2] == "false" && r[1].parse::<f64>().unwrap() > 10.0)
            .count();
        (tugged, held, slipped)
    };
    let (gentle_n, gentle, _) = held("gentle", "0.5");
    let (hard_n, hard, slipped) = held("hard", "60.0");
    assert_eq!(gentle_n, hard_n);
    assert!(gentle_n > 0);
    assert_eq!(gentle, gentle_n, "0.5 m/s^2 tugs lose no grasp");
    assert!(
        hard < gentle,
        "60 m/s^2 tugs must lose some: {hard} of {hard_n}"
    );
    assert_eq!(
        slipped,
        hard_n - hard,
        "every lost grasp slipped past the limit"
    );
}

/// The tugs are the straight lines they claim to be: with the kinematic arm the measured
/// peak acceleration of the TCP is within 10 % of the nominal on every tug of every trial
/// (the joint-space tugs this replaced overshot by 6.5× in median on the trials they lost).
#[test]
fn tugs_accelerate_the_tcp_as_asked() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("straight");
    let mut args = vec!["run", "--quiet", "--trials", "24", "--out"];
    args.push(out.to_str().unwrap());
    args.extend(["--set", "robustness.enabled=true"]);
    let o = harness(&args);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let dev: Vec<f64> = column(&out, "robust_accel_dev")
        .iter()
        .filter(|x| !x.is_empty())
        .map(|x| x.parse().unwrap())
        .collect();
    assert!(dev.len() >= 10, "enough tugged trials: {}", dev.len());
    assert!(dev.iter().all(|&x| x <= 0.10), "{dev:?}");
}

/// A static grip does not creep: over 10 m/s² tugs in five directions a held cylinder ends
/// less than 0.05 mm from where it started in the pads (median under 0.02 mm; the solver's
/// creep before the friction anchors was 0.4 mm per tug), for the Panda hand and for the
/// 2F-85 linkage; at most one held trial in eight may creep more.
#[test]
fn held_cylinders_do_not_creep() {
    for file in ["default.toml", "ur5e-2f85.toml"] {
        if file != "default.toml" && shared().is_none() {
            continue;
        }
        let d = tempfile::tempdir().unwrap();
        let out = d.path().join("creep");
        let o = harness(&[
            "run",
            "--quiet",
            "--trials",
            "16",
            "--scene",
            scene(file).to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--set",
            "robustness.enabled=true",
            "--set",
            "robustness.accelerations=[10.0]",
        ]);
        assert_eq!(o.status.code(), Some(0), "{file}: {}", stderr(&o));
        let creep = column(&out, "robust_creep_mm");
        let held = column(&out, "robust_held");
        let kept: Vec<f64> = creep
            .iter()
            .zip(&held)
            .filter(|(_, h)| *h == "true")
            .map(|(c, _)| c.parse().unwrap())
            .collect();
        assert!(!kept.is_empty(), "{file}: no held trial");
        // Rare outliers are a known residual (docs/physics.md): 2 of 61 held default
        // trials crept more, the worst 3.9 mm on a vertical tug.
        let creeping = kept.iter().filter(|&&c| c >= 0.05).count();
        assert!(creeping * 8 <= kept.len(), "{file}: {kept:?}");
        let mut sorted = kept.clone();
        sorted.sort_by(f64::total_cmp);
        assert!(
            sorted[sorted.len() / 2] < 0.02,
            "{file}: median creep {kept:?}"
        );
    }
}

#[test]
fn a_bad_robustness_section_is_an_error() {
    let d = tempfile::tempdir().unwrap();
    let o = run_two_kinematic(
        &scene("default.toml"),
        &d.path().join("out"),
        &[
            "--set",
            "robustness.enabled=true",
            "--set",
            "robustness.directions=[[0.0, 0.0, 0.0]]",
        ],
    );
    assert_bad_input(&o, &["robustness.directions[0]", "zero vector"]);
}
