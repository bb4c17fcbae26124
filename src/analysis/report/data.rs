//! What the report shows, streamed from trials.csv: exact tallies and per-parameter bins of
//! every run, bounded deterministic samples for the map and the measured-column histograms,
//! and the worst trials; also what the page embeds as JSON ([`ReportInfo`]).

use std::collections::{BTreeMap, BinaryHeap};
use std::path::PathBuf;

use serde::{Deserialize, Serialize};

use crate::analysis::format::sig;
use crate::analysis::report::run_folder::RunMeta;
use crate::error::{HarnessError, Result};
use crate::grasp::sampling::Placement;
use crate::outcome::Outcome;
use crate::run::record::TrialRecord;
use crate::run::summary::Tally;

/// Most trial positions drawn on one outcome map; larger runs are sampled.
pub const MAP_POINT_LIMIT: usize = 20_000;
/// Bins of each success-rate plot.
pub const RATE_BINS: usize = 10;
/// Most values kept per measured column for its histogram; larger runs are sampled.
pub const MEASURE_SAMPLE_LIMIT: usize = 100_000;
/// Rows of the worst-trials table.
pub const WORST_TRIALS: usize = 20;
/// Bins of each measured-column histogram.
pub(crate) const MEASURE_BINS: usize = 40;

/// What a report was built from: returned by [`build_report`](crate::analysis::report::page::build_report) and [`write_report`](crate::analysis::report::page::write_report) and
/// embedded in the page as JSON (`id="bins"`), so tests can check the page's numbers.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReportInfo {
    /// The file written (None from [`build_report`](crate::analysis::report::page::build_report)).
    pub path: Option<PathBuf>,
    /// One entry per run, in the order given.
    pub runs: Vec<RunInfo>,
    /// The ids of the plots in the page, in page order (one `<svg>` each).
    pub plots: Vec<String>,
}

/// One run of a report.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunInfo {
    /// The run folder as given.
    pub dir: PathBuf,
    /// Label in the page (`A`, `B`, …).
    pub label: String,
    /// Scene name.
    pub scene: String,
    /// `dynamic` or `kinematic`.
    pub mode: String,
    /// Rows read from trials.csv.
    pub trials: u64,
    /// Successful rows.
    pub successes: u64,
    /// True when every requested trial (of the shard) is in trials.csv.
    pub complete: bool,
    /// Rows per outcome (all outcomes listed).
    pub outcomes: BTreeMap<String, u64>,
    /// Accepted candidate (−1 for none) → rows.
    pub candidates: BTreeMap<i32, u64>,
    /// Rejection reason → candidates rejected (sum of the reject_* columns).
    pub rejections: BTreeMap<String, u64>,
    /// Per-parameter bins of the success-rate plots.
    pub bins: Vec<ParamBins>,
    /// Points drawn on the outcome map.
    pub map_points: u64,
    /// The clips the worst-trials table links (`report --clips N`: the first N rows).
    #[serde(default)]
    pub clips: Vec<ClipLink>,
}

/// A clip the report links: a trial and its file, relative to the report's folder.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ClipLink {
    /// Trial index.
    pub trial: u64,
    /// The clip file, relative to the report's folder (`clips/trial-12.html`).
    pub file: String,
}

/// The clip file of trial `trial` of run `label` (empty for a report of one run), relative
/// to the report's folder.
pub fn clip_file(label: &str, trial: u64) -> String {
    if label.is_empty() {
        format!("clips/trial-{trial}.html")
    } else {
        format!("clips/{label}-trial-{trial}.html")
    }
}

/// The bins of one sampled parameter for one run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ParamBins {
    /// Parameter key: `radius`, `height`, `mass`, `distance`, `bearing`, `yaw`, `z`.
    pub param: String,
    /// How the value is computed from a row.
    pub definition: String,
    /// Unit of the edges.
    pub unit: String,
    /// `RATE_BINS + 1` edges; bin i is `[edges[i], edges[i+1])`, the last one closed.
    pub edges: Vec<f64>,
    /// Where the edges came from: `scene` or `data`.
    pub edges_from: String,
    /// Rows per bin.
    pub n: Vec<u64>,
    /// Successful rows per bin.
    pub k: Vec<u64>,
    /// Rows whose value fell outside the edges (or was not finite).
    pub outside: u64,
}

