//! Guards issue 24's smaller cases: `--resume` compares canonical forms (the scene file by
//! its contents and canonical path however it is spelled — `..`, absolute, a symlinked
//! folder — and `--set` overrides as parsed), also for a sweep; `--vary` compares values as
//! parsed and keeps a range finite; `check --min-rate -0.5` is a number refused as out of
//! range; a missing mesh searched in 20 000 package paths gives a short line.

mod common;
use common::*;

use std::path::Path;

const KIN: [&str; 5] = ["--trials", "6", "--mode", "kinematic", "--quiet"];

fn h(dir: &Path, args: &[&str]) -> std::process::Output {
    let mut a = args.to_vec();
    a.extend_from_slice(&KIN);
    harness_in(dir, &a)
}

/// Makes the finished run in `dir` look interrupted before its first chunk was recorded:
/// `progress.json` records only the header, `summary.json` is gone; `--resume` then cuts
/// the unrecorded rows and computes them again.
fn interrupt(dir: &Path) {
    let csv = std::fs::read_to_string(dir.join("trials.csv")).unwrap();
    let header_len = csv.find('\n').unwrap() + 1;
    let kept = serde_json::json!({
        "rows": 0,
        "bytes": header_len,
        "sha256": grasp_harness::run::progress::sha256_hex(&csv.as_bytes()[..header_len]),
    });
    let p = dir.join("progress.json");
    let mut v: serde_json::Value = serde_json::from_slice(&std::fs::read(&p).unwrap()).unwrap();
    for (k, x) in kept.as_object().unwrap() {
        v[k] = x.clone();
    }
    std::fs::write(&p, serde_json::to_vec(&v).unwrap()).unwrap();
    std::fs::remove_file(dir.join("summary.json")).unwrap();
}

#[test]
fn resume_accepts_the_same_scene_and_overrides_spelled_differently() {
    let t = scenes_copy();
    let d = t.path();
    std::os::unix::fs::symlink("scenes", d.join("linked")).unwrap();
    let abs = d.join("scenes/default.toml").display().to_string();
    let set = ["--set", "cylinder.friction = 0.5"];
    let first = [
        "run",
        "--out",
        "r",
        "--scene",
        "scenes/default.toml",
        set[0],
        set[1],
    ];
    assert_ok(&h(d, &first));
    let want = std::fs::read(d.join("r/trials.csv")).unwrap();
    for (scene, over) in [
        ("scenes/../scenes/default.toml", "cylinder.friction=0.5"),
        (abs.as_str(), "cylinder.friction=5e-1"),
        ("linked/default.toml", " cylinder.friction =0.50"),
        ("./scenes/default.toml", "cylinder.friction = 0.5"),
    ] {
        interrupt(&d.join("r"));
        let o = h(
            d,
            &[
                "run", "--out", "r", "--resume", "--scene", scene, "--set", over,
            ],
        );
        assert_ok(&o);
        assert_eq!(
            std::fs::read(d.join("r/trials.csv")).unwrap(),
            want,
            "{scene} {over}"
        );
    }
    // Another value or another file is still refused.
    interrupt(&d.join("r"));
    let o = h(
        d,
        &[
            "run",
            "--out",
            "r",
            "--resume",
            "--set",
            "cylinder.friction=0.6",
        ],
    );
    assert_bad_input(&o, &["r: holds a run with different settings", "overrides"]);
    std::fs::copy(d.join("scenes/default.toml"), d.join("copy.toml")).unwrap();
    let text = std::fs::read_to_string(d.join("copy.toml")).unwrap();
    std::fs::write(
        d.join("copy.toml"),
        text.replace("\"panda.urdf\"", "\"scenes/panda.urdf\""),
    )
    .unwrap();
    let o = h(
        d,
        &[
            "run",
            "--out",
            "r",
            "--resume",
            "--scene",
            "copy.toml",
            set[0],
            set[1],
        ],
    );
    assert_bad_input(&o, &["r: holds a run with different settings"]);
}

