//! Golden runs pinned per trial: the outcome and accepted candidate of every trial of four
//! fixed runs, and the SHA-256 of their whole `trials.csv`.
//!
//! Output is byte-deterministic (a trial depends only on the run seed and its index), so
//! these pin it exactly: a refactor must leave every file here unchanged. Counts alone
//! would miss a success traded for a failure; the per-trial lists name the trials that
//! moved. What may legitimately change them: the scene files, the URDF, the IK, the sweep,
//! the physics settings or the Rapier version (the outcome lines and the digest), and a
//! new or changed CSV column (the digest only). Then re-measure, explain the change in the
//! commit, and regenerate with `GRASP_BLESS=1 cargo test --release --test golden`.

mod common;
use common::*;

use std::fmt::Write as _;
use std::path::Path;

use grasp_harness::run::csv::read_rows;
use sha2::{Digest, Sha256};

/// The golden text of a run: one `trial,outcome,candidate` line per trial, then the digest.
fn golden_text(csv: &Path) -> String {
    let bytes = std::fs::read(csv).expect("trials.csv");
    let (rows, _) = read_rows(csv).expect("rows");
    let mut out = String::from("# trial,outcome,candidate (see tests/golden.rs)\n");
    for r in &rows {
        writeln!(out, "{},{},{}", r.trial, r.outcome.as_str(), r.candidate).unwrap();
    }
    let digest: String = Sha256::digest(&bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect();
    writeln!(out, "sha256 {digest}").unwrap();
    out
}

/// The lines of `want` and `got` that differ, as `want -> got`.
fn differences(want: &str, got: &str) -> String {
    let w: Vec<&str> = want.lines().collect();
    let g: Vec<&str> = got.lines().collect();
    let mut out = String::new();
    for i in 0..w.len().max(g.len()) {
        let (a, b) = (w.get(i).copied(), g.get(i).copied());
        if a != b {
            writeln!(
                out,
                "  {} -> {}",
                a.unwrap_or("(none)"),
                b.unwrap_or("(none)")
            )
            .unwrap();
        }
    }
    out
}

fn check_golden(name: &str, args: &[&str]) {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("run");
    let mut all = vec!["--quiet", "--out", out.to_str().unwrap()];
    all.extend_from_slice(args);
    let o = harness(&all);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let got = golden_text(&out.join("trials.csv"));
    let file = repo().join("tests/golden").join(format!("{name}.txt"));
    if std::env::var("GRASP_BLESS").is_ok_and(|v| v == "1") {
        std::fs::write(&file, &got).expect("write golden file");
        eprintln!("BLESSED: {} rewritten", file.display());
        return;
    }
    let want = std::fs::read_to_string(&file).expect("golden file (GRASP_BLESS=1 writes it)");
    assert!(
        want == got,
        "{name}: trials.csv differs from {} (want -> got):\n{}",
        file.display(),
        differences(&want, &got)
    );
}

/// The golden text without its digest line: the per-trial outcomes and candidates.
fn outcome_lines(text: &str) -> Vec<&str> {
    text.lines().filter(|l| !l.starts_with("sha256")).collect()
}

/// A dynamic golden run twice: as shipped (free-space steps), pinned in `NAME-free.txt`,
/// and with every step `dt` (`physics.free_space_steps=1`), pinned in `NAME.txt`, which
/// holds the bytes from before free-space steps existed. Both must give the same outcomes.
fn check_dynamic_golden(name: &str, args: &[&str]) {
    let mut dt_args = args.to_vec();
    dt_args.extend_from_slice(&["--set", "physics.free_space_steps=1"]);
    check_golden(name, &dt_args);
    let free = format!("{name}-free");
    check_golden(&free, args);
    let read =
        |n: &str| std::fs::read_to_string(repo().join("tests/golden").join(format!("{n}.txt")));
    let (dt, fs) = (read(name).unwrap(), read(&free).unwrap());
    assert_eq!(
        outcome_lines(&dt),
        outcome_lines(&fs),
        "{name}: free-space steps changed per-trial outcomes"
    );
}

#[test]
fn default_dynamic_seed_1_first_40_trials() {
    check_dynamic_golden("default-dynamic-1-40", &["--trials", "40", "--seed", "1"]);
}

#[test]
fn default_kinematic_seed_1_first_1000_trials() {
    check_golden(
        "default-kinematic-1-1000",
        &["--trials", "1000", "--seed", "1", "--mode", "kinematic"],
    );
}

#[test]
fn lying_dynamic_seed_2_first_20_trials() {
    let scene = scene("lying.toml");
    let s = scene.to_str().unwrap();
    check_dynamic_golden(
        "lying-dynamic-2-20",
        &["--scene", s, "--trials", "20", "--seed", "2"],
    );
}

#[test]
fn free_axis_dynamic_seed_3_first_20_trials() {
    let scene = scene("free-axis.toml");
    let s = scene.to_str().unwrap();
    check_dynamic_golden(
        "free-axis-dynamic-3-20",
        &["--scene", s, "--trials", "20", "--seed", "3"],
    );
}

/// The UR5e + 2F-85 (needs ../shared). Its golden file was written from a run of the scene
/// in its full 127-line form (before it became an `extends` scene of the default): the
/// short scene gives the same bytes.
#[test]
fn ur5e_2f85_dynamic_seed_1_first_20_trials() {
    if shared().is_none() {
        return;
    }
    let scene = scene("ur5e-2f85.toml");
    let s = scene.to_str().unwrap();
    check_golden(
        "ur5e-2f85-dynamic-1-20-free",
        &["--scene", s, "--trials", "20", "--seed", "1"],
    );
}
