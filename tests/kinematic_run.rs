//! End to end: the real binary on the real scenes in kinematic mode, files checked.

mod common;
use common::*;

use grasp_harness::run::csv::read_rows;

fn run_kinematic(
    scene_name: &str,
    trials: &str,
    extra: &[&str],
) -> (tempfile::TempDir, std::path::PathBuf, std::process::Output) {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("run");
    let sc = scene(scene_name);
    let mut args = vec![
        "--scene",
        sc.to_str().unwrap(),
        "--mode",
        "kinematic",
        "--trials",
        trials,
        "--seed",
        "5",
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ];
    args.extend_from_slice(extra);
    let o = harness(&args);
    (d, out, o)
}

const SPEC_COLUMNS: &str = "trial,seed,cyl_x,cyl_y,cyl_z,axis_x,axis_y,axis_z,radius,height,mass,candidate,candidate_kind,theta,standoff,candidates_tried,reject_ik,reject_limits,reject_table,reject_cylinder,reject_self,ik_iterations,ik_pos_err,ik_rot_err,reach_err,cyl_shift_before_close,cyl_tilt_before_close,contacts_after_close,contacts_after_hold,lift_dz,outcome,sim_steps";

#[test]
fn default_scene_kinematic_run_writes_consistent_files() {
    let (_d, out, o) = run_kinematic("default.toml", "300", &[]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let text = std::fs::read_to_string(out.join("trials.csv")).unwrap();
    assert!(
        text.starts_with(SPEC_COLUMNS),
        "SPEC §4 columns first, in order"
    );
    let (rows, _) = read_rows(&out.join("trials.csv")).unwrap();
    assert_eq!(rows.len(), 300);
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["trials"], 300);
    assert_eq!(s["mode"], "kinematic");
    assert_eq!(s["scene"], "default");
    assert_eq!(s["complete"], true);
    let mut successes = 0;
    for (i, r) in rows.iter().enumerate() {
        assert_eq!(r.trial, i as u64);
        assert_eq!(r.seed, 5);
        // Upright placement within the scene's distributions.
        let rho = (r.cyl_x * r.cyl_x + r.cyl_y * r.cyl_y).sqrt();
        assert!((0.35..=0.65).contains(&rho), "rho {rho}");
        assert!((r.cyl_z - r.height / 2.0).abs() < 1e-12);
        assert_eq!((r.axis_x, r.axis_y, r.axis_z), (0.0, 0.0, 1.0));
        let rejected =
            r.reject_ik + r.reject_limits + r.reject_table + r.reject_cylinder + r.reject_self;
        match r.outcome.as_str() {
            "success" => {
                successes += 1;
                assert!(r.candidate >= 0 && r.candidate <= 16);
                assert_eq!(
                    rejected + 1,
                    r.candidates_tried,
                    "every tried candidate but the accepted one has a reason"
                );
                assert!(r.ik_pos_err.unwrap() <= 0.001 && r.ik_rot_err.unwrap() <= 0.01);
                let kind = match r.candidate {
                    0 => "primary",
                    1..=11 => "angle",
                    _ => "radius",
                };
                assert_eq!(r.candidate_kind, kind);
            }
            "no_candidate" => {
                assert_eq!(r.candidate, -1);
                assert_eq!(r.candidate_kind, "none");
                assert_eq!(r.candidates_tried, 17);
                assert_eq!(rejected, 17);
            }
            other => panic!("kinematic mode produced {other}"),
        }
        // Columns a kinematic run does not measure are empty.
        assert!(
            r.dynamic.sim_steps.is_none()
                && r.dynamic.lift_dz.is_none()
                && r.dynamic.reach_err.is_none()
        );
    }
    assert_eq!(s["successes"], successes);
    assert_eq!(s["outcomes"]["success"], successes);
    let hist_total: u64 = s["candidate_histogram"]
        .as_object()
        .unwrap()
        .values()
        .map(|v| v.as_u64().unwrap())
        .sum();
    assert_eq!(hist_total, 300);
    for o in [
        "success",
        "no_candidate",
        "unreached",
        "knocked",
        "missed",
        "dropped",
        "unstable",
    ] {
        assert!(s["outcomes"].get(o).is_some(), "outcome {o} listed");
    }
    // The seed's strategy really does work for most upright cylinders, and SPEC §1 says
    // short ones get no candidate: both must show.
    assert!(successes > 150, "reachability {successes}/300");
    let short_fail = rows
        .iter()
        .filter(|r| r.height < 0.095 && r.outcome.as_str() == "no_candidate")
        .count();
    let short = rows.iter().filter(|r| r.height < 0.095).count();
    assert!(
        short > 0 && short_fail * 10 >= short * 8,
        "short cylinders: {short_fail}/{short} no_candidate"
    );
    // The terminal summary reads well.
    let human = stdout(&o);
    assert!(
        human.contains("95% Wilson interval") && human.contains("no_candidate"),
        "{human}"
    );
}

#[test]
fn thread_count_does_not_change_a_byte() {
    let (_a, out1, o1) = run_kinematic("default.toml", "120", &["--threads", "1"]);
    let (_b, out2, o2) = run_kinematic("default.toml", "120", &["--threads", "2"]);
    assert_eq!(o1.status.code(), Some(0));
    assert_eq!(o2.status.code(), Some(0));
    let a = std::fs::read(out1.join("trials.csv")).unwrap();
    let b = std::fs::read(out2.join("trials.csv")).unwrap();
    assert!(a == b, "trials.csv differs between 1 and 2 threads");
}

#[test]
fn lying_and_free_axis_scenes_run() {
    for (name, axis_check) in [("lying.toml", 0), ("free-axis.toml", 1)] {
        let (_d, out, o) = run_kinematic(name, "60", &[]);
        assert_eq!(o.status.code(), Some(0), "{name}: {}", stderr(&o));
        let (rows, _) = read_rows(&out.join("trials.csv")).unwrap();
        assert_eq!(rows.len(), 60);
        for r in &rows {
            let n = (r.axis_x.powi(2) + r.axis_y.powi(2) + r.axis_z.powi(2)).sqrt();
            assert!((n - 1.0).abs() < 1e-12);
            if axis_check == 0 {
                assert_eq!(r.axis_z, 0.0);
                assert!((r.cyl_z - r.radius).abs() < 1e-12);
            } else {
                assert!((0.10..=0.40).contains(&r.cyl_z));
            }
        }
        assert!(
            rows.iter().any(|r| r.outcome.as_str() == "success"),
            "{name}: some candidate accepted"
        );
    }
}
