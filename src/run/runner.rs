//! Runs many trials of one scene into a run folder: parallel on a rayon pool, rows written
//! in trial order as chunks finish, the summary folded incrementally, with progress,
//! interrupts and resume.
//!
//! Memory is bounded by the chunk size, not the number of trials. Each chunk's rows are
//! written with a single `write` call and flushed, so an interrupted or killed run leaves
//! only whole rows (a torn tail from a crash mid-write is cut off by `--resume`). After each
//! chunk, `progress.json` records the rows and their SHA-256; `--resume` continues only
//! from rows that verify ([`crate::run::verify`]). The folder is locked for the whole run.

use std::io::{IsTerminal, Seek, Write};
use std::ops::Range;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use crate::error::{HarnessError, HeldRun, Result};
use crate::panics::{panic_message, with_quiet_panics};
use crate::run::control::RunControl;
use crate::run::csv::{csv_header, csv_rows};
use crate::run::files::{write_json_atomic, RunFolder};
use crate::run::lock::FolderLock;
use crate::run::progress::RowsDigest;
use crate::run::record::{Mode, TrialRecord};
use crate::run::request::RunRequest;
use crate::run::settings::RunSettings;
use crate::run::summary::{Summary, Tally, VERSION};
use crate::run::trial::TrialContext;
use crate::run::verify::verify_rows;
use rayon::prelude::*;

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

/// Runs the trials of `req`, writing `trials.csv`, `run.json` and `summary.json` into
/// `req.out`.
///
/// A fresh run refuses a folder that already holds one unless `req.force`; `req.resume`
/// continues one made with the same settings. `summary.json` is written even when the run
/// fails or is interrupted, and then describes the rows written; an interrupt is
/// [`HarnessError::Interrupted`]. The folder is locked first: a folder another process
/// holds is refused before anything in it is read or removed.
pub fn run(req: &RunRequest) -> Result<Summary> {
    let lock = FolderLock::take(&req.out)?;
    run_locked(req, &lock)
}