/// The bin of `v` among `bins` equal bins over `[lo, hi]` (last bin closed), None outside.
/// Values within 1e-9 of the range width outside it (rounding of ρ and φ) count as inside.
pub fn bin_index(v: f64, lo: f64, hi: f64, bins: usize) -> Option<usize> {
    let w = hi - lo;
    if !v.is_finite() || w.is_nan() || w <= 0.0 || bins == 0 {
        return None;
    }
    let tol = 1e-9 * w;
    if v < lo - tol || v > hi + tol {
        return None;
    }
    let i = ((v - lo) / w * bins as f64).floor();
    Some((i.max(0.0) as usize).min(bins - 1))
}

/// All runs of one report: their folders, what was streamed from each, and the shared
/// parameters of the rate plots.
pub(crate) struct Analysed {
    /// The run folders, in the order given.
    pub(crate) metas: Vec<RunMeta>,
    /// What was streamed from each run's rows.
    pub(crate) data: Vec<RunData>,
    /// The parameters of the rate plots, with edges shared by all runs.
    pub(crate) params: Vec<ParamSpec>,
    /// Clips linked per run: the first this many rows of its worst-trials table.
    pub(crate) clips: usize,
}

impl Analysed {
    /// Opens every run folder and streams its rows (one run: no labels; several: A, B, …).
    pub(crate) fn load(runs: &[PathBuf], clips: usize) -> Result<Analysed> {
        if runs.is_empty() {
            return Err(HarnessError::arg(
                "--run",
                "give at least one run folder (--run DIR)",
            ));
        }
        let mut metas = Vec::new();
        for (i, dir) in runs.iter().enumerate() {
            metas.push(RunMeta::open(dir, label_of(i, runs.len()))?);
        }
        let params = param_specs(&metas)?;
        let mut data = Vec::new();
        for m in &metas {
            data.push(RunData::stream(m, &params)?);
        }
        Ok(Analysed {
            metas,
            data,
            params,
            clips: clips.min(WORST_TRIALS),
        })
    }

    /// True when every requested trial (of the shard) is in trials.csv and summary.json, if
    /// any, says complete.
    pub(crate) fn complete(&self, r: usize) -> bool {
        let (m, d) = (&self.metas[r], &self.data[r]);
        let by_rows = d.rows == m.expected;
        match &m.summary {
            Some(s) => s.complete && by_rows,
            None => by_rows,
        }
    }

    /// The embedded JSON's entry of every run.
    pub(crate) fn run_infos(&self) -> Vec<RunInfo> {
        (0..self.metas.len()).map(|r| self.run_info(r)).collect()
    }

    fn run_info(&self, r: usize) -> RunInfo {
        let (m, d) = (&self.metas[r], &self.data[r]);
        RunInfo {
            dir: m.dir.clone(),
            label: m.label.clone(),
            scene: m.settings.scene.clone(),
            mode: m.mode().to_string(),
            trials: d.rows,
            successes: d.tally.successes(),
            complete: self.complete(r),
            outcomes: d.tally.outcomes.clone(),
            candidates: d.tally.candidate_histogram.clone(),
            rejections: d.tally.rejections.clone(),
            bins: self
                .params
                .iter()
                .zip(&d.bins)
                .map(|(p, (n, k, outside))| ParamBins {
                    param: p.key.to_string(),
                    definition: p.definition.to_string(),
                    unit: p.unit.to_string(),
                    edges: p.edges.clone(),
                    edges_from: p.edges_from.to_string(),
                    n: n.clone(),
                    k: k.clone(),
                    outside: *outside,
                })
                .collect(),
            map_points: d.map.len() as u64,
            clips: d
                .worst
                .iter()
                .take(self.clips)
                .map(|w| ClipLink {
                    trial: w.trial,
                    file: clip_file(&m.label, w.trial),
                })
                .collect(),
        }
    }
}

/// The label of run `i` of `n`: none for one run, else A, B, … (R27, … past Z).
fn label_of(i: usize, n: usize) -> String {
    if n == 1 {
        String::new()
    } else if i < 26 {
        ((b'A' + i as u8) as char).to_string()
    } else {
        format!("R{}", i + 1)
    }
}

