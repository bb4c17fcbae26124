//! The baseline file `results/baseline.json`: its format ([`Baseline`], [`Entry`]),
//! reading and validating it, writing it atomically, and recording a finished run as an entry.

use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::analysis::gate::counts::Counts;
use crate::analysis::gate::diff::settings_diff;
use crate::analysis::gate::error::{invalid, GateError};
use crate::analysis::stats::rate;
use crate::run::runner::RunSettings;
use crate::run::summary::{wilson, Summary, Z95};

/// The `format_version` this module writes and the only one it reads.
pub const FORMAT_VERSION: u32 = 1;

/// `results/baseline.json`: one [`Entry`] per (scene name, mode).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Baseline {
    /// File format version; [`FORMAT_VERSION`].
    pub format_version: u32,
    /// Entries, kept sorted by (scene, mode), at most one per pair.
    pub entries: Vec<Entry>,
    /// The file it was read from (not stored), for error messages.
    #[serde(skip)]
    source: Option<PathBuf>,
}

/// The baseline of one (scene, mode): what was run and what came out.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Entry {
    /// Scene name (the scene file's `name`).
    pub scene: String,
    /// Scene file as given when the baseline was made.
    pub scene_file: String,
    /// `dynamic` or `kinematic`.
    pub mode: String,
    /// Run seed.
    pub seed: u64,
    /// Trials run (all of them: a baseline is a complete, unsharded run).
    pub trials: u64,
    /// Harness version that made it.
    pub harness_version: String,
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
}

impl Default for Baseline {
    fn default() -> Self {
        Baseline::new()
    }
}

impl Baseline {
    /// An empty baseline of the current format.
    pub fn new() -> Self {
        Baseline {
            format_version: FORMAT_VERSION,
            entries: Vec::new(),
            source: None,
        }
    }

    /// Reads and validates a baseline file. A missing file is [`GateError::Io`]; bad JSON,
    /// a missing or unknown field, another `format_version`, a duplicate (scene, mode) or
    /// counts that do not add up are [`GateError::Corrupt`], naming the entry and field.
    pub fn read(path: &Path) -> Result<Baseline, GateError> {
        let text = std::fs::read_to_string(path).map_err(|e| GateError::Io {
            path: path.to_path_buf(),
            message: format!("reading baseline: {e}"),
        })?;
        let mut b = Self::from_json(&text).map_err(|message| GateError::Corrupt {
            path: path.to_path_buf(),
            message,
        })?;
        b.source = Some(path.to_path_buf());
        Ok(b)
    }

