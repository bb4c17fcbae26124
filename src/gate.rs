//! The regression gate: decides whether a run's success rate regressed against a committed
//! baseline (`results/baseline.json`), and says why in a few lines.
//!
//! One job, in four parts: the baseline file format ([`Baseline`], [`Entry`]); the exact
//! one-sided statistics ([`fisher_one_sided_lower`], [`binomial_lower_tail`]); the list of
//! settings that changed between the baseline and the run ([`settings_diff`],
//! [`Entry::changes`]); and the verdict with its report ([`compare`], [`Verdict::report`]).
//!
//! The rule ([`compare`]): a run **regresses** iff the one-sided Fisher exact test of
//! "new success probability < baseline's" gives `p < alpha` (default [`DEFAULT_ALPHA`] = 0.01),
//! or a floor `min_rate` is given and `new_rate < min_rate`. Both comparisons are strict:
//! `p == alpha` or `new_rate == min_rate` passes.
//!
//! Every [`GateError`] is an input problem (exit code 2): a missing or corrupt baseline, a
//! baseline without an entry for the run's scene and mode, an incomplete run, a bad `alpha`.

use std::collections::{BTreeMap, BTreeSet};
use std::io::Write;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::run::runner::RunSettings;
use crate::run::summary::{wilson, Summary, Z95};

/// The `format_version` this module writes and the only one it reads.
pub const FORMAT_VERSION: u32 = 1;

/// Default significance level of the one-sided test.
pub const DEFAULT_ALPHA: f64 = 0.01;

// ---------------------------------------------------------------------------------------
// Errors
// ---------------------------------------------------------------------------------------

/// Why the gate could not judge (exit code 2). Each message is one line naming the file or
/// the field.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GateError {
    /// Reading or writing a file failed.
    #[error("{path}: {message}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The operation and the OS error.
        message: String,
    },
    /// The baseline file is not valid JSON, lacks a field, or its numbers do not add up.
    #[error("{path}: not a valid baseline: {message}")]
    Corrupt {
        /// The baseline file.
        path: PathBuf,
        /// What is wrong, naming the entry and field (JSON line/column for syntax errors).
        message: String,
    },
    /// The baseline has no entry for this scene and mode.
    #[error("{source_name}: no baseline for scene `{scene}` in mode `{mode}`; it has {available}")]
    NoEntry {
        /// The baseline file (or `baseline` if it was not read from a file).
        source_name: String,
        /// Scene asked for.
        scene: String,
        /// Mode asked for.
        mode: String,
        /// The `scene/mode` pairs it does have, or `no entries`.
        available: String,
    },
    /// The baseline entry or the run cannot be compared (another scene or mode, an
    /// incomplete run, a malformed override or scene text, a bad `alpha`/`min_rate`).
    #[error("{what}: {message}")]
    Invalid {
        /// What is wrong: a field, an argument or a side (`baseline`, `run`).
        what: String,
        /// Why.
        message: String,
    },
}

fn invalid(what: impl Into<String>, message: impl Into<String>) -> GateError {
    GateError::Invalid {
        what: what.into(),
        message: message.into(),
    }
}

// ---------------------------------------------------------------------------------------
// The baseline file
// ---------------------------------------------------------------------------------------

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

    /// The counts [`compare`] uses.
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

fn rate(k: u64, n: u64) -> f64 {
    if n == 0 {
        0.0
    } else {
        k as f64 / n as f64
    }
}

// ---------------------------------------------------------------------------------------
// Exact one-sided statistics
// ---------------------------------------------------------------------------------------
//
// Probabilities are evaluated as in C. Loader, "Fast and accurate computation of binomial
// probabilities" (2000), the method of R's dbinom/dhyper/phyper: log-factorials are written
// ln n! = (n + ½) ln n − n + ½ ln 2π + δ(n) with the Stirling remainder δ(n) (exact table for
// n ≤ 15, asymptotic series above), so a binomial log-probability becomes
//   ln b(x; n, p) = δ(n) − δ(x) − δ(n−x) − D(x, np) − D(n−x, nq) − ½ ln(2π x (n−x)/n),
// with the deviance D(x, μ) = x ln(x/μ) + μ − x computed without cancellation. Unlike a
// plain sum of ln Γ values (each ~1e8 at n = 1e7, so ~1e-8 absolute error), every term here is
// small, which keeps ~1e-14 relative accuracy for n up to 1e7 and beyond. Tails are summed
// from the point probability with the exact term ratio, always over the tail below the mean
// (the other tail by complement), stopping when a term falls below ε·sum.

/// ln(2π).
const LN_2PI: f64 = 1.837_877_066_409_345_5;

/// δ(n) = ln n! − (n + ½) ln n + n − ½ ln 2π for n = 0..=15 (δ(0) := 0, never used).
/// Computed with 50-digit decimal arithmetic.
const STIRLERR: [f64; 16] = [
    0.0,
    0.08106146679532726,
    0.0413406959554093,
    0.02767792568499834,
    0.020790672103765093,
    0.016644691189821193,
    0.013876128823070748,
    0.01189670994589177,
    0.010411265261972096,
    0.009255462182712733,
    0.00833056343336287,
    0.007573675487951841,
    0.00694284010720953,
    0.006408994188004207,
    0.0059513701127588475,
    0.005554733551962801,
];