/// [`run`] in a folder whose lock the caller holds (`check` keeps it while it judges).
pub fn run_locked(req: &RunRequest, _lock: &FolderLock) -> Result<Summary> {
    crate::run::kind::not_a_sweep(&req.out)?;
    let settings = req.settings()?;
    let folder = RunFolder::new(&req.out);
    let range = req.range();
    let ctx = &req.context;
    let mut tally = Tally::new(ctx.scene.sweep.candidate_count());
    let (mut rows, start) = open_rows(req, &folder, &settings, range.clone(), &mut tally)?;
    let mut summary = new_summary(req);

    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(req.threads)
        .build()
        .map_err(|e| HarnessError::internal(format!("cannot start {} threads", req.threads), e))?;
    let stop = req
        .control
        .as_ref()
        .map_or_else(interrupt_flag, RunControl::stop_flag);
    let total = range.end - range.start;
    let progress = Progress::new(req.progress, total, start - range.start)
        .labelled(req.progress_label.as_deref())
        .controlled(req.control.clone());
    let started = Instant::now();
    let chunks = Chunks {
        ctx,
        pool: &pool,
        stop: &stop,
        progress: &progress,
        size: chunk_size(ctx.mode(), req.threads),
        ran: AtomicU64::new(0),
    };
    let result = with_quiet_panics(|| chunks.run_all(start..range.end, &mut rows, &mut tally));
    progress.finish();
    rows.sync();

    summary.set_tally(&tally);
    summary.complete = tally.trials == total;
    summary.set_timing(
        started.elapsed().as_secs_f64(),
        chunks.ran.load(Ordering::Relaxed),
    );
    // Written before any error is returned: it then describes the rows that are in the file.
    let write_summary = write_json_atomic(&folder.summary_json, &summary);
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

/// Opens `trials.csv` for appending: resumed (`--resume` on a folder holding a run),
/// otherwise started afresh (refusing a folder holding a run without `--force`). Returns
/// the file and the next trial to run; resumed rows are counted into `tally`.
fn open_rows(
    req: &RunRequest,
    folder: &RunFolder,
    settings: &RunSettings,
    range: Range<u64>,
    tally: &mut Tally,
) -> Result<(RowsFile, u64)> {
    let existing = folder.holds_run();
    if existing && req.resume {
        return resume(folder, settings, range, tally);
    }
    if existing && !req.force {
        return Err(refusal(folder));
    }
    Ok((start_fresh(folder, settings, req.by_check)?, range.start))
}

/// `--resume`: checks the folder's `run.json` against `settings` and verifies its rows
/// ([`verify_rows`]: digest, trial sequence, seed, count). Rows after the recorded digest
/// (written before a kill could record them) are cut and recomputed, as is a torn line.
/// Counts the kept rows into `tally`; returns the reopened file and the next trial to run.
fn resume(
    folder: &RunFolder,
    settings: &RunSettings,
    range: Range<u64>,
    tally: &mut Tally,
) -> Result<(RowsFile, u64)> {
    let old: RunSettings = crate::read::text(&folder.run_json)
        .ok()
        .and_then(|t| serde_json::from_str(&t).ok())
        .ok_or_else(|| HarnessError::NothingToResume {
            dir: folder.dir.clone(),
        })?;
    let differences = old.differences(settings);
    if !differences.is_empty() {
        return Err(HarnessError::ResumeDiffers {
            dir: folder.dir.clone(),
            differences,
        });
    }
    let v = verify_rows(folder, settings.seed, range.clone())?;
    for r in &v.records {
        tally.add(r);
    }
    let start = range.start + v.records.len() as u64;
    Ok((RowsFile::reopen(folder, &v.bytes, v.records.len())?, start))
}

/// The refusal to start a run in a folder that already holds one (without `--force`),
/// naming what it holds as far as its `summary.json` tells.
fn refusal(folder: &RunFolder) -> HarnessError {
    let held = match crate::read::text(&folder.summary_json)
        .ok()
        .and_then(|t| serde_json::from_str::<Summary>(&t).ok())
    {
        Some(s) if s.complete => HeldRun::Finished,
        Some(s) => HeldRun::Unfinished { trials: s.trials },
        None => HeldRun::Other,
    };
    HarnessError::HoldsRun {
        dir: folder.dir.clone(),
        held,
    }
}

/// A fresh start: removes an old `trials.csv`, `summary.json` and `progress.json`, then
/// writes `run.json` and a `trials.csv` holding only the header; the check mark is set
/// if `by_check`, else removed.
fn start_fresh(folder: &RunFolder, settings: &RunSettings, by_check: bool) -> Result<RowsFile> {
    let mark = &folder.check_mark;
    for p in [
        &folder.csv,
        &folder.summary_json,
        &folder.progress_json,
        mark,
    ] {
        if p.exists() {
            std::fs::remove_file(p).map_err(|e| HarnessError::io(p, "removing old file", e))?;
        }
    }
    if by_check {
        std::fs::write(mark, b"").map_err(|e| HarnessError::io(mark, "writing", e))?;
    }
    write_json_atomic(&folder.run_json, settings)?;
    RowsFile::create(folder)
}

/// The summary of a run before any row is counted.
fn new_summary(req: &RunRequest) -> Summary {
    let scene = req.scene();
    Summary {
        harness_version: VERSION.to_string(),
        scene: scene.name.clone(),
        scene_file: scene.path.display().to_string(),
        mode: req.mode().as_str().to_string(),
        seed: req.seed(),
        trials_requested: req.trials,
        shard: req.shard.map(|s| s.label()),
        trials: 0,
        successes: 0,
        success_rate: 0.0,
        wilson95: [0.0, 1.0],
        complete: false,
        outcomes: Default::default(),
        candidate_histogram: Default::default(),
        rejections: Default::default(),
        unstable_reasons: Default::default(),
        robust_tested: 0,
        robust_held: 0,
        robust_partial: 0,
        culprits: Default::default(),
        rejection_culprits: Default::default(),
        overrides: scene.overrides.clone(),
        threads: req.threads,
        wall_seconds: 0.0,
        trials_per_second: 0.0,
    }
}

/// Trials per chunk: many for cheap kinematic trials, a few per thread for dynamic ones.
fn chunk_size(mode: Mode, threads: usize) -> u64 {
    match mode {
        Mode::Kinematic => 512,
        Mode::Dynamic => (threads as u64 * 8).max(16),
    }
}

/// `trials.csv` open for appending whole rows; `digest` covers its whole rows and is
/// recorded in `progress.json` after every append.
struct RowsFile {
    file: std::fs::File,
    path: PathBuf,
    progress: PathBuf,
    digest: RowsDigest,
}

impl RowsFile {
    /// Records an empty run in `progress.json`, then creates the file holding the header.
    fn create(folder: &RunFolder) -> Result<Self> {
        let header = csv_header();
        let digest = RowsDigest::of(&header, 0);
        write_json_atomic(&folder.progress_json, &digest.kept())?;
        let path = &folder.csv;
        let mut file =
            std::fs::File::create(path).map_err(|e| HarnessError::io(path, "creating", e))?;
        file.write_all(&header)
            .map_err(|e| HarnessError::io(path, "writing", e))?;
        Ok(Self::with(file, folder, digest))
    }

    /// Reopens the file and cuts it to its verified leading `kept` bytes holding `rows`
    /// rows (dropping unrecorded rows and a torn line); records that in `progress.json`.
    fn reopen(folder: &RunFolder, kept: &[u8], rows: usize) -> Result<Self> {
        let path = &folder.csv;
        let mut file = std::fs::OpenOptions::new()
            .write(true)
            .open(path)
            .map_err(|e| HarnessError::io(path, "opening", e))?;
        file.set_len(kept.len() as u64)
            .map_err(|e| HarnessError::io(path, "cutting unrecorded rows", e))?;
        file.seek(std::io::SeekFrom::End(0))
            .map_err(|e| HarnessError::io(path, "seeking", e))?;
        let digest = RowsDigest::of(kept, rows as u64);
        write_json_atomic(&folder.progress_json, &digest.kept())?;
        Ok(Self::with(file, folder, digest))
    }

    fn with(file: std::fs::File, folder: &RunFolder, digest: RowsDigest) -> Self {
        RowsFile {
            file,
            path: folder.csv.clone(),
            progress: folder.progress_json.clone(),
            digest,
        }
    }

    /// Appends `records` with a single write and flushes, then records the new extent and
    /// digest; on a failed write cuts the file back to its whole rows, so it never ends in
    /// a partly written chunk.
    fn append(&mut self, records: &[TrialRecord]) -> Result<()> {
        let bytes = csv_rows(records);
        if let Err(e) = self.file.write_all(&bytes).and_then(|_| self.file.flush()) {
            let _ = self.file.set_len(self.digest.kept().bytes);
            return Err(HarnessError::io(&self.path, "writing rows", e));
        }
        self.digest.add(&bytes, records.len() as u64);
        write_json_atomic(&self.progress, &self.digest.kept())
            .map_err(|e| HarnessError::corrupt(&self.path, format!("recording its rows: {e}")))
    }

    /// Syncs the file to disk, best effort (the rows are already written).
    fn sync(&self) {
        self.file.sync_all().ok();
    }
}

/// The parallel part of a run: trials in chunks on the pool, each chunk's finished prefix
/// appended in trial order before the next chunk starts.
struct Chunks<'a> {
    ctx: &'a TrialContext,
    pool: &'a rayon::ThreadPool,
    stop: &'a AtomicBool,
    progress: &'a Progress,
    /// Trials per chunk.
    size: u64,
    /// Trials run by this process (resumed rows not included).
    ran: AtomicU64,
}

