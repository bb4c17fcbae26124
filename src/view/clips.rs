//! Writing clips: of a replayed trial (`replay --view`), and of the worst trials of a report
//! (`report --clips N`), each replayed from its run's recorded settings.

use std::path::{Path, PathBuf};
use std::time::Instant;

use crate::analysis::report::data::ReportInfo;
use crate::error::{HarnessError, Result};
use crate::run::kind::check_output;
use crate::run::replay::{context_of, recompute, recorded_trial, Replay};
use crate::view::data::clip_data;
use crate::view::page::{may_write, write_clip};

/// One clip written.
#[derive(Debug, Clone)]
pub struct ClipWritten {
    /// Where.
    pub path: PathBuf,
    /// Its size, bytes.
    pub bytes: u64,
    /// Seconds to build and write it (the replay of the trial not included).
    pub seconds: f64,
}

/// The command that replays trial `k` of the run in `dir`.
pub fn replay_command(dir: &Path, k: u64) -> String {
    format!("grasp-harness replay --run {} --trial {k}", dir.display())
}

/// Checks before any work that `path` may take a clip of a trial of the run in `dir`: it
/// is not one of the run's own files, and it is absent or a clip already.
pub fn check_clip_path(dir: &Path, path: &Path) -> Result<()> {
    not_a_run_file(dir, path)?;
    may_write(path)
}

/// Refuses a clip path that would replace a run's or a sweep's own file, or an input of
/// the run in `dir` ([`check_output`], whatever the files hold now).
fn not_a_run_file(dir: &Path, path: &Path) -> Result<()> {
    check_output("--view", path, &[dir])
}

/// Writes the clip of a replayed trial `k` of the run in `dir` to `path` (the replay must
/// have kept its physics steps).
pub fn write_replayed(rep: &Replay, dir: &Path, k: u64, path: &Path) -> Result<ClipWritten> {
    not_a_run_file(dir, path)?;
    let start = Instant::now();
    let data = clip_data(
        &rep.context,
        &rep.detail,
        &rep.samples,
        replay_command(dir, k),
    );
    let bytes = write_clip(path, &data)?;
    Ok(ClipWritten {
        path: path.to_path_buf(),
        bytes,
        seconds: start.elapsed().as_secs_f64(),
    })
}

/// Replays trial `k` of the run in `dir` and writes its clip to `path`.
pub fn write_trial_clip(dir: &Path, k: u64, path: &Path) -> Result<ClipWritten> {
    not_a_run_file(dir, path)?;
    let (settings, _) = recorded_trial(dir, k)?;
    let ctx = context_of(&settings)?;
    let (detail, samples) = recompute(&ctx, k, true);
    let start = Instant::now();
    let data = clip_data(&ctx, &detail, &samples, replay_command(dir, k));
    let bytes = write_clip(path, &data)?;
    Ok(ClipWritten {
        path: path.to_path_buf(),
        bytes,
        seconds: start.elapsed().as_secs_f64(),
    })
}

/// Writes the clips a report links (see [`ReportInfo`]'s `clips` of each run) into the
/// folder of the report `out`.
pub fn write_report_clips(info: &ReportInfo, out: &Path) -> Result<Vec<ClipWritten>> {
    let folder = out.parent().unwrap_or(Path::new("."));
    let mut written = Vec::new();
    for run in &info.runs {
        for c in &run.clips {
            let path = folder.join(&c.file);
            if let Some(p) = path.parent() {
                std::fs::create_dir_all(p)
                    .map_err(|e| HarnessError::io(p, "creating the clips folder", e))?;
            }
            written.push(write_trial_clip(&run.dir, c.trial, &path)?);
        }
    }
    Ok(written)
}