#[test]
fn a_sweep_resumes_under_another_spelling_of_its_scene_and_values() {
    let t = scenes_copy();
    let d = t.path();
    let vary = ["--vary", "cylinder.friction=0.4,0.6"];
    assert_ok(&h(d, &["sweep", vary[0], vary[1], "--out", "s"]));
    let want = std::fs::read(d.join("s/sweep.csv")).unwrap();
    let o = h(
        d,
        &[
            "sweep",
            "--vary",
            "cylinder.friction=4e-1,0.60",
            "--out",
            "s",
            "--resume",
            "--scene",
            "scenes/../scenes/default.toml",
        ],
    );
    assert_ok(&o);
    assert_eq!(std::fs::read(d.join("s/sweep.csv")).unwrap(), want);
    let o = h(
        d,
        &[
            "sweep",
            "--vary",
            "cylinder.friction=0.4,0.7",
            "--out",
            "s",
            "--resume",
        ],
    );
    assert_bad_input(
        &o,
        &["s: holds a sweep with a different definition", "--vary"],
    );
}

#[test]
fn vary_values_are_compared_as_parsed_and_ranges_stay_finite() {
    let t = scenes_copy();
    let d = t.path();
    let o = h(
        d,
        &[
            "sweep",
            "--vary",
            "cylinder.friction=0.01,1e-2,0.010",
            "--out",
            "v",
        ],
    );
    assert_bad_input(
        &o,
        &["--vary", "value `1e-2` is given twice (the same as `0.01`)"],
    );
    assert!(!d.join("v").exists());
    let o = h(
        d,
        &[
            "sweep",
            "--vary",
            "cylinder.bearing_deg.min=-1e308:1e308:3",
            "--out",
            "v",
        ],
    );
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(!err.contains("NaN") && !err.contains("inf"), "{err}");
    assert!(err.contains("`-1e308`"), "{err}");
}

#[test]
fn a_negative_min_rate_is_a_number_refused_as_out_of_range() {
    let b = repo().join("results/baseline.json");
    for r in ["-0.5", "-0.25", "1.5"] {
        let o = harness(&["check", "--baseline", b.to_str().unwrap(), "--min-rate", r]);
        assert_bad_input(&o, &["--min-rate", "must be in [0, 1]", r]);
    }
    let o = harness(&[
        "check",
        "--baseline",
        b.to_str().unwrap(),
        "--alpha",
        "-0.1",
    ]);
    assert_bad_input(&o, &["--alpha"]);
}

#[test]
fn a_missing_mesh_among_20000_package_paths_is_a_short_line() {
    let t = scenes_copy();
    let d = t.path().join("scenes");
    let paths: Vec<String> = (0..20_000).map(|i| format!("\"p{i}\"")).collect();
    let text = std::fs::read_to_string(d.join("default.toml"))
        .unwrap()
        .replacen(
            "urdf = \"panda.urdf\"",
            &format!(
                "urdf = \"mesh.urdf\"\npackage_paths = [{}]",
                paths.join(",")
            ),
            1,
        );
    std::fs::write(d.join("pp.toml"), text).unwrap();
    let urdf = std::fs::read_to_string(d.join("panda.urdf"))
        .unwrap()
        .replacen(
            "<geometry><cylinder radius=\"0.05512\" length=\"0.14\"/></geometry>",
            "<geometry><mesh filename=\"package://nopkg/missing.stl\"/></geometry>",
            1,
        );
    std::fs::write(d.join("mesh.urdf"), urdf).unwrap();
    let o = h(
        t.path(),
        &["run", "--scene", "scenes/pp.toml", "--out", "pp"],
    );
    assert_bad_input(&o, &["missing.stl` not found", " more)"]);
    assert!(stderr(&o).len() < 2_000, "{} bytes", stderr(&o).len());
}