impl Chunks<'_> {
    /// Runs trials `range` chunk by chunk until done or interrupted, appending their rows to
    /// `rows` and counting them into `tally`.
    fn run_all(&self, range: Range<u64>, rows: &mut RowsFile, tally: &mut Tally) -> Result<()> {
        let mut next = range.start;
        while next < range.end {
            if self.stop.load(Ordering::SeqCst) {
                break;
            }
            let hi = (next + self.size).min(range.end);
            let finished = self.run_chunk(next..hi);
            rows.append(&finished)?;
            for r in &finished {
                tally.add(r);
            }
            self.progress.set_success(tally.successes(), tally.trials);
            let interrupted = (finished.len() as u64) < hi - next;
            next += finished.len() as u64;
            if interrupted {
                break;
            }
        }
        Ok(())
    }

    /// Runs the trials of `chunk` in parallel and returns the contiguous prefix of finished
    /// ones: once interrupted, trials not yet started are skipped, and only the rows before
    /// the first skipped trial are kept.
    fn run_chunk(&self, chunk: Range<u64>) -> Vec<TrialRecord> {
        let results: Vec<Option<TrialRecord>> = self.pool.install(|| {
            chunk
                .into_par_iter()
                .map(|i| {
                    if self.stop.load(Ordering::SeqCst) {
                        return None;
                    }
                    // A trial stopped part-way is unfinished: no row (resume reruns it).
                    let mut stopped = false;
                    let rec = guarded(self.ctx, i, || {
                        let r = self.ctx.run_until(i, crate::stop::Stop::on(self.stop));
                        stopped = r.is_err();
                        r.unwrap_or_else(|_| self.ctx.panicked(i, "stopped (discarded)"))
                    });
                    if stopped {
                        return None;
                    }
                    self.ran.fetch_add(1, Ordering::Relaxed);
                    self.progress.inc();
                    Some(rec)
                })
                .collect()
        });
        results.into_iter().map_while(|r| r).collect()
    }
}

