//! The paired, per-trial, sequential gate (issue 21), on real runs of the real scenes:
//! lower finger friction fails it on 200 dynamic trials, a change that moves trials both ways
//! and an unchanged build pass (also with `--sequential`, early); a `[fault]` on trials 0..9
//! fails it naming exactly those trials and touches no other row; a counts-only (format 1)
//! baseline is refused with the command that regenerates it, which works; one baseline file
//! gates several scenes in one table. Expectations come from the baselines the tests record,
//! not from hard-coded counts, so a physics change that moves the numbers does not break them.

mod common;
use common::*;

use std::path::{Path, PathBuf};

use grasp_harness::analysis::gate::baseline::Baseline;
use grasp_harness::analysis::gate::sequential::Design;
use grasp_harness::outcome::Outcome;

fn p(path: &Path) -> &str {
    path.to_str().unwrap()
}

/// Records a baseline of `trials` trials of seed `seed` (scene and mode in `extra`) in
/// `dir/baseline.json`, its run in `dir/<run>`.
fn record(dir: &Path, run: &str, trials: &str, seed: &str, extra: &[&str]) -> PathBuf {
    let b = dir.join("baseline.json");
    let out = dir.join(run);
    let args = [
        &[
            "check",
            "--baseline",
            p(&b),
            "--write",
            "--trials",
            trials,
            "--seed",
            seed,
        ][..],
        &["--out", p(&out), "--quiet"],
        extra,
    ]
    .concat();
    let o = harness(&args);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    b
}

/// `check` of baseline `b` into `out` with `extra` arguments.
fn check(b: &Path, out: &Path, extra: &[&str]) -> std::process::Output {
    harness(
        &[
            &["check", "--baseline", p(b), "--out", p(out), "--quiet"][..],
            extra,
        ]
        .concat(),
    )
}

/// The `lost (success → failure)` trial indices of a report.
fn lost_trials(report: &str) -> Vec<u64> {
    report
        .lines()
        .skip_while(|l| !l.starts_with("lost (success → failure)"))
        .skip(1)
        .take_while(|l| l.starts_with("  trial "))
        .map(|l| {
            l["  trial ".len()..]
                .split(':')
                .next()
                .unwrap()
                .parse()
                .unwrap()
        })
        .collect()
}