/// Stirling remainder δ(n): table for n ≤ 15, else the series
/// δ(n) = 1/(12n) − 1/(360n³) + 1/(1260n⁵) − 1/(1680n⁷) + 1/(1188n⁹) − …, truncated by n.
fn stirlerr(n: f64) -> f64 {
    const S0: f64 = 1.0 / 12.0;
    const S1: f64 = 1.0 / 360.0;
    const S2: f64 = 1.0 / 1260.0;
    const S3: f64 = 1.0 / 1680.0;
    const S4: f64 = 1.0 / 1188.0;
    if n <= 15.0 {
        return STIRLERR[n as usize];
    }
    let nn = n * n;
    if n > 500.0 {
        (S0 - S1 / nn) / n
    } else if n > 80.0 {
        (S0 - (S1 - S2 / nn) / nn) / n
    } else if n > 35.0 {
        (S0 - (S1 - (S2 - S3 / nn) / nn) / nn) / n
    } else {
        (S0 - (S1 - (S2 - (S3 - S4 / nn) / nn) / nn) / nn) / n
    }
}

/// Deviance D(x, μ) = x ln(x/μ) + μ − x. Near x = μ it uses the series
/// D = (x−μ)v + 2x Σ_{j≥1} v^{2j+1}/(2j+1) with v = (x−μ)/(x+μ), free of cancellation.
fn bd0(x: f64, mu: f64) -> f64 {
    if (x - mu).abs() < 0.1 * (x + mu) {
        let mut v = (x - mu) / (x + mu);
        let mut s = (x - mu) * v;
        if s.abs() < f64::MIN_POSITIVE {
            return s;
        }
        let mut ej = 2.0 * x * v;
        v *= v;
        for j in 1..1000 {
            ej *= v;
            let s1 = s + ej / (2 * j + 1) as f64;
            if s1 == s {
                return s1;
            }
            s = s1;
        }
    }
    x * (x / mu).ln() + mu - x
}

/// ln P[X = x], X ~ Bin(n, p), q = 1 − p given separately for accuracy (Loader's formula).
fn ln_dbinom(x: f64, n: f64, p: f64, q: f64) -> f64 {
    if x < 0.0 || x > n {
        return f64::NEG_INFINITY;
    }
    if p == 0.0 {
        return if x == 0.0 { 0.0 } else { f64::NEG_INFINITY };
    }
    if q == 0.0 {
        return if x == n { 0.0 } else { f64::NEG_INFINITY };
    }
    if x == 0.0 {
        if n == 0.0 {
            return 0.0;
        }
        // n ln q, via the deviance when q is near 1.
        return if p < 0.1 {
            -bd0(n, n * q) - n * p
        } else {
            n * q.ln()
        };
    }
    if x == n {
        return if q < 0.1 {
            -bd0(n, n * p) - n * q
        } else {
            n * p.ln()
        };
    }
    let lc = stirlerr(n) - stirlerr(x) - stirlerr(n - x) - bd0(x, n * p) - bd0(n - x, n * q);
    let lf = LN_2PI + x.ln() + (-x / n).ln_1p();
    lc - 0.5 * lf
}

/// ln P[X = x], X ~ Hypergeometric(r successes, b failures, m draws), as in R's dhyper:
/// h(x) = b(x; r, p) · b(m−x; b, p) / b(m; r+b, p) with p = m/(r+b), which holds for any p.
fn ln_dhyper(x: f64, r: f64, b: f64, m: f64) -> f64 {
    if x < 0.0 || x > r || x > m || m - x > b {
        return f64::NEG_INFINITY;
    }
    if m == 0.0 {
        return 0.0;
    }
    let total = r + b;
    let p = m / total;
    let q = (total - m) / total;
    ln_dbinom(x, r, p, q) + ln_dbinom(m - x, b, p, q) - ln_dbinom(m, total, p, q)
}

/// P[X ≤ x] for X ~ Hypergeometric(r, b, m) (R's phyper/pdhyper): the tail below the mean is
/// h(x)·(1 + Σ_j Π ratios), with h(x−1)/h(x) = x (b−m+x) / ((m+1−x)(r+1−x)); the tail above
/// the mean is obtained by swapping successes and failures and taking the complement.
fn hyper_cdf(x: u64, r: u64, b: u64, m: u64) -> f64 {
    let (mut x, mut r, mut b, m) = (x as f64, r as f64, b as f64, m as f64);
    let mut lower = true;
    if x * (r + b) > m * r {
        std::mem::swap(&mut r, &mut b);
        x = m - x - 1.0;
        lower = false;
    }
    let (zero, one) = if lower { (0.0, 1.0) } else { (1.0, 0.0) };
    if x < 0.0 || x < m - b {
        return zero;
    }
    if x >= r || x >= m {
        return one;
    }
    let ld = ln_dhyper(x, r, b, m);
    let (mut sum, mut term, mut j) = (0.0f64, 1.0f64, x);
    while j > 0.0 && term >= f64::EPSILON * sum {
        term *= j * (b - m + j) / (m + 1.0 - j) / (r + 1.0 - j);
        if term == 0.0 {
            break;
        }
        sum += term;
        j -= 1.0;
    }
    let tail = (ld + sum.ln_1p()).exp();
    if lower {
        tail.min(1.0)
    } else {
        (1.0 - tail).max(0.0)
    }
}

