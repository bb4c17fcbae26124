//! Many trials: parallel on a rayon pool, rows written in trial order as chunks finish,
//! the summary folded incrementally, progress, interrupts, resume and shards.
//!
//! Memory is bounded by the chunk size, not the number of trials. Each chunk's rows are
//! written with a single `write` call and flushed, so an interrupted or killed run leaves
//! only whole rows (a torn tail from a crash mid-write is cut off by `--resume`).

use std::io::{IsTerminal, Seek, Write};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::error::{HarnessError, Result};
use crate::run::csv::{csv_header, csv_rows, read_rows};
use crate::run::files::write_json_atomic;
use crate::run::record::{Mode, TrialRecord};
use crate::run::summary::{Summary, Tally, VERSION};
use crate::run::trial::TrialContext;
use crate::scene::LoadedScene;

/// A shard `index/count` (0-based index): trials `[index·T/count, (index+1)·T/count)`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// 0-based shard index.
    pub index: u64,
    /// Number of shards.
    pub count: u64,
}

impl Shard {
    /// Parses `I/N` with 0 ≤ I < N.
    pub fn parse(s: &str) -> Result<Self> {
        let bad = || {
            HarnessError::arg(
                "--shard",
                format!("`{s}`: expected I/N with 0 <= I < N, e.g. 0/4"),
            )
        };
        let (i, n) = s.split_once('/').ok_or_else(bad)?;
        let index: u64 = i.trim().parse().map_err(|_| bad())?;
        let count: u64 = n.trim().parse().map_err(|_| bad())?;
        if count == 0 || index >= count {
            return Err(bad());
        }
        Ok(Shard { index, count })
    }

    /// The trial indices of this shard of a `trials`-trial run.
    pub fn range(&self, trials: u64) -> std::ops::Range<u64> {
        let lo = (self.index as u128 * trials as u128 / self.count as u128) as u64;
        let hi = ((self.index + 1) as u128 * trials as u128 / self.count as u128) as u64;
        lo..hi
    }

    /// `I/N`.
    pub fn label(&self) -> String {
        format!("{}/{}", self.index, self.count)
    }
}

/// What identifies a run: everything that determines the bytes of `trials.csv`.
/// Written as `run.json` at the start; `--resume` and `merge` compare it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunSettings {
    /// Harness version.
    pub harness_version: String,
    /// Scene file path as given.
    pub scene_file: String,
    /// Scene name.
    pub scene: String,
    /// Full text of the scene file.
    pub scene_text: String,
    /// Text of the URDF the scene uses.
    pub urdf_text: String,
    /// `--set` overrides.
    pub overrides: Vec<String>,
    /// Run seed.
    pub seed: u64,
    /// Trials in the whole run.
    pub trials: u64,
    /// Mode.
    pub mode: Mode,
    /// Shard, if any.
    pub shard: Option<Shard>,
}

/// A validated run request.
pub struct RunConfig {
    /// The scene.
    pub scene: LoadedScene,
    /// Trials in the whole run.
    pub trials: u64,
    /// Run seed.
    pub seed: u64,
    /// Mode.
    pub mode: Mode,
    /// Worker threads.
    pub threads: usize,
    /// Output folder.
    pub out: PathBuf,
    /// Shard.
    pub shard: Option<Shard>,
    /// Continue an interrupted run.
    pub resume: bool,
    /// Overwrite an existing run.
    pub force: bool,
    /// Show progress on stderr.
    pub progress: bool,
}

/// The set once SIGINT/SIGTERM arrives.
pub fn interrupt_flag() -> Arc<AtomicBool> {
    static FLAG: std::sync::OnceLock<Arc<AtomicBool>> = std::sync::OnceLock::new();
    FLAG.get_or_init(|| {
        let f = Arc::new(AtomicBool::new(false));
        let g = f.clone();
        // If a handler cannot be installed (e.g. one already is), runs are simply not
        // interruptible gracefully; that is not a reason to refuse to run.
        let _ = ctrlc::set_handler(move || g.store(true, Ordering::SeqCst));
        f
    })
    .clone()
}

