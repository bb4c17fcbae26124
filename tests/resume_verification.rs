//! Guards "verified resume": `--resume` continues only from rows that hash to the digest in
//! progress.json and are exactly this run's trials in order (seed column, count); edited,
//! duplicated, foreign or surplus rows and a missing or edited digest are refused (exit 2,
//! one line naming trials.csv), and unrecorded rows after the digest are recomputed.

mod common;
use common::*;

use std::path::{Path, PathBuf};

use grasp_harness::run::progress::sha256_hex;

fn run(out: &Path, seed: &str, extra: &[&str]) -> std::process::Output {
    let mut a = vec![
        "--mode",
        "kinematic",
        "--trials",
        "1000",
        "--seed",
        seed,
        "--quiet",
    ];
    a.extend_from_slice(&["--out", out.to_str().unwrap()]);
    a.extend_from_slice(extra);
    harness(&a)
}

/// A finished 1000-trial kinematic run of seed 1 copied into a fresh folder `name`.
fn finished(d: &Path, name: &str) -> PathBuf {
    let master = d.join("master");
    if !master.exists() {
        assert_eq!(run(&master, "1", &[]).status.code(), Some(0));
    }
    let out = d.join(name);
    std::fs::create_dir_all(&out).unwrap();
    for f in ["run.json", "summary.json", "trials.csv", "progress.json"] {
        std::fs::copy(master.join(f), out.join(f)).unwrap();
    }
    out
}

fn lines(p: &Path) -> Vec<String> {
    let t = std::fs::read_to_string(p.join("trials.csv")).unwrap();
    t.lines().map(|l| format!("{l}\n")).collect()
}

fn set_lines(p: &Path, l: &[String]) {
    std::fs::write(p.join("trials.csv"), l.concat()).unwrap();
}

#[test]
fn tampered_rows_and_digests_are_refused() {
    let d = tempfile::tempdir().unwrap();
    let other = d.path().join("seed2");
    assert_eq!(run(&other, "2", &[]).status.code(), Some(0));
    let foreign = lines(&other);
    type Edit = Box<dyn Fn(&Path, &mut Vec<String>)>;
    let cases: Vec<(&str, Edit, &str)> = vec![
        (
            "middle row edited",
            Box::new(|_, l| l[400] = l[400].replacen(",1,", ",1,9", 1)),
            "SHA-256",
        ),
        (
            "duplicate, neighbour removed",
            Box::new(|_, l| l[301] = l[300].clone()),
            "progress.json",
        ),
        (
            "500 rows of another seed",
            Box::new(move |_, l| l[201..701].clone_from_slice(&foreign[201..701])),
            "SHA-256",
        ),
        (
            "extra row appended",
            Box::new(|_, l| {
                let x = l[1000].clone();
                l.push(x)
            }),
            "more rows",
        ),
        (
            "1200 rows",
            Box::new(|_, l| {
                let x = l[801..1001].to_vec();
                l.extend(x)
            }),
            "more rows",
        ),
        (
            "digest removed",
            Box::new(|p, _| std::fs::remove_file(p.join("progress.json")).unwrap()),
            "progress.json",
        ),
        (
            "digest edited",
            Box::new(|p, _| {
                let t = std::fs::read_to_string(p.join("progress.json")).unwrap();
                std::fs::write(
                    p.join("progress.json"),
                    t.replace("\"rows\": 1000", "\"rows\": 999"),
                )
                .unwrap()
            }),
            "trials.csv",
        ),
    ];
    for (i, (what, edit, needle)) in cases.iter().enumerate() {
        let out = finished(d.path(), &format!("case{i}"));
        let mut l = lines(&out);
        edit(&out, &mut l);
        if !matches!(*what, "digest removed" | "digest edited") {
            set_lines(&out, &l);
        }
        let before = std::fs::read(out.join("trials.csv")).unwrap();
        let o = run(&out, "1", &["--resume"]);
        assert_bad_input(&o, &["trials.csv", needle]);
        assert!(
            !stderr(&o).contains("interrupted"),
            "{what}: {}",
            stderr(&o)
        );
        assert_eq!(
            before,
            std::fs::read(out.join("trials.csv")).unwrap(),
            "{what}: file touched"
        );
    }
}

#[test]
fn unrecorded_rows_after_the_digest_are_recomputed_and_bad_ones_refused() {
    let d = tempfile::tempdir().unwrap();
    let out = finished(d.path(), "killed");
    let want = std::fs::read(out.join("trials.csv")).unwrap();
    let l = lines(&out);
    // As if killed after appending rows 600.. but before recording them.
    let kept = l[..601].concat();
    let progress = format!(
        "{{\"rows\": 600, \"bytes\": {}, \"sha256\": \"{}\"}}",
        kept.len(),
        sha256_hex(kept.as_bytes())
    );
    std::fs::write(out.join("progress.json"), &progress).unwrap();
    let mut torn = l[..800].concat();
    torn.push_str("800,1,0.5");
    std::fs::write(out.join("trials.csv"), torn).unwrap();
    let o = run(&out, "1", &["--resume"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert_eq!(want, std::fs::read(out.join("trials.csv")).unwrap());
    // An unrecorded row that repeats a trial is refused.
    std::fs::write(out.join("progress.json"), &progress).unwrap();
    let mut dup = l[..700].to_vec();
    dup.push(l[699].clone());
    set_lines(&out, &dup);
    assert_bad_input(&run(&out, "1", &["--resume"]), &["trials.csv", "row 700"]);
}