/// One-sided Fisher exact test: the p-value of H1 "the new success probability is lower than
/// the baseline's", from the 2×2 table
///
/// ```text
///            success          failure
/// baseline   k_base           n_base − k_base
/// new        k_new            n_new − k_new
/// ```
///
/// Given the margins, the new run's successes X follow the hypergeometric law
/// P[X = x] = C(K, x) C(N−K, n_new−x) / C(N, n_new) with K = k_base + k_new, N = n_base + n_new,
/// and the p-value is P[X ≤ k_new] (tables with as few or fewer new successes). This equals
/// `scipy.stats.fisher_exact([[k_base, n_base-k_base], [k_new, n_new-k_new]],
/// alternative="greater").pvalue`. With `n_new == 0` or `n_base == 0` it is 1.
///
/// Panics if `k_base > n_base` or `k_new > n_new`.
pub fn fisher_one_sided_lower(k_base: u64, n_base: u64, k_new: u64, n_new: u64) -> f64 {
    assert!(
        k_base <= n_base && k_new <= n_new,
        "fisher_one_sided_lower: successes exceed trials ({k_base}/{n_base}, {k_new}/{n_new})"
    );
    let successes = k_base + k_new;
    let failures = (n_base - k_base) + (n_new - k_new);
    hyper_cdf(k_new, successes, failures, n_new)
}

/// Binomial lower tail P[X ≤ k], X ~ Bin(n, p): b(k)·(1 + Σ_j Π ratios) with
/// b(x−1)/b(x) = x q / ((n−x+1) p), summed on the side of the mean (else 1 − upper tail, the
/// upper tail being the lower tail of n − X ~ Bin(n, 1 − p)). Equals
/// `scipy.stats.binom.cdf(k, n, p)`.
///
/// Panics if `p` is not in [0, 1].
pub fn binomial_lower_tail(k: u64, n: u64, p: f64) -> f64 {
    assert!(
        (0.0..=1.0).contains(&p),
        "binomial_lower_tail: p = {p} is not a probability"
    );
    if k >= n || p == 0.0 {
        return 1.0;
    }
    if p == 1.0 {
        return 0.0;
    }
    let nf = n as f64;
    let (mut x, mut p, mut q) = (k as f64, p, 1.0 - p);
    let mut lower = true;
    if x > nf * p {
        // P[X ≤ k] = 1 − P[n − X ≤ n − k − 1], n − X ~ Bin(n, q).
        x = nf - x - 1.0;
        std::mem::swap(&mut p, &mut q);
        lower = false;
    }
    let ld = ln_dbinom(x, nf, p, q);
    let (mut sum, mut term, mut j) = (0.0f64, 1.0f64, x);
    while j > 0.0 && term >= f64::EPSILON * sum {
        term *= j * q / ((nf - j + 1.0) * p);
        if term == 0.0 {
            break;
        }
        sum += term;
        j -= 1.0;
    }
    let tail = (ld + sum.ln_1p()).exp();
    if lower {
        tail.min(1.0)
    } else {
        (1.0 - tail).max(0.0)
    }
}

// ---------------------------------------------------------------------------------------
// Settings diff
// ---------------------------------------------------------------------------------------

/// The settings that differ between two runs, as `"cylinder.friction: 0.9 → 0.2"`.
///
/// Both scene texts are parsed as TOML and their `section.field=value` overrides applied
/// (the value parsed as a TOML value, a bare word as a string, an integer given for a float
/// field taken as that float, as the scene loader does; a path the scene lacks is added).
/// Every leaf that differs is listed by dotted path with old → new (arrays compared whole, a
/// missing leaf shown as `(absent)`; an integer and a float of equal value are equal),
/// sorted by path; then `"URDF: changed"` last if the URDF texts differ.
/// Identical settings give an empty list. Unparseable text or a malformed override is an
/// error naming the side (`baseline` / `run`).
pub fn settings_diff(
    old_scene_text: &str,
    new_scene_text: &str,
    old_overrides: &[String],
    new_overrides: &[String],
    old_urdf: &str,
    new_urdf: &str,
) -> Result<Vec<String>, GateError> {
    let old = effective_scene("baseline", old_scene_text, old_overrides)?;
    let new = effective_scene("run", new_scene_text, new_overrides)?;
    let mut old_leaves = BTreeMap::new();
    let mut new_leaves = BTreeMap::new();
    flatten("", &old, &mut old_leaves);
    flatten("", &new, &mut new_leaves);
    let paths: BTreeSet<&String> = old_leaves.keys().chain(new_leaves.keys()).collect();
    let mut out = Vec::new();
    for path in paths {
        let (a, b) = (old_leaves.get(path), new_leaves.get(path));
        let differs = match (a, b) {
            (Some(a), Some(b)) => !same(a, b),
            _ => true,
        };
        if differs {
            out.push(format!("{path}: {} → {}", show(a), show(b)));
        }
    }
    if old_urdf != new_urdf {
        out.push("URDF: changed".to_string());
    }
    Ok(out)
}

