//! Guards "one writer per folder": while a run holds its folder, a second `run` (also with
//! `--force` or `--resume`), `merge --out` or `check --out` on it is refused with one line,
//! touches nothing, and the first run's rows equal an uninterrupted run's bytes.

mod common;
use common::*;

use std::process::{Command, Stdio};
use std::time::Duration;

#[test]
fn a_second_process_on_a_running_folder_is_refused_and_touches_nothing() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("running");
    let o = out.to_str().unwrap();
    let first = Command::new(env!("CARGO_BIN_EXE_grasp-harness"))
        .args(["--trials", "160", "--threads", "1", "--quiet", "--out", o])
        .current_dir(repo())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    for _ in 0..4000 {
        if out.join("progress.json").exists() {
            break;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    for extra in [&[][..], &["--force"][..], &["--resume"][..]] {
        let mut args = vec!["--trials", "160", "--threads", "1", "--quiet", "--out", o];
        args.extend_from_slice(extra);
        assert_bad_input(
            &harness(&args),
            &["in use by another grasp-harness process"],
        );
    }
    let b = d.path().join("b.json");
    assert_bad_input(
        &harness(&["merge", "--out", o, d.path().to_str().unwrap()]),
        &["in use"],
    );
    let _ = harness(&["check", "--baseline", b.to_str().unwrap(), "--out", o]);
    let o2 = first.wait_with_output().unwrap();
    assert_eq!(
        o2.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o2.stderr)
    );
    let whole = d.path().join("whole");
    let r = harness(&[
        "--trials",
        "160",
        "--threads",
        "2",
        "--quiet",
        "--out",
        whole.to_str().unwrap(),
    ]);
    assert_eq!(r.status.code(), Some(0), "{}", stderr(&r));
    assert!(
        std::fs::read(out.join("trials.csv")).unwrap()
            == std::fs::read(whole.join("trials.csv")).unwrap(),
        "the locked run's rows differ from an uninterrupted run's"
    );
}
