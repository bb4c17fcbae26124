//! A finished whole run as `check` judges it: its `run.json`, its input files unchanged,
//! its rows verified complete, and a summary whose counts are recounted from those rows
//! (an edited `summary.json` cannot change a verdict).

use std::path::Path;

use crate::error::{FolderProblem, HarnessError, Result};
use crate::outcome::Outcome;
use crate::run::files::{read_json, RunFolder};
use crate::run::inputs::check_inputs;
use crate::run::settings::RunSettings;
use crate::run::summary::Summary;
use crate::run::verify::verify_complete;

/// A finished whole run as `check` judges it.
pub struct FinishedRun {
    /// Its `run.json`.
    pub settings: RunSettings,
    /// Its `summary.json` with the counts recounted from the verified rows.
    pub summary: Summary,
    /// Each trial's outcome, in trial order (from the verified rows).
    pub outcomes: Vec<Outcome>,
}

/// The settings of the finished whole run in `dir`, its summary counted from its rows and
/// its outcomes.
///
/// Refuses a shard folder, a run whose recorded input files changed, and rows that do not
/// verify as exactly the run's trials.
pub fn finished_run(dir: &Path) -> Result<FinishedRun> {
    crate::run::kind::one_kind(dir)?;
    let folder = RunFolder::new(dir);
    let settings: RunSettings = read_json(&folder.run_json)?;
    if let Some(s) = settings.shard {
        return Err(HarnessError::Folder {
            dir: dir.to_path_buf(),
            problem: FolderProblem::Shard { shard: s.label() },
        });
    }
    check_inputs(&settings.inputs)?;
    let v = verify_complete(&folder, settings.seed, 0..settings.trials)?;
    let mut tally = settings.empty_tally()?;
    v.records.iter().for_each(|r| tally.add(r));
    let mut summary: Summary = read_json(&folder.summary_json)?;
    summary.scene = settings.scene.clone();
    summary.mode = settings.mode.as_str().to_string();
    summary.seed = settings.seed;
    summary.trials_requested = settings.trials;
    summary.shard = None;
    summary.overrides = settings.overrides.clone();
    summary.set_tally(&tally);
    summary.complete = true;
    Ok(FinishedRun {
        outcomes: v.records.iter().map(|r| r.outcome).collect(),
        settings,
        summary,
    })
}
