//! The baseline file `results/baseline.json`: its format ([`Baseline`], [`Entry`]),
//! reading and validating it, writing it atomically, and recording a finished run as an
//! entry.
//!
//! Format 2 stores per (scene, mode) every trial's outcome as a letter ([`codes`]) besides
//! the counts, with the seed, the trial range and the SHA-256 of the settings that determine
//! the rows ([`settings_sha256`]), so the gate can rerun exactly those trials and pair them.
//! Format 1 (counts only) is read only for what re-recording its entries needs
//! ([`Baseline::recipes`]); judging with it is refused with the command that regenerates it.

use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::analysis::gate::codes;
use crate::analysis::gate::diff::settings_diff;
use crate::analysis::gate::error::{invalid, GateError};
use crate::analysis::stats::rate;
use crate::analysis::stats::{wilson, Z95};
use crate::outcome::Outcome;
use crate::run::progress::sha256_hex;
use crate::run::record::Mode;
use crate::run::settings::RunSettings;
use crate::run::summary::Summary;

/// The `format_version` this module writes and judges with.
pub const FORMAT_VERSION: u32 = 2;
/// The counts-only format that is still read to re-record its entries.
pub const OLD_FORMAT_VERSION: u32 = 1;

/// Most trials a baseline entry may hold (1e9): a count past it is an edited file, and
/// the gate's sums over it stay far from `u64` overflow.
pub const MAX_TRIALS: u64 = 1_000_000_000;

/// `results/baseline.json`: one [`Entry`] per (scene name, mode).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Baseline {
    /// File format version; [`FORMAT_VERSION`].
    pub format_version: u32,
    /// The letters of [`Entry::trial_outcomes`]: [`codes::legend`].
    pub outcome_codes: String,
    /// Entries, kept sorted by (scene, mode), at most one per pair.
    pub entries: Vec<Entry>,
    /// The file it was read from (not stored), for error messages.
    #[serde(skip)]
    source: Option<PathBuf>,
}

/// The baseline of one (scene, mode): what was run and what came out, trial by trial.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Entry {
    /// Scene name (the scene file's `name`).
    pub scene: String,
    /// Scene file as given when the baseline was made (`check` runs it from there).
    pub scene_file: String,
    /// `dynamic` or `kinematic`.
    pub mode: String,
    /// Run seed.
    pub seed: u64,
    /// Trials run (all of them: a baseline is a complete, unsharded run).
    pub trials: u64,
    /// The trials recorded, `[first, end)`: always `[0, trials]`.
    pub trial_range: [u64; 2],
    /// Harness version that made it.
    pub harness_version: String,
    /// SHA-256 of the settings that determine the rows ([`settings_sha256`]).
    pub settings_sha256: String,
    /// Full text of the scene file (before overrides).
    pub scene_text: String,
    /// Text of the URDF the scene used.
    pub urdf_text: String,
    /// `--set` overrides applied.
    pub overrides: Vec<String>,
    /// Trials per outcome (every outcome listed, `success` included).
    pub outcomes: BTreeMap<String, u64>,
    /// Successful trials.
    pub successes: u64,
    /// successes / trials.
    pub success_rate: f64,
    /// Wilson 95% interval of the success rate.
    pub wilson95: [f64; 2],
    /// Each trial's outcome letter in trial order, 50 per line ([`codes`]).
    pub trial_outcomes: Vec<String>,
}

/// What re-recording an entry runs again: its scene, mode, seed, trials and overrides (read
/// from format 1 or 2).
#[derive(Debug, Clone, PartialEq, Deserialize)]
pub struct Recipe {
    /// Scene name.
    pub scene: String,
    /// Scene file as given when the entry was made.
    pub scene_file: String,
    /// `dynamic` or `kinematic`.
    pub mode: String,
    /// Run seed.
    pub seed: u64,
    /// Trials.
    pub trials: u64,
    /// `--set` overrides the entry was made with.
    pub overrides: Vec<String>,
}

impl Recipe {
    /// The mode to run, `mode` parsed; another name is [`GateError::Invalid`] naming the
    /// entry (a file read by [`Baseline::recipes`] has none).
    pub fn run_mode(&self) -> Result<Mode, GateError> {
        match self.mode.as_str() {
            "dynamic" => Ok(Mode::Dynamic),
            "kinematic" => Ok(Mode::Kinematic),
            m => Err(invalid(
                format!("baseline {}/{}", self.scene, self.mode),
                format!("mode `{m}`: expected dynamic or kinematic"),
            )),
        }
    }
}

