//! A run folder as the report reads it: run.json, summary.json, the recorded scene (loaded
//! again with the scene module) and trials.csv, streamed row by row with its header and every
//! row checked.

use std::io::{BufReader, Read, Seek, SeekFrom};
use std::path::{Path, PathBuf};

use serde::Deserialize;

use crate::error::{FolderProblem, HarnessError, Result};
use crate::grasp::sampling::{Placement, UniformRange};
use crate::grasp::seed::SweepParams;
use crate::run::files::{read_json, RunFolder};
use crate::run::record::{Mode, TrialRecord};
use crate::run::settings::RunSettings;
use crate::run::summary::Summary;
use crate::run::verify::{verify_complete, verify_rows};
use crate::scene::{OutcomeConfig, Scene};

/// The recorded scene of a run (its text and `--set` overrides, loaded and validated as a
/// run would load them). When the text no longer loads, the report falls back to the data's
/// min/max for the bins and to the default thresholds and sweep, and says why.
#[derive(Debug, Clone)]
pub(crate) struct SceneInfo {
    /// The scene, None when the recorded text no longer loads.
    pub(crate) scene: Option<Scene>,
    /// Why the scene text could not be loaded, if it could not.
    pub(crate) problem: Option<String>,
}

impl SceneInfo {
    /// Loads the scene text recorded in run.json with its overrides.
    pub(crate) fn load(text: &str, overrides: &[String]) -> SceneInfo {
        match crate::scene::load_str(Path::new("run.json"), text, overrides) {
            Ok(l) => SceneInfo {
                scene: Some(l.scene),
                problem: None,
            },
            Err(e) => SceneInfo {
                scene: None,
                problem: Some(format!(
                    "scene text of run.json does not parse ({e}); bins from the data"
                )),
            },
        }
    }

    /// The cylinder placement (upright when the scene did not load).
    pub(crate) fn placement(&self) -> Placement {
        self.scene
            .as_ref()
            .map_or(Placement::Upright, |s| s.cylinder.placement)
    }

    /// The placement as written in scene files.
    pub(crate) fn placement_name(&self) -> &'static str {
        match self.placement() {
            Placement::Upright => "upright",
            Placement::Lying => "lying",
            Placement::FreeAxis => "free-axis",
        }
    }

    /// The `[cylinder]` range called `key` (radius, height, mass, distance, bearing_deg,
    /// yaw_deg, z), if the scene has it.
    pub(crate) fn range(&self, key: &str) -> Option<(f64, f64)> {
        let c = &self.scene.as_ref()?.cylinder;
        let r: &UniformRange = match key {
            "radius" => &c.radius,
            "height" => &c.height,
            "mass" => &c.mass,
            "distance" => &c.distance,
            "bearing_deg" => &c.bearing_deg,
            "yaw_deg" => c.yaw_deg.as_ref()?,
            "z" => c.z.as_ref()?,
            _ => return None,
        };
        Some((r.min, r.max))
    }

    /// The `[outcome]` thresholds (the defaults when the scene did not load).
    pub(crate) fn thresholds(&self) -> OutcomeConfig {
        self.scene
            .as_ref()
            .map_or_else(OutcomeConfig::default, |s| s.outcome.clone())
    }

    /// Table top: centre and size, metres.
    pub(crate) fn table(&self) -> Option<([f64; 2], [f64; 2])> {
        self.scene.as_ref().map(|s| (s.table.center, s.table.size))
    }

    /// The candidate sweep (the defaults when the scene did not load).
    pub(crate) fn sweep(&self) -> SweepParams {
        self.scene
            .as_ref()
            .map_or_else(SweepParams::default, |s| s.sweep.clone())
    }

    /// Candidates of the sweep: 1 + angle_count + radii.
    pub(crate) fn candidates(&self) -> usize {
        self.sweep().candidate_count()
    }
}

/// A run folder's files other than the rows.
pub(crate) struct RunMeta {
    /// The folder as given.
    pub(crate) dir: PathBuf,
    /// Label in the page (`A`, `B`, …; empty for a single run).
    pub(crate) label: String,
    /// Its trials.csv.
    pub(crate) csv: PathBuf,
    /// Its run.json.
    pub(crate) settings: RunSettings,
    /// Its summary.json, if readable.
    pub(crate) summary: Option<Summary>,
    /// The recorded scene, loaded again.
    pub(crate) scene: SceneInfo,
    /// Trials this run (or shard) was asked for.
    pub(crate) expected: u64,
}

