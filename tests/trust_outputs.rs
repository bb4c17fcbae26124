//! Guards issue 24's most severe class, files written where they must not be: a scene's
//! `name` (the default output folder of `run` and `sweep`) is a plain file-name component,
//! and no output flag (`replay --trajectory`/`--view`, `report --out`) replaces a run's or
//! a sweep's own files — named directly, through `..`, through a symlink to the file or to
//! its folder — or an input file of the run it reads. The refused files keep their bytes.

mod common;
use common::*;

use std::path::Path;

const KIN: [&str; 5] = ["--trials", "4", "--mode", "kinematic", "--quiet"];

fn with(args: &[&str], tail: &[&str]) -> Vec<String> {
    args.iter().chain(tail).map(|s| s.to_string()).collect()
}

fn run_in(dir: &Path, args: &[String]) -> std::process::Output {
    let a: Vec<&str> = args.iter().map(String::as_str).collect();
    harness_in(dir, &a)
}

#[test]
fn a_scene_name_that_is_not_a_plain_file_name_is_refused_and_nothing_is_written() {
    let t = scenes_copy();
    let d = t.path().join("work");
    std::fs::create_dir(&d).unwrap();
    std::fs::rename(t.path().join("scenes"), d.join("scenes")).unwrap();
    let text = std::fs::read_to_string(d.join("scenes/default.toml")).unwrap();
    let abs = t.path().join("abs-x");
    let names = [
        "../../up-x".to_string(),
        "../up-x".into(),
        abs.display().to_string(),
        "a\\nb".into(),
        ".".into(),
        "..".into(),
        "a/b".into(),
        String::new(),
        "x".repeat(101),
        "caf\u{e9}".into(),
    ];
    for (i, name) in names.iter().enumerate() {
        let file = format!("scenes/evil{i}.toml");
        let evil = text.replacen("name = \"default\"", &format!("name = \"{name}\""), 1);
        std::fs::write(d.join(&file), evil).unwrap();
        for cmd in [
            with(&["run", "--scene", &file], &KIN),
            with(
                &[
                    "sweep",
                    "--scene",
                    &file,
                    "--vary",
                    "cylinder.friction=0.4,0.6",
                ],
                &KIN,
            ),
        ] {
            let o = run_in(&d, &cmd);
            assert_bad_input(&o, &[&file, "name: must be a plain file-name part"]);
        }
    }
    // Nothing outside the working folder, nothing at the absolute name, no results/.
    let mut outside: Vec<_> = std::fs::read_dir(t.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    outside.sort();
    assert_eq!(outside, ["work"], "written beside the working folder");
    assert!(!d.join("results").exists(), "a results/ folder was made");
    // A plain name still runs.
    let ok = run_in(&d, &with(&["run", "--scene", "scenes/default.toml"], &KIN));
    assert_ok(&ok);
    assert!(d.join("results/default-1-4-kinematic/trials.csv").is_file());
}

/// The bytes of every file of a run folder `dir`, by name.
fn snapshot(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut v: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap())
        .filter(|e| e.path().is_file())
        .map(|e| {
            let name = e.file_name().to_string_lossy().into_owned();
            (name, std::fs::read(e.path()).unwrap())
        })
        .collect();
    v.sort();
    v
}

#[test]
fn no_output_flag_replaces_a_runs_or_sweeps_own_files_or_its_inputs() {
    let t = scenes_copy();
    let d = t.path();
    assert_ok(&run_in(d, &with(&["run", "--out", "r"], &KIN)));
    let sweep = with(
        &["sweep", "--vary", "cylinder.friction=0.4,0.6", "--out", "s"],
        &KIN,
    );
    assert_ok(&run_in(d, &sweep));
    std::os::unix::fs::symlink("r/trials.csv", d.join("link-csv")).unwrap();
    std::os::unix::fs::symlink("r/run.json", d.join("link-json")).unwrap();
    std::os::unix::fs::symlink("r", d.join("link-dir")).unwrap();
    std::os::unix::fs::symlink(d.join("r/summary.json"), d.join("link-abs")).unwrap();
    let (run_before, sweep_before) = (snapshot(&d.join("r")), snapshot(&d.join("s")));
    let scene_before = std::fs::read(d.join("scenes/default.toml")).unwrap();
    let urdf_before = std::fs::read(d.join("scenes/panda.urdf")).unwrap();
    let value = "s/values/000_friction=0.4";
    let replay = |flag: &str, path: &str| {
        let p = path.to_string();
        vec!["replay", "--run", "r", "--trial", "0", flag, &p]
            .into_iter()
            .map(String::from)
            .collect::<Vec<_>>()
    };
    let report =
        |dir: &str, out: &str| vec!["report".to_string(), dir.into(), "--out".into(), out.into()];
    let cases: Vec<(Vec<String>, &str)> = vec![
        (
            replay("--trajectory", "r/trials.csv"),
            "trials.csv of the run",
        ),
        (replay("--trajectory", "r/run.json"), "run.json of the run"),
        (replay("--trajectory", "r/progress.json"), "progress.json"),
        (replay("--trajectory", "r/.lock"), ".lock"),
        (replay("--trajectory", "link-csv"), "trials.csv of the run"),
        (replay("--trajectory", "link-json"), "run.json of the run"),
        (
            replay("--trajectory", "link-dir/summary.json"),
            "summary.json",
        ),
        (replay("--trajectory", "link-abs"), "summary.json"),
        (replay("--trajectory", "r/../r/trials.csv"), "trials.csv"),
        (
            replay("--trajectory", "s/sweep.csv"),
            "sweep.csv of the sweep",
        ),
        (
            replay("--trajectory", &format!("{value}/trials.csv")),
            "trials.csv",
        ),
        (
            replay("--trajectory", "scenes/default.toml"),
            "an input file of the run",
        ),
        (
            replay("--trajectory", "scenes/panda.urdf"),
            "an input file of the run",
        ),
        (replay("--view", "link-json"), "run.json of the run"),
        (replay("--view", "s/sweep.json"), "sweep.json of the sweep"),
        (report("r", "r/trials.csv"), "trials.csv of the run"),
        (report("r", "link-csv"), "trials.csv of the run"),
        (report("r", "s/sweep.csv"), "sweep.csv of the sweep"),
        (
            report("r", "scenes/default.toml"),
            "an input file of the run",
        ),
        (report("s", "s/sweep.json"), "sweep.json of the sweep"),
        (
            report("s", &format!("{value}/run.json")),
            "run.json of the run",
        ),
    ];
    for (args, why) in &cases {
        let o = run_in(d, args);
        let flag = args
            .iter()
            .find(|a| ["--trajectory", "--view", "--out"].contains(&a.as_str()))
            .unwrap();
        assert_bad_input(&o, &[flag, why, "refusing to overwrite it"]);
    }
    assert_eq!(snapshot(&d.join("r")), run_before, "a run file changed");
    assert_eq!(snapshot(&d.join("s")), sweep_before, "a sweep file changed");
    assert_eq!(
        std::fs::read(d.join("scenes/default.toml")).unwrap(),
        scene_before
    );
    assert_eq!(
        std::fs::read(d.join("scenes/panda.urdf")).unwrap(),
        urdf_before
    );
    // Other files in the same folders are still written.
    assert_ok(&run_in(d, &replay("--trajectory", "r/steps.csv")));
    assert!(d.join("r/steps.csv").is_file());
    assert_ok(&run_in(d, &report("r", "r/page.html")));
    assert_ok(&run_in(d, &report("s", "s/page.html")));
}