impl Default for Baseline {
    fn default() -> Self {
        Baseline::new()
    }
}

/// The SHA-256 (lowercase hex) of what determines a run's rows besides the code: the scene
/// text, the overrides, the URDF text, the digests of every input file (sorted, so the
/// folder a run was made in does not matter), the seed, the mode and the trial count. Two
/// runs with the same digest ran the same trials of the same settings.
pub fn settings_sha256(s: &RunSettings) -> String {
    let mut inputs: Vec<&str> = s.inputs.iter().map(|f| f.sha256.as_str()).collect();
    inputs.sort_unstable();
    let key = serde_json::json!({
        "scene_text": s.scene_text,
        "overrides": s.overrides,
        "urdf_text": s.urdf_text,
        "inputs": inputs,
        "seed": s.seed,
        "mode": s.mode.as_str(),
        "trials": s.trials,
    });
    sha256_hex(key.to_string().as_bytes())
}

impl Baseline {
    /// An empty baseline of the current format.
    pub fn new() -> Self {
        Baseline {
            format_version: FORMAT_VERSION,
            outcome_codes: codes::legend(),
            entries: Vec::new(),
            source: None,
        }
    }

    /// Reads and validates a baseline file for judging. A missing file is
    /// [`GateError::Io`]; a format 1 file is [`GateError::OldFormat`] (saying how to
    /// regenerate it); bad JSON, a missing or unknown field, a duplicate (scene, mode) or
    /// numbers that do not add up are [`GateError::Corrupt`], naming the entry and field.
    pub fn read(path: &Path) -> Result<Baseline, GateError> {
        let root = read_root(path)?;
        let corrupt = |message| GateError::Corrupt {
            path: path.to_path_buf(),
            message,
        };
        match root.version {
            FORMAT_VERSION => {}
            OLD_FORMAT_VERSION => {
                return Err(GateError::OldFormat {
                    path: path.to_path_buf(),
                    version: root.version,
                })
            }
            v => return Err(corrupt(unknown_version(v))),
        }
        let mut b = Self::from_value(root.value).map_err(corrupt)?;
        b.source = Some(path.to_path_buf());
        Ok(b)
    }

    /// What re-recording every entry of the baseline file at `path` runs (format 1 or 2),
    /// sorted by (scene, mode). Errors as [`Baseline::read`], naming the entry and field.
    pub fn recipes(path: &Path) -> Result<Vec<Recipe>, GateError> {
        let root = read_root(path)?;
        let corrupt = |message| GateError::Corrupt {
            path: path.to_path_buf(),
            message,
        };
        if root.version != FORMAT_VERSION && root.version != OLD_FORMAT_VERSION {
            return Err(corrupt(unknown_version(root.version)));
        }
        let list = entry_list(&root.value).map_err(corrupt)?;
        let mut out: Vec<Recipe> = Vec::with_capacity(list.len());
        for (i, raw) in list.iter().enumerate() {
            let label = entry_label(i, raw);
            let r: Recipe = serde_json::from_value(raw.clone())
                .map_err(|e| corrupt(format!("{label}: {e}")))?;
            if r.trials == 0 || r.trials > MAX_TRIALS {
                return Err(corrupt(format!(
                    "{label}: `trials`: {}; expected 1..={MAX_TRIALS}",
                    r.trials
                )));
            }
            if r.run_mode().is_err() {
                return Err(corrupt(format!(
                    "{label}: `mode`: `{}`, expected `dynamic` or `kinematic`",
                    r.mode
                )));
            }
            out.push(r);
        }
        out.sort_by(|a, b| (&a.scene, &a.mode).cmp(&(&b.scene, &b.mode)));
        Ok(out)
    }

