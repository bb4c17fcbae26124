//! Guards `grasp-harness sweep`: `--vary` values and their errors (exit 2 before any run),
//! a sweep's per-value run folders (the normal run machinery: `report` and `replay` accept
//! them), common random numbers (trial k samples the same cylinder at every value),
//! `sweep.csv`'s columns and its paired counts against the per-value `trials.csv`, resume of
//! a partial sweep to the same bytes, a 2×2 grid, and the merge of a sharded sweep.
//! Kinematic mode and a few dozen trials: `acceptance.margin` changes outcomes there.

mod common;
use common::*;

use std::path::{Path, PathBuf};

use grasp_harness::analysis::stats::mcnemar_exact;
use grasp_harness::run::progress::sha256_hex;

/// `sweep --mode kinematic --trials 40 --quiet --out OUT` with `extra`.
fn sweep(out: &Path, extra: &[&str]) -> std::process::Output {
    let mut a = vec!["sweep", "--mode", "kinematic", "--trials", "40", "--quiet"];
    a.extend_from_slice(&["--out", out.to_str().unwrap()]);
    a.extend_from_slice(extra);
    harness(&a)
}

fn ok(o: &std::process::Output) {
    assert_eq!(o.status.code(), Some(0), "stderr: {}", stderr(o));
}

/// The rows of a CSV file as maps from column to field.
fn csv_rows(path: &Path) -> Vec<std::collections::HashMap<String, String>> {
    let mut r = csv::Reader::from_path(path).unwrap();
    let h: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
    r.records()
        .map(|rec| {
            let rec = rec.unwrap();
            h.iter()
                .cloned()
                .zip(rec.iter().map(String::from))
                .collect()
        })
        .collect()
}