// ---------------------------------------------------------------------------------------
// Parameters and bins
// ---------------------------------------------------------------------------------------

/// A sampled parameter of the rate plots.
#[derive(Clone)]
pub(crate) struct ParamSpec {
    /// Parameter key (`radius`, …, `z`).
    pub(crate) key: &'static str,
    /// Axis title with unit.
    pub(crate) axis: &'static str,
    /// How the value is computed from a row.
    pub(crate) definition: &'static str,
    /// Unit of the edges.
    pub(crate) unit: &'static str,
    /// Name of its range in `[cylinder]`.
    pub(crate) scene_key: &'static str,
    /// The value of a row.
    pub(crate) get: fn(&TrialRecord) -> f64,
    /// `RATE_BINS + 1` shared edges.
    pub(crate) edges: Vec<f64>,
    /// `scene` or `data`.
    pub(crate) edges_from: &'static str,
}

/// ρ: horizontal distance of the centroid from the base.
fn rho(r: &TrialRecord) -> f64 {
    r.cyl_x.hypot(r.cyl_y)
}

/// φ: bearing of the centroid from +x, degrees.
fn phi_deg(r: &TrialRecord) -> f64 {
    r.cyl_y.atan2(r.cyl_x).to_degrees()
}

/// ψ: yaw of the axis, degrees in [0, 180].
fn yaw_deg(r: &TrialRecord) -> f64 {
    let y = r.axis_y.atan2(r.axis_x).to_degrees();
    // ψ ∈ [0, 180]: atan2 of (cos ψ, sin ψ) is ψ except that 180 may come back as −180.
    if y < -90.0 {
        y + 360.0
    } else {
        y
    }
}

/// The sampled parameters, without edges.
fn base_params() -> Vec<ParamSpec> {
    let p = |key, axis, definition, unit, scene_key, get: fn(&TrialRecord) -> f64| ParamSpec {
        key,
        axis,
        definition,
        unit,
        scene_key,
        get,
        edges: Vec::new(),
        edges_from: "scene",
    };
    vec![
        p("radius", "radius (m)", "radius", "m", "radius", |r| {
            r.radius
        }),
        p("height", "height (m)", "height", "m", "height", |r| {
            r.height
        }),
        p("mass", "mass (kg)", "mass", "kg", "mass", |r| r.mass),
        p(
            "distance",
            "distance from the base ρ (m)",
            "hypot(cyl_x, cyl_y)",
            "m",
            "distance",
            rho,
        ),
        p(
            "bearing",
            "bearing φ from +x (°)",
            "atan2(cyl_y, cyl_x) in degrees",
            "deg",
            "bearing_deg",
            phi_deg,
        ),
        p(
            "yaw",
            "axis yaw ψ (°)",
            "atan2(axis_y, axis_x) in degrees, in [0, 180]",
            "deg",
            "yaw_deg",
            yaw_deg,
        ),
        p("z", "centroid height z (m)", "cyl_z", "m", "z", |r| r.cyl_z),
    ]
}

/// The parameters to plot and their shared edges: from the scenes' ranges (joined), or the
/// data's min/max where no run's scene has a usable range.
pub(crate) fn param_specs(metas: &[RunMeta]) -> Result<Vec<ParamSpec>> {
    let mut out = Vec::new();
    let mut need_data = Vec::new();
    for mut p in base_params() {
        let sampled = |m: &RunMeta| match p.key {
            "yaw" => m.scene.placement() == Placement::Lying,
            "z" => m.scene.placement() == Placement::FreeAxis,
            _ => true,
        };
        if !metas.iter().any(sampled) {
            continue;
        }
        let mut range: Option<(f64, f64)> = None;
        for m in metas.iter().filter(|m| sampled(m)) {
            if let Some((lo, hi)) = m.scene.range(p.scene_key) {
                if lo.is_finite() && hi.is_finite() && hi > lo {
                    range = Some(range.map_or((lo, hi), |(a, b)| (a.min(lo), b.max(hi))));
                }
            }
        }
        match range {
            Some((lo, hi)) => p.edges = edges(lo, hi),
            None => {
                p.edges_from = "data";
                need_data.push(out.len());
            }
        }
        out.push(p);
    }
    if !need_data.is_empty() {
        data_edges(metas, &mut out, &need_data)?;
    }
    Ok(out)
}