    /// Parses and validates format 2 baseline JSON; the error is a one-line description.
    fn from_value(v: serde_json::Value) -> Result<Baseline, String> {
        let obj = v.as_object().expect("checked by read_root");
        if let Some(k) = obj
            .keys()
            .find(|k| !matches!(k.as_str(), "format_version" | "outcome_codes" | "entries"))
        {
            return Err(format!(
                "unknown field `{k}`, expected `format_version`, `outcome_codes` or `entries`"
            ));
        }
        let legend = obj
            .get("outcome_codes")
            .ok_or("missing field `outcome_codes`")?;
        if legend.as_str() != Some(codes::legend().as_str()) {
            return Err(format!(
                "`outcome_codes`: {legend}, but this harness writes \"{}\"",
                codes::legend()
            ));
        }
        let list = entry_list(&v)?;
        let mut entries: Vec<Entry> = Vec::with_capacity(list.len());
        for (i, raw) in list.iter().enumerate() {
            let label = entry_label(i, raw);
            let e: Entry =
                serde_json::from_value(raw.clone()).map_err(|err| format!("{label}: {err}"))?;
            e.validate().map_err(|m| format!("{label}: {m}"))?;
            if entries
                .iter()
                .any(|o| o.scene == e.scene && o.mode == e.mode)
            {
                return Err(format!(
                    "{label}: a second entry for scene `{}` in mode `{}`",
                    e.scene, e.mode
                ));
            }
            entries.push(e);
        }
        let mut b = Baseline::new();
        b.entries = entries;
        b.sort();
        Ok(b)
    }

    fn sort(&mut self) {
        self.entries
            .sort_by(|a, b| (&a.scene, &a.mode).cmp(&(&b.scene, &b.mode)));
    }

    /// Writes the baseline as pretty JSON (entries sorted, trailing newline) atomically: a
    /// temporary file `<name>.tmp` in the same folder, synced, then renamed over `path`.
    /// Creates the parent folder if needed.
    pub fn write(&self, path: &Path) -> Result<(), GateError> {
        let io = |what: &str, e: std::io::Error| GateError::Io {
            path: path.to_path_buf(),
            message: format!("{what}: {e}"),
        };
        let mut sorted = self.clone();
        sorted.format_version = FORMAT_VERSION;
        sorted.outcome_codes = codes::legend();
        sorted.sort();
        let mut text = serde_json::to_string_pretty(&sorted)
            .map_err(|e| io("serialising baseline", std::io::Error::other(e)))?;
        text.push('\n');
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(|e| io("creating folder", e))?;
        }
        let mut name = path
            .file_name()
            .ok_or_else(|| io("writing baseline", std::io::Error::other("not a file name")))?
            .to_os_string();
        name.push(".tmp");
        let tmp = path.with_file_name(name);
        let result = (|| -> std::io::Result<()> {
            let mut f = std::fs::File::create(&tmp)?;
            f.write_all(text.as_bytes())?;
            f.sync_all()?;
            std::fs::rename(&tmp, path)
        })();
        result.map_err(|e| {
            let _ = std::fs::remove_file(&tmp);
            io("writing baseline", e)
        })
    }

    /// The entry for `scene` in `mode` (`"dynamic"` / `"kinematic"`, i.e. `Mode::as_str`).
    /// Missing → [`GateError::NoEntry`] listing the `scene/mode` pairs the baseline has.
    pub fn entry(&self, scene: &str, mode: &str) -> Result<&Entry, GateError> {
        Ok(self.select(Some(scene), Some(mode))?[0])
    }

    /// The entries of scene `scene` (any scene if `None`) in mode `mode` (any mode if
    /// `None`), sorted by (scene, mode). None found → [`GateError::NoEntry`] listing the
    /// `scene/mode` pairs the baseline has.
    pub fn select(
        &self,
        scene: Option<&str>,
        mode: Option<&str>,
    ) -> Result<Vec<&Entry>, GateError> {
        let found: Vec<&Entry> = self
            .entries
            .iter()
            .filter(|e| scene.is_none_or(|s| e.scene == s) && mode.is_none_or(|m| e.mode == m))
            .collect();
        if !found.is_empty() {
            return Ok(found);
        }
        let wanted = match (scene, mode) {
            (Some(s), Some(m)) => format!("scene `{s}` in mode `{m}`"),
            (Some(s), None) => format!("scene `{s}`"),
            (None, Some(m)) => format!("mode `{m}`"),
            (None, None) => "any scene".to_string(),
        };
        Err(GateError::NoEntry {
            source_name: self
                .source
                .as_ref()
                .map_or_else(|| "baseline".to_string(), |p| p.display().to_string()),
            wanted,
            available: if self.entries.is_empty() {
                "no entries".to_string()
            } else {
                self.entries
                    .iter()
                    .map(|e| format!("{}/{}", e.scene, e.mode))
                    .collect::<Vec<_>>()
                    .join(", ")
            },
        })
    }

    /// Inserts `entry`, replacing the one with the same (scene, mode) if any; keeps the
    /// entries sorted by (scene, mode).
    pub fn upsert(&mut self, entry: Entry) {
        match self
            .entries
            .iter_mut()
            .find(|e| e.scene == entry.scene && e.mode == entry.mode)
        {
            Some(slot) => *slot = entry,
            None => self.entries.push(entry),
        }
        self.sort();
    }
}

