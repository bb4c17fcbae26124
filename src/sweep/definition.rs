//! What a sweep is (`sweep.json`): the varied fields and their values, the run options
//! every value shares (scene, `--set`, seed, trials, mode, shard), and the points of the
//! grid, each a run folder `values/NNN_field=value` under the sweep's folder.
//!
//! Every point runs with the same seed, so trial k of every value samples from the same
//! trial RNG (run seed, k): the values are compared on common random numbers.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::error::{HarnessError, Result};
use crate::run::files::read_json;
use crate::run::inputs::absolute;
use crate::run::record::Mode;
use crate::run::request::RunOptions;
use crate::run::settings::Shard;
use crate::run::summary::VERSION;
use crate::scene::{same_overrides, value_key};
use crate::sweep::values::{Vary, MAX_VALUES};

pub use crate::run::kind::{holds_sweep, SWEEP_CSV, SWEEP_JSON};
/// The folder under the sweep's folder holding one run folder per value.
pub const VALUES_DIR: &str = "values";

/// A sweep's definition, as written to `sweep.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepDef {
    /// Harness version.
    pub harness_version: String,
    /// Scene file as given.
    pub scene_file: String,
    /// `--set` overrides shared by every value (the varied fields come after them).
    pub overrides: Vec<String>,
    /// The varied fields, first outermost in the grid.
    pub vary: Vec<Vary>,
    /// Run seed of every value.
    pub seed: u64,
    /// Trials of every value (the whole run, across shards).
    pub trials: u64,
    /// Mode.
    pub mode: Mode,
    /// Shard of every value's trials, if any.
    pub shard: Option<Shard>,
    /// Index of the point the others are paired against (`--reference`, default 0). Not
    /// part of what a resume compares: it changes only the paired columns of `sweep.csv`.
    pub reference: usize,
}

/// One point of the grid: a value per varied field.
#[derive(Debug, Clone, PartialEq)]
pub struct Point {
    /// Position in sweep order (first `--vary` outermost).
    pub index: usize,
    /// The value of each varied field, in `--vary` order.
    pub values: Vec<String>,
}

impl SweepDef {
    /// A definition with this harness's version, the seed, trials, mode and shard of `run`;
    /// checks the fields differ and the grid has at most [`MAX_VALUES`] points.
    pub fn new(
        scene_file: String,
        overrides: Vec<String>,
        vary: Vec<Vary>,
        run: &RunOptions,
    ) -> Result<Self> {
        for (i, v) in vary.iter().enumerate() {
            if vary[..i].iter().any(|w| w.field == v.field) {
                return Err(HarnessError::arg(
                    "--vary",
                    format!(
                        "`{}` is varied twice; give its values in one --vary",
                        v.field
                    ),
                ));
            }
            if let Some(s) = overrides.iter().find(|s| set_field(s) == v.field) {
                return Err(HarnessError::arg(
                    "--vary",
                    format!("`{}` is also set by --set {s}; drop one of them", v.field),
                ));
            }
        }
        let points = vary
            .iter()
            .try_fold(1usize, |n, v| n.checked_mul(v.values.len()));
        if points.is_none_or(|n| n > MAX_VALUES) {
            return Err(HarnessError::arg(
                "--vary",
                format!("the grid has more than {MAX_VALUES} points; vary fewer values"),
            ));
        }
        Ok(SweepDef {
            harness_version: VERSION.to_string(),
            scene_file,
            overrides,
            vary,
            seed: run.seed,
            trials: run.trials,
            mode: run.mode,
            shard: run.shard,
            reference: 0,
        })
    }

