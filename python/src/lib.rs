//! `grasp_harness._native`: the Rust library's runs, sweeps, robot reports and checks for
//! the Python package (`grasp_harness/__init__.py` wraps these in `Run`, `Sweep` and
//! DataFrames).
//!
//! Every call that runs trials releases the GIL and runs on the library's own threads
//! ([`drive`]); the calling thread keeps the GIL only to poll for signals (Ctrl-C stops the
//! run through its [`RunControl`] and raises `KeyboardInterrupt` once the finished trials
//! are written) and to report progress. Data crosses as JSON text and the verified bytes of
//! `trials.csv`, read by pandas on the Python side; errors are `HarnessError` with the
//! command line's one-line message.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use grasp_harness::analysis::gate::verdict::DEFAULT_ALPHA;
use grasp_harness::cli::{default_scene, CheckArgs, RobotArgs, RunArgs, SweepArgs};
use grasp_harness::error::HarnessError as Error;
use grasp_harness::outcome::Outcome;
use grasp_harness::run::control::RunControl;
use grasp_harness::run::files::{read_json, RunFolder};
use grasp_harness::run::inputs::check_inputs;
use grasp_harness::run::record::{Mode, COLUMNS};
use grasp_harness::run::settings::RunSettings;
use grasp_harness::run::summary::Summary;
use grasp_harness::run::verify::verify_rows;
use pyo3::exceptions::{PyKeyboardInterrupt, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyBytes;

pyo3::create_exception!(
    grasp_harness,
    HarnessError,
    PyValueError,
    "A bad scene, argument or run folder: the command line's one-line message."
);

/// How often the calling thread looks for Ctrl-C and reports progress.
const POLL: Duration = Duration::from_millis(100);

/// A library error as a Python exception: an interrupt as `KeyboardInterrupt`, anything
/// else as `HarnessError` with the message the command line prints after `error: `.
fn to_py(e: Error) -> PyErr {
    match e {
        Error::Interrupted { done, total } => PyKeyboardInterrupt::new_err(format!(
            "interrupted: {done} of {total} trials written; continue with resume=True"
        )),
        e => HarnessError::new_err(e.to_string()),
    }
}

/// Runs `work` on its own thread with the GIL released; meanwhile, every [`POLL`], calls
/// `progress(done, total)` and checks for signals. A signal's exception (Ctrl-C's
/// `KeyboardInterrupt`) stops the run through `control`; it is raised once the run has
/// written its finished trials and returned.
fn drive<T: Send>(
    py: Python<'_>,
    control: &RunControl,
    progress: Option<&Bound<'_, PyAny>>,
    work: impl FnOnce() -> Result<T, Error> + Send,
) -> PyResult<T> {
    std::thread::scope(|s| {
        let handle = s.spawn(work);
        let mut raised: Option<PyErr> = None;
        loop {
            let finished = py.allow_threads(|| {
                let until = Instant::now() + POLL;
                while !handle.is_finished() && Instant::now() < until {
                    std::thread::sleep(Duration::from_millis(5));
                }
                handle.is_finished()
            });
            if let (Some(cb), None) = (progress, &raised) {
                let (done, total) = control.progress();
                if let Err(e) = cb.call1((done, total)) {
                    control.stop();
                    raised = Some(e);
                }
            }
            if finished {
                break;
            }
            if raised.is_none() {
                if let Err(e) = py.check_signals() {
                    control.stop();
                    raised = Some(e);
                }
            }
        }
        let result = match handle.join() {
            Ok(r) => r,
            Err(panic) => std::panic::resume_unwind(panic),
        };
        match (raised, result) {
            (Some(e), _) => Err(e),
            (None, r) => r.map_err(to_py),
        }
    })
}

/// The run mode named `mode`, or the error `--mode` gives.
fn mode_of(mode: &str) -> Result<Mode, Error> {
    <Mode as clap::ValueEnum>::from_str(mode, false).map_err(|_| {
        Error::arg(
            "--mode",
            format!("`{mode}`: expected `dynamic` or `kinematic`"),
        )
    })
}

/// The run arguments of a call, as the command line would parse them (no progress output:
/// Python shows its own).
#[allow(clippy::too_many_arguments)]
fn run_args(
    scene: Option<PathBuf>,
    trials: u64,
    seed: u64,
    mode: &str,
    set: Vec<String>,
    threads: Option<usize>,
    out: Option<PathBuf>,
    shard: Option<String>,
    resume: bool,
    force: bool,
    control: &RunControl,
) -> Result<RunArgs, Error> {
    Ok(RunArgs {
        scene,
        trials,
        seed,
        mode: mode_of(mode)?,
        threads,
        out,
        shard,
        resume,
        force,
        set,
        quiet: true,
        report: false,
        clips: None,
        control: Some(control.clone()),
    })
}

/// Runs trials into a run folder; returns the folder.
#[pyfunction]
#[pyo3(signature = (scene, trials, seed, mode, set, threads, out, shard, resume, force, progress))]
#[allow(clippy::too_many_arguments)]
fn run(
    py: Python<'_>,
    scene: Option<PathBuf>,
    trials: u64,
    seed: u64,
    mode: &str,
    set: Vec<String>,
    threads: Option<usize>,
    out: Option<PathBuf>,
    shard: Option<String>,
    resume: bool,
    force: bool,
    progress: Option<Bound<'_, PyAny>>,
) -> PyResult<PathBuf> {
    let control = RunControl::default();
    let args = run_args(
        scene, trials, seed, mode, set, threads, out, shard, resume, force, &control,
    )
    .map_err(to_py)?;
    let req = grasp_harness::cli::run_request(&args).map_err(to_py)?;
    drive(py, &control, progress.as_ref(), || {
        grasp_harness::run::runner::run(&req)
    })?;
    Ok(req.out)
}

/// The run folder `dir` verified as `--resume` verifies it (`run.json` readable, its input
/// files unchanged, `trials.csv` matching the digest in `progress.json`, every row one of
/// the run's trials in order): returns (`run.json`, `summary.json` with the counts
/// recounted from the verified rows, the verified bytes of `trials.csv`).
#[pyfunction]
fn load(py: Python<'_>, dir: PathBuf) -> PyResult<(String, String, Bound<'_, PyBytes>)> {
    let (settings, summary, bytes) = py.allow_threads(|| load_folder(&dir)).map_err(to_py)?;
    Ok((settings, summary, PyBytes::new(py, &bytes)))
}

fn load_folder(dir: &std::path::Path) -> Result<(String, String, Vec<u8>), Error> {
    let folder = RunFolder::new(dir);
    let settings: RunSettings = read_json(&folder.run_json)?;
    check_inputs(&settings.inputs)?;
    let range = settings
        .shard
        .map_or(0..settings.trials, |s| s.range(settings.trials));
    let rows = verify_rows(&folder, settings.seed, range.clone())?;
    if rows.trailing {
        return Err(Error::corrupt(
            &folder.csv,
            "holds bytes after the rows progress.json records (an interrupted write); continue the run with resume=True",
        ));
    }
    let mut tally = settings.empty_tally()?;
    rows.records.iter().for_each(|r| tally.add(r));
    let mut summary: Summary = read_json(&folder.summary_json)?;
    summary.set_tally(&tally);
    summary.complete = tally.trials == range.end - range.start;
    Ok((
        serde_json::to_string(&settings).expect("serializable"),
        serde_json::to_string(&summary).expect("serializable"),
        rows.bytes,
    ))
}

/// Runs a sweep; returns (the sweep folder, the folder of each value in `sweep.csv` order).
#[pyfunction]
#[pyo3(signature = (scene, vary, reference, trials, seed, mode, set, threads, out, shard, resume, force, progress))]
#[allow(clippy::too_many_arguments)]
fn sweep(
    py: Python<'_>,
    scene: Option<PathBuf>,
    vary: Vec<String>,
    reference: Option<String>,
    trials: u64,
    seed: u64,
    mode: &str,
    set: Vec<String>,
    threads: Option<usize>,
    out: Option<PathBuf>,
    shard: Option<String>,
    resume: bool,
    force: bool,
    progress: Option<Bound<'_, PyAny>>,
) -> PyResult<(PathBuf, Vec<PathBuf>)> {
    let control = RunControl::default();
    let run = run_args(
        scene, trials, seed, mode, set, threads, out, shard, resume, force, &control,
    )
    .map_err(to_py)?;
    let args = SweepArgs {
        vary,
        reference,
        run,
    };
    let done = drive(py, &control, progress.as_ref(), || {
        grasp_harness::commands::sweep::sweep(&args)
    })?;
    let folders = done
        .def
        .points()
        .iter()
        .map(|p| done.def.folder_of(&done.dir, p))
        .collect();
    Ok((done.dir, folders))
}

/// Merges shard folders into `out`, as `grasp-harness merge`; returns `out`.
#[pyfunction]
fn merge(py: Python<'_>, out: PathBuf, shards: Vec<PathBuf>, force: bool) -> PyResult<PathBuf> {
    py.allow_threads(|| grasp_harness::run::shards::merge(&out, &shards, force))
        .map_err(to_py)?;
    Ok(out)
}

/// The `robot` report of a scene's robot as JSON: its facts (problems and warnings
/// included) and `text`, what the command prints.
#[pyfunction]
#[pyo3(signature = (scene, set, preview, seed))]
fn robot(
    py: Python<'_>,
    scene: Option<PathBuf>,
    set: Vec<String>,
    preview: Option<u64>,
    seed: u64,
) -> PyResult<String> {
    let args = RobotArgs {
        scene,
        set,
        preview,
        seed,
    };
    let rep = py
        .allow_threads(|| grasp_harness::commands::robot::robot(&args))
        .map_err(to_py)?;
    let mut v = serde_json::to_value(&rep.facts).expect("serializable");
    v["text"] = serde_json::Value::String(rep.text);
    Ok(v.to_string())
}

/// `check` as JSON: a list of each judged entry's verdict with `text`, what `check` prints
/// (`alpha` `None`: the command line's default).
#[pyfunction]
#[pyo3(signature = (baseline, run, scene, mode, set, threads, out, force, alpha, min_rate, sequential, progress))]
#[allow(clippy::too_many_arguments)]
fn check(
    py: Python<'_>,
    baseline: PathBuf,
    run: Option<PathBuf>,
    scene: Option<PathBuf>,
    mode: Option<&str>,
    set: Vec<String>,
    threads: Option<usize>,
    out: Option<PathBuf>,
    force: bool,
    alpha: Option<f64>,
    min_rate: Option<f64>,
    sequential: bool,
    progress: Option<Bound<'_, PyAny>>,
) -> PyResult<String> {
    let control = RunControl::default();
    let args = CheckArgs {
        baseline,
        run,
        scene,
        mode: mode.map(mode_of).transpose().map_err(to_py)?,
        sequential,
        set,
        threads,
        out,
        force,
        alpha: alpha.unwrap_or(DEFAULT_ALPHA),
        min_rate,
        write: false,
        trials: None,
        seed: None,
        quiet: true,
        report: None,
        baseline_run: None,
        control: Some(control.clone()),
    };
    let verdicts = drive(py, &control, progress.as_ref(), || {
        grasp_harness::commands::check::verdicts(&args)
    })?;
    let list: Vec<serde_json::Value> = verdicts
        .into_iter()
        .map(|(verdict, text)| {
            let mut v = serde_json::to_value(&verdict).expect("serializable");
            v["text"] = serde_json::Value::String(text);
            v
        })
        .collect();
    Ok(serde_json::Value::Array(list).to_string())
}

/// The columns of `trials.csv`, in file order.
#[pyfunction]
fn columns() -> Vec<&'static str> {
    COLUMNS.to_vec()
}

/// Every outcome, in SPEC order.
#[pyfunction]
fn outcomes() -> Vec<&'static str> {
    Outcome::ALL.iter().map(|o| o.as_str()).collect()
}

/// The scene a call without `scene` uses.
#[pyfunction]
fn default_scene_path() -> PathBuf {
    default_scene()
}

/// The harness version (`harness_version` in `run.json`).
#[pyfunction]
fn version() -> &'static str {
    grasp_harness::run::summary::VERSION
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("HarnessError", m.py().get_type::<HarnessError>())?;
    m.add_function(wrap_pyfunction!(run, m)?)?;
    m.add_function(wrap_pyfunction!(load, m)?)?;
    m.add_function(wrap_pyfunction!(sweep, m)?)?;
    m.add_function(wrap_pyfunction!(merge, m)?)?;
    m.add_function(wrap_pyfunction!(robot, m)?)?;
    m.add_function(wrap_pyfunction!(check, m)?)?;
    m.add_function(wrap_pyfunction!(columns, m)?)?;
    m.add_function(wrap_pyfunction!(outcomes, m)?)?;
    m.add_function(wrap_pyfunction!(default_scene_path, m)?)?;
    m.add_function(wrap_pyfunction!(version, m)?)?;
    Ok(())
}