fn effective_scene(side: &str, text: &str, overrides: &[String]) -> Result<toml::Table, GateError> {
    crate::scene::overridden_table(Path::new(side), text, overrides)
        .map_err(|e| invalid(format!("{side} scene"), e.to_string()))
}

/// Leaves of a TOML tree by dotted path; tables recurse (an empty one is a leaf), all else
/// (arrays included) is a leaf.
fn flatten(prefix: &str, t: &toml::Table, out: &mut BTreeMap<String, toml::Value>) {
    for (k, v) in t {
        let path = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        match v {
            toml::Value::Table(sub) if !sub.is_empty() => flatten(&path, sub, out),
            _ => {
                out.insert(path, v.clone());
            }
        }
    }
}

/// Value equality as the scene loader sees it: NaN equals NaN, 1 equals 1.0.
fn same(a: &toml::Value, b: &toml::Value) -> bool {
    use toml::Value as V;
    match (a, b) {
        (V::Float(x), V::Float(y)) => x == y || (x.is_nan() && y.is_nan()),
        (V::Float(x), V::Integer(i)) | (V::Integer(i), V::Float(x)) => *x == *i as f64,
        (V::Array(x), V::Array(y)) => {
            x.len() == y.len() && x.iter().zip(y).all(|(a, b)| same(a, b))
        }
        (V::Table(x), V::Table(y)) => {
            x.len() == y.len() && x.iter().all(|(k, v)| y.get(k).is_some_and(|w| same(v, w)))
        }
        _ => a == b,
    }
}

fn show(v: Option<&toml::Value>) -> String {
    match v {
        None => "(absent)".to_string(),
        Some(v) => v.to_string(),
    }
}

// ---------------------------------------------------------------------------------------
// Verdict
// ---------------------------------------------------------------------------------------

/// Trial counts of one side of the comparison.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Counts {
    /// Trials.
    pub trials: u64,
    /// Successful trials.
    pub successes: u64,
    /// Trials per outcome.
    pub outcomes: BTreeMap<String, u64>,
}

impl Counts {
    /// The counts of a finished run's `summary.json`; an incomplete run or one without
    /// trials is an error (judging half a run is almost always a mistake).
    pub fn from_summary(s: &Summary) -> Result<Counts, GateError> {
        if !s.complete {
            return Err(invalid(
                "run",
                format!(
                    "summary is incomplete ({} of {} trials); finish or --resume it first",
                    s.trials, s.trials_requested
                ),
            ));
        }
        if s.trials == 0 {
            return Err(invalid("run", "has no trials"));
        }
        Ok(Counts {
            trials: s.trials,
            successes: s.successes,
            outcomes: s.outcomes.clone(),
        })
    }
}

/// The gate's decision and the numbers behind it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Verdict {
    /// True iff `p_value < alpha` or (`min_rate` given and `new_rate < min_rate`).
    pub regression: bool,
    /// One-sided Fisher exact p-value of "new rate < baseline rate".
    pub p_value: f64,
    /// Significance level used.
    pub alpha: f64,
    /// Absolute floor on the new rate, if any.
    pub min_rate: Option<f64>,
    /// Baseline successes.
    pub base_successes: u64,
    /// Baseline trials.
    pub base_trials: u64,
    /// Baseline success rate.
    pub base_rate: f64,
    /// Wilson 95% interval of the baseline rate.
    pub base_wilson: [f64; 2],
    /// New successes.
    pub new_successes: u64,
    /// New trials.
    pub new_trials: u64,
    /// New success rate.
    pub new_rate: f64,
    /// Wilson 95% interval of the new rate.
    pub new_wilson: [f64; 2],
    /// Why: for a regression, each rule it broke; for a pass, why each rule held.
    pub reasons: Vec<String>,
    /// Non-success outcomes whose share grew, largest growth first:
    /// `"dropped: 12 → 41 (1.2% → 4.1%)"`.
    pub outcome_changes: Vec<String>,
}

