//! Guards "check judges what it says": counts come from verified trials.csv rows, not an
//! edited summary.json; shard folders are refused; `check --out` never deletes a run it
//! did not make (but may overwrite its own, so the CI gate runs twice); inconsistent or
//! overflowing baselines are errors naming the file; changed input files (a mesh) are named
//! by resume, replay and check; replay works from any working folder.

mod common;
use common::*;

use std::path::Path;

fn kin(out: &Path, extra: &[&str]) -> std::process::Output {
    let mut a = vec![
        "--mode",
        "kinematic",
        "--trials",
        "200",
        "--seed",
        "3",
        "--quiet",
    ];
    a.extend_from_slice(&["--out", out.to_str().unwrap()]);
    a.extend_from_slice(extra);
    harness(&a)
}

fn check(b: &Path, extra: &[&str]) -> std::process::Output {
    harness(
        &[
            &["check", "--baseline", b.to_str().unwrap(), "--quiet"][..],
            extra,
        ]
        .concat(),
    )
}

#[test]
fn check_counts_rows_and_protects_folders() {
    let d = tempfile::tempdir().unwrap();
    let run = d.path().join("run");
    assert_eq!(kin(&run, &[]).status.code(), Some(0));
    let b = d.path().join("b.json");
    let r = run.to_str().unwrap();
    assert_eq!(check(&b, &["--write", "--run", r]).status.code(), Some(0));
    let honest = stdout(&check(&b, &["--run", r]));
    let sum = run.join("summary.json");
    let t = std::fs::read_to_string(&sum).unwrap();
    std::fs::write(&sum, t.replace("\"successes\": ", "\"successes\": 1")).unwrap();
    assert_eq!(
        honest,
        stdout(&check(&b, &["--run", r])),
        "summary.json was trusted"
    );
    // A shard folder is not a whole run.
    let sh = d.path().join("shard");
    assert_eq!(kin(&sh, &["--shard", "0/2"]).status.code(), Some(0));
    assert_bad_input(&check(&b, &["--run", sh.to_str().unwrap()]), &["shard"]);
    // check --out on a run it did not make: refused, rows kept.
    let rows = std::fs::read(run.join("trials.csv")).unwrap();
    let o = check(&b, &["--mode", "kinematic", "--out", r]);
    assert_bad_input(&o, &["not made by check"]);
    assert_eq!(rows, std::fs::read(run.join("trials.csv")).unwrap());
    // Its own folder twice (the CI gate run locally again).
    let own = d.path().join("own");
    let own_s = own.to_str().unwrap();
    std::fs::write(&b, std::fs::read_to_string(&b).unwrap()).unwrap();
    for _ in 0..2 {
        let o = check(
            &b,
            &[
                "--mode",
                "kinematic",
                "--scene",
                "scenes/default.toml",
                "--out",
                own_s,
            ],
        );
        assert_ne!(o.status.code(), Some(2), "{}", stderr(&o));
    }
}

#[test]
fn inconsistent_or_overflowing_baselines_name_the_file() {
    let d = tempfile::tempdir().unwrap();
    let run = d.path().join("run");
    assert_eq!(kin(&run, &[]).status.code(), Some(0));
    let b = d.path().join("b.json");
    let r = run.to_str().unwrap();
    assert_eq!(check(&b, &["--write", "--run", r]).status.code(), Some(0));
    let good = std::fs::read_to_string(&b).unwrap();
    let v: serde_json::Value = serde_json::from_str(&good).unwrap();
    let e = &v["entries"][0];
    let k = e["successes"].as_u64().unwrap();
    for (from, to) in [
        (
            format!("\"successes\": {k}"),
            "\"successes\": 201".to_string(),
        ),
        (
            format!("\"success\": {k}"),
            format!("\"success\": {}", u64::MAX),
        ),
        ("\"trials\": 200".to_string(), "\"trials\": 199".to_string()),
    ] {
        let bad = d.path().join("bad.json");
        std::fs::write(&bad, good.replacen(&from, &to, 1)).unwrap();
        assert_bad_input(&check(&bad, &["--run", r]), &["bad.json"]);
    }
}

const CUBE: &str =
    "v 0 0 0\nv 0.01 0 0\nv 0 0.01 0\nv 0 0 0.01\nf 1 2 3\nf 1 2 4\nf 1 3 4\nf 2 3 4\n";

#[test]
fn a_changed_mesh_is_named_by_resume_replay_and_check() {
    let d = tempfile::tempdir().unwrap();
    let scenes = d.path().join("scenes");
    std::fs::create_dir_all(&scenes).unwrap();
    for f in ["default.toml", "panda.urdf"] {
        std::fs::copy(scene(f), scenes.join(f)).unwrap();
    }
    let urdf = std::fs::read_to_string(scenes.join("panda.urdf")).unwrap();
    let visual = "<visual><geometry><mesh filename=\"cube.obj\"/></geometry></visual>\n    <collision name=\"link0_c0\">";
    let urdf = urdf.replacen("<collision name=\"link0_c0\">", visual, 1);
    std::fs::write(scenes.join("panda.urdf"), urdf).unwrap();
    let mesh = write(&scenes, "cube.obj", CUBE);
    let run = d.path().join("run");
    let sc = scenes.join("default.toml");
    let r = run.to_str().unwrap();
    let args = [
        "--scene",
        sc.to_str().unwrap(),
        "--trials",
        "4",
        "--quiet",
        "--out",
        r,
    ];
    let o = harness(&args);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let rj = std::fs::read_to_string(run.join("run.json")).unwrap();
    assert!(rj.contains("cube.obj"), "mesh not recorded");
    // Replay from `/`: the recorded absolute paths are used.
    let bin = env!("CARGO_BIN_EXE_grasp-harness");
    let replay = || {
        std::process::Command::new(bin)
            .args(["replay", "--run", r, "--trial", "2"])
            .current_dir("/")
            .output()
            .unwrap()
    };
    let o = replay();
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    std::fs::write(&mesh, CUBE.replace("0.01", "0.02")).unwrap();
    assert_bad_input(&replay(), &["cube.obj", "changed"]);
    assert_bad_input(
        &harness(&[&args[..], &["--resume"]].concat()),
        &["cube.obj"],
    );
    let b = d.path().join("b.json");
    assert_bad_input(&check(&b, &["--write", "--run", r]), &["cube.obj"]);
}