#[test]
fn low_friction_fails_two_hundred_paired_trials_and_unchanged_or_harmless_builds_pass() {
    let d = tempfile::tempdir().unwrap();
    let b = record(d.path(), "base", "200", "1", &["--mode", "dynamic"]);
    let base = Baseline::read(&b).unwrap();
    let entry = base.entry("default", "dynamic").unwrap();
    let now = d.path().join("now");

    // Unchanged: the same trials, nothing lost or gained.
    let o = check(&b, &now, &[]);
    let r = stdout(&o);
    assert_eq!(o.status.code(), Some(0), "{r}{}", stderr(&o));
    assert!(r.starts_with("PASS: no significant loss: 0 trial(s) went from success to failure and 0 the other way"), "{r}");
    assert!(r.contains("this gate catches a drop of ≥ "), "{r}");

    // Finger friction 0.2 (the README's example): a regression, with the lost trials named.
    let o = check(&b, &now, &["--set", "physics.finger_friction=0.2"]);
    let r = stdout(&o);
    assert_eq!(o.status.code(), Some(1), "{r}{}", stderr(&o));
    assert!(r.starts_with("REGRESSION: "), "{r}");
    assert!(r.contains("physics.finger_friction: 0.9 → 0.2"), "{r}");
    let lost = lost_trials(&r);
    assert!(!lost.is_empty() && lost.len() <= 10, "{r}");
    let base_outcomes = entry.trial_outcomes().unwrap();
    for &t in &lost {
        assert_eq!(
            base_outcomes[t as usize],
            Outcome::Success,
            "trial {t} was not a success"
        );
    }
    // The first named trial's replay command reproduces its row.
    let cmd = format!("grasp-harness replay --run {} --trial {}", p(&now), lost[0]);
    assert!(r.contains(&cmd), "{r}");
    let o = harness(&["replay", "--run", p(&now), "--trial", &lost[0].to_string()]);
    assert_eq!(o.status.code(), Some(0), "{}{}", stdout(&o), stderr(&o));

    // Finger friction 0.1: a larger regression, failed as well.
    let o = check(&b, &now, &["--set", "physics.finger_friction=0.1"]);
    assert_eq!(o.status.code(), Some(1), "{}{}", stdout(&o), stderr(&o));
    assert!(stdout(&o).starts_with("REGRESSION: "), "{}", stdout(&o));

    // Another PGS iteration count (moves no trial of this scene today): passes.
    let o = check(&b, &now, &["--set", "physics.internal_pgs_iterations=5"]);
    assert_eq!(o.status.code(), Some(0), "{}{}", stdout(&o), stderr(&o));

    // Sequential, unchanged: passes after the fewest trials the design allows.
    let design = Design::new(entry.successes, entry.trials, 0.01);
    let early = design.trials_if_unchanged();
    assert!(early < 200, "the design stops an unchanged build early");
    let seq = d.path().join("seq");
    let o = check(&b, &seq, &["--sequential"]);
    let r = stdout(&o);
    assert_eq!(o.status.code(), Some(0), "{r}{}", stderr(&o));
    assert!(
        r.starts_with(&format!(
            "PASS: passed early after {early} of 200 trials: 0 lost"
        )),
        "{r}"
    );
    let looks: Vec<_> = std::fs::read_dir(&seq)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    let ran = design.looks.iter().position(|&n| n == early).unwrap() + 1;
    assert_eq!(looks.len(), ran, "one run folder per look: {looks:?}");

    // Sequential, finger friction 0.1: fails, before the last look; the later looks a
    // previous check left are removed.
    let o = check(
        &b,
        &seq,
        &["--sequential", "--set", "physics.finger_friction=0.1"],
    );
    let r = stdout(&o);
    assert_eq!(o.status.code(), Some(1), "{r}{}", stderr(&o));
    assert!(r.contains("sequential: look "), "{r}");
    assert!(
        !r.contains("look 8 of 8"),
        "a clear regression fails early: {r}"
    );
    let o = check(&b, &seq, &["--sequential"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    for k in ran + 1..=8 {
        let later = seq.join(format!("look-{k}of8"));
        assert!(
            !later.join("trials.csv").exists(),
            "{} kept",
            later.display()
        );
    }
}

/// A 1/250 s physics step instead of 1/240 s turns some UR5e trials from knocked into
/// success and others the other way (trials 53 and 55 of seed 1 when this was written):
/// the paired test sees b ≈ c and passes.
#[test]
fn a_change_that_moves_trials_both_ways_passes() {
    if shared().is_none() {
        return;
    }
    let d = tempfile::tempdir().unwrap();
    let ur5e = scene("ur5e-2f85.toml");
    let b = record(d.path(), "base", "60", "1", &["--scene", p(&ur5e)]);
    let o = check(&b, &d.path().join("now"), &["--set", "physics.dt=0.004"]);
    let r = stdout(&o);
    assert_eq!(o.status.code(), Some(0), "{r}{}", stderr(&o));
    assert!(r.starts_with("PASS: no significant loss: "), "{r}");
    assert!(
        r.contains("physics.dt: 0.004166666666666667 → 0.004"),
        "{r}"
    );
    eprintln!("{}", r.lines().next().unwrap());
}

#[test]
fn a_fault_on_trials_0_to_9_fails_naming_exactly_those_trials() {
    let d = tempfile::tempdir().unwrap();
    let b = record(d.path(), "base", "40", "1", &["--mode", "dynamic"]);
    let base = Baseline::read(&b).unwrap();
    let outcomes = base
        .entry("default", "dynamic")
        .unwrap()
        .trial_outcomes()
        .unwrap();
    let successes: Vec<u64> = (0..10)
        .filter(|&t| outcomes[t as usize] == Outcome::Success)
        .collect();
    // 7 lost and none gained is the fewest that fail at α = 0.01 (2^-7 < 0.01 < 2^-6).
    assert!(
        successes.len() >= 7,
        "seed 1 has only {successes:?} successes in trials 0..9: pick another seed"
    );
    let text = default_scene_text() + "\n[fault]\nfrictionless_trials = [0, 10]\n";
    let faulted = write(d.path(), "default.toml", &text);
    let out = d.path().join("faulted");
    let o = check(&b, &out, &["--scene", p(&faulted)]);
    let r = stdout(&o);
    assert_eq!(o.status.code(), Some(1), "{r}{}", stderr(&o));
    assert!(
        r.starts_with(&format!(
            "REGRESSION: {} trial(s) went from success to failure and 0 the other way",
            successes.len()
        )),
        "{r}"
    );
    assert_eq!(lost_trials(&r), successes, "{r}");
    assert!(
        r.contains("fault.frictionless_trials: (absent) → [0, 10]"),
        "{r}"
    );
    // Every other trial's row is byte for byte the baseline run's.
    let rows = |dir: &Path| -> Vec<String> {
        std::fs::read_to_string(dir.join("trials.csv"))
            .unwrap()
            .lines()
            .map(String::from)
            .collect()
    };
    let (base_rows, new_rows) = (rows(&d.path().join("base")), rows(&out));
    assert_eq!(base_rows[0], new_rows[0]);
    assert_eq!(
        base_rows[11..],
        new_rows[11..],
        "rows of trials 10.. changed"
    );
    assert_ne!(base_rows[1], new_rows[1]);
    // A kinematic run has no friction to take away: the setting is refused, naming it.
    let o = harness(&[
        "--scene",
        p(&faulted),
        "--mode",
        "kinematic",
        "--trials",
        "2",
        "--out",
        p(&d.path().join("k")),
        "--quiet",
    ]);
    assert_bad_input(
        &o,
        &["default.toml", "fault.frictionless_trials", "dynamic"],
    );
}

#[test]
fn an_old_format_baseline_is_refused_and_regenerated_by_one_command() {
    let d = tempfile::tempdir().unwrap();
    // A format 1 entry: counts only (the fields the old harness wrote).
    let text = std::fs::read_to_string(scene("default.toml")).unwrap();
    let v1 = serde_json::json!({
        "format_version": 1,
        "entries": [{
            "scene": "default", "scene_file": "scenes/default.toml", "mode": "kinematic",
            "seed": 2, "trials": 60, "harness_version": "0.1.0", "scene_text": text,
            "urdf_text": "", "overrides": [],
            "outcomes": {"success": 48, "no_candidate": 12, "unreached": 0, "knocked": 0,
                         "missed": 0, "dropped": 0, "unstable": 0},
            "successes": 48, "success_rate": 0.8, "wilson95": [0.68, 0.88]
        }]
    });
    let b = write(
        d.path(),
        "baseline.json",
        &serde_json::to_string_pretty(&v1).unwrap(),
    );
    let out = d.path().join("now");
    let o = check(&b, &out, &[]);
    let cmd = format!("grasp-harness check --baseline {} --write", p(&b));
    assert_bad_input(&o, &["baseline.json", "format_version 1", &cmd]);
    assert!(!out.exists(), "no trial ran");
    // The command the message gives: re-records the entry with its seed and trials.
    let o = harness(&[
        "check",
        "--baseline",
        p(&b),
        "--write",
        "--out",
        p(&out),
        "--quiet",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let now = Baseline::read(&b).unwrap();
    let e = now.entry("default", "kinematic").unwrap();
    assert_eq!((e.seed, e.trials, now.format_version), (2, 60, 2));
    assert_eq!(check(&b, &out, &[]).status.code(), Some(0));
}

#[test]
fn one_baseline_file_gates_several_scenes_in_one_table() {
    let d = tempfile::tempdir().unwrap();
    record(d.path(), "default", "200", "1", &["--mode", "kinematic"]);
    let lying = scene("lying.toml");
    let b = record(
        d.path(),
        "lying",
        "100",
        "2",
        &["--mode", "kinematic", "--scene", p(&lying)],
    );
    let out = d.path().join("gate");
    let o = check(&b, &out, &[]);
    let r = stdout(&o);
    assert_eq!(o.status.code(), Some(0), "{r}{}", stderr(&o));
    assert!(r.starts_with("PASS: all 2 baseline entries\nentry "), "{r}");
    for e in ["default/kinematic", "lying/kinematic"] {
        assert!(
            r.contains(&format!("\n{e} ")) && r.contains(&format!("\n== {e} ==\nPASS")),
            "{r}"
        );
    }
    for f in ["default-kinematic", "lying-kinematic"] {
        assert!(out.join(f).join("trials.csv").is_file(), "{f}");
    }
    // A wider clearance margin rejects more candidates in both scenes: both regress.
    let o = check(&b, &out, &["--set", "acceptance.margin=0.02"]);
    let r = stdout(&o);
    assert_eq!(o.status.code(), Some(1), "{r}{}", stderr(&o));
    assert!(
        r.starts_with(
            "REGRESSION: 2 of 2 baseline entries regressed: default/kinematic, lying/kinematic\n"
        ),
        "{r}"
    );
    // --scene picks one entry; its run goes into --out itself.
    let one = d.path().join("one");
    let o = check(&b, &one, &["--scene", p(&lying)]);
    let r = stdout(&o);
    assert_eq!(o.status.code(), Some(0), "{r}{}", stderr(&o));
    assert!(r.starts_with("PASS: no significant loss"), "{r}");
    assert!(one.join("trials.csv").is_file());
}