/// A baseline file's JSON and its `format_version`.
struct Root {
    version: u32,
    value: serde_json::Value,
}

/// Reads `path` as a JSON object with a whole-number `format_version`.
fn read_root(path: &Path) -> Result<Root, GateError> {
    let text = crate::read::text(path).map_err(|e| GateError::Io {
        path: path.to_path_buf(),
        message: format!("reading baseline: {e}"),
    })?;
    let parse = || -> Result<Root, String> {
        let value: serde_json::Value =
            serde_json::from_str(&text).map_err(|e| format!("JSON syntax error: {e}"))?;
        let obj = value
            .as_object()
            .ok_or("expected a JSON object with `format_version` and `entries`")?;
        let version = obj
            .get("format_version")
            .ok_or("missing field `format_version`")?
            .as_u64()
            .and_then(|v| u32::try_from(v).ok())
            .ok_or("`format_version`: expected a whole number")?;
        Ok(Root { version, value })
    };
    parse().map_err(|message| GateError::Corrupt {
        path: path.to_path_buf(),
        message,
    })
}

fn unknown_version(v: u32) -> String {
    format!(
        "format_version {v}, but this harness reads format_version {FORMAT_VERSION} (and {OLD_FORMAT_VERSION} to re-record it); re-record the baseline with this harness"
    )
}

/// The `entries` list of a baseline's JSON object.
fn entry_list(v: &serde_json::Value) -> Result<&Vec<serde_json::Value>, String> {
    v.get("entries")
        .ok_or("missing field `entries`")?
        .as_array()
        .ok_or_else(|| "`entries`: expected a list".to_string())
}

fn entry_label(i: usize, raw: &serde_json::Value) -> String {
    let scene = raw.get("scene").and_then(|v| v.as_str());
    let mode = raw.get("mode").and_then(|v| v.as_str());
    match (scene, mode) {
        (Some(s), Some(m)) => format!("entries[{i}] (scene `{s}`, mode `{m}`)"),
        (Some(s), None) => format!("entries[{i}] (scene `{s}`)"),
        _ => format!("entries[{i}]"),
    }
}

/// Trials per outcome name, every outcome listed (zeros included), as `outcomes` is stored.
pub fn outcome_counts(outcomes: &[Outcome]) -> BTreeMap<String, u64> {
    let mut m: BTreeMap<String, u64> = Outcome::ALL
        .iter()
        .map(|o| (o.as_str().to_string(), 0))
        .collect();
    for o in outcomes {
        *m.get_mut(o.as_str()).expect("every outcome listed") += 1;
    }
    m
}