/// Sets the edges of the parameters `which` from the data's min/max over all runs (an extra
/// streaming pass); an empty range is padded, no finite value gives [0, 1].
fn data_edges(metas: &[RunMeta], out: &mut [ParamSpec], which: &[usize]) -> Result<()> {
    let mut mm = vec![(f64::INFINITY, f64::NEG_INFINITY); out.len()];
    for m in metas {
        m.stream(|r| {
            for &i in which {
                let v = (out[i].get)(r);
                if v.is_finite() {
                    mm[i].0 = mm[i].0.min(v);
                    mm[i].1 = mm[i].1.max(v);
                }
            }
        })?;
    }
    for &i in which {
        let (mut lo, mut hi) = mm[i];
        if !(lo.is_finite() && hi.is_finite()) {
            (lo, hi) = (0.0, 1.0);
        }
        if hi <= lo {
            let pad = if lo == 0.0 { 1e-3 } else { lo.abs() * 1e-3 };
            (lo, hi) = (lo - pad, hi + pad);
        }
        out[i].edges = edges(lo, hi);
    }
    Ok(())
}

/// `RATE_BINS + 1` equal-step edges from `lo` to `hi`.
fn edges(lo: f64, hi: f64) -> Vec<f64> {
    (0..=RATE_BINS)
        .map(|i| lo + (hi - lo) * i as f64 / RATE_BINS as f64)
        .collect()
}
// ---------------------------------------------------------------------------------------
// Streaming accumulation
// ---------------------------------------------------------------------------------------

/// An item with a sampling key; the max-heap keeps the smallest keys.
struct Keyed<T> {
    key: u64,
    item: T,
}

impl<T> PartialEq for Keyed<T> {
    fn eq(&self, o: &Self) -> bool {
        self.key == o.key
    }
}
impl<T> Eq for Keyed<T> {}
impl<T> PartialOrd for Keyed<T> {
    fn partial_cmp(&self, o: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(o))
    }
}
impl<T> Ord for Keyed<T> {
    fn cmp(&self, o: &Self) -> std::cmp::Ordering {
        self.key.cmp(&o.key)
    }
}

/// A deterministic bottom-k sample: the `cap` items with the smallest keys.
pub(crate) struct Sample<T> {
    cap: usize,
    seen: u64,
    heap: BinaryHeap<Keyed<T>>,
}

impl<T> Sample<T> {
    /// An empty sample that keeps at most `cap` items.
    pub(crate) fn new(cap: usize) -> Self {
        Sample {
            cap,
            seen: 0,
            heap: BinaryHeap::new(),
        }
    }

    /// Offers an item with its key; `make` runs only when it is kept.
    pub(crate) fn offer(&mut self, key: u64, make: impl FnOnce() -> T) {
        self.seen += 1;
        if self.heap.len() < self.cap {
            self.heap.push(Keyed { key, item: make() });
        } else if self.heap.peek().is_some_and(|top| key < top.key) {
            self.heap.pop();
            self.heap.push(Keyed { key, item: make() });
        }
    }

    /// True when items were dropped (more were offered than kept).
    pub(crate) fn sampled(&self) -> bool {
        self.seen > self.heap.len() as u64
    }

    /// The kept items, in no particular order.
    pub(crate) fn items(&self) -> impl Iterator<Item = &T> {
        self.heap.iter().map(|k| &k.item)
    }

    /// How many items are kept.
    pub(crate) fn len(&self) -> usize {
        self.heap.len()
    }
}

/// One trial on the outcome map.
#[derive(Clone, Copy)]
pub(crate) struct MapPoint {
    /// Centroid x (m).
    pub(crate) x: f64,
    /// Centroid y (m).
    pub(crate) y: f64,
    /// Half the cylinder's axis as projected on the table, x (m).
    pub(crate) ax: f64,
    /// Half the cylinder's axis as projected on the table, y (m).
    pub(crate) ay: f64,
    /// The trial's outcome.
    pub(crate) outcome: Outcome,
}

/// The measured columns that decide dynamic outcomes.
pub(crate) const MEASURES: [(&str, &str); 4] = [
    ("reach_err", "m"),
    ("cyl_shift_before_close", "m"),
    ("cyl_tilt_before_close", "°"),
    ("lift_dz", "m"),
];