    /// Parses and validates baseline JSON; the error is a one-line description.
    fn from_json(text: &str) -> Result<Baseline, String> {
        let v: serde_json::Value =
            serde_json::from_str(text).map_err(|e| format!("JSON syntax error: {e}"))?;
        let obj = v
            .as_object()
            .ok_or("expected a JSON object with `format_version` and `entries`")?;
        if let Some(k) = obj
            .keys()
            .find(|k| !matches!(k.as_str(), "format_version" | "entries"))
        {
            return Err(format!(
                "unknown field `{k}`, expected `format_version` or `entries`"
            ));
        }
        let fv = obj
            .get("format_version")
            .ok_or("missing field `format_version`")?
            .as_u64()
            .ok_or("`format_version`: expected a whole number")?;
        if fv != FORMAT_VERSION as u64 {
            return Err(format!(
                "format_version {fv}, but this harness reads format_version {FORMAT_VERSION}; re-record the baseline with this harness"
            ));
        }
        let list = obj
            .get("entries")
            .ok_or("missing field `entries`")?
            .as_array()
            .ok_or("`entries`: expected a list")?;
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
        entries.sort_by(|a, b| (&a.scene, &a.mode).cmp(&(&b.scene, &b.mode)));
        Ok(Baseline {
            format_version: FORMAT_VERSION,
            entries,
            source: None,
        })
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
        sorted
            .entries
            .sort_by(|a, b| (&a.scene, &a.mode).cmp(&(&b.scene, &b.mode)));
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
        self.entries
            .iter()
            .find(|e| e.scene == scene && e.mode == mode)
            .ok_or_else(|| GateError::NoEntry {
                source_name: self
                    .source
                    .as_ref()
                    .map_or_else(|| "baseline".to_string(), |p| p.display().to_string()),
                scene: scene.to_string(),
                mode: mode.to_string(),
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
        self.entries
            .sort_by(|a, b| (&a.scene, &a.mode).cmp(&(&b.scene, &b.mode)));
    }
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

impl Entry {
    /// The baseline entry of a finished run: its `run.json` settings and `summary.json`.
    /// Refuses an incomplete or sharded run and a summary that is not of these settings.
    pub fn from_run(settings: &RunSettings, summary: &Summary) -> Result<Entry, GateError> {
        let what = "baseline run";
        if settings.shard.is_some() || summary.shard.is_some() {
            return Err(invalid(
                what,
                "is one shard; record a baseline from a whole (or merged) run",
            ));
        }
        if !summary.complete || summary.trials != settings.trials {
            return Err(invalid(
                what,
                format!(
                    "is incomplete ({} of {} trials); finish it first",
                    summary.trials, settings.trials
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
        let e = Entry {
            scene: settings.scene.clone(),
            scene_file: settings.scene_file.clone(),
            mode: settings.mode.as_str().to_string(),
            seed: settings.seed,
            trials: summary.trials,
            harness_version: settings.harness_version.clone(),
            scene_text: settings.scene_text.clone(),
            urdf_text: settings.urdf_text.clone(),
            overrides: settings.overrides.clone(),
            outcomes: summary.outcomes.clone(),
            successes: summary.successes,
            success_rate: rate(summary.successes, summary.trials),
            wilson95: wilson(summary.successes, summary.trials, Z95),
        };
        e.validate().map_err(|m| invalid(what, m))?;
        Ok(e)
    }

    /// The counts [`compare`](crate::analysis::gate::verdict::compare) judges this entry by.
    pub fn counts(&self) -> Counts {
        Counts {
            trials: self.trials,
            successes: self.successes,
            outcomes: self.outcomes.clone(),
        }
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

    /// Checks that the numbers add up; the error names the field.
    fn validate(&self) -> Result<(), String> {
        if self.scene.is_empty() {
            return Err("`scene`: empty".into());
        }
        if self.mode.is_empty() {
            return Err("`mode`: empty".into());
        }
        if self.trials == 0 {
            return Err("`trials`: 0; a baseline needs at least one trial".into());
        }
        if self.successes > self.trials {
            return Err(format!(
                "`successes` {} exceeds `trials` {}",
                self.successes, self.trials
            ));
        }
        let sum: u128 = self.outcomes.values().map(|&v| v as u128).sum();
        if sum != self.trials as u128 {
            return Err(format!(
                "`outcomes` add up to {sum}, but `trials` is {}",
                self.trials
            ));
        }
        match self.outcomes.get("success") {
            Some(&s) if s == self.successes => {}
            Some(&s) => {
                return Err(format!(
                    "`outcomes.success` {s} differs from `successes` {}",
                    self.successes
                ))
            }
            None => return Err("`outcomes`: no `success` count".into()),
        }
        let r = rate(self.successes, self.trials);
        if !near(self.success_rate, r) {
            return Err(format!(
                "`success_rate` {} is not successes/trials = {r}",
                self.success_rate
            ));
        }
        let w = wilson(self.successes, self.trials, Z95);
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

/// A baseline entry of `k` successes in `n` trials of the fixture scene, for tests.
#[cfg(test)]
pub(crate) mod fixtures {
    use super::*;
    use crate::analysis::gate::diff::fixtures::SCENE;

    pub(crate) fn entry(k: u64, n: u64) -> Entry {
        let mut outcomes = BTreeMap::new();
        outcomes.insert("success".to_string(), k);
        outcomes.insert("dropped".to_string(), n - k);
        outcomes.insert("missed".to_string(), 0);
        Entry {
            scene: "default".into(),
            scene_file: "scenes/default.toml".into(),
            mode: "dynamic".into(),
            seed: 1,
            trials: n,
            harness_version: "0.1.0".into(),
            scene_text: SCENE.into(),
            urdf_text: "<robot/>".into(),
            overrides: vec![],
            outcomes,
            successes: k,
            success_rate: rate(k, n),
            wilson95: wilson(k, n, Z95),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::fixtures::entry;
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
        let text = std::fs::read_to_string(&path).unwrap();
        assert!(text.starts_with("{\n  \"format_version\": 1,") && text.ends_with("}\n"));
        let back = Baseline::read(&path).unwrap();
        assert_eq!(back.entries, b.entries);
        assert_eq!(back.entries[0].mode, "dynamic"); // sorted by (scene, mode)
        assert_eq!(back.entry("default", "dynamic").unwrap().successes, 800);
        assert_eq!(back.entry("default", "kinematic").unwrap(), &kin);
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
        check(
            "{\"format_version\": 1, \"entries\": [",
            "JSON syntax error: EOF while parsing a list at line 1 column 34",
        );
        check("[]", "expected a JSON object");
        check("{\"entries\": []}", "missing field `format_version`");
        check(
            "{\"format_version\": 2, \"entries\": []}",
            "format_version 2, but this harness reads format_version 1",
        );
        let mut v = serde_json::to_value(entry(8, 10)).unwrap();
        v.as_object_mut().unwrap().remove("seed");
        let doc = serde_json::json!({"format_version": 1, "entries": [v]});
        check(
            &doc.to_string(),
            "entries[0] (scene `default`, mode `dynamic`): missing field `seed`",
        );
        let mut bad = entry(8, 10);
        bad.successes = 9;
        let doc = serde_json::json!({"format_version": 1, "entries": [bad]});
        check(
            &doc.to_string(),
            "`outcomes.success` 8 differs from `successes` 9",
        );
        let doc = serde_json::json!({"format_version": 1, "entries": [entry(8, 10), entry(8, 10)]});
        check(
            &doc.to_string(),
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

    fn settings(e: &Entry) -> RunSettings {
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
        let e = entry(800, 1000);
        let s = settings(&e);
        assert_eq!(Entry::from_run(&s, &summary(&e)).unwrap(), e);
        assert!(e.changes(&s).unwrap().is_empty());
        let mut s2 = s.clone();
        s2.seed = 7;
        s2.overrides = ovs(&["cylinder.friction=0.2"]);
        s2.urdf_text = "<robot x/>".into();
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
        assert!(Entry::from_run(&s, &sum).is_err());
        assert!(Counts::from_summary(&sum).is_err());
        assert_eq!(Counts::from_summary(&summary(&e)).unwrap(), e.counts());
    }
}