/// Runs one trial's computation `f` at the trial border: a panic inside it (e.g. in the
/// physics engine) becomes that trial's record with outcome `unstable`, never a crash.
pub fn guarded(ctx: &TrialContext, trial: u64, f: impl FnOnce() -> TrialRecord) -> TrialRecord {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(r) => r,
        Err(payload) => ctx.panicked(trial, &panic_message(&payload)),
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
    /// `"value 3/15: "` or empty.
    label: String,
    /// The caller's control, whose progress count follows `done`.
    control: Option<RunControl>,
}

impl Progress {
    fn new(enabled: bool, total: u64, already: u64) -> Self {
        let tty = std::io::stderr().is_terminal();
        let bar = (enabled && tty).then(|| {
            let b = indicatif::ProgressBar::new(total);
            b.set_style(
                indicatif::ProgressStyle::with_template(
                    "{prefix}{bar:30.cyan/blue} {pos}/{len} trials  {per_sec}  ETA {eta}  {msg}",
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
            label: String::new(),
            control: None,
        }
    }

    /// Keeps `control`'s progress count (the caller's display) with this one.
    fn controlled(mut self, control: Option<RunControl>) -> Self {
        if let Some(c) = &control {
            c.start(self.total, self.done.load(Ordering::Relaxed));
        }
        self.control = control;
        self
    }

    /// Shows `label` before the bar and in the lines.
    fn labelled(mut self, label: Option<&str>) -> Self {
        if let Some(l) = label {
            self.label = format!("{l}: ");
            if let Some(b) = &self.bar {
                b.set_prefix(self.label.clone());
            }
        }
        self
    }

    fn inc(&self) {
        let d = self.done.fetch_add(1, Ordering::Relaxed) + 1;
        if let Some(c) = &self.control {
            c.finished_one();
        }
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
                crate::console::warn_line(&format!(
                    "progress: {}{d}/{} trials ({:.0}%), {rate:.1} trials/s{sr}",
                    self.label,
                    self.total,
                    100.0 * d as f64 / self.total.max(1) as f64
                ));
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