fn value_dirs(out: &Path) -> Vec<PathBuf> {
    let mut d: Vec<PathBuf> = std::fs::read_dir(out.join("values"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    d.sort();
    d
}

#[test]
fn bad_values_are_refused_before_any_run() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("s");
    for (vary, needles) in [
        (
            "physics.grip_force",
            &["--vary", "expected SECTION.FIELD="][..],
        ),
        ("physics.grip_force=1:5:0", &["--vary", "COUNT `0`"]),
        ("physics.grip_force=1:inf:3", &["--vary", "STOP `inf`"]),
        ("physics.grip_force=1,,2", &["--vary", "empty"]),
        (
            "physics.grip_force=10,-5",
            &["--vary", "value `-5`", "physics.grip_force", "> 0"],
        ),
        (
            "physics.no_such=1,2",
            &["--vary", "no field `physics.no_such`"],
        ),
        (
            "physics.solver_iterations=1:2:3",
            &["--vary", "value `1.5`", "integer"],
        ),
    ] {
        let o = sweep(&out, &["--vary", vary]);
        assert_bad_input(&o, needles);
        assert!(
            !out.exists(),
            "{vary}: a folder was made before the values were checked"
        );
    }
    let two = [
        "--vary",
        "acceptance.margin=0.005",
        "--vary",
        "acceptance.margin=0.01",
    ];
    assert_bad_input(&sweep(&out, &two), &["--vary", "varied twice"]);
    let set = [
        "--vary",
        "acceptance.margin=0.005",
        "--set",
        "acceptance.margin=0.01",
    ];
    assert_bad_input(&sweep(&out, &set), &["--vary", "also set by --set"]);
    let r = [
        "--vary",
        "acceptance.margin=0.005,0.01",
        "--reference",
        "0.3",
    ];
    assert_bad_input(&sweep(&out, &r), &["--reference", "`0.3`"]);
    assert!(!out.exists());
}

#[test]
fn two_value_sweep_pairs_the_value_runs() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("s");
    ok(&sweep(
        &out,
        &["--vary", "acceptance.margin=0.005,0.01", "--report"],
    ));
    let header = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
    assert_eq!(
        header.lines().next().unwrap(),
        "value,acceptance.margin,folder,trials,successes,rate,wilson95_low,wilson95_high,success,no_candidate,unreached,knocked,missed,dropped,unstable,reference,success_to_failure,failure_to_success,mcnemar_p"
    );
    let rows = csv_rows(&out.join("sweep.csv"));
    let dirs = value_dirs(&out);
    assert_eq!(rows.len(), 2);
    assert_eq!(
        dirs,
        [
            out.join("values/000_margin=0.005"),
            out.join("values/001_margin=0.01")
        ]
    );
    let trials: Vec<_> = dirs
        .iter()
        .map(|d| csv_rows(&d.join("trials.csv")))
        .collect();
    // Common random numbers: trial k has the same cylinder at both values.
    for (a, b) in trials[0].iter().zip(&trials[1]) {
        for c in [
            "trial", "seed", "cyl_x", "cyl_y", "cyl_z", "axis_z", "radius", "height", "mass",
        ] {
            assert_eq!(a[c], b[c], "column {c} of trial {}", a["trial"]);
        }
    }
    let success = |t: &[std::collections::HashMap<String, String>]| -> Vec<bool> {
        t.iter().map(|r| r["outcome"] == "success").collect()
    };
    let (s0, s1) = (success(&trials[0]), success(&trials[1]));
    let b = s0.iter().zip(&s1).filter(|(x, y)| **x && !**y).count() as u64;
    let c = s0.iter().zip(&s1).filter(|(x, y)| !**x && **y).count() as u64;
    assert!(b > 0, "the margin should change some outcomes");
    let r1 = &rows[1];
    assert_eq!(r1["success_to_failure"], b.to_string());
    assert_eq!(r1["failure_to_success"], c.to_string());
    assert_eq!(r1["mcnemar_p"].parse::<f64>().unwrap(), mcnemar_exact(b, c));
    assert_eq!(
        r1["successes"],
        s1.iter().filter(|x| **x).count().to_string()
    );
    assert_eq!(r1["folder"], "values/001_margin=0.01");
    assert_eq!(rows[0]["success_to_failure"], "0");
    assert_eq!(rows[0]["mcnemar_p"], "1.0");
    let outcome_sum: u64 = grasp_harness::outcome::Outcome::ALL
        .iter()
        .map(|o| r1[o.as_str()].parse::<u64>().unwrap())
        .sum();
    assert_eq!(outcome_sum, 40);
    // The value folders are normal runs.
    ok(&harness(&["report", "--run", dirs[1].to_str().unwrap()]));
    assert!(dirs[1].join("report.html").is_file());
    ok(&harness(&[
        "replay",
        "--run",
        dirs[1].to_str().unwrap(),
        "--trial",
        "3",
    ]));
    // The sweep page, by --report and by `report SWEEP`.
    let page = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(page.contains("id=\"plot-sweep-rate\"") && page.contains("id=\"plot-sweep-outcomes\""));
    assert!(
        !page.contains("plot-sweep-heat"),
        "a heat map needs two fields"
    );
    std::fs::remove_file(out.join("report.html")).unwrap();
    ok(&harness(&["report", out.to_str().unwrap()]));
    assert!(out.join("report.html").is_file());
}

/// Cuts value `dir`'s rows to `keep` recorded rows plus `extra` unrecorded ones and a torn
/// line (what a kill leaves), marks its summary unfinished.
fn cut_run(dir: &Path, keep: usize, extra: usize) {
    let text = std::fs::read_to_string(dir.join("trials.csv")).unwrap();
    let lines: Vec<String> = text.lines().map(|l| format!("{l}\n")).collect();
    let kept = lines[..=keep].concat();
    let digest = format!(
        "{{\"rows\": {keep}, \"bytes\": {}, \"sha256\": \"{}\"}}",
        kept.len(),
        sha256_hex(kept.as_bytes())
    );
    std::fs::write(dir.join("progress.json"), digest).unwrap();
    let torn = &lines[keep + extra + 1][..10];
    let written = format!("{}{torn}", lines[..=keep + extra].concat());
    std::fs::write(dir.join("trials.csv"), written).unwrap();
    let s = std::fs::read_to_string(dir.join("summary.json")).unwrap();
    std::fs::write(
        dir.join("summary.json"),
        s.replace("\"complete\": true", "\"complete\": false"),
    )
    .unwrap();
}