fn settings_of(cfg: &RunConfig) -> Result<RunSettings> {
    let urdf_path = cfg.scene.urdf_path();
    let urdf_text = std::fs::read_to_string(&urdf_path)
        .map_err(|e| HarnessError::io(&urdf_path, "reading URDF", e))?;
    Ok(RunSettings {
        harness_version: VERSION.to_string(),
        scene_file: cfg.scene.path.display().to_string(),
        scene: cfg.scene.scene.name.clone(),
        scene_text: cfg.scene.text.clone(),
        urdf_text,
        overrides: cfg.scene.overrides.clone(),
        seed: cfg.seed,
        trials: cfg.trials,
        mode: cfg.mode,
        shard: cfg.shard,
    })
}

/// Runs the trials of `cfg` with `ctx`, writing `trials.csv`, `run.json` and `summary.json`.
pub fn run(cfg: &RunConfig, ctx: &TrialContext) -> Result<Summary> {
    let settings = settings_of(cfg)?;
    let out = &cfg.out;
    let csv_path = out.join("trials.csv");
    let run_path = out.join("run.json");
    let summary_path = out.join("summary.json");
    std::fs::create_dir_all(out).map_err(|e| HarnessError::io(out, "creating output folder", e))?;

    let range = cfg.shard.map_or(0..cfg.trials, |s| s.range(cfg.trials));
    let mut tally = Tally::new(1 + ctx.scene.sweep.angle_count + ctx.scene.sweep.radii.len());
    let mut start = range.start;

    let existing = run_path.exists() || csv_path.exists();
    let mut file;
    if existing && cfg.resume {
        let old: RunSettings = std::fs::read_to_string(&run_path)
            .ok()
            .and_then(|t| serde_json::from_str(&t).ok())
            .ok_or_else(|| {
                HarnessError::Run(format!(
                    "{}: no readable run.json to resume from",
                    out.display()
                ))
            })?;
        if old != settings {
            return Err(HarnessError::Run(format!(
                "{}: holds a run with different settings ({}); --resume needs the same scene, overrides, seed, trials, mode and shard, or use --force to start over",
                out.display(),
                differences(&old, &settings).join(", ")
            )));
        }
        let (rows, whole) = read_rows(&csv_path)?;
        for r in &rows {
            tally.add(r);
        }
        start = range.start + rows.len() as u64;
        if let Some(last) = rows.last() {
            if last.trial + 1 != start {
                return Err(HarnessError::Run(format!(
                    "{}: rows are not the trials of this run in order",
                    csv_path.display()
                )));
            }
        }
        file = std::fs::OpenOptions::new()
            .write(true)
            .open(&csv_path)
            .map_err(|e| HarnessError::io(&csv_path, "opening", e))?;
        file.set_len(whole)
            .map_err(|e| HarnessError::io(&csv_path, "truncating torn row", e))?;
        file.seek(std::io::SeekFrom::End(0))
            .map_err(|e| HarnessError::io(&csv_path, "seeking", e))?;
    } else {
        if existing && !cfg.force {
            let what = match std::fs::read_to_string(&summary_path)
                .ok()
                .and_then(|t| serde_json::from_str::<Summary>(&t).ok())
            {
                Some(s) if s.complete => "a finished run".to_string(),
                Some(s) => format!("an unfinished run ({} trials written)", s.trials),
                None => "files of another run".to_string(),
            };
            return Err(HarnessError::Run(format!(
                "{}: already holds {what}; use --resume to continue it (same settings) or --force to start over",
                out.display()
            )));
        }
        for p in [&csv_path, &summary_path] {
            if p.exists() {
                std::fs::remove_file(p).map_err(|e| HarnessError::io(p, "removing old file", e))?;
            }
        }
        write_json_atomic(&run_path, &settings)?;
        file = std::fs::File::create(&csv_path)
            .map_err(|e| HarnessError::io(&csv_path, "creating", e))?;
        file.write_all(&csv_header())
            .map_err(|e| HarnessError::io(&csv_path, "writing", e))?;
    }
    let mut written_len = file
        .stream_position()
        .map_err(|e| HarnessError::io(&csv_path, "seeking", e))?;

    let mut summary = Summary {
        harness_version: VERSION.to_string(),
        scene: ctx.scene.name.clone(),
        scene_file: cfg.scene.path.display().to_string(),
        mode: cfg.mode.as_str().to_string(),
        seed: cfg.seed,
        trials_requested: cfg.trials,
        shard: cfg.shard.map(|s| s.label()),
        trials: 0,
        successes: 0,
        success_rate: 0.0,
        wilson95: [0.0, 1.0],
        complete: false,
        outcomes: Default::default(),
        candidate_histogram: Default::default(),
        rejections: Default::default(),
        unstable_reasons: Default::default(),
        overrides: cfg.scene.overrides.clone(),
        threads: cfg.threads,
        wall_seconds: 0.0,
        trials_per_second: 0.0,
    };

    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(cfg.threads)
        .build()
        .map_err(|e| HarnessError::Run(format!("cannot start {} threads: {e}", cfg.threads)))?;
    let stop = interrupt_flag();
    let total = range.end - range.start;
    let progress = Progress::new(cfg.progress, total, start - range.start);
    let started = Instant::now();
    let chunk = match cfg.mode {
        Mode::Kinematic => 512,
        Mode::Dynamic => (cfg.threads as u64 * 8).max(16),
    };
    let done_in_run = AtomicU64::new(0);

    // Trial panics are outcomes, not crashes: keep their messages off the terminal.
    let old_hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(|_| {}));
    let result = (|| -> Result<()> {
        let mut next = start;
        while next < range.end {
            if stop.load(Ordering::SeqCst) {
                break;
            }
            let hi = (next + chunk).min(range.end);
            let results: Vec<Option<TrialRecord>> = pool.install(|| {
                (next..hi)
                    .into_par_iter()
                    .map(|i| {
                        if stop.load(Ordering::SeqCst) {
                            return None;
                        }
                        let rec = guarded(ctx, i, || ctx.run(i));
                        done_in_run.fetch_add(1, Ordering::Relaxed);
                        progress.inc();
                        Some(rec)
                    })
                    .collect()
            });
            // Only the contiguous prefix of finished trials is written.
            let finished: Vec<TrialRecord> = results.into_iter().map_while(|r| r).collect();
            let bytes = csv_rows(&finished);
            if let Err(e) = file.write_all(&bytes).and_then(|_| file.flush()) {
                // Keep whole rows only: cut a partially written chunk off again.
                let _ = file.set_len(written_len);
                return Err(HarnessError::io(&csv_path, "writing rows", e));
            }
            written_len += bytes.len() as u64;
            for r in &finished {
                tally.add(r);
            }
            progress.set_success(tally.successes(), tally.trials);
            let interrupted = (finished.len() as u64) < hi - next;
            next += finished.len() as u64;
            if interrupted {
                break;
            }
        }
        Ok(())
    })();
    std::panic::set_hook(old_hook);
    progress.finish();
    file.sync_all().ok();

    let elapsed = started.elapsed().as_secs_f64();
    summary.set_tally(&tally);
    summary.complete = tally.trials == total;
    summary.wall_seconds = elapsed;
    let ran = done_in_run.load(Ordering::Relaxed);
    summary.trials_per_second = if elapsed > 0.0 {
        ran as f64 / elapsed
    } else {
        0.0
    };
    let write_summary = write_json_atomic(&summary_path, &summary);
    result?;
    write_summary?;
    if !summary.complete {
        return Err(HarnessError::Interrupted {
            done: tally.trials,
            total,
        });
    }
    Ok(summary)
}