    /// Checks what a definition read back must hold before it is used: at least one
    /// varied field, each named once with 1..=[`MAX_VALUES`] distinct values, at most
    /// [`MAX_VALUES`] points, a reference among them, at least one trial and a shard
    /// `I/N` with `I < N <= trials`. Returns the message naming the field.
    pub fn verify(&self) -> std::result::Result<(), String> {
        if self.vary.is_empty() {
            return Err("vary: no varied field".into());
        }
        for (i, v) in self.vary.iter().enumerate() {
            if v.field.trim().is_empty() {
                return Err(format!("vary[{i}].field: empty"));
            }
            if self.vary[..i].iter().any(|w| w.field == v.field) {
                return Err(format!("vary[{i}].field: `{}` is varied twice", v.field));
            }
            if v.values.is_empty() || v.values.len() > MAX_VALUES {
                return Err(format!(
                    "vary[{i}].values: {} values of `{}`; expected 1..={MAX_VALUES}",
                    v.values.len(),
                    v.field
                ));
            }
            if let Some(d) = crate::sweep::values::first_duplicate(&v.values) {
                return Err(format!("vary[{i}].values: {d}"));
            }
        }
        let points = self
            .vary
            .iter()
            .try_fold(1usize, |n, v| n.checked_mul(v.values.len()))
            .filter(|&n| n <= MAX_VALUES)
            .ok_or_else(|| format!("vary: the grid has more than {MAX_VALUES} points"))?;
        if self.reference >= points {
            return Err(format!(
                "reference: {} is past the last of the {points} points",
                self.reference
            ));
        }
        if self.trials == 0 {
            return Err("trials: must be at least 1".into());
        }
        match self.shard {
            Some(s) if s.count == 0 || s.index >= s.count || s.count > self.trials => Err(format!(
                "shard: {} of a {}-trial sweep; expected I/N with I < N <= trials",
                s.label(),
                self.trials
            )),
            _ => Ok(()),
        }
    }

    /// The points of the grid (the Cartesian product, first field outermost).
    pub fn points(&self) -> Vec<Point> {
        let mut points = vec![Vec::<String>::new()];
        for v in &self.vary {
            points = points
                .into_iter()
                .flat_map(|p| {
                    v.values.iter().map(move |x| {
                        let mut q = p.clone();
                        q.push(x.clone());
                        q
                    })
                })
                .collect();
        }
        points
            .into_iter()
            .enumerate()
            .map(|(index, values)| Point { index, values })
            .collect()
    }

    /// The `--set` overrides of point `p`: the shared ones, then its varied fields.
    pub fn overrides_of(&self, p: &Point) -> Vec<String> {
        let mut o = self.overrides.clone();
        o.extend(self.vary.iter().zip(&p.values).map(|(v, x)| v.set(x)));
        o
    }

    /// `field=value,…` of point `p`, for people.
    pub fn label(&self, p: &Point) -> String {
        self.vary
            .iter()
            .zip(&p.values)
            .map(|(v, x)| format!("{}={x}", v.field))
            .collect::<Vec<_>>()
            .join(",")
    }

    /// The run folder of point `p` under the sweep folder `dir`:
    /// `values/NNN_name=value[,name=value]`, the name being the field's last path part
    /// (the whole path when two varied fields share it), unsafe characters as `_`.
    pub fn folder_of(&self, dir: &Path, p: &Point) -> PathBuf {
        let width = self.points_len().saturating_sub(1).to_string().len().max(3);
        let names: Vec<String> = self
            .vary
            .iter()
            .map(|v| {
                let last = v.field.rsplit('.').next().unwrap_or(&v.field);
                let shared = self
                    .vary
                    .iter()
                    .filter(|w| w.field.rsplit('.').next() == Some(last))
                    .count();
                if shared > 1 {
                    v.field.clone()
                } else {
                    last.to_string()
                }
            })
            .collect();
        let label: Vec<String> = names
            .iter()
            .zip(&p.values)
            .map(|(n, x)| format!("{n}={x}"))
            .collect();
        let name = format!("{:0width$}_{}", p.index, safe_name(&label.join(",")));
        dir.join(VALUES_DIR).join(name)
    }

    /// Number of points.
    pub fn points_len(&self) -> usize {
        self.vary.iter().map(|v| v.values.len()).product()
    }

