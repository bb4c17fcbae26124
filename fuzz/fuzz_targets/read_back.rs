//! Fuzzes the files the harness reads back from its own folders, through the library's
//! own read and verify functions: the first input byte picks the file (mod 4), the rest is
//! its content.
//!
//! - 0 `run.json` and 1 `progress.json`: written into a copy of a real 2-trial run folder
//!   (`fuzz/fixtures/run/`), then read as `check --run` ([`finished_run`]), `--resume` and
//!   `merge` ([`verify_rows`], [`verify_complete`]), `replay` ([`recorded_trial`]) and
//!   `report` ([`build_report`]) read it;
//! - 2 a baseline: [`Baseline::read`] and [`Baseline::recipes`];
//! - 3 `sweep.json`: read and its grid, labels, folders and table built as `report` and
//!   `merge` do.
//!
//! Every one must return (an error is fine), never panic or allocate without bound.
#![no_main]

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use grasp_harness::analysis::gate::baseline::Baseline;
use grasp_harness::analysis::report::page::build_report;
use grasp_harness::run::files::{read_json, RunFolder};
use grasp_harness::run::finished::finished_run;
use grasp_harness::run::replay::recorded_trial;
use grasp_harness::run::settings::RunSettings;
use grasp_harness::run::verify::{verify_complete, verify_rows};
use grasp_harness::sweep::definition::{read_def, SWEEP_JSON};
use grasp_harness::sweep::table::build_table;
use libfuzzer_sys::fuzz_target;

const FIXTURE: [(&str, &[u8]); 4] = [
    ("run.json", include_bytes!("../fixtures/run/run.json")),
    ("summary.json", include_bytes!("../fixtures/run/summary.json")),
    ("progress.json", include_bytes!("../fixtures/run/progress.json")),
    ("trials.csv", include_bytes!("../fixtures/run/trials.csv")),
];

/// This process's scratch folder (one per fuzzing process, reused by every input).
fn scratch() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let d = std::env::temp_dir().join(format!("grasp-fuzz-read-back-{}", std::process::id()));
        std::fs::create_dir_all(d.join("run")).unwrap();
        d
    })
}

/// The real run folder with `name` replaced by `body`.
fn run_folder(name: &str, body: &[u8]) -> PathBuf {
    let dir = scratch().join("run");
    for (f, bytes) in FIXTURE {
        std::fs::write(dir.join(f), if f == name { body } else { bytes }).unwrap();
    }
    dir
}

fn run_files(dir: &Path) {
    let _ = finished_run(dir);
    let folder = RunFolder::new(dir);
    if let Ok(s) = read_json::<RunSettings>(&folder.run_json) {
        let range = s.shard.map_or(0..s.trials, |sh| sh.range(s.trials));
        let _ = verify_rows(&folder, s.seed, range.clone());
        let _ = verify_complete(&folder, s.seed, range);
        let _ = s.empty_tally();
    }
    let _ = recorded_trial(dir, 0);
    let _ = build_report(&[dir.to_path_buf()], 0);
}

fn sweep_file(body: &[u8]) {
    let dir = scratch().join("sweep");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(SWEEP_JSON);
    std::fs::write(&path, body).unwrap();
    // As `report`, `merge` and `--resume` read it: verified before anything is indexed.
    let Ok(def) = read_def(&dir) else { return };
    for p in def.points() {
        let _ = def.label(&p);
        let _ = def.overrides_of(&p);
        let _ = def.folder_of(&dir, &p);
    }
    let _ = def.range();
    let _ = build_table(&def, &dir);
}

fuzz_target!(|data: &[u8]| {
    let Some((&kind, body)) = data.split_first() else { return };
    match kind % 4 {
        0 => run_files(&run_folder("run.json", body)),
        1 => run_files(&run_folder("progress.json", body)),
        2 => {
            let path = scratch().join("baseline.json");
            std::fs::write(&path, body).unwrap();
            let _ = Baseline::read(&path);
            let _ = Baseline::recipes(&path);
        }
        _ => sweep_file(body),
    }
});
