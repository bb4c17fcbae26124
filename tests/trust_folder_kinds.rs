//! Guards issue 24's "a folder is one kind": `run` (plain, `--force`, `--resume`) never
//! writes into a sweep folder; `sweep` over a run folder refuses (plain, `--resume`) or,
//! with `--force`, removes every file of the run; `check --run`, `report`, `replay` and
//! `merge` on a folder holding both say so.

mod common;
use common::*;

use std::path::Path;

const KIN: [&str; 5] = ["--trials", "4", "--mode", "kinematic", "--quiet"];

fn h(dir: &Path, args: &[&str]) -> std::process::Output {
    let mut a = args.to_vec();
    a.extend_from_slice(&KIN);
    harness_in(dir, &a)
}

fn tree(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = walk(dir, dir);
    v.sort();
    v
}

fn walk(root: &Path, dir: &Path) -> Vec<String> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            out.extend(walk(root, &p));
        } else {
            let bytes = std::fs::read(&p).unwrap();
            let name = p.strip_prefix(root).unwrap().display();
            out.push(format!(
                "{name} {}",
                grasp_harness::run::progress::sha256_hex(&bytes)
            ));
        }
    }
    out
}

const VARY: [&str; 2] = ["--vary", "cylinder.friction=0.4,0.6"];

#[test]
fn a_run_never_shares_a_sweep_folder() {
    let t = scenes_copy();
    let d = t.path();
    assert_ok(&h(d, &["sweep", VARY[0], VARY[1], "--out", "s"]));
    let before = tree(&d.join("s"));
    for extra in [&[][..], &["--force"], &["--resume"]] {
        let mut a = vec!["run", "--out", "s"];
        a.extend_from_slice(extra);
        assert_bad_input(
            &h(d, &a),
            &["s: holds a sweep (sweep.json)", "a run cannot share"],
        );
        assert!(!d.join("s/run.json").exists() && !d.join("s/trials.csv").exists());
    }
    assert_eq!(tree(&d.join("s")), before, "the sweep folder changed");
    // merge --out of a run into a sweep folder: refused too.
    assert_ok(&h(d, &["run", "--shard", "0/2", "--out", "a"]));
    assert_ok(&h(d, &["run", "--shard", "1/2", "--out", "b"]));
    let o = harness_in(d, &["merge", "--out", "s", "--force", "a", "b"]);
    assert_bad_input(&o, &["s: holds a sweep (sweep.json)"]);
    assert_eq!(tree(&d.join("s")), before, "the sweep folder changed");
}

#[test]
fn a_sweep_over_a_run_refuses_or_with_force_replaces_all_of_it() {
    let t = scenes_copy();
    let d = t.path();
    assert_ok(&h(d, &["run", "--out", "r", "--report"]));
    let before = tree(&d.join("r"));
    let o = h(d, &["sweep", VARY[0], VARY[1], "--out", "r"]);
    assert_bad_input(&o, &["r: already holds a run"]);
    let o = h(d, &["sweep", VARY[0], VARY[1], "--out", "r", "--resume"]);
    assert_bad_input(&o, &["r: holds a run (run.json), not a sweep"]);
    assert_eq!(tree(&d.join("r")), before, "the run folder changed");
    assert_ok(&h(d, &["sweep", VARY[0], VARY[1], "--out", "r", "--force"]));
    for gone in [
        "run.json",
        "trials.csv",
        "summary.json",
        "progress.json",
        "report.html",
    ] {
        assert!(
            !d.join("r").join(gone).exists(),
            "{gone} of the old run kept"
        );
    }
    assert!(d.join("r/sweep.csv").is_file());
    // The folder is now a sweep: check --run judges no stale run in it.
    let baseline = repo().join("results/baseline.json");
    let o = harness_in(
        d,
        &[
            "check",
            "--baseline",
            baseline.to_str().unwrap(),
            "--run",
            "r",
        ],
    );
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(!stdout(&o).contains("PASS"), "{}", stdout(&o));
}

#[test]
fn a_folder_holding_a_run_and_a_sweep_is_named_as_mixed() {
    let t = scenes_copy();
    let d = t.path();
    assert_ok(&h(d, &["run", "--out", "m"]));
    assert_ok(&h(d, &["sweep", VARY[0], VARY[1], "--out", "s"]));
    std::fs::copy(d.join("s/sweep.json"), d.join("m/sweep.json")).unwrap();
    let baseline = repo().join("results/baseline.json");
    let b = baseline.to_str().unwrap();
    let mixed = "m: holds both a run (run.json or trials.csv) and a sweep (sweep.json)";
    for args in [
        vec!["check", "--baseline", b, "--run", "m"],
        vec!["report", "m", "--out", "m.html"],
        vec!["replay", "--run", "m", "--trial", "0"],
        vec!["merge", "--out", "x", "m"],
    ] {
        assert_bad_input(&harness_in(d, &args), &[mixed]);
    }
    let o = h(d, &["sweep", VARY[0], VARY[1], "--out", "m", "--resume"]);
    assert_bad_input(&o, &[mixed]);
}
