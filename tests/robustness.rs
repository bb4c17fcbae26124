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

#[test]
fn harder_tugs_lose_more_grasps() {
    let d = tempfile::tempdir().unwrap();
    let held = |name: &str, accel: &str| {
        let out = d.path().join(name);
        let set = format!("robustness.accelerations=[{accel}]");
        let o = run(&out, &["--set", "robustness.enabled=true", "--set", &set]);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        let rows = rows(&out);
        let tugged = rows.iter().filter(|r| !r[1].is_empty()).count();
        let held = rows.iter().filter(|r| r[2] == "true").count();
        (tugged, held)
    };
    let (gentle_n, gentle) = held("gentle", "0.5");
    let (hard_n, hard) = held("hard", "60.0");
    assert_eq!(gentle_n, hard_n);
    assert!(gentle_n > 0);
    assert_eq!(gentle, gentle_n, "0.5 m/s^2 tugs lose no grasp");
    assert!(
        hard < gentle,
        "60 m/s^2 tugs must lose some: {hard} of {hard_n}"
    );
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
