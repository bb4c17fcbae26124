//! The runner users trust: byte-identical output across threads and shards, interrupts
//! (real signals to a real child process) that leave whole rows and resume exactly,
//! and folders that are never silently overwritten.

mod common;
use common::*;

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use grasp_harness::run::csv::read_rows;

fn run_args(out: &Path, mode: &str, trials: &str, extra: &[&str]) -> Vec<String> {
    let mut v: Vec<String> = ["--mode", mode, "--trials", trials, "--quiet", "--out"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    v.push(out.display().to_string());
    v.extend(extra.iter().map(|s| s.to_string()));
    if !extra.contains(&"--seed") {
        v.extend(["--seed".to_string(), "11".to_string()]);
    }
    v
}

fn run_ok(out: &Path, mode: &str, trials: &str, extra: &[&str]) {
    let args = run_args(out, mode, trials, extra);
    let o = harness(&args.iter().map(String::as_str).collect::<Vec<_>>());
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
}

fn bytes(p: PathBuf) -> Vec<u8> {
    std::fs::read(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

#[test]
fn dynamic_runs_are_identical_on_one_and_two_threads() {
    let d = tempfile::tempdir().unwrap();
    run_ok(&d.path().join("t1"), "dynamic", "12", &["--threads", "1"]);
    run_ok(&d.path().join("t2"), "dynamic", "12", &["--threads", "2"]);
    assert!(bytes(d.path().join("t1/trials.csv")) == bytes(d.path().join("t2/trials.csv")));
}

#[test]
fn shards_merge_to_the_bytes_of_one_run() {
    let d = tempfile::tempdir().unwrap();
    for mode in ["kinematic", "dynamic"] {
        let trials = if mode == "kinematic" { "90" } else { "12" };
        let whole = d.path().join(format!("{mode}-whole"));
        run_ok(&whole, mode, trials, &[]);
        let mut shard_dirs = Vec::new();
        for i in 0..3 {
            let s = d.path().join(format!("{mode}-shard{i}"));
            run_ok(&s, mode, trials, &["--shard", &format!("{i}/3")]);
            shard_dirs.push(s);
        }
        let merged = d.path().join(format!("{mode}-merged"));
        let mut args = vec![
            "merge".to_string(),
            "--out".into(),
            merged.display().to_string(),
        ];
        // Any order on the command line.
        for s in shard_dirs.iter().rev() {
            args.push(s.display().to_string());
        }
        let o = harness(&args.iter().map(String::as_str).collect::<Vec<_>>());
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        assert!(
            bytes(whole.join("trials.csv")) == bytes(merged.join("trials.csv")),
            "{mode}: merged bytes differ"
        );
        let a: serde_json::Value =
            serde_json::from_slice(&bytes(whole.join("summary.json"))).unwrap();
        let b: serde_json::Value =
            serde_json::from_slice(&bytes(merged.join("summary.json"))).unwrap();
        for k in [
            "trials",
            "successes",
            "outcomes",
            "candidate_histogram",
            "rejections",
            "wilson95",
        ] {
            assert_eq!(a[k], b[k], "{mode}: summary field {k}");
        }
        // A missing shard and a repeated shard are refused.
        let o = harness(&[
            "merge",
            "--out",
            d.path().join("x").to_str().unwrap(),
            shard_dirs[0].to_str().unwrap(),
            shard_dirs[1].to_str().unwrap(),
        ]);
        assert_bad_input(&o, &["missing shard(s): 2/3"]);
        let o = harness(&[
            "merge",
            "--out",
            d.path().join("y").to_str().unwrap(),
            shard_dirs[0].to_str().unwrap(),
            shard_dirs[0].to_str().unwrap(),
            shard_dirs[1].to_str().unwrap(),
        ]);
        assert_bad_input(&o, &["given twice"]);
    }
    // Shards of different runs (another seed) are refused.
    let other = d.path().join("other");
    run_ok(
        &other,
        "kinematic",
        "90",
        &["--shard", "2/3", "--seed", "12"],
    );
    let o = harness(&[
        "merge",
        "--out",
        d.path().join("z").to_str().unwrap(),
        d.path().join("kinematic-shard0").to_str().unwrap(),
        d.path().join("kinematic-shard1").to_str().unwrap(),
        other.to_str().unwrap(),
    ]);
    assert_bad_input(&o, &["belongs to another run"]);
}

/// Starts a run as a child, waits until it has written at least `rows` rows, sends `signal`.
fn interrupted_run(
    out: &Path,
    trials: &str,
    signal: &str,
    rows: usize,
) -> std::process::ExitStatus {
    let args = run_args(out, "dynamic", trials, &["--threads", "2"]);
    let mut child = Command::new(env!("CARGO_BIN_EXE_grasp-harness"))
        .args(&args)
        .current_dir(repo())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let csv = out.join("trials.csv");
    let start = Instant::now();
    loop {
        let n = std::fs::read_to_string(&csv)
            .map(|t| t.lines().count().saturating_sub(1))
            .unwrap_or(0);
        if n >= rows {
            break;
        }
        if let Some(st) = child.try_wait().unwrap() {
            panic!("run finished ({st}) before it could be interrupted; make it longer");
        }
        assert!(
            start.elapsed() < Duration::from_secs(120),
            "no rows appeared"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    let st = Command::new("kill")
        .args([signal, &child.id().to_string()])
        .status()
        .unwrap();
    assert!(st.success());
    child.wait().unwrap()
}

#[test]
fn sigint_and_sigterm_stop_cleanly_and_resume_exactly() {
    let d = tempfile::tempdir().unwrap();
    let whole = d.path().join("whole");
    run_ok(&whole, "dynamic", "80", &[]);
    for signal in ["-INT", "-TERM"] {
        let out = d.path().join(format!("int{signal}"));
        let st = interrupted_run(&out, "80", signal, 1);
        assert_eq!(st.code(), Some(130), "{signal}: exit code");
        let s: serde_json::Value =
            serde_json::from_slice(&bytes(out.join("summary.json"))).unwrap();
        assert_eq!(s["complete"], false);
        let (rows, whole_len) = read_rows(&out.join("trials.csv")).unwrap();
        assert_eq!(
            whole_len as usize,
            bytes(out.join("trials.csv")).len(),
            "only whole rows"
        );
        assert!(!rows.is_empty() && rows.len() < 80);
        assert_eq!(s["trials"], rows.len() as u64);
        // Without --resume or --force the folder is refused.
        let args = run_args(&out, "dynamic", "80", &[]);
        let o = harness(&args.iter().map(String::as_str).collect::<Vec<_>>());
        assert_bad_input(&o, &["unfinished run", "--resume"]);
        // Resume with other settings is refused.
        let args = run_args(&out, "dynamic", "80", &["--resume", "--seed", "99"]);
        let o = harness(&args.iter().map(String::as_str).collect::<Vec<_>>());
        assert_bad_input(&o, &["different settings", "seed"]);
        run_ok(&out, "dynamic", "80", &["--resume"]);
        assert!(
            bytes(out.join("trials.csv")) == bytes(whole.join("trials.csv")),
            "{signal}: resumed bytes differ"
        );
    }
}

#[test]
fn kill_9_leaves_parseable_rows_and_resume_completes_them() {
    let d = tempfile::tempdir().unwrap();
    let whole = d.path().join("whole");
    run_ok(&whole, "dynamic", "80", &[]);
    let out = d.path().join("killed");
    let st = interrupted_run(&out, "80", "-KILL", 1);
    assert_eq!(st.code(), None, "killed by a signal");
    let (rows, _) = read_rows(&out.join("trials.csv")).expect("parses up to its last complete row");
    assert!(rows.len() < 80);
    for (i, r) in rows.iter().enumerate() {
        assert_eq!(r.trial, i as u64);
    }
    run_ok(&out, "dynamic", "80", &["--resume"]);
    assert!(bytes(out.join("trials.csv")) == bytes(whole.join("trials.csv")));
}

#[test]
fn finished_runs_are_not_overwritten_without_force() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("k");
    run_ok(&out, "kinematic", "20", &[]);
    let args = run_args(&out, "kinematic", "20", &[]);
    let o = harness(&args.iter().map(String::as_str).collect::<Vec<_>>());
    assert_bad_input(&o, &["a finished run", "--force"]);
    run_ok(&out, "kinematic", "30", &["--force"]);
    let (rows, _) = read_rows(&out.join("trials.csv")).unwrap();
    assert_eq!(rows.len(), 30);
}

#[test]
fn replay_reproduces_a_recorded_dynamic_trial() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("r");
    run_ok(&out, "dynamic", "10", &[]);
    let (rows, _) = read_rows(&out.join("trials.csv")).unwrap();
    let k = rows
        .iter()
        .find(|r| r.dynamic.sim_steps.is_some())
        .expect("a simulated trial")
        .trial;
    let traj = d.path().join("traj.csv");
    let o = harness(&[
        "replay",
        "--run",
        out.to_str().unwrap(),
        "--trial",
        &k.to_string(),
        "--trajectory",
        traj.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let text = stdout(&o);
    assert!(
        text.contains("replay reproduces the recorded row exactly"),
        "{text}"
    );
    assert!(
        text.contains("candidate sweep") && text.contains("reach error"),
        "{text}"
    );
    // One row per physics step; `step` counts dt, so the last row's is `sim_steps`, and
    // free-space steps (several dt each) make fewer rows than that.
    let text = std::fs::read_to_string(&traj).unwrap();
    let last: u64 = text
        .lines()
        .last()
        .unwrap()
        .split(',')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    let sim_steps = rows[k as usize].dynamic.sim_steps.unwrap();
    assert_eq!(last, sim_steps);
    assert!((text.lines().count() as u64 - 1) < sim_steps);
}

/// The trial border: a panic inside a trial's computation becomes an `unstable` row that
/// still describes the trial's cylinder, and the caller goes on.
#[test]
fn a_panicking_trial_becomes_an_unstable_record() {
    use grasp_harness::run::record::Mode;
    use grasp_harness::run::trial::TrialContext;
    let s = grasp_harness::scene::load(&scene("default.toml"), &[]).unwrap();
    let ctx = TrialContext::new(&s, Mode::Kinematic, 5).unwrap();
    let normal = ctx.run(3);
    let rec =
        grasp_harness::run::runner::guarded(&ctx, 3, || panic!("engine blew up at step {}", 42));
    assert_eq!(rec.outcome.as_str(), "unstable");
    assert_eq!(
        rec.unstable_reason.as_deref(),
        Some("panic: engine blew up at step 42")
    );
    assert_eq!(
        (rec.trial, rec.cyl_x, rec.radius),
        (normal.trial, normal.cyl_x, normal.radius)
    );
    let ok = grasp_harness::run::runner::guarded(&ctx, 3, || ctx.run(3));
    assert_eq!(ok, normal);
}
