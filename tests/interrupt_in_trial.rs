//! A stop request (SIGINT/SIGTERM) takes effect inside a trial, not only between trials:
//! a real child process in a long physics trial exits 130 soon after the signal, leaves only
//! whole rows, and a resume completes the bytes of an uninterrupted run; and each loop of a
//! trial (IK, sweep, waypoints, physics steps) gives up at once when the stop is set.

mod common;
use common::*;

use std::path::Path;
use std::process::{Command, Stdio};
use std::sync::atomic::AtomicBool;
use std::time::{Duration, Instant};

use grasp_harness::grasp::candidates::search;
use grasp_harness::grasp::sampling::{sample_cylinder, trial_rng};
use grasp_harness::robot::ik;
use grasp_harness::run::csv::read_rows;
use grasp_harness::run::record::Mode;
use grasp_harness::run::trial::TrialContext;
use grasp_harness::scene;
use grasp_harness::stop::{Stop, Stopped};
use nalgebra::Isometry3;
use rand::SeedableRng;

/// Two dynamic trials of about 100 000 physics steps each (dt 0.1 ms, a 6 s hold): long
/// but valid.
const LONG: [&str; 4] = ["--set", "physics.dt=0.0001", "--set", "motion.hold=6"];

fn run_args(out: &Path, threads: &str, extra: &[&str]) -> Vec<String> {
    let mut v: Vec<String> = [
        "--mode",
        "dynamic",
        "--trials",
        "2",
        "--seed",
        "11",
        "--quiet",
        "--threads",
        threads,
        "--out",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    v.push(out.display().to_string());
    v.extend(LONG.iter().chain(extra).map(|s| s.to_string()));
    v
}

fn run_ok(out: &Path, threads: &str, extra: &[&str]) {
    let args = run_args(out, threads, extra);
    let o = harness(&args.iter().map(String::as_str).collect::<Vec<_>>());
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
}

#[test]
fn sigint_inside_a_long_physics_trial_stops_within_seconds_and_resumes_exactly() {
    let d = tempfile::tempdir().unwrap();
    let whole = d.path().join("whole");
    run_ok(&whole, "2", &[]);
    let out = d.path().join("interrupted");
    let args = run_args(&out, "1", &[]);
    let mut child = Command::new(env!("CARGO_BIN_EXE_grasp-harness"))
        .args(&args)
        .current_dir(repo())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(1500));
    assert!(
        child.try_wait().unwrap().is_none(),
        "run finished before it could be interrupted; make it longer"
    );
    let st = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(st.success());
    let signalled = Instant::now();
    let status = loop {
        if let Some(st) = child.try_wait().unwrap() {
            break st;
        }
        if signalled.elapsed() > Duration::from_secs(3) {
            let _ = child.kill();
            panic!("still running 3 s after SIGINT: the trial in progress did not stop");
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    assert_eq!(status.code(), Some(130), "exit code");
    let (rows, whole_len) = read_rows(&out.join("trials.csv")).unwrap();
    let csv = std::fs::read(out.join("trials.csv")).unwrap();
    assert_eq!(whole_len as usize, csv.len(), "only whole rows");
    assert!(rows.len() < 2, "the run was stopped part-way");
    let s: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["complete"], false);
    run_ok(&out, "2", &["--resume"]);
    assert!(
        std::fs::read(out.join("trials.csv")).unwrap()
            == std::fs::read(whole.join("trials.csv")).unwrap(),
        "resumed bytes differ from an uninterrupted run"
    );
}

fn context(mode: Mode) -> TrialContext {
    let s = scene::load(&scene("default.toml"), &[]).unwrap();
    TrialContext::new(&s, mode, 4).unwrap()
}

#[test]
fn a_set_stop_ends_ik_sweep_and_trials_at_once() {
    let set = AtomicBool::new(true);
    let stop = Stop::on(&set);
    let ctx = context(Mode::Dynamic);
    let r = &ctx.robot;
    // An unreachable target: without the stop this runs every restart.
    let target = Isometry3::translation(5.0, 0.0, 0.0);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    let mut p = ctx.scene.ik.clone();
    p.restarts = 1000;
    let f = ik::solve(r, &target, &r.home, &p, &mut rng, stop).unwrap_err();
    assert!(
        f.iterations <= 1,
        "{} iterations after a stop",
        f.iterations
    );
    let f = ik::solve_warm(r, &target, &r.home, &p, stop).unwrap_err();
    assert!(f.iterations <= 1);
    let mut rng = trial_rng(4, 0);
    let cyl = sample_cylinder(&ctx.scene.cylinder, &mut rng);
    let cfg = ctx.scene.sweep_config();
    assert_eq!(search(r, &cfg, &cyl, &mut rng, stop).unwrap_err(), Stopped);
    for mode in [Mode::Kinematic, Mode::Dynamic] {
        let ctx = context(mode);
        assert_eq!(ctx.run_until(0, stop).unwrap_err(), Stopped, "{mode:?}");
    }
    // Never stopped: the same record as a plain run.
    let never = AtomicBool::new(false);
    assert_eq!(ctx.run_until(0, Stop::on(&never)).unwrap(), ctx.run(0));
    assert_eq!(ctx.run_until(0, Stop::NEVER).unwrap(), ctx.run(0));
}