    /// What differs from `self` (the recorded definition) to `new`, one phrase each, old
    /// first; the reference is not compared. Empty when a resume may continue.
    pub fn differences(&self, new: &SweepDef) -> Vec<String> {
        let (a, b) = (self, new);
        let mut d = Vec::new();
        fn diff(d: &mut Vec<String>, what: &str, x: String, y: String) {
            if x != y {
                d.push(format!("{what} {x} vs {y}"));
            }
        }
        diff(
            &mut d,
            "harness version",
            a.harness_version.clone(),
            b.harness_version.clone(),
        );
        // The same scene file however it is spelled (relative, absolute, `..`, a
        // symlinked folder); its contents are compared by every value's run.
        let file = |s: &SweepDef| absolute(Path::new(&s.scene_file));
        if file(a) != file(b) {
            d.push(format!("scene file {} vs {}", a.scene_file, b.scene_file));
        }
        if !same_overrides(&a.overrides, &b.overrides) {
            d.push(format!("overrides {:?} vs {:?}", a.overrides, b.overrides));
        }
        let vary = |s: &SweepDef, key: fn(&str) -> String| -> Vec<String> {
            s.vary
                .iter()
                .map(|v| {
                    let values: Vec<String> = v.values.iter().map(|x| key(x)).collect();
                    format!("{}={}", v.field.trim(), values.join(","))
                })
                .collect()
        };
        if vary(a, value_key) != vary(b, value_key) {
            let text = |x: &str| x.to_string();
            d.push(format!("--vary {:?} vs {:?}", vary(a, text), vary(b, text)));
        }
        diff(&mut d, "seed", a.seed.to_string(), b.seed.to_string());
        diff(&mut d, "trials", a.trials.to_string(), b.trials.to_string());
        diff(
            &mut d,
            "mode",
            a.mode.as_str().into(),
            b.mode.as_str().into(),
        );
        let shard = |s: &SweepDef| s.shard.map_or("none".into(), |x| x.label());
        diff(&mut d, "shard", shard(a), shard(b));
        d
    }

    /// The trial indices every value runs (its shard's, or all).
    pub fn range(&self) -> std::ops::Range<u64> {
        self.shard.map_or(0..self.trials, |s| s.range(self.trials))
    }
}

/// The field a `--set section.field=value` names.
fn set_field(s: &str) -> &str {
    s.split_once('=').map_or(s, |(k, _)| k).trim()
}

/// `s` with every character but ASCII letters, digits and `._-=,+` replaced by `_`, and at
/// most 100 characters (the index prefix keeps folder names distinct).
fn safe_name(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || "._-=,+".contains(c) {
                c
            } else {
                '_'
            }
        })
        .take(100)
        .collect()
}

/// Reads the `sweep.json` of the sweep folder `dir` and verifies it before anything is
/// indexed by it ([`SweepDef::verify`]); an error names the file and the field.
pub fn read_def(dir: &Path) -> Result<SweepDef> {
    crate::run::kind::one_kind(dir)?;
    let path = dir.join(SWEEP_JSON);
    let def: SweepDef = read_json(&path)?;
    def.verify().map_err(|m| {
        HarnessError::corrupt(
            &path,
            format!("{m} (edited or not a sweep of this harness)"),
        )
    })?;
    Ok(def)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn vary(field: &str, values: &[&str]) -> Vary {
        Vary {
            field: field.into(),
            values: values.iter().map(|s| s.to_string()).collect(),
        }
    }

    fn run(trials: u64) -> RunOptions {
        RunOptions {
            trials,
            mode: Mode::Kinematic,
            ..RunOptions::default()
        }
    }

    fn def(v: Vec<Vary>) -> SweepDef {
        SweepDef::new("s.toml".into(), vec![], v, &run(10)).unwrap()
    }

    #[test]
    fn grid_is_the_product_first_outermost() {
        let d = def(vec![
            vary("a.x", &["1", "2"]),
            vary("b.y", &["p", "q", "r"]),
        ]);
        let p = d.points();
        assert_eq!(p.len(), 6);
        assert_eq!(p[1].values, ["1", "q"]);
        assert_eq!(p[3].values, ["2", "p"]);
        assert_eq!(d.overrides_of(&p[5]), ["a.x=2", "b.y=r"]);
        let f = d.folder_of(Path::new("out"), &p[5]);
        assert_eq!(f, Path::new("out/values/005_x=2,y=r"));
    }

    #[test]
    fn folder_names_are_safe_and_distinct() {
        let d = def(vec![vary("a.f", &["1"]), vary("b.f", &["[0.3, 0.2]"])]);
        let f = d.folder_of(Path::new("o"), &d.points()[0]);
        assert_eq!(f, Path::new("o/values/000_a.f=1,b.f=_0.3,_0.2_"));
    }

    #[test]
    fn a_field_varied_twice_or_also_set_is_refused() {
        let twice = SweepDef::new(
            "s".into(),
            vec![],
            vec![vary("a.x", &["1"]), vary("a.x", &["2"])],
            &run(1),
        );
        assert!(twice.unwrap_err().to_string().contains("varied twice"));
        let set = SweepDef::new(
            "s".into(),
            vec!["a.x = 3".into()],
            vec![vary("a.x", &["1"])],
            &run(1),
        );
        assert!(set.unwrap_err().to_string().contains("also set by --set"));
    }
}