/// Judges `new` against the baseline `entry`.
///
/// Rule: p = [`fisher_one_sided_lower`]`(base successes, base trials, new successes, new
/// trials)`; **regression iff `p < alpha` or (`min_rate = Some(f)` and `new_rate < f`)**. Both
/// are strict, so `p == alpha` and `new_rate == f` pass. `alpha` must be in (0, 1) and
/// `min_rate` in [0, 1]; `new` must have trials and no more successes than trials.
pub fn compare(
    entry: &Entry,
    new: &Counts,
    alpha: f64,
    min_rate: Option<f64>,
) -> Result<Verdict, GateError> {
    if !(alpha > 0.0 && alpha < 1.0) {
        return Err(invalid(
            "--alpha",
            format!("must be in (0, 1), got {alpha}"),
        ));
    }
    if let Some(f) = min_rate {
        if !(0.0..=1.0).contains(&f) {
            return Err(invalid("--min-rate", format!("must be in [0, 1], got {f}")));
        }
    }
    if new.trials == 0 {
        return Err(invalid("run", "has no trials"));
    }
    if new.successes > new.trials {
        return Err(invalid(
            "run",
            format!("{} successes in {} trials", new.successes, new.trials),
        ));
    }
    let base = entry.counts();
    if base.trials == 0 || base.successes > base.trials {
        return Err(invalid(
            format!("baseline {}/{}", entry.scene, entry.mode),
            format!("{} successes in {} trials", base.successes, base.trials),
        ));
    }
    let p_value = fisher_one_sided_lower(base.successes, base.trials, new.successes, new.trials);
    let base_rate = rate(base.successes, base.trials);
    let new_rate = rate(new.successes, new.trials);

    let significant = p_value < alpha;
    let below_floor = min_rate.is_some_and(|f| new_rate < f);
    let regression = significant || below_floor;
    let test = format!(
        "one-sided Fisher exact p = {} {} α = {}",
        fmt_p(p_value),
        if significant { "<" } else { "≥" },
        alpha
    );
    let mut reasons = Vec::new();
    if regression {
        if significant {
            reasons.push(format!(
                "success rate fell significantly: {} → {} ({test})",
                pct(base_rate),
                pct(new_rate)
            ));
        }
        if below_floor {
            reasons.push(format!(
                "success rate {} is below the floor {} (--min-rate)",
                pct(new_rate),
                pct(min_rate.unwrap_or(0.0))
            ));
        }
    } else {
        reasons.push(format!(
            "no significant drop: {} → {} ({test})",
            pct(base_rate),
            pct(new_rate)
        ));
        if let Some(f) = min_rate {
            reasons.push(format!(
                "success rate {} is at or above the floor {} (--min-rate)",
                pct(new_rate),
                pct(f)
            ));
        }
    }

    let mut grown: Vec<(f64, String)> = Vec::new();
    let names: BTreeSet<&String> = base.outcomes.keys().chain(new.outcomes.keys()).collect();
    for name in names {
        if name == "success" {
            continue;
        }
        let b = base.outcomes.get(name).copied().unwrap_or(0);
        let n = new.outcomes.get(name).copied().unwrap_or(0);
        let (sb, sn) = (rate(b, base.trials), rate(n, new.trials));
        if sn > sb {
            grown.push((
                sn - sb,
                format!("{name}: {b} → {n} ({} → {})", pct(sb), pct(sn)),
            ));
        }
    }
    // Largest growth first; ties keep name order (stable sort).
    grown.sort_by(|a, b| b.0.total_cmp(&a.0));

    Ok(Verdict {
        regression,
        p_value,
        alpha,
        min_rate,
        base_successes: base.successes,
        base_trials: base.trials,
        base_rate,
        base_wilson: wilson(base.successes, base.trials, Z95),
        new_successes: new.successes,
        new_trials: new.trials,
        new_rate,
        new_wilson: wilson(new.successes, new.trials, Z95),
        reasons,
        outcome_changes: grown.into_iter().map(|(_, s)| s).collect(),
    })
}

/// A share as a percentage: one decimal, more for small nonzero shares.
fn pct(x: f64) -> String {
    if x > 0.0 && x < 0.001 {
        format!("{:.3}%", 100.0 * x)
    } else {
        format!("{:.1}%", 100.0 * x)
    }
}

/// A p-value: 4 significant digits, scientific below 1e-3.
fn fmt_p(p: f64) -> String {
    if p == 0.0 {
        "< 1e-300".to_string()
    } else if p < 1e-3 {
        format!("{p:.3e}")
    } else {
        format!("{p:.4}")
    }
}

impl Verdict {
    /// The process exit code of `check`: 0 pass, 1 regression (errors are 2).
    pub fn exit_code(&self) -> i32 {
        if self.regression {
            1
        } else {
            0
        }
    }

    /// A multi-line report: the verdict (`PASS` / `REGRESSION`) and its reasons first, then
    /// both rates with Wilson 95% intervals, the p-value, α and floor, the outcomes that grew
    /// and the changed settings (`settings_changes`, e.g. from [`Entry::changes`]).
    pub fn report(&self, settings_changes: &[String]) -> String {
        let mut s = String::new();
        if self.regression {
            s.push_str("REGRESSION: ");
        } else {
            s.push_str("PASS: ");
        }
        s.push_str(&self.reasons.join("; "));
        s.push('\n');
        if self.regression {
            if let Some(first) = self.outcome_changes.first() {
                s.push_str(&format!("  most grown outcome: {first}\n"));
            }
            if !settings_changes.is_empty() {
                s.push_str(&format!(
                    "  {} setting(s) changed, see below\n",
                    settings_changes.len()
                ));
            }
        }
        let line = |name: &str, k: u64, n: u64, r: f64, w: [f64; 2]| {
            format!(
                "{name:<9} {k} / {n} = {}  (Wilson 95% {} – {})\n",
                pct(r),
                pct(w[0]),
                pct(w[1])
            )
        };
        s.push_str(&line(
            "baseline:",
            self.base_successes,
            self.base_trials,
            self.base_rate,
            self.base_wilson,
        ));
        s.push_str(&line(
            "new:",
            self.new_successes,
            self.new_trials,
            self.new_rate,
            self.new_wilson,
        ));
        s.push_str(&format!(
            "test:     one-sided Fisher exact (H1: new rate < baseline rate), p = {}, α = {}, regression if p < α\n",
            fmt_p(self.p_value),
            self.alpha
        ));
        s.push_str(&format!(
            "floor:    {}\n",
            self.min_rate
                .map_or("none (--min-rate not given)".to_string(), |f| format!(
                    "{} (regression if new rate < floor)",
                    pct(f)
                ))
        ));
        if self.outcome_changes.is_empty() {
            s.push_str("outcomes that grew: none\n");
        } else {
            s.push_str("outcomes that grew (baseline → new):\n");
            for c in &self.outcome_changes {
                s.push_str(&format!("  {c}\n"));
            }
        }
        if settings_changes.is_empty() {
            s.push_str("settings changed: none\n");
        } else {
            s.push_str("settings changed (baseline → new):\n");
            for c in settings_changes {
                s.push_str(&format!("  {c}\n"));
            }
        }
        s
    }
}

