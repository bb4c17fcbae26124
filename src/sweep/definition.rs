//! What a sweep is (`sweep.json`): the varied fields and their values, the run options
//! every value shares (scene, `--set`, seed, trials, mode, shard), and the points of the
//! grid, each a run folder `values/NNN_field=value` under the sweep's folder.
//!
//! Every point runs with the same seed, so trial k of every value samples from the same
//! trial RNG (run seed, k): the values are compared on common random numbers.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::error::{HarnessError, Result};
use crate::run::record::Mode;
use crate::run::request::RunOptions;
use crate::run::settings::Shard;
use crate::run::summary::VERSION;
use crate::sweep::values::{Vary, MAX_VALUES};

/// The sweep's definition file in its folder.
pub const SWEEP_JSON: &str = "sweep.json";
/// The sweep's table, one row per value.
pub const SWEEP_CSV: &str = "sweep.csv";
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
        let mut diff = |what: &str, x: String, y: String| {
            if x != y {
                d.push(format!("{what} {x} vs {y}"));
            }
        };
        diff(
            "harness version",
            a.harness_version.clone(),
            b.harness_version.clone(),
        );
        diff("scene file", a.scene_file.clone(), b.scene_file.clone());
        diff(
            "overrides",
            format!("{:?}", a.overrides),
            format!("{:?}", b.overrides),
        );
        let vary = |s: &SweepDef| -> Vec<String> {
            s.vary
                .iter()
                .map(|v| format!("{}={}", v.field, v.values.join(",")))
                .collect()
        };
        diff("--vary", format!("{:?}", vary(a)), format!("{:?}", vary(b)));
        diff("seed", a.seed.to_string(), b.seed.to_string());
        diff("trials", a.trials.to_string(), b.trials.to_string());
        diff("mode", a.mode.as_str().into(), b.mode.as_str().into());
        let shard = |s: &SweepDef| s.shard.map_or("none".into(), |x| x.label());
        diff("shard", shard(a), shard(b));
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

/// Whether `dir` holds a sweep (a `sweep.json`).
pub fn holds_sweep(dir: &Path) -> bool {
    dir.join(SWEEP_JSON).is_file()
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