#[test]
fn resumed_partial_sweep_writes_the_same_bytes() {
    let d = tempfile::tempdir().unwrap();
    let (whole, part) = (d.path().join("whole"), d.path().join("part"));
    let vary = ["--vary", "acceptance.margin=0.005,0.008,0.01"];
    ok(&sweep(&whole, &vary));
    // An interrupted sweep: value 0 finished, value 1 cut mid-run, value 2 not started.
    ok(&sweep(&part, &vary));
    let dirs = value_dirs(&part);
    cut_run(&dirs[1], 17, 5);
    std::fs::remove_dir_all(&dirs[2]).unwrap();
    std::fs::remove_file(part.join("sweep.csv")).unwrap();
    let other = ["--vary", "acceptance.margin=0.005,0.008"];
    let refused = sweep(&part, &[&other[..], &["--resume"]].concat());
    assert_bad_input(&refused, &["different definition", "--vary"]);
    assert_bad_input(&sweep(&part, &vary), &["already holds a sweep", "--resume"]);
    ok(&sweep(&part, &[&vary[..], &["--resume"]].concat()));
    let read = |p: PathBuf| std::fs::read(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    assert_eq!(read(whole.join("sweep.csv")), read(part.join("sweep.csv")));
    for (w, p) in value_dirs(&whole).iter().zip(value_dirs(&part)) {
        assert_eq!(
            read(w.join("trials.csv")),
            read(p.join("trials.csv")),
            "{}",
            p.display()
        );
    }
}

#[test]
fn a_two_by_two_grid_runs_every_combination() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("grid");
    let args = [
        "--vary",
        "sweep.standoff=0.2:0.3:2",
        "--vary",
        "acceptance.margin=0.005,0.01",
        "--reference",
        "0.3,0.005",
        "--report",
    ];
    ok(&sweep(&out, &args));
    let rows = csv_rows(&out.join("sweep.csv"));
    let points: Vec<(&str, &str)> = rows
        .iter()
        .map(|r| {
            (
                r["sweep.standoff"].as_str(),
                r["acceptance.margin"].as_str(),
            )
        })
        .collect();
    assert_eq!(
        points,
        [
            ("0.2", "0.005"),
            ("0.2", "0.01"),
            ("0.3", "0.005"),
            ("0.3", "0.01")
        ]
    );
    assert!(rows.iter().all(|r| r["reference"] == "2"));
    assert_eq!(rows[2]["success_to_failure"], "0");
    assert_eq!(rows[2]["failure_to_success"], "0");
    assert_eq!(
        value_dirs(&out)[3],
        out.join("values/003_standoff=0.3,margin=0.01")
    );
    let page = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(page.contains("id=\"plot-sweep-heat\""));
}

#[test]
fn shards_of_a_sweep_merge_to_the_unsharded_sweep() {
    let d = tempfile::tempdir().unwrap();
    let p = |n: &str| d.path().join(n);
    let vary = ["--vary", "acceptance.margin=0.005,0.01"];
    ok(&sweep(&p("whole"), &vary));
    for i in 0..2 {
        let shard = format!("{i}/2");
        ok(&sweep(
            &p(&format!("shard{i}")),
            &[&vary[..], &["--shard", &shard]].concat(),
        ));
    }
    let (s0, s1, all) = (p("shard0"), p("shard1"), p("all"));
    let only_one = harness(&[
        "merge",
        "--out",
        all.to_str().unwrap(),
        s0.to_str().unwrap(),
    ]);
    assert_bad_input(&only_one, &["shard 1/2", "missing"]);
    let o = harness(&[
        "merge",
        "--out",
        all.to_str().unwrap(),
        s1.to_str().unwrap(),
        s0.to_str().unwrap(),
    ]);
    ok(&o);
    let read = |p: PathBuf| std::fs::read(p).unwrap();
    assert_eq!(
        read(p("whole").join("sweep.csv")),
        read(all.join("sweep.csv"))
    );
    for (w, m) in value_dirs(&p("whole")).iter().zip(value_dirs(&all)) {
        assert_eq!(read(w.join("trials.csv")), read(m.join("trials.csv")));
    }
}