// ---------------------------------------------------------------------------------------
// Tests
// ---------------------------------------------------------------------------------------

#[cfg(test)]
mod tests {
    use super::*;

    fn close(got: f64, want: f64, what: &str) {
        let tol = 1e-9 * want.abs().max(f64::MIN_POSITIVE);
        assert!(
            (got - want).abs() <= tol,
            "{what}: got {got:e}, scipy {want:e}, rel err {:e}",
            ((got - want) / want).abs()
        );
    }

    /// (k_base, n_base, k_new, n_new, p) with p from scipy 1.17.1:
    /// `scipy.stats.fisher_exact([[k_base, n_base-k_base], [k_new, n_new-k_new]],
    /// alternative="greater").pvalue` (identical to `alternative="less"` on the rows swapped,
    /// and to `scipy.stats.hypergeom.cdf(k_new, n_base+n_new, k_base+k_new, n_new)`).
    const FISHER_REFS: &[(u64, u64, u64, u64, f64)] = &[
        (800, 1000, 500, 1000, 5.490825046811721e-46),
        (500, 1000, 500, 1000, 0.5178345519517917), // equal rates
        (0, 10, 0, 10, 1.0),                        // 0 successes
        (10, 10, 10, 10, 1.0),                      // all successes
        (10, 10, 0, 10, 5.412544112234515e-06),     // all → none: 1/C(20,10)
        (0, 10, 10, 10, 1.0),
        (1, 1, 0, 1, 0.5), // n = 1
        (0, 1, 1, 1, 1.0),
        (90000, 100000, 89700, 100000, 0.013415768453867457), // large n
        (50000, 100000, 50400, 100000, 0.9635409138368176),   // new higher
        (12, 20, 3, 15, 0.020336825722036343),
        (9500, 10000, 9450, 10000, 0.0601329515932754),
        (5, 1000, 0, 1000, 0.0310937892581744),
        (700, 1000, 3300, 5000, 0.007613814958525195), // unequal trial counts
        (3, 4, 1, 1, 1.0),
        (0, 5, 0, 1, 1.0),
    ];

    /// (k, n, p, P[X ≤ k]) with the value from scipy 1.17.1 `scipy.stats.binom.cdf(k, n, p)`.
    const BINOM_REFS: &[(u64, u64, f64, f64)] = &[
        (0, 10, 0.5, 0.0009765625),
        (10, 10, 0.3, 1.0),
        (0, 1, 0.3, 0.7),
        (500, 1000, 0.5, 0.5126125090891802),
        (49500, 100000, 0.5, 0.0007911799394257577),
        (79000, 100000, 0.8, 2.009887062041828e-15),
        (3, 100, 0.1, 0.00783648712118442),
        (0, 100000, 1e-05, 0.3678776017665722),
        (4_999_000, 10_000_000, 0.5, 0.26364792810335774),
        (95, 100, 0.99, 0.0034323215877545333),
        (1, 1, 0.5, 1.0),
        (7, 20, 0.6, 0.021028927477771155),
    ];

    #[test]
    fn fisher_matches_scipy() {
        for &(kb, nb, kn, nn, want) in FISHER_REFS {
            let got = fisher_one_sided_lower(kb, nb, kn, nn);
            close(got, want, &format!("fisher({kb}/{nb} vs {kn}/{nn})"));
        }
    }

    /// Cases checked against 40-digit mpmath 1.3.0 (pmf from `mpmath.loggamma`, tail summed by
    /// the term ratio at 40 digits), to 1e-12 relative: (k_base, n_base, k_new, n_new, p).
    /// At n = 1e7 scipy 1.17.1 itself is off by 2.4e-9 relative:
    /// `fisher_exact([[8000000, 2000000], [7998000, 2002000]], alternative="greater")` gives
    /// 0.13194040218546907, the 40-digit value is 0.13194040187322963791.
    const FISHER_MPMATH: &[(u64, u64, u64, u64, f64)] = &[
        (
            8_000_000,
            10_000_000,
            7_998_000,
            10_000_000,
            0.131_940_401_873_229_64,
        ),
        (90000, 100000, 89700, 100000, 0.013_415_768_453_570_087),
        (800, 1000, 500, 1000, 5.490_825_046_811_734e-46),
        (700, 1000, 3300, 5000, 0.007_613_814_958_525_203),
        (9500, 10000, 9450, 10000, 0.060_132_951_593_275_3),
    ];

    /// (k, n, p, P[X ≤ k]) against 40-digit mpmath as above, to 1e-12 relative.
    const BINOM_MPMATH: &[(u64, u64, f64, f64)] = &[
        (4_999_000, 10_000_000, 0.5, 0.263_647_928_103_321_9),
        (49500, 100000, 0.5, 0.000_791_179_939_425_797_8),
        (79000, 100000, 0.8, 2.009_887_062_041_380_5e-15),
    ];