impl Entry {
    /// The baseline entry of a finished run: its `run.json` settings, its `summary.json`
    /// and its outcomes in trial order (from the verified rows). Refuses an incomplete or
    /// sharded run and a summary or outcome list that is not of these settings.
    pub fn from_run(
        settings: &RunSettings,
        summary: &Summary,
        outcomes: &[Outcome],
    ) -> Result<Entry, GateError> {
        let what = "baseline run";
        if settings.shard.is_some() || summary.shard.is_some() {
            return Err(invalid(
                what,
                "is one shard; record a baseline from a whole (or merged) run",
            ));
        }
        if !summary.complete
            || summary.trials != settings.trials
            || outcomes.len() as u64 != settings.trials
        {
            return Err(invalid(
                what,
                format!(
                    "is incomplete ({} of {} trials); finish it first",
                    outcomes.len(),
                    settings.trials
                ),
            ));
        }
        if summary.scene != settings.scene
            || summary.mode != settings.mode.as_str()
            || summary.seed != settings.seed
        {
            return Err(invalid(
                what,
                format!(
                    "summary.json (scene {}, mode {}, seed {}) is not of run.json (scene {}, mode {}, seed {})",
                    summary.scene,
                    summary.mode,
                    summary.seed,
                    settings.scene,
                    settings.mode.as_str(),
                    settings.seed
                ),
            ));
        }
        let successes = outcomes.iter().filter(|&&o| o == Outcome::Success).count() as u64;
        let e = Entry {
            scene: settings.scene.clone(),
            scene_file: settings.scene_file.clone(),
            mode: settings.mode.as_str().to_string(),
            seed: settings.seed,
            trials: settings.trials,
            trial_range: [0, settings.trials],
            harness_version: settings.harness_version.clone(),
            settings_sha256: settings_sha256(settings),
            scene_text: settings.scene_text.clone(),
            urdf_text: settings.urdf_text.clone(),
            overrides: settings.overrides.clone(),
            outcomes: outcome_counts(outcomes),
            successes,
            success_rate: rate(successes, settings.trials),
            wilson95: wilson(successes, settings.trials, Z95),
            trial_outcomes: codes::encode(outcomes),
        };
        e.validate().map_err(|m| invalid(what, m))?;
        Ok(e)
    }

    /// What re-running this entry runs.
    pub fn recipe(&self) -> Recipe {
        Recipe {
            scene: self.scene.clone(),
            scene_file: self.scene_file.clone(),
            mode: self.mode.clone(),
            seed: self.seed,
            trials: self.trials,
            overrides: self.overrides.clone(),
        }
    }

    /// Each trial's outcome, in trial order (trial `trial_range[0] + i` at index i).
    pub fn trial_outcomes(&self) -> Result<Vec<Outcome>, GateError> {
        codes::decode(&self.trial_outcomes).map_err(|m| {
            invalid(
                format!("baseline {}/{}", self.scene, self.mode),
                format!("`trial_outcomes`: {m}"),
            )
        })
    }

    /// Every setting of `new` that differs from this entry's, as `"name: old → new"`: harness
    /// version, scene file, seed, trials (in that order), then the scene leaves and URDF from
    /// [`settings_diff`]. Another scene name or mode is an error (a baseline made for another
    /// scene or mode cannot judge this run).
    pub fn changes(&self, new: &RunSettings) -> Result<Vec<String>, GateError> {
        if new.scene != self.scene || new.mode.as_str() != self.mode {
            return Err(invalid(
                "baseline",
                format!(
                    "entry is for scene `{}` in mode `{}`, the run is scene `{}` in mode `{}`",
                    self.scene,
                    self.mode,
                    new.scene,
                    new.mode.as_str()
                ),
            ));
        }
        let mut out = Vec::new();
        if self.harness_version != new.harness_version {
            out.push(format!(
                "harness version: {} → {}",
                self.harness_version, new.harness_version
            ));
        }
        if self.scene_file != new.scene_file {
            out.push(format!(
                "scene file: {} → {}",
                self.scene_file, new.scene_file
            ));
        }
        if self.seed != new.seed {
            out.push(format!("seed: {} → {}", self.seed, new.seed));
        }
        if self.trials != new.trials {
            out.push(format!("trials: {} → {}", self.trials, new.trials));
        }
        out.extend(settings_diff(
            &self.scene_text,
            &new.scene_text,
            &self.overrides,
            &new.overrides,
            &self.urdf_text,
            &new.urdf_text,
        )?);
        Ok(out)
    }