/// The values of [`MEASURES`] in a row.
fn measure_values(r: &TrialRecord) -> [Option<f64>; 4] {
    [
        r.dynamic.reach_err,
        r.dynamic.cyl_shift_before_close,
        r.dynamic.cyl_tilt_before_close,
        r.dynamic.lift_dz,
    ]
}

/// Failure order of the worst-trials table: lower is worse.
fn severity(o: Outcome) -> u8 {
    match o {
        Outcome::Unstable => 0,
        Outcome::Dropped => 1,
        Outcome::Missed => 2,
        Outcome::Knocked => 3,
        Outcome::Unreached => 4,
        Outcome::NoCandidate => 5,
        Outcome::Success => 6,
    }
}

/// One row of the worst-trials table.
#[derive(Clone)]
pub(crate) struct WorstRow {
    /// Trial index.
    pub(crate) trial: u64,
    /// Its outcome.
    pub(crate) outcome: Outcome,
    /// Within an outcome, lower is worse.
    pub(crate) badness: f64,
    /// Centroid x (m).
    pub(crate) x: f64,
    /// Centroid y (m).
    pub(crate) y: f64,
    /// Radius (m).
    pub(crate) radius: f64,
    /// Height (m).
    pub(crate) height: f64,
    /// Mass (kg).
    pub(crate) mass: f64,
    /// Accepted candidate, −1 for none.
    pub(crate) candidate: i32,
    /// Candidates tried.
    pub(crate) tried: u32,
    /// The measured values that explain the outcome.
    pub(crate) detail: String,
    /// The culprit column (empty for none).
    pub(crate) culprit: String,
}

impl WorstRow {
    /// The table row of a trial.
    fn of(r: &TrialRecord) -> WorstRow {
        let opt = |v: Option<f64>, unit: &str, name: &str| {
            v.map_or(String::new(), |v| format!("{name} {} {unit}", sig(v)))
        };
        let (badness, detail) = match r.outcome {
            Outcome::Dropped => (
                r.dynamic.lift_dz.unwrap_or(f64::NEG_INFINITY),
                format!(
                    "{}; contacts after hold {}",
                    opt(r.dynamic.lift_dz, "m", "lift_dz"),
                    r.dynamic
                        .contacts_after_hold
                        .map_or("–".into(), |c| c.to_string())
                ),
            ),
            Outcome::Missed => (
                r.dynamic.contacts_after_close.map_or(-1.0, f64::from),
                format!(
                    "contacts after close {}",
                    r.dynamic
                        .contacts_after_close
                        .map_or("–".into(), |c| c.to_string())
                ),
            ),
            Outcome::Knocked => (
                -r.dynamic.cyl_shift_before_close.unwrap_or(f64::INFINITY),
                format!(
                    "{}; {}",
                    opt(r.dynamic.cyl_shift_before_close, "m", "shift"),
                    opt(r.dynamic.cyl_tilt_before_close, "°", "tilt")
                ),
            ),
            Outcome::Unreached => (
                -r.dynamic.reach_err.unwrap_or(f64::INFINITY),
                format!(
                    "{}; {}",
                    opt(r.dynamic.reach_err, "m", "reach_err"),
                    opt(r.dynamic.reach_rot_err, "°", "rot")
                ),
            ),
            Outcome::Unstable => (0.0, r.unstable_reason.clone().unwrap_or_default()),
            Outcome::NoCandidate => (
                0.0,
                format!(
                    "rejected: ik {}, limits {}, table {}, cylinder {}, self {}",
                    r.reject_ik, r.reject_limits, r.reject_table, r.reject_cylinder, r.reject_self
                ),
            ),
            Outcome::Success => (
                r.dynamic.lift_dz.unwrap_or(0.0),
                opt(r.dynamic.lift_dz, "m", "lift_dz"),
            ),
        };
        WorstRow {
            trial: r.trial,
            outcome: r.outcome,
            badness: if badness.is_nan() { 0.0 } else { badness },
            x: r.cyl_x,
            y: r.cyl_y,
            radius: r.radius,
            height: r.height,
            mass: r.mass,
            candidate: r.candidate,
            tried: r.candidates_tried,
            detail,
            culprit: r.culprit.clone().unwrap_or_default(),
        }
    }

