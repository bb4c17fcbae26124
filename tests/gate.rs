//! The CI regression gate: passes on the baseline's own settings, fails with exit 1 and a
//! readable report on a degraded configuration, errors with exit 2 on a foreign or corrupt
//! baseline; the committed baseline holds what `.ci/run` gates. (The paired, sequential and
//! multi-scene gate of issue 21: `tests/gate_paired.rs`.)

mod common;
use common::*;

fn write_baseline(dir: &std::path::Path, mode: &str, trials: &str) -> std::path::PathBuf {
    let b = dir.join("baseline.json");
    let o = harness(&[
        "check",
        "--baseline",
        b.to_str().unwrap(),
        "--write",
        "--mode",
        mode,
        "--trials",
        trials,
        "--seed",
        "3",
        "--out",
        dir.join(format!("base-{mode}")).to_str().unwrap(),
        "--quiet",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    b
}

#[test]
fn gate_passes_on_its_own_settings_and_fails_on_low_friction() {
    let d = tempfile::tempdir().unwrap();
    let b = write_baseline(d.path(), "dynamic", "40");
    let out = d.path().join("now");
    let o = harness(&[
        "check",
        "--baseline",
        b.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}{}", stdout(&o), stderr(&o));
    assert!(stdout(&o).starts_with("PASS"), "{}", stdout(&o));

    let o = harness(&[
        "check",
        "--baseline",
        b.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
        "--set",
        "physics.finger_friction=0.05",
        "--set",
        "cylinder.friction=0.05",
    ]);
    let report = stdout(&o);
    assert_eq!(o.status.code(), Some(1), "{report}{}", stderr(&o));
    assert!(report.starts_with("REGRESSION"), "{report}");
    assert!(
        report.contains("physics.finger_friction: 0.9 → 0.05"),
        "{report}"
    );
    assert!(report.contains("cylinder.friction: 0.9 → 0.05"), "{report}");
    assert!(
        report.contains("Wilson 95%") && report.contains("p = "),
        "{report}"
    );
    assert!(
        report.contains("dropped:") || report.contains("missed:"),
        "grown outcomes named: {report}"
    );
}

#[test]
fn gate_judges_an_existing_run_folder_and_applies_the_floor() {
    let d = tempfile::tempdir().unwrap();
    let b = write_baseline(d.path(), "kinematic", "200");
    let run = d.path().join("base-kinematic");
    let o = harness(&[
        "check",
        "--baseline",
        b.to_str().unwrap(),
        "--run",
        run.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stdout(&o));
    let o = harness(&[
        "check",
        "--baseline",
        b.to_str().unwrap(),
        "--run",
        run.to_str().unwrap(),
        "--min-rate",
        "0.99",
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stdout(&o));
    assert!(
        stdout(&o).contains("0.99") || stdout(&o).contains("99.0%"),
        "{}",
        stdout(&o)
    );
}

#[test]
fn baseline_for_another_mode_is_an_error() {
    let d = tempfile::tempdir().unwrap();
    let b = write_baseline(d.path(), "kinematic", "20");
    let o = harness(&[
        "check",
        "--baseline",
        b.to_str().unwrap(),
        "--mode",
        "dynamic",
        "--out",
        d.path().join("x").to_str().unwrap(),
        "--quiet",
    ]);
    assert_bad_input(&o, &["baseline.json", "dynamic"]);
}

#[test]
fn baseline_for_another_scene_is_an_error() {
    let d = tempfile::tempdir().unwrap();
    let b = write_baseline(d.path(), "kinematic", "20");
    let o = harness(&[
        "check",
        "--baseline",
        b.to_str().unwrap(),
        "--mode",
        "kinematic",
        "--scene",
        scene("lying.toml").to_str().unwrap(),
        "--out",
        d.path().join("x").to_str().unwrap(),
        "--quiet",
    ]);
    assert_bad_input(&o, &["baseline.json", "lying"]);
}

#[test]
fn corrupt_baseline_is_an_error() {
    let d = tempfile::tempdir().unwrap();
    let b = write(
        d.path(),
        "baseline.json",
        "{\"format_version\": 2, \"entries\": [ {\"scene\": ",
    );
    let o = harness(&["check", "--baseline", b.to_str().unwrap(), "--quiet"]);
    assert_bad_input(&o, &["baseline.json", "JSON syntax error"]);
    let legend = grasp_harness::analysis::gate::codes::legend();
    let b = write(
        d.path(),
        "b2.json",
        &format!("{{\"format_version\": 2, \"outcome_codes\": \"{legend}\", \"entries\": [{{\"scene\": \"default\"}}]}}"),
    );
    let o = harness(&["check", "--baseline", b.to_str().unwrap(), "--quiet"]);
    assert_bad_input(&o, &["b2.json", "missing field"]);
}

/// The committed baseline parses (format 2) and holds the entries `.ci/run` gates: the
/// default scene in both modes and the UR5e + 2F-85, each recorded from today's scene file.
#[test]
fn committed_baseline_matches_the_scenes() {
    let b = grasp_harness::analysis::gate::baseline::Baseline::read(
        &repo().join("results/baseline.json"),
    )
    .expect("committed baseline parses");
    for (name, file, mode) in [
        ("default", "default.toml", "dynamic"),
        ("default", "default.toml", "kinematic"),
        ("ur5e-2f85", "ur5e-2f85.toml", "dynamic"),
    ] {
        let e = b.entry(name, mode).expect("entry");
        // The text a run records: the file's, or with `extends` the resolved scene.
        let text = grasp_harness::scene::load(&scene(file), &[]).unwrap().text;
        assert_eq!(
            e.scene_text, text,
            "results/baseline.json is stale for {name}/{mode}: regenerate it with `grasp-harness check --baseline results/baseline.json --write` and review the diff"
        );
        assert_eq!(e.scene_file, format!("scenes/{file}"));
    }
}

#[test]
fn bad_alpha_or_min_rate_is_refused_before_any_trial_runs() {
    let d = tempfile::tempdir().unwrap();
    // No baseline exists and no --run is given: a check that got past the arguments would
    // fail on the baseline (or run trials); the argument must be named first.
    let b = d.path().join("none.json");
    let out = d.path().join("never");
    for (arg, value) in [
        ("--alpha", "0"),
        ("--alpha", "1"),
        ("--alpha", "-0.5"),
        ("--alpha", "NaN"),
        ("--alpha", "inf"),
        ("--min-rate", "1.5"),
        ("--min-rate", "-0.1"),
        ("--min-rate", "NaN"),
    ] {
        let o = harness(&[
            "check",
            "--baseline",
            b.to_str().unwrap(),
            "--write",
            "--trials",
            "5",
            "--out",
            out.to_str().unwrap(),
            "--quiet",
            &format!("{arg}={value}"),
        ]);
        assert_bad_input(&o, &[&format!("argument {arg}: must be in")]);
        assert!(!out.exists(), "{arg} {value}: a trial ran");
        assert!(!b.exists(), "{arg} {value}: a baseline was written");
    }
}