    /// Checks that the numbers add up and agree with the per-trial outcomes; the error
    /// names the field.
    fn validate(&self) -> Result<(), String> {
        if self.scene.is_empty() {
            return Err("`scene`: empty".into());
        }
        if !matches!(self.mode.as_str(), "dynamic" | "kinematic") {
            return Err(format!(
                "`mode`: `{}`, expected `dynamic` or `kinematic`",
                self.mode
            ));
        }
        if self.trials == 0 {
            return Err("`trials`: 0; a baseline needs at least one trial".into());
        }
        if self.trials > MAX_TRIALS {
            return Err(format!(
                "`trials`: {}; expected at most {MAX_TRIALS}",
                self.trials
            ));
        }
        if let Some((name, n)) = self.outcomes.iter().find(|(_, &n)| n > self.trials) {
            return Err(format!(
                "`outcomes`: `{name}` counts {n}, more than the {} trials",
                self.trials
            ));
        }
        if self.successes > self.trials {
            return Err(format!(
                "`successes` {} is more than the {} trials",
                self.successes, self.trials
            ));
        }
        if self.trial_range != [0, self.trials] {
            return Err(format!(
                "`trial_range` {:?}, but a baseline is the whole run [0, {}]",
                self.trial_range, self.trials
            ));
        }
        let digest_ok = self.settings_sha256.len() == 64
            && self
                .settings_sha256
                .bytes()
                .all(|b| b.is_ascii_digit() || (b'a'..=b'f').contains(&b));
        if !digest_ok {
            return Err("`settings_sha256`: expected 64 lowercase hex digits".into());
        }
        let per_trial =
            codes::decode(&self.trial_outcomes).map_err(|m| format!("`trial_outcomes`: {m}"))?;
        if per_trial.len() as u64 != self.trials {
            return Err(format!(
                "`trial_outcomes` holds {} trials, but `trials` is {}",
                per_trial.len(),
                self.trials
            ));
        }
        let counted = outcome_counts(&per_trial);
        if counted != self.outcomes {
            return Err(format!(
                "`outcomes` {:?} are not the counts of `trial_outcomes` {counted:?}",
                self.outcomes
            ));
        }
        let k = counted["success"];
        if self.successes != k {
            return Err(format!(
                "`successes` {} differs from the {k} successes of `trial_outcomes`",
                self.successes
            ));
        }
        let r = rate(k, self.trials);
        if !near(self.success_rate, r) {
            return Err(format!(
                "`success_rate` {} is not successes/trials = {r}",
                self.success_rate
            ));
        }
        let w = wilson(k, self.trials, Z95);
        if !(near(self.wilson95[0], w[0]) && near(self.wilson95[1], w[1])) {
            return Err(format!(
                "`wilson95` {:?} is not the Wilson 95% interval {w:?} of the counts",
                self.wilson95
            ));
        }
        Ok(())
    }
}

/// Equal to 1e-9 (false for NaN).
fn near(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9
}

/// Baseline entries of the fixture scene, for tests.
#[cfg(test)]
pub(crate) mod fixtures {
    use super::*;
    use crate::analysis::gate::diff::fixtures::SCENE;

    /// The entry of a run of `outcomes` (trial i's outcome at index i).
    pub(crate) fn entry_of(outcomes: &[Outcome]) -> Entry {
        let n = outcomes.len() as u64;
        let k = outcomes.iter().filter(|&&o| o == Outcome::Success).count() as u64;
        Entry {
            scene: "default".into(),
            scene_file: "scenes/default.toml".into(),
            mode: "dynamic".into(),
            seed: 1,
            trials: n,
            trial_range: [0, n],
            harness_version: "0.1.0".into(),
            settings_sha256: "0".repeat(64),
            scene_text: SCENE.into(),
            urdf_text: "<robot/>".into(),
            overrides: vec![],
            outcomes: outcome_counts(outcomes),
            successes: k,
            success_rate: rate(k, n),
            wilson95: wilson(k, n, Z95),
            trial_outcomes: codes::encode(outcomes),
        }
    }

    /// `k` successes, then `n - k` drops.
    pub(crate) fn outcomes(k: u64, n: u64) -> Vec<Outcome> {
        (0..n)
            .map(|i| {
                if i < k {
                    Outcome::Success
                } else {
                    Outcome::Dropped
                }
            })
            .collect()
    }

    /// The entry of `k` successes, then `n - k` drops.
    pub(crate) fn entry(k: u64, n: u64) -> Entry {
        entry_of(&outcomes(k, n))
    }
}

#[cfg(test)]
mod tests {
    use super::fixtures::{entry, outcomes};
    use super::*;
    use crate::analysis::gate::diff::fixtures::ovs;