    /// Worst first: by outcome severity, then badness, then trial index.
    fn order(a: &WorstRow, b: &WorstRow) -> std::cmp::Ordering {
        severity(a.outcome)
            .cmp(&severity(b.outcome))
            .then(a.badness.total_cmp(&b.badness))
            .then(a.trial.cmp(&b.trial))
    }
}

/// Everything streamed from one run's rows.
pub(crate) struct RunData {
    /// Rows read.
    pub(crate) rows: u64,
    /// Outcomes, candidates and rejections, exact.
    pub(crate) tally: Tally,
    /// Per parameter: trials per bin, successes per bin, trials outside the bins.
    pub(crate) bins: Vec<(Vec<u64>, Vec<u64>, u64)>,
    /// The outcome map's sample of trials.
    pub(crate) map: Sample<MapPoint>,
    /// Per measured column, a sample of its values.
    pub(crate) measures: Vec<Sample<f64>>,
    /// Rows with a value per measured column (all of them, not the sample).
    pub(crate) measure_counts: [u64; 4],
    /// The worst trials, worst first.
    pub(crate) worst: Vec<WorstRow>,
}

impl RunData {
    /// Streams one run's rows into bins, tallies, samples and the worst trials.
    pub(crate) fn stream(meta: &RunMeta, params: &[ParamSpec]) -> Result<RunData> {
        let mut d = RunData {
            rows: 0,
            tally: Tally::new(meta.scene.candidates()),
            bins: params
                .iter()
                .map(|_| (vec![0; RATE_BINS], vec![0; RATE_BINS], 0))
                .collect(),
            map: Sample::new(MAP_POINT_LIMIT),
            measures: (0..4).map(|_| Sample::new(MEASURE_SAMPLE_LIMIT)).collect(),
            measure_counts: [0; 4],
            worst: Vec::new(),
        };
        let rows = meta.stream(|r| {
            d.tally.add(r);
            let ok = r.outcome == Outcome::Success;
            for (p, (n, k, outside)) in params.iter().zip(d.bins.iter_mut()) {
                let lo = p.edges[0];
                let hi = p.edges[RATE_BINS];
                match bin_index((p.get)(r), lo, hi, RATE_BINS) {
                    Some(i) => {
                        n[i] += 1;
                        k[i] += ok as u64;
                    }
                    None => *outside += 1,
                }
            }
            let key = crate::grasp::sampling::splitmix64(r.trial);
            d.map.offer(key, || MapPoint {
                x: r.cyl_x,
                y: r.cyl_y,
                ax: 0.5 * r.height * r.axis_x,
                ay: 0.5 * r.height * r.axis_y,
                outcome: r.outcome,
            });
            for (i, v) in measure_values(r).into_iter().enumerate() {
                if let Some(v) = v.filter(|v| v.is_finite()) {
                    d.measure_counts[i] += 1;
                    d.measures[i].offer(
                        crate::grasp::sampling::splitmix64(key ^ (i as u64 + 1)),
                        || v,
                    );
                }
            }
            d.worst.push(WorstRow::of(r));
            if d.worst.len() >= 4 * WORST_TRIALS {
                d.worst.sort_by(WorstRow::order);
                d.worst.truncate(WORST_TRIALS);
            }
        })?;
        d.rows = rows;
        d.worst.sort_by(WorstRow::order);
        d.worst.truncate(WORST_TRIALS);
        Ok(d)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bins_close_the_last_edge() {
        assert_eq!(bin_index(0.0, 0.0, 1.0, 10), Some(0));
        assert_eq!(bin_index(1.0, 0.0, 1.0, 10), Some(9));
        assert_eq!(bin_index(0.55, 0.0, 1.0, 10), Some(5));
        assert_eq!(bin_index(1.1, 0.0, 1.0, 10), None);
        assert_eq!(bin_index(f64::NAN, 0.0, 1.0, 10), None);
    }

    #[test]
    fn sample_keeps_the_smallest_keys() {
        let mut s = Sample::new(3);
        for k in [5u64, 1, 9, 3, 7, 2] {
            s.offer(k, || k);
        }
        let mut v: Vec<u64> = s.items().copied().collect();
        v.sort();
        assert_eq!(v, vec![1, 2, 3]);
        assert!(s.sampled());
    }
}