fn differences(a: &RunSettings, b: &RunSettings) -> Vec<String> {
    let mut d = Vec::new();
    if a.harness_version != b.harness_version {
        d.push(format!(
            "harness version {} vs {}",
            a.harness_version, b.harness_version
        ));
    }
    if a.scene_text != b.scene_text {
        d.push("scene file contents".into());
    }
    if a.urdf_text != b.urdf_text {
        d.push("URDF contents".into());
    }
    if a.overrides != b.overrides {
        d.push(format!("overrides {:?} vs {:?}", a.overrides, b.overrides));
    }
    if a.seed != b.seed {
        d.push(format!("seed {} vs {}", a.seed, b.seed));
    }
    if a.trials != b.trials {
        d.push(format!("trials {} vs {}", a.trials, b.trials));
    }
    if a.mode != b.mode {
        d.push(format!("mode {} vs {}", a.mode.as_str(), b.mode.as_str()));
    }
    if a.shard != b.shard {
        d.push("shard".into());
    }
    if a.scene_file != b.scene_file && d.is_empty() {
        d.push(format!("scene file {} vs {}", a.scene_file, b.scene_file));
    }
    d
}

/// Runs one trial's computation `f` at the trial border: a panic inside it (e.g. in the
/// physics engine) becomes that trial's record with outcome `unstable`, never a crash.
pub fn guarded(ctx: &TrialContext, trial: u64, f: impl FnOnce() -> TrialRecord) -> TrialRecord {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(r) => r,
        Err(payload) => ctx.panicked(trial, &panic_message(&payload)),
    }
}

