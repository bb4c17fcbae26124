//! The identity of a run, as `run.json` records it ([`RunSettings`]), and its [`Shard`]:
//! what `--resume`, `merge`, `replay`, `check`, the report and a sweep read from a run folder.

use serde::{Deserialize, Serialize};

use crate::error::{HarnessError, Result};
use crate::run::inputs::InputFile;
use crate::run::record::Mode;
use crate::run::summary::Tally;

/// A shard `index/count` (0-based index): trials `[index·T/count, (index+1)·T/count)`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// 0-based shard index.
    pub index: u64,
    /// Number of shards.
    pub count: u64,
}

impl Shard {
    /// Parses `I/N` with 0 ≤ I < N (the run checks N ≤ trials).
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
    /// Absolute path of the scene file: `replay` resolves the URDF against it.
    #[serde(default)]
    pub scene_abs: String,
    /// Every file the run read (scene, URDF, meshes), with its SHA-256.
    #[serde(default)]
    pub inputs: Vec<InputFile>,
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

impl RunSettings {
    /// What differs from `self` (the recorded, older settings) to `new`, one phrase each,
    /// old value first: `"harness version 0.1.0 vs 0.2.0"`, `"scene file contents"`,
    /// `"URDF contents"`, `"overrides [..] vs [..]"`, `"seed 4 vs 9"`, `"trials 10 vs 20"`,
    /// `"mode dynamic vs kinematic"`, `"shard"`, in that order. The scene file path is
    /// listed (`"scene file a vs b"`) only when nothing else differs: a moved but unchanged
    /// scene file. The scene name is never listed (it comes from the scene text).
    ///
    /// Settings of the same run give an empty list: the scene by its contents (and
    /// canonical path, not its spelling), `--set` overrides as parsed
    /// ([`crate::scene::same_overrides`]: `a.b = 0.5` is `a.b=0.5`). This is the run-side
    /// comparison `--resume` makes; it compares texts whole, not scene fields one by one.
    pub fn differences(&self, new: &RunSettings) -> Vec<String> {
        let (a, b) = (self, new);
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
        if d.is_empty() && a.inputs != b.inputs {
            d.push(changed_inputs(&a.inputs, &b.inputs));
        }
        if !crate::scene::same_overrides(&a.overrides, &b.overrides) {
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
        if a.scene_path() != b.scene_path() && d.is_empty() {
            d.push(format!("scene file {} vs {}", a.scene_file, b.scene_file));
        }
        d
    }

    /// The scene file's canonical path, however it was spelled (relative or absolute,
    /// through `..` or a symlinked folder): `scene_abs`, or for an old `run.json` without
    /// it, `scene_file` made canonical now.
    fn scene_path(&self) -> std::path::PathBuf {
        let p = if self.scene_abs.is_empty() {
            &self.scene_file
        } else {
            &self.scene_abs
        };
        crate::run::inputs::absolute(std::path::Path::new(p))
    }
}

impl RunSettings {
    /// A tally with every key of this run's scene at zero, to recount its rows into.
    pub fn empty_tally(&self) -> Result<Tally> {
        let path = std::path::Path::new(&self.scene_file);
        let loaded = crate::scene::load_str(path, &self.scene_text, &self.overrides)?;
        Ok(Tally::new(loaded.scene.sweep.candidate_count()))
    }
}

/// The phrase for input files that differ: the first one changed, gone or new.
fn changed_inputs(old: &[InputFile], new: &[InputFile]) -> String {
    for f in old {
        match new.iter().find(|n| n.path == f.path) {
            Some(n) if n.sha256 != f.sha256 => return format!("file {} changed", f.path),
            None => return format!("file {} no longer read", f.path),
            _ => {}
        }
    }
    match new.iter().find(|n| !old.iter().any(|o| o.path == n.path)) {
        Some(n) => format!("file {} newly read", n.path),
        None => "input files".into(),
    }
}
