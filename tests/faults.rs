//! Faults while writing: a full disk or a vanished output folder ends the run with exit 2
//! and a clear message, and the rows already written stay whole.

mod common;
use common::*;

use std::process::{Command, Stdio};
use std::time::Duration;

use grasp_harness::run::csv::read_rows;

/// A tiny tmpfs of `size`, unmounted on drop. None (with the reason printed) where mounting
/// is not allowed; under CI (`CI=true`, root) it must work.
struct TinyFs(tempfile::TempDir);

impl TinyFs {
    fn new(size: &str) -> Option<Self> {
        let d = tempfile::tempdir().unwrap();
        let ok = Command::new("mount")
            .args([
                "-t",
                "tmpfs",
                "-o",
                &format!("size={size}"),
                "tmpfs",
                d.path().to_str().unwrap(),
            ])
            .stderr(Stdio::null())
            .status()
            .is_ok_and(|s| s.success());
        if ok {
            return Some(TinyFs(d));
        }
        if std::env::var("CI").is_ok_and(|v| v == "true") {
            panic!("cannot mount a tmpfs for the disk-full test under CI");
        }
        eprintln!(
            "SKIPPED: cannot mount a tmpfs here (needs root); the disk-full test did not run"
        );
        None
    }
}

impl Drop for TinyFs {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg(self.0.path()).status();
    }
}

#[test]
fn a_full_disk_stops_the_run_with_whole_rows_kept() {
    // run.json (with the scene and URDF text) takes about 34 KB; rows about 330 B each.
    let Some(fs) = TinyFs::new("80k") else { return };
    let out = fs.0.path().join("run");
    let o = harness(&[
        "--trials",
        "400",
        "--seed",
        "3",
        "--quiet",
        "--out",
        out.to_str().unwrap(),
    ]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("trials.csv") && err.contains("No space left"),
        "{err}"
    );
    assert_eq!(err.lines().count(), 1, "{err}");
    let (rows, whole) = read_rows(&out.join("trials.csv")).expect("rows before the failure parse");
    assert!(
        !rows.is_empty(),
        "some rows were written before the disk filled"
    );
    assert_eq!(
        whole as usize,
        std::fs::read(out.join("trials.csv")).unwrap().len(),
        "no torn row"
    );
    for (i, r) in rows.iter().enumerate() {
        assert_eq!(r.trial, i as u64);
    }
}

#[test]
fn a_vanished_output_folder_is_a_clear_error() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("run");
    let child = Command::new(env!("CARGO_BIN_EXE_grasp-harness"))
        .args([
            "--trials",
            "60",
            "--seed",
            "3",
            "--quiet",
            "--out",
            out.to_str().unwrap(),
        ])
        .current_dir(repo())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Wait for the folder, then remove it under the running harness.
    for _ in 0..2000 {
        if out.join("trials.csv").exists() {
            break;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    std::fs::remove_dir_all(&out).unwrap();
    let o = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    // progress.json (the rows' digest, written after every chunk) is usually the first file
    // to fail; summary.json when the folder vanishes after the last chunk.
    assert!(
        err.contains("summary.json") || err.contains("progress.json"),
        "{err}"
    );
    assert!(!err.contains("panicked"), "{err}");
}