    fn tmpdir(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("gate-test-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn baseline_round_trip_upsert_and_lookup() {
        let dir = tmpdir("roundtrip");
        let path = dir.join("results").join("baseline.json");
        let mut b = Baseline::new();
        let mut kin = entry(990, 1000);
        kin.mode = "kinematic".into();
        b.upsert(kin.clone());
        b.upsert(entry(700, 1000));
        b.upsert(entry(800, 1000)); // replaces default/dynamic
        assert_eq!(b.entries.len(), 2);
        b.write(&path).unwrap();
        assert!(!dir.join("results").join("baseline.json.tmp").exists());
        let text = crate::read::text(&path).unwrap();
        assert!(text.starts_with("{\n  \"format_version\": 2,") && text.ends_with("}\n"));
        assert!(
            text.contains("\"SSSSSSSSSS SSSSSSSSSS SSSSSSSSSS SSSSSSSSSS SSSSSSSSSS\",\n"),
            "one line of 50 outcome codes per JSON string"
        );
        let back = Baseline::read(&path).unwrap();
        assert_eq!(back.entries, b.entries);
        assert_eq!(back.entries[0].mode, "dynamic"); // sorted by (scene, mode)
        assert_eq!(back.entry("default", "dynamic").unwrap().successes, 800);
        assert_eq!(back.entry("default", "kinematic").unwrap(), &kin);
        assert_eq!(
            back.entry("default", "dynamic")
                .unwrap()
                .trial_outcomes()
                .unwrap(),
            outcomes(800, 1000)
        );
        assert_eq!(back.select(None, None).unwrap().len(), 2);
        assert_eq!(back.select(None, Some("kinematic")).unwrap(), vec![&kin]);
        let err = back.entry("lying", "dynamic").unwrap_err().to_string();
        assert_eq!(
            err,
            format!(
                "{}: no baseline for scene `lying` in mode `dynamic`; it has default/dynamic, default/kinematic",
                path.display()
            )
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// A format 1 file (counts only) is refused for judging with the command that
    /// regenerates it, and still gives what re-recording its entries runs.
    #[test]
    fn old_format_is_refused_for_judging_and_read_for_re_recording() {
        let dir = tmpdir("old");
        let path = dir.join("baseline.json");
        let mut v1 = serde_json::to_value(entry(8, 10)).unwrap();
        let o = v1.as_object_mut().unwrap();
        for k in ["trial_range", "settings_sha256", "trial_outcomes"] {
            o.remove(k);
        }
        o.insert("overrides".into(), serde_json::json!(["ik.restarts=4"]));
        let doc = serde_json::json!({"format_version": 1, "entries": [v1]});
        std::fs::write(&path, doc.to_string()).unwrap();
        let e = Baseline::read(&path).unwrap_err();
        assert!(matches!(e, GateError::OldFormat { .. }), "{e}");
        let msg = e.to_string();
        assert!(!msg.contains('\n'), "{msg}");
        assert!(
            msg.contains(&format!(
                "regenerate it with `grasp-harness check --baseline {} --write`",
                path.display()
            )),
            "{msg}"
        );
        let r = Baseline::recipes(&path).unwrap();
        assert_eq!(
            r,
            vec![Recipe {
                scene: "default".into(),
                scene_file: "scenes/default.toml".into(),
                mode: "dynamic".into(),
                seed: 1,
                trials: 10,
                overrides: vec!["ik.restarts=4".into()],
            }]
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn corrupt_baselines_are_one_line_errors() {
        let dir = tmpdir("corrupt");
        let path = dir.join("baseline.json");
        let check = |text: &str, want: &str| {
            std::fs::write(&path, text).unwrap();
            let e = Baseline::read(&path).unwrap_err();
            let msg = e.to_string();
            assert!(matches!(e, GateError::Corrupt { .. }), "{msg}");
            assert!(!msg.contains('\n'), "{msg}");
            assert!(
                msg.starts_with(&format!("{}: not a valid baseline: ", path.display())),
                "{msg}"
            );
            assert!(msg.contains(want), "{msg} lacks {want}");
        };
        let doc = |entries: serde_json::Value| {
            serde_json::json!({"format_version": 2, "outcome_codes": codes::legend(), "entries": entries})
                .to_string()
        };
        check(
            "{\"format_version\": 2, \"entries\": [",
            "JSON syntax error: EOF while parsing a list at line 1 column 34",
        );
        check("[]", "expected a JSON object");
        check("{\"entries\": []}", "missing field `format_version`");
        check(
            "{\"format_version\": 3, \"entries\": []}",
            "format_version 3, but this harness reads format_version 2",
        );
        check(
            "{\"format_version\": 2, \"entries\": []}",
            "missing field `outcome_codes`",
        );
        let mut v = serde_json::to_value(entry(8, 10)).unwrap();
        v.as_object_mut().unwrap().remove("seed");
        check(
            &doc(serde_json::json!([v])),
            "entries[0] (scene `default`, mode `dynamic`): missing field `seed`",
        );
        let mut bad = entry(8, 10);
        bad.successes = 9;
        check(
            &doc(serde_json::json!([bad])),
            "`successes` 9 differs from the 8 successes of `trial_outcomes`",
        );
        let mut bad = entry(8, 10);
        bad.trial_outcomes = vec!["SSSSSSSSDQ".into()];
        check(
            &doc(serde_json::json!([bad])),
            "`trial_outcomes`: line 0: `Q` (trial 9) is not an outcome code",
        );
        let mut bad = entry(8, 10);
        bad.trial_outcomes = vec!["SSSSSSSDDD".into()];
        check(&doc(serde_json::json!([bad])), "are not the counts of");
        let mut bad = entry(8, 10);
        bad.mode = "fast".into();
        check(
            &doc(serde_json::json!([bad])),
            "`mode`: `fast`, expected `dynamic` or `kinematic`",
        );
        let mut bad = entry(8, 10);
        bad.trial_range = [5, 10];
        check(&doc(serde_json::json!([bad])), "`trial_range` [5, 10]");
        check(
            &doc(serde_json::json!([entry(8, 10), entry(8, 10)])),
            "entries[1] (scene `default`, mode `dynamic`): a second entry",
        );
        let e = Baseline::read(&dir.join("missing.json")).unwrap_err();
        assert!(matches!(e, GateError::Io { .. }));
        assert!(
            e.to_string().contains("missing.json: reading baseline: "),
            "{e}"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    pub(crate) fn settings(e: &Entry) -> RunSettings {
        RunSettings {
            harness_version: e.harness_version.clone(),
            scene_file: e.scene_file.clone(),
            scene: e.scene.clone(),
            scene_text: e.scene_text.clone(),
            urdf_text: e.urdf_text.clone(),
            scene_abs: String::new(),
            inputs: Vec::new(),
            overrides: e.overrides.clone(),
            seed: e.seed,
            trials: e.trials,
            mode: crate::run::record::Mode::Dynamic,
            shard: None,
        }
    }

    fn summary(e: &Entry) -> Summary {
        Summary {
            harness_version: e.harness_version.clone(),
            scene: e.scene.clone(),
            scene_file: e.scene_file.clone(),
            mode: e.mode.clone(),
            seed: e.seed,
            trials_requested: e.trials,
            shard: None,
            trials: e.trials,
            successes: e.successes,
            success_rate: e.success_rate,
            wilson95: e.wilson95,
            complete: true,
            outcomes: e.outcomes.clone(),
            candidate_histogram: Default::default(),
            rejections: Default::default(),
            unstable_reasons: Default::default(),
            robust_tested: 0,
            robust_held: 0,
            robust_partial: 0,
            culprits: Default::default(),
            rejection_culprits: Default::default(),
            overrides: e.overrides.clone(),
            threads: 2,
            wall_seconds: 1.0,
            trials_per_second: 1.0,
        }
    }

    #[test]
    fn entry_from_run_and_changes() {
        let mut e = entry(800, 1000);
        let s = settings(&e);
        e.settings_sha256 = settings_sha256(&s);
        let per_trial = outcomes(800, 1000);
        assert_eq!(Entry::from_run(&s, &summary(&e), &per_trial).unwrap(), e);
        assert!(e.changes(&s).unwrap().is_empty());
        let mut s2 = s.clone();
        s2.seed = 7;
        s2.overrides = ovs(&["cylinder.friction=0.2"]);
        s2.urdf_text = "<robot x/>".into();
        assert_ne!(settings_sha256(&s2), e.settings_sha256);
        assert_eq!(
            e.changes(&s2).unwrap(),
            vec![
                "seed: 1 → 7",
                "cylinder.friction: 0.9 → 0.2",
                "URDF: changed"
            ]
        );
        let mut s3 = s.clone();
        s3.mode = crate::run::record::Mode::Kinematic;
        assert!(e.changes(&s3).is_err());
        let mut sum = summary(&e);
        sum.complete = false;
        assert!(Entry::from_run(&s, &sum, &per_trial).is_err());
        assert!(Entry::from_run(&s, &summary(&e), &per_trial[1..]).is_err());
    }
}