impl RunMeta {
    /// Opens a run folder: checks it holds run.json and trials.csv, reads the settings,
    /// the summary (if any) and the recorded scene.
    pub(crate) fn open(dir: &Path, label: String) -> Result<RunMeta> {
        if !dir.exists() {
            return Err(HarnessError::Folder {
                dir: dir.to_path_buf(),
                problem: FolderProblem::Missing,
            });
        }
        if !dir.is_dir() {
            return Err(HarnessError::Folder {
                dir: dir.to_path_buf(),
                problem: FolderProblem::NotAFolder,
            });
        }
        let run_json = dir.join("run.json");
        if !run_json.is_file() {
            return Err(HarnessError::Folder {
                dir: dir.to_path_buf(),
                problem: FolderProblem::NoRunJson,
            });
        }
        let settings: RunSettings = read_json(&run_json)?;
        let csv = dir.join("trials.csv");
        if !csv.is_file() {
            return Err(HarnessError::Folder {
                dir: dir.to_path_buf(),
                problem: FolderProblem::NoRows,
            });
        }
        let summary_path = dir.join("summary.json");
        let summary = if summary_path.is_file() {
            read_json::<Summary>(&summary_path).ok()
        } else {
            None
        };
        let scene = SceneInfo::load(&settings.scene_text, &settings.overrides);
        let range = settings
            .shard
            .map_or(0..settings.trials, |s| s.range(settings.trials));
        let expected = range.end - range.start;
        // The rows as `--resume` and `merge` verify them: digest, trial sequence, seed and
        // count; a summary that says complete needs every trial.
        let folder = RunFolder::new(dir);
        if summary.as_ref().is_some_and(|s| s.complete) {
            verify_complete(&folder, settings.seed, range)?;
        } else {
            verify_rows(&folder, settings.seed, range)?;
        }
        Ok(RunMeta {
            dir: dir.to_path_buf(),
            label,
            csv,
            settings,
            summary,
            scene,
            expected,
        })
    }

    /// `dynamic` or `kinematic`.
    pub(crate) fn mode(&self) -> &'static str {
        self.settings.mode.as_str()
    }

    /// True for a dynamic run.
    pub(crate) fn dynamic(&self) -> bool {
        self.settings.mode == Mode::Dynamic
    }

    /// `A: folder` or `folder`.
    pub(crate) fn title(&self) -> String {
        let name = self.dir.display().to_string();
        if self.label.is_empty() {
            name
        } else {
            format!("{}: {name}", self.label)
        }
    }

    /// Short name for legends.
    pub(crate) fn short(&self) -> String {
        if self.label.is_empty() {
            self.settings.scene.clone()
        } else {
            let base = self
                .dir
                .file_name()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default();
            format!("{} {base}", self.label)
        }
    }

    /// Streams the rows of trials.csv through `f`, checking the header and every row.
    /// A torn last line (a crash mid-write) is ignored, as `--resume` would cut it.
    pub(crate) fn stream(&self, mut f: impl FnMut(&TrialRecord)) -> Result<u64> {
        let path = &self.csv;
        let mut file =
            std::fs::File::open(path).map_err(|e| HarnessError::io(path, "reading", e))?;
        let len = file
            .metadata()
            .map_err(|e| HarnessError::io(path, "reading", e))?
            .len();
        if len == 0 {
            return Err(HarnessError::corrupt(
                path,
                "empty file (no header, no trials)",
            ));
        }
        let whole =
            whole_length(&mut file, len).map_err(|e| HarnessError::io(path, "reading", e))?;
        file.seek(SeekFrom::Start(0))
            .map_err(|e| HarnessError::io(path, "reading", e))?;
        let mut rdr = csv::ReaderBuilder::new()
            .has_headers(true)
            .from_reader(BufReader::with_capacity(1 << 16, file.take(whole)));
        check_header(path, &mut rdr)?;
        let mut rows = 0u64;
        for r in rdr.deserialize::<TrialRecord>() {
            let rec = r.map_err(|e| row_error(path, rows + 1, &e))?;
            if rec.seed != self.settings.seed {
                return Err(HarnessError::corrupt(
                    path,
                    format!(
                        "row {}: seed {} is not the run's seed {} (rows of another run)",
                        rows + 1,
                        rec.seed,
                        self.settings.seed
                    ),
                ));
            }
            rows += 1;
            f(&rec);
        }
        if rows == 0 {
            return Err(HarnessError::Folder {
                dir: self.dir.clone(),
                problem: FolderProblem::NoTrials,
            });
        }
        Ok(rows)
    }
}