fn panic_message(payload: &Box<dyn std::any::Any + Send>) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        s.to_string()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "unknown panic".to_string()
    }
}

/// A progress bar on a terminal; periodic plain lines otherwise (CI logs).
struct Progress {
    bar: Option<indicatif::ProgressBar>,
    lines: bool,
    total: u64,
    done: AtomicU64,
    last_line: std::sync::Mutex<Instant>,
    started: Instant,
    success: AtomicU64,
    counted: AtomicU64,
}

impl Progress {
    fn new(enabled: bool, total: u64, already: u64) -> Self {
        let tty = std::io::stderr().is_terminal();
        let bar = (enabled && tty).then(|| {
            let b = indicatif::ProgressBar::new(total);
            b.set_style(
                indicatif::ProgressStyle::with_template(
                    "{bar:30.cyan/blue} {pos}/{len} trials  {per_sec}  ETA {eta}  {msg}",
                )
                .expect("valid template"),
            );
            b.set_position(already);
            b
        });
        Progress {
            bar,
            lines: enabled && !tty,
            total,
            done: AtomicU64::new(already),
            last_line: std::sync::Mutex::new(Instant::now()),
            started: Instant::now(),
            success: AtomicU64::new(0),
            counted: AtomicU64::new(0),
        }
    }

    fn inc(&self) {
        let d = self.done.fetch_add(1, Ordering::Relaxed) + 1;
        if let Some(b) = &self.bar {
            b.inc(1);
        } else if self.lines {
            let mut last = self.last_line.lock().unwrap_or_else(|p| p.into_inner());
            if last.elapsed() >= Duration::from_secs(5) || d == self.total {
                *last = Instant::now();
                let rate = d as f64 / self.started.elapsed().as_secs_f64().max(1e-9);
                let (s, c) = (
                    self.success.load(Ordering::Relaxed),
                    self.counted.load(Ordering::Relaxed),
                );
                let sr = if c == 0 {
                    String::new()
                } else {
                    format!(", success so far {:.1}%", 100.0 * s as f64 / c as f64)
                };
                eprintln!(
                    "progress: {d}/{} trials ({:.0}%), {rate:.1} trials/s{sr}",
                    self.total,
                    100.0 * d as f64 / self.total.max(1) as f64
                );
            }
        }
    }

    fn set_success(&self, successes: u64, trials: u64) {
        self.success.store(successes, Ordering::Relaxed);
        self.counted.store(trials, Ordering::Relaxed);
        if let Some(b) = &self.bar {
            if trials > 0 {
                b.set_message(format!(
                    "success {:.1}%",
                    100.0 * successes as f64 / trials as f64
                ));
            }
        }
    }

    fn finish(&self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}