    #[test]
    fn statistics_match_40_digit_references() {
        for &(kb, nb, kn, nn, want) in FISHER_MPMATH {
            let got = fisher_one_sided_lower(kb, nb, kn, nn);
            let rel = ((got - want) / want).abs();
            assert!(
                rel < 1e-12,
                "fisher({kb}/{nb} vs {kn}/{nn}): {got:e} vs {want:e}, rel {rel:e}"
            );
        }
        for &(k, n, p, want) in BINOM_MPMATH {
            let got = binomial_lower_tail(k, n, p);
            let rel = ((got - want) / want).abs();
            assert!(
                rel < 1e-12,
                "binom({k}, {n}, {p}): {got:e} vs {want:e}, rel {rel:e}"
            );
        }
        // And scipy's value at n = 1e7 is within its own 2.4e-9 of ours.
        let got = fisher_one_sided_lower(8_000_000, 10_000_000, 7_998_000, 10_000_000);
        assert!(((got - 0.13194040218546907) / got).abs() < 3e-9);
    }

    #[test]
    fn binomial_matches_scipy() {
        for &(k, n, p, want) in BINOM_REFS {
            close(
                binomial_lower_tail(k, n, p),
                want,
                &format!("binom.cdf({k}, {n}, {p})"),
            );
        }
    }

    #[test]
    fn statistics_edge_cases() {
        // No trials on either side: nothing can be concluded.
        assert_eq!(fisher_one_sided_lower(5, 10, 0, 0), 1.0);
        assert_eq!(fisher_one_sided_lower(0, 0, 3, 10), 1.0);
        assert_eq!(binomial_lower_tail(3, 10, 0.0), 1.0);
        assert_eq!(binomial_lower_tail(3, 10, 1.0), 0.0);
        assert_eq!(binomial_lower_tail(0, 0, 0.5), 1.0);
        // A p-value far below f64's range underflows to 0, which still reads as p < alpha.
        let p = fisher_one_sided_lower(1_000_000, 1_000_000, 0, 1_000_000);
        assert!((0.0..1e-300).contains(&p));
        // Fisher's p is monotone in the new successes and always a probability.
        let mut last = 0.0;
        for kn in 0..=50 {
            let p = fisher_one_sided_lower(40, 50, kn, 50);
            assert!((0.0..=1.0).contains(&p) && p >= last, "kn = {kn}: {p}");
            last = p;
        }
        assert_eq!(last, 1.0);
    }

    #[test]
    fn binomial_tail_sums_to_one() {
        // P[X ≤ k] − P[X ≤ k−1] summed over k is 1; checks both tail branches agree.
        let n = 40;
        let p = 0.3;
        let mut prev = 0.0;
        let mut total = 0.0;
        for k in 0..=n {
            let c = binomial_lower_tail(k, n, p);
            total += c - prev;
            prev = c;
        }
        assert!((total - 1.0).abs() < 1e-14);
    }

    const SCENE: &str = r#"
name = "default"
[robot]
urdf = "panda.urdf"
home = [0.0, 0.5]
finger_open = 0.04
[cylinder]
radius = { min = 0.020, max = 0.035 }
friction = 0.9
[sweep]
angle_count = 11
"#;