/// Checks that a CSV's header is exactly [`trial_columns`], naming the first difference.
fn check_header<R: std::io::Read>(path: &Path, rdr: &mut csv::Reader<R>) -> Result<()> {
    let expected = trial_columns();
    let found: Vec<String> = rdr
        .headers()
        .map_err(|e| row_error(path, 0, &e))?
        .iter()
        .map(str::to_string)
        .collect();
    if found.len() != expected.len() || found.iter().zip(expected).any(|(a, b)| a != b) {
        let first_diff = found
            .iter()
            .zip(expected)
            .position(|(a, b)| a != b)
            .unwrap_or(found.len().min(expected.len()));
        return Err(HarnessError::corrupt(
            path,
            format!(
                "not a trials.csv of this harness (header differs at column {}: expected `{}`, found `{}`)",
                first_diff + 1,
                expected.get(first_diff).copied().unwrap_or("(end)"),
                found.get(first_diff).map_or("(end)", |s| s.as_str()),
            ),
        ));
    }
    Ok(())
}

/// A CSV read error as one line: the header (row 0) or row `row` is corrupt.
fn row_error(path: &Path, row: u64, e: &csv::Error) -> HarnessError {
    let msg = e.to_string().replace(['\n', '\r'], " ");
    if row == 0 {
        HarnessError::corrupt(path, format!("unreadable header: {msg}"))
    } else {
        HarnessError::corrupt(path, format!("row {row} is corrupt: {msg}"))
    }
}

/// The length of the file up to and including its last newline (all of it if it ends in one).
fn whole_length(file: &mut std::fs::File, len: u64) -> std::io::Result<u64> {
    let tail = len.min(1 << 16);
    file.seek(SeekFrom::Start(len - tail))?;
    let mut buf = vec![0u8; tail as usize];
    file.read_exact(&mut buf)?;
    Ok(match buf.iter().rposition(|b| *b == b'\n') {
        Some(p) => len - tail + p as u64 + 1,
        None if tail == len => len, // one line without newline: let the parser judge it
        None => len,
    })
}

/// The column names of trials.csv: the serde field names of [`TrialRecord`], in order.
pub(crate) fn trial_columns() -> &'static [&'static str] {
    static COLS: std::sync::OnceLock<&'static [&'static str]> = std::sync::OnceLock::new();
    COLS.get_or_init(|| {
        let mut fields: &'static [&'static str] = &[];
        let _ = <TrialRecord as Deserialize>::deserialize(FieldGrab(&mut fields));
        fields
    })
}

/// A deserializer that only records the field names a struct asks for.
struct FieldGrab<'a>(&'a mut &'static [&'static str]);

#[derive(Debug)]
struct Grabbed;

impl std::fmt::Display for Grabbed {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("field names grabbed")
    }
}

impl std::error::Error for Grabbed {}

impl serde::de::Error for Grabbed {
    fn custom<T: std::fmt::Display>(_: T) -> Self {
        Grabbed
    }
}

impl<'de> serde::Deserializer<'de> for FieldGrab<'_> {
    type Error = Grabbed;
    fn deserialize_any<V: serde::de::Visitor<'de>>(self, _: V) -> Result<V::Value, Grabbed> {
        Err(Grabbed)
    }
    fn deserialize_struct<V: serde::de::Visitor<'de>>(
        self,
        _: &'static str,
        fields: &'static [&'static str],
        _: V,
    ) -> Result<V::Value, Grabbed> {
        *self.0 = fields;
        Err(Grabbed)
    }
    serde::forward_to_deserialize_any! {
        bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string bytes byte_buf
        option unit unit_struct newtype_struct seq tuple tuple_struct map enum identifier
        ignored_any
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn columns_are_the_record_fields() {
        let c = trial_columns();
        assert_eq!(c.first(), Some(&"trial"));
        assert!(c.contains(&"outcome"));
        assert!(c.contains(&"lift_dz"));
    }

    #[test]
    fn overrides_change_the_ranges() {
        let text = include_str!("../../../scenes/default.toml");
        let s = SceneInfo::load(
            text,
            &[
                "cylinder.distance.max=0.7".into(),
                "outcome.lift_min=0.05".into(),
            ],
        );
        assert!(s.problem.is_none(), "{:?}", s.problem);
        assert_eq!(s.range("distance"), Some((0.35, 0.7)));
        assert_eq!(s.thresholds().lift_min, 0.05);
        assert_eq!(s.placement_name(), "upright");
    }

    #[test]
    fn a_scene_that_no_longer_loads_falls_back() {
        let s = SceneInfo::load("[cylinder]\nradius = { min = 0.02, max = 0.03 }\n", &[]);
        assert!(s.problem.as_deref().unwrap().contains("bins from the data"));
        assert_eq!(s.range("radius"), None);
        assert_eq!(s.candidates(), 17);
        assert_eq!(s.thresholds().reach_pos, 0.01);
    }
}