    fn ovs(v: &[&str]) -> Vec<String> {
        v.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn diff_identical_is_empty() {
        let d = settings_diff(SCENE, SCENE, &[], &[], "<robot/>", "<robot/>").unwrap();
        assert!(d.is_empty(), "{d:?}");
        // The same value written in the text or as an override (int for a float) is no change.
        let text2 = SCENE.replace("friction = 0.9", "friction = 1.0");
        let d = settings_diff(&text2, SCENE, &[], &ovs(&["cylinder.friction=1"]), "", "").unwrap();
        assert!(d.is_empty(), "{d:?}");
    }

    #[test]
    fn diff_lists_friction_change() {
        let new = SCENE.replace("friction = 0.9", "friction = 0.2");
        let d = settings_diff(SCENE, &new, &[], &[], "", "").unwrap();
        assert_eq!(d, vec!["cylinder.friction: 0.9 → 0.2"]);
    }

    #[test]
    fn diff_lists_added_override_sorted_and_arrays_whole() {
        let d = settings_diff(
            SCENE,
            SCENE,
            &[],
            &ovs(&[
                "sweep.angle_count=7",
                "cylinder.radius.max=0.03",
                "robot.home=[0.0, 0.6]",
                "cylinder.friction=0.2",
            ]),
            "",
            "",
        )
        .unwrap();
        assert_eq!(
            d,
            vec![
                "cylinder.friction: 0.9 → 0.2",
                "cylinder.radius.max: 0.035 → 0.03",
                "robot.home: [0.0, 0.5] → [0.0, 0.6]",
                "sweep.angle_count: 11 → 7",
            ]
        );
        // An override present on both sides with the same value is no change.
        let same = ovs(&["cylinder.friction=0.2"]);
        assert!(settings_diff(SCENE, SCENE, &same, &same, "", "")
            .unwrap()
            .is_empty());
        // An override of a field the scene lacks is refused, as the loader refuses it.
        let e = settings_diff(SCENE, SCENE, &[], &ovs(&["cylinder.spin=1"]), "", "").unwrap_err();
        assert!(e.to_string().contains("no field `cylinder.spin`"), "{e}");
    }

    #[test]
    fn diff_urdf_change_and_errors() {
        let d = settings_diff(SCENE, SCENE, &[], &[], "<robot a/>", "<robot b/>").unwrap();
        assert_eq!(d, vec!["URDF: changed"]);
        let new = SCENE.replace("friction = 0.9", "friction = 0.5");
        let d = settings_diff(SCENE, &new, &[], &[], "a", "b").unwrap();
        assert_eq!(d, vec!["cylinder.friction: 0.9 → 0.5", "URDF: changed"]);
        let e = settings_diff("x = [", SCENE, &[], &[], "", "").unwrap_err();
        assert!(e.to_string().starts_with("baseline scene: "), "{e}");
        let e = settings_diff(SCENE, SCENE, &[], &ovs(&["nonsense"]), "", "").unwrap_err();
        assert!(
            e.to_string().contains("expected section.field=value"),
            "{e}"
        );
        let e =
            settings_diff(SCENE, SCENE, &[], &ovs(&["cylinder.friction.x=1"]), "", "").unwrap_err();
        assert!(e.to_string().contains("is a value, not a section"), "{e}");
    }

    fn entry(k: u64, n: u64) -> Entry {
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

    #[test]
    fn equal_counts_do_not_regress() {
        let e = entry(800, 1000);
        let v = compare(&e, &e.counts(), DEFAULT_ALPHA, None).unwrap();
        assert!(!v.regression);
        assert_eq!(v.exit_code(), 0);
        assert!(v.p_value > 0.5);
        assert!(v.outcome_changes.is_empty());
        assert!(v.report(&[]).starts_with("PASS: "));
    }

    #[test]
    fn big_drop_regresses_and_says_why() {
        let e = entry(800, 1000);
        let mut new = entry(500, 1000).counts();
        new.outcomes.insert("missed".into(), 100);
        new.outcomes.insert("dropped".into(), 400);
        let v = compare(&e, &new, DEFAULT_ALPHA, None).unwrap();
        assert!(v.regression);
        assert_eq!(v.exit_code(), 1);
        close(v.p_value, 5.490825046811721e-46, "p");
        assert_eq!(
            v.outcome_changes,
            vec![
                "dropped: 200 → 400 (20.0% → 40.0%)",
                "missed: 0 → 100 (0.0% → 10.0%)"
            ]
        );
        let changes = vec!["cylinder.friction: 0.9 → 0.2".to_string()];
        let r = v.report(&changes);
        let first: Vec<&str> = r.lines().take(3).collect();
        assert!(
            first[0].starts_with("REGRESSION: success rate fell significantly: 80.0% → 50.0%"),
            "{r}"
        );
        assert!(first[0].contains("p = 5.491e-46 < α = 0.01"), "{r}");
        assert!(first[1].contains("dropped: 200 → 400"), "{r}");
        assert!(
            r.contains("baseline: 800 / 1000 = 80.0%  (Wilson 95% 77.4% – 82.4%)"),
            "{r}"
        );
        assert!(
            r.contains("new:      500 / 1000 = 50.0%  (Wilson 95% 46.9% – 53.1%)"),
            "{r}"
        );
        assert!(r.contains("  cylinder.friction: 0.9 → 0.2"), "{r}");
    }

    #[test]
    fn floor_violation_regresses_without_significance() {
        let e = entry(500, 1000);
        let v = compare(&e, &e.counts(), DEFAULT_ALPHA, Some(0.6)).unwrap();
        assert!(v.regression);
        assert!(v.p_value > 0.5);
        assert_eq!(v.reasons.len(), 1);
        assert!(
            v.reasons[0].contains("below the floor 60.0%"),
            "{:?}",
            v.reasons
        );
        // Exactly at the floor passes.
        let v = compare(&e, &e.counts(), DEFAULT_ALPHA, Some(0.5)).unwrap();
        assert!(!v.regression, "{:?}", v.reasons);
    }

    /// p == alpha is not a regression (the rule is the strict p < alpha); one ulp above is.
    #[test]
    fn alpha_boundary_is_strict() {
        let e = entry(800, 1000);
        let new = entry(760, 1000).counts();
        let p = fisher_one_sided_lower(800, 1000, 760, 1000);
        assert!(p > 0.0 && p < 1.0);
        assert!(!compare(&e, &new, p, None).unwrap().regression);
        assert!(compare(&e, &new, p.next_up(), None).unwrap().regression);
        assert!(!compare(&e, &new, p.next_down(), None).unwrap().regression);
    }

    #[test]
    fn bad_arguments_are_errors() {
        let e = entry(8, 10);
        let c = e.counts();
        assert_eq!(
            compare(&e, &c, 0.0, None).unwrap_err().to_string(),
            "--alpha: must be in (0, 1), got 0"
        );
        assert!(compare(&e, &c, 0.01, Some(1.5)).is_err());
        assert!(compare(&e, &Counts::default(), 0.01, None).is_err());
    }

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
