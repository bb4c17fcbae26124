//! `grasp-harness report`: one self-contained HTML page about one run, or several runs side
//! by side (a baseline against a change), with inline SVG plots drawn by plotters.
//!
//! The page needs nothing from the network and runs no script: it opens offline and can be
//! attached as a CI artifact. Plots: the outcome map (top view of the table), the success
//! rate per bin of every sampled parameter with Wilson 95% intervals and trial counts, the
//! outcome breakdown, the candidate histogram and the sweep's rejection reasons, and for
//! dynamic runs the distributions of the measured columns that decide outcomes with the
//! scene's thresholds. A header per run and a table of the worst trials (with the `replay`
//! command of each) complete it.
//!
//! `trials.csv` is streamed row by row ([`csv::Reader::deserialize`]), so memory is bounded
//! whatever the number of trials: the map keeps a deterministic sample of at most
//! [`MAP_POINT_LIMIT`] points (the smallest hashes of the trial index, so runs of the same
//! size show the same trials), the measured-column histograms keep at most
//! [`MEASURE_SAMPLE_LIMIT`] values per column, and the page says when either sampled.
//! Counts (outcomes, candidates, rejections, bins) are always exact.
//!
//! Bin edges of the rate plots come from the scene's distribution ranges (`[cylinder]` of
//! the scene text recorded in `run.json`, with the run's `--set` overrides applied), joined
//! over all runs, so runs of the same scene share bins; a range that is missing or empty
//! falls back to the data's min/max (an extra streaming pass). The per-bin counts are
//! embedded in the page as JSON (`<script type="application/json" id="bins">`) and
//! returned in [`ReportInfo`].

use std::collections::{BTreeMap, BinaryHeap};
use std::fmt::Write as _;
use std::io::{BufReader, Read, Seek, SeekFrom};
use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;
use serde::{Deserialize, Serialize};

use crate::error::{HarnessError, Result};
use crate::outcome::Outcome;
use crate::run::files::read_json;
use crate::run::record::{Mode, TrialRecord};
use crate::run::runner::RunSettings;
use crate::run::summary::{wilson, Summary, Tally, VERSION, Z95};

/// Most trial positions drawn on one outcome map; larger runs are sampled.
pub const MAP_POINT_LIMIT: usize = 20_000;
/// Bins of each success-rate plot.
pub const RATE_BINS: usize = 10;
/// Most values kept per measured column for its histogram; larger runs are sampled.
pub const MEASURE_SAMPLE_LIMIT: usize = 100_000;
/// Rows of the worst-trials table.
pub const WORST_TRIALS: usize = 20;
/// Bins of each measured-column histogram.
const MEASURE_BINS: usize = 40;

/// What a report was built from: returned by [`build_report`] and [`write_report`] and
/// embedded in the page as JSON (`id="bins"`), so tests can check the page's numbers.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReportInfo {
    /// The file written (None from [`build_report`]).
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

/// The default output file: `report.html` in the first run's folder.
pub fn default_output(runs: &[PathBuf]) -> Option<PathBuf> {
    runs.first().map(|d| d.join("report.html"))
}

/// Builds the report of `runs` (one or more run folders) and writes it to `out`
/// (atomically: a temporary file beside it, then renamed). The returned info has `path` set.
pub fn write_report(runs: &[PathBuf], out: &Path) -> Result<ReportInfo> {
    let (html, mut info) = build_report(runs)?;
    let tmp = out.with_extension("html.tmp");
    std::fs::write(&tmp, html.as_bytes())
        .and_then(|_| std::fs::rename(&tmp, out))
        .map_err(|e| {
            let _ = std::fs::remove_file(&tmp);
            HarnessError::io(out, "writing report", e)
        })?;
    info.path = Some(out.to_path_buf());
    Ok(info)
}

/// Builds the report page of `runs` in memory: the HTML text and what it shows.
///
/// Errors (one line each): no run given, a missing folder, a folder without a readable
/// `run.json` or `trials.csv`, a CSV of another kind (header differs), a corrupt row,
/// rows of another seed, and a run without trials.
pub fn build_report(runs: &[PathBuf]) -> Result<(String, ReportInfo)> {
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
    let page = Page {
        metas: &metas,
        data: &data,
        params: &params,
    };
    page.render()
}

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
// Run folders: run.json, summary.json, the scene text, trials.csv
// ---------------------------------------------------------------------------------------

/// SPEC thresholds of the `[outcome]` section.
#[derive(Debug, Clone, Copy)]
struct Thresholds {
    reach_pos: f64,
    knock_shift: f64,
    knock_tilt_deg: f64,
    lift_min: f64,
}

impl Default for Thresholds {
    fn default() -> Self {
        Thresholds {
            reach_pos: 0.01,
            knock_shift: 0.02,
            knock_tilt_deg: 10.0,
            lift_min: 0.08,
        }
    }
}

/// What the report reads from the scene text (with overrides applied).
#[derive(Debug, Clone)]
struct SceneInfo {
    placement: String,
    held: bool,
    /// `[cylinder]` ranges by name (radius, height, mass, distance, bearing_deg, yaw_deg, z).
    ranges: BTreeMap<String, (f64, f64)>,
    thresholds: Thresholds,
    /// Table top: centre and size, metres.
    table: Option<([f64; 2], [f64; 2])>,
    /// Candidates of the sweep: 1 + angle_count + radii.
    angle_count: usize,
    radii: usize,
    /// Why the scene text could not be read, if it could not.
    problem: Option<String>,
}

impl SceneInfo {
    fn candidates(&self) -> usize {
        1 + self.angle_count + self.radii
    }

    fn parse(text: &str, overrides: &[String]) -> SceneInfo {
        let mut info = SceneInfo {
            placement: "upright".into(),
            held: false,
            ranges: BTreeMap::new(),
            thresholds: Thresholds::default(),
            table: None,
            angle_count: 11,
            radii: 5,
            problem: None,
        };
        let root = match crate::scene::overridden_table(Path::new("run.json"), text, overrides) {
            Ok(t) => t,
            Err(e) => {
                info.problem = Some(format!(
                    "scene text of run.json does not parse ({e}); bins from the data"
                ));
                return info;
            }
        };
        let f = |v: Option<&toml::Value>| -> Option<f64> {
            match v? {
                toml::Value::Float(x) => Some(*x),
                toml::Value::Integer(i) => Some(*i as f64),
                _ => None,
            }
        };
        if let Some(toml::Value::Table(c)) = root.get("cylinder") {
            if let Some(toml::Value::String(p)) = c.get("placement") {
                info.placement = p.clone();
            }
            if let Some(toml::Value::Boolean(h)) = c.get("held") {
                info.held = *h;
            }
            for (k, v) in c {
                if let toml::Value::Table(r) = v {
                    if let (Some(lo), Some(hi)) = (f(r.get("min")), f(r.get("max"))) {
                        info.ranges.insert(k.clone(), (lo, hi));
                    }
                }
            }
        }
        if let Some(toml::Value::Table(o)) = root.get("outcome") {
            let t = &mut info.thresholds;
            t.reach_pos = f(o.get("reach_pos")).unwrap_or(t.reach_pos);
            t.knock_shift = f(o.get("knock_shift")).unwrap_or(t.knock_shift);
            t.knock_tilt_deg = f(o.get("knock_tilt_deg")).unwrap_or(t.knock_tilt_deg);
            t.lift_min = f(o.get("lift_min")).unwrap_or(t.lift_min);
        }
        if let Some(toml::Value::Table(t)) = root.get("table") {
            let pair = |v: Option<&toml::Value>| -> Option<[f64; 2]> {
                match v? {
                    toml::Value::Array(a) if a.len() == 2 => Some([f(a.first())?, f(a.get(1))?]),
                    _ => None,
                }
            };
            if let (Some(c), Some(s)) = (pair(t.get("center")), pair(t.get("size"))) {
                info.table = Some((c, s));
            }
        }
        if let Some(toml::Value::Table(s)) = root.get("sweep") {
            if let Some(toml::Value::Integer(n)) = s.get("angle_count") {
                info.angle_count = (*n).max(0) as usize;
            }
            if let Some(toml::Value::Array(r)) = s.get("radii") {
                info.radii = r.len();
            }
        }
        info
    }
}

/// A run folder's files other than the rows.
struct RunMeta {
    dir: PathBuf,
    label: String,
    csv: PathBuf,
    settings: RunSettings,
    summary: Option<Summary>,
    scene: SceneInfo,
    /// Trials this run (or shard) was asked for.
    expected: u64,
}

impl RunMeta {
    fn open(dir: &Path, label: String) -> Result<RunMeta> {
        if !dir.exists() {
            return Err(HarnessError::Run(format!(
                "{}: no such run folder",
                dir.display()
            )));
        }
        if !dir.is_dir() {
            return Err(HarnessError::Run(format!(
                "{}: not a run folder (it is a file)",
                dir.display()
            )));
        }
        let run_json = dir.join("run.json");
        if !run_json.is_file() {
            return Err(HarnessError::Run(format!(
                "{}: not a run folder of this harness (no run.json)",
                dir.display()
            )));
        }
        let settings: RunSettings = read_json(&run_json)?;
        let csv = dir.join("trials.csv");
        if !csv.is_file() {
            return Err(HarnessError::Run(format!(
                "{}: the run has no trials.csv",
                dir.display()
            )));
        }
        let summary_path = dir.join("summary.json");
        let summary = if summary_path.is_file() {
            read_json::<Summary>(&summary_path).ok()
        } else {
            None
        };
        let scene = SceneInfo::parse(&settings.scene_text, &settings.overrides);
        let expected = settings.shard.map_or(settings.trials, |s| {
            let r = s.range(settings.trials);
            r.end - r.start
        });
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

    fn mode(&self) -> &'static str {
        self.settings.mode.as_str()
    }

    fn dynamic(&self) -> bool {
        self.settings.mode == Mode::Dynamic
    }

    /// `A: folder` or `folder`.
    fn title(&self) -> String {
        let name = self.dir.display().to_string();
        if self.label.is_empty() {
            name
        } else {
            format!("{}: {name}", self.label)
        }
    }

    /// Short name for legends.
    fn short(&self) -> String {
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
    fn stream(&self, mut f: impl FnMut(&TrialRecord)) -> Result<u64> {
        let path = &self.csv;
        let mut file =
            std::fs::File::open(path).map_err(|e| HarnessError::io(path, "reading", e))?;
        let len = file
            .metadata()
            .map_err(|e| HarnessError::io(path, "reading", e))?
            .len();
        if len == 0 {
            return Err(HarnessError::Run(format!(
                "{}: empty file (no header, no trials)",
                path.display()
            )));
        }
        let whole =
            whole_length(&mut file, len).map_err(|e| HarnessError::io(path, "reading", e))?;
        file.seek(SeekFrom::Start(0))
            .map_err(|e| HarnessError::io(path, "reading", e))?;
        let mut rdr = csv::ReaderBuilder::new()
            .has_headers(true)
            .from_reader(BufReader::with_capacity(1 << 16, file.take(whole)));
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
            return Err(HarnessError::Run(format!(
                "{}: not a trials.csv of this harness (header differs at column {}: expected `{}`, found `{}`)",
                path.display(),
                first_diff + 1,
                expected.get(first_diff).copied().unwrap_or("(end)"),
                found.get(first_diff).map_or("(end)", |s| s.as_str()),
            )));
        }
        let mut rows = 0u64;
        for r in rdr.deserialize::<TrialRecord>() {
            let rec = r.map_err(|e| row_error(path, rows + 1, &e))?;
            if rec.seed != self.settings.seed {
                return Err(HarnessError::Run(format!(
                    "{}: row {}: seed {} is not the run's seed {} (rows of another run)",
                    path.display(),
                    rows + 1,
                    rec.seed,
                    self.settings.seed
                )));
            }
            rows += 1;
            f(&rec);
        }
        if rows == 0 {
            return Err(HarnessError::Run(format!(
                "{}: the run has no trials (trials.csv holds only its header)",
                self.dir.display()
            )));
        }
        Ok(rows)
    }
}

fn row_error(path: &Path, row: u64, e: &csv::Error) -> HarnessError {
    let msg = e.to_string().replace(['\n', '\r'], " ");
    if row == 0 {
        HarnessError::Run(format!("{}: unreadable header: {msg}", path.display()))
    } else {
        HarnessError::Run(format!("{}: row {row} is corrupt: {msg}", path.display()))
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
pub fn trial_columns() -> &'static [&'static str] {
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

// ---------------------------------------------------------------------------------------
// Parameters and bins
// ---------------------------------------------------------------------------------------

/// A sampled parameter of the rate plots.
#[derive(Clone)]
struct ParamSpec {
    key: &'static str,
    /// Axis title with unit.
    axis: &'static str,
    definition: &'static str,
    unit: &'static str,
    /// Name of its range in `[cylinder]`.
    scene_key: &'static str,
    get: fn(&TrialRecord) -> f64,
    edges: Vec<f64>,
    edges_from: &'static str,
}

fn rho(r: &TrialRecord) -> f64 {
    r.cyl_x.hypot(r.cyl_y)
}

fn phi_deg(r: &TrialRecord) -> f64 {
    r.cyl_y.atan2(r.cyl_x).to_degrees()
}

fn yaw_deg(r: &TrialRecord) -> f64 {
    let y = r.axis_y.atan2(r.axis_x).to_degrees();
    // ψ ∈ [0, 180]: atan2 of (cos ψ, sin ψ) is ψ except that 180 may come back as −180.
    if y < -90.0 {
        y + 360.0
    } else {
        y
    }
}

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
fn param_specs(metas: &[RunMeta]) -> Result<Vec<ParamSpec>> {
    let mut out = Vec::new();
    let mut need_data = Vec::new();
    for mut p in base_params() {
        let sampled = |m: &RunMeta| match p.key {
            "yaw" => m.scene.placement == "lying",
            "z" => m.scene.placement == "free-axis",
            _ => true,
        };
        if !metas.iter().any(sampled) {
            continue;
        }
        let mut range: Option<(f64, f64)> = None;
        for m in metas.iter().filter(|m| sampled(m)) {
            if let Some(&(lo, hi)) = m.scene.ranges.get(p.scene_key) {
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
        let mut mm = vec![(f64::INFINITY, f64::NEG_INFINITY); out.len()];
        for m in metas {
            m.stream(|r| {
                for &i in &need_data {
                    let v = (out[i].get)(r);
                    if v.is_finite() {
                        mm[i].0 = mm[i].0.min(v);
                        mm[i].1 = mm[i].1.max(v);
                    }
                }
            })?;
        }
        for &i in &need_data {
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
    }
    Ok(out)
}

fn edges(lo: f64, hi: f64) -> Vec<f64> {
    (0..=RATE_BINS)
        .map(|i| lo + (hi - lo) * i as f64 / RATE_BINS as f64)
        .collect()
}

// ---------------------------------------------------------------------------------------
// Streaming accumulation
// ---------------------------------------------------------------------------------------

fn splitmix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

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
struct Sample<T> {
    cap: usize,
    seen: u64,
    heap: BinaryHeap<Keyed<T>>,
}

impl<T> Sample<T> {
    fn new(cap: usize) -> Self {
        Sample {
            cap,
            seen: 0,
            heap: BinaryHeap::new(),
        }
    }

    fn offer(&mut self, key: u64, make: impl FnOnce() -> T) {
        self.seen += 1;
        if self.heap.len() < self.cap {
            self.heap.push(Keyed { key, item: make() });
        } else if self.heap.peek().is_some_and(|top| key < top.key) {
            self.heap.pop();
            self.heap.push(Keyed { key, item: make() });
        }
    }

    fn sampled(&self) -> bool {
        self.seen > self.heap.len() as u64
    }

    fn items(&self) -> impl Iterator<Item = &T> {
        self.heap.iter().map(|k| &k.item)
    }
}

#[derive(Clone, Copy)]
struct MapPoint {
    x: f64,
    y: f64,
    /// Half the cylinder's axis as projected on the table (m).
    ax: f64,
    ay: f64,
    outcome: Outcome,
}

/// The measured columns that decide dynamic outcomes.
const MEASURES: [(&str, &str); 4] = [
    ("reach_err", "m"),
    ("cyl_shift_before_close", "m"),
    ("cyl_tilt_before_close", "°"),
    ("lift_dz", "m"),
];

fn measure_values(r: &TrialRecord) -> [Option<f64>; 4] {
    [
        r.reach_err,
        r.cyl_shift_before_close,
        r.cyl_tilt_before_close,
        r.lift_dz,
    ]
}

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
struct WorstRow {
    trial: u64,
    outcome: Outcome,
    /// Within an outcome, lower is worse.
    badness: f64,
    x: f64,
    y: f64,
    radius: f64,
    height: f64,
    mass: f64,
    candidate: i32,
    tried: u32,
    detail: String,
}

impl WorstRow {
    fn of(r: &TrialRecord) -> WorstRow {
        let opt = |v: Option<f64>, unit: &str, name: &str| {
            v.map_or(String::new(), |v| format!("{name} {} {unit}", sig(v)))
        };
        let (badness, detail) = match r.outcome {
            Outcome::Dropped => (
                r.lift_dz.unwrap_or(f64::NEG_INFINITY),
                format!(
                    "{}; contacts after hold {}",
                    opt(r.lift_dz, "m", "lift_dz"),
                    r.contacts_after_hold.map_or("–".into(), |c| c.to_string())
                ),
            ),
            Outcome::Missed => (
                r.contacts_after_close.map_or(-1.0, f64::from),
                format!(
                    "contacts after close {}",
                    r.contacts_after_close.map_or("–".into(), |c| c.to_string())
                ),
            ),
            Outcome::Knocked => (
                -r.cyl_shift_before_close.unwrap_or(f64::INFINITY),
                format!(
                    "{}; {}",
                    opt(r.cyl_shift_before_close, "m", "shift"),
                    opt(r.cyl_tilt_before_close, "°", "tilt")
                ),
            ),
            Outcome::Unreached => (
                -r.reach_err.unwrap_or(f64::INFINITY),
                format!(
                    "{}; {}",
                    opt(r.reach_err, "m", "reach_err"),
                    opt(r.reach_rot_err, "°", "rot")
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
            Outcome::Success => (r.lift_dz.unwrap_or(0.0), opt(r.lift_dz, "m", "lift_dz")),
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
        }
    }

    fn order(a: &WorstRow, b: &WorstRow) -> std::cmp::Ordering {
        severity(a.outcome)
            .cmp(&severity(b.outcome))
            .then(a.badness.total_cmp(&b.badness))
            .then(a.trial.cmp(&b.trial))
    }
}

/// Everything streamed from one run's rows.
struct RunData {
    rows: u64,
    tally: Tally,
    bins: Vec<(Vec<u64>, Vec<u64>, u64)>,
    map: Sample<MapPoint>,
    measures: Vec<Sample<f64>>,
    /// Rows with a value per measured column (all of them, not the sample).
    measure_counts: [u64; 4],
    worst: Vec<WorstRow>,
}

impl RunData {
    fn stream(meta: &RunMeta, params: &[ParamSpec]) -> Result<RunData> {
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
            let key = splitmix64(r.trial);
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
                    d.measures[i].offer(splitmix64(key ^ (i as u64 + 1)), || v);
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

// ---------------------------------------------------------------------------------------
// The page
// ---------------------------------------------------------------------------------------

struct Page<'a> {
    metas: &'a [RunMeta],
    data: &'a [RunData],
    params: &'a [ParamSpec],
}

type PlotResult = std::result::Result<(), Box<dyn std::error::Error>>;

/// Draws one SVG with plotters.
fn svg(
    id: &str,
    size: (u32, u32),
    draw: impl FnOnce(&DrawingArea<SVGBackend<'_>, Shift>) -> PlotResult,
) -> Result<String> {
    let mut buf = String::new();
    let res = (|| -> PlotResult {
        let root = SVGBackend::with_string(&mut buf, size).into_drawing_area();
        root.fill(&WHITE)?;
        draw(&root)?;
        root.present()?;
        Ok(())
    })();
    res.map_err(|e| HarnessError::Run(format!("drawing the {id} plot: {e}")))?;
    Ok(buf)
}

/// A legend entry's marker.
#[derive(Clone, Copy)]
enum Mark {
    Box(RGBAColor),
    Line(RGBAColor),
    Dot(RGBAColor),
    ErrBar(RGBAColor),
}

const LEGEND_ROW: u32 = 17;

/// Draws one SVG with plotters: the chart on top and its legend in a strip below it, in
/// `cols` columns, so the legend never hides data.
fn svg_plot(
    id: &str,
    size: (u32, u32),
    legend: &[(Mark, String)],
    cols: usize,
    draw: impl FnOnce(&DrawingArea<SVGBackend<'_>, Shift>) -> PlotResult,
) -> Result<String> {
    let cols = cols.max(1);
    let rows = legend.len().div_ceil(cols) as u32;
    let lh = if rows == 0 { 0 } else { rows * LEGEND_ROW + 10 };
    svg(id, (size.0, size.1 + lh), |root| {
        let (top, bottom) = root.split_vertically(size.1);
        draw(&top)?;
        let w = size.0 as i32;
        for (i, (mark, label)) in legend.iter().enumerate() {
            let c = (i % cols) as i32;
            let r = (i / cols) as i32;
            let x = 50 + c * (w - 60) / cols as i32;
            let y = 4 + r * LEGEND_ROW as i32 + 7;
            match *mark {
                Mark::Box(col) => bottom.draw(&Rectangle::new(
                    [(x - 6, y - 5), (x + 6, y + 5)],
                    col.filled(),
                ))?,
                Mark::Line(col) => bottom.draw(&PathElement::new(
                    vec![(x - 9, y), (x + 9, y)],
                    col.stroke_width(2),
                ))?,
                Mark::Dot(col) => bottom.draw(&Circle::new((x, y), 4, col.filled()))?,
                Mark::ErrBar(col) => {
                    bottom.draw(&PathElement::new(
                        vec![(x, y - 6), (x, y + 6)],
                        col.stroke_width(2),
                    ))?;
                    bottom.draw(&Circle::new((x, y), 3, col.filled()))?;
                }
            }
            bottom.draw(&Text::new(
                label.clone(),
                (x + 14, y - 6),
                ("sans-serif", 12),
            ))?;
        }
        Ok(())
    })
}

/// An axis tick: at most 4 decimals, trailing zeros dropped, no "-0".
fn tick(v: f64) -> String {
    if v.abs() < 1e-12 {
        return "0".into();
    }
    if v.abs() < 1e-4 {
        return format!("{v:.0e}");
    }
    let s = format!("{v:.4}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".into()
    } else {
        s.to_string()
    }
}

fn outcome_color(o: Outcome) -> RGBColor {
    match o {
        Outcome::Success => RGBColor(44, 160, 44),
        Outcome::NoCandidate => RGBColor(127, 127, 127),
        Outcome::Unreached => RGBColor(255, 127, 14),
        Outcome::Knocked => RGBColor(148, 103, 189),
        Outcome::Missed => RGBColor(23, 190, 207),
        Outcome::Dropped => RGBColor(214, 39, 40),
        Outcome::Unstable => RGBColor(0, 0, 0),
    }
}

fn run_color(i: usize) -> RGBColor {
    const C: [RGBColor; 6] = [
        RGBColor(31, 119, 180),
        RGBColor(255, 127, 14),
        RGBColor(44, 160, 44),
        RGBColor(214, 39, 40),
        RGBColor(148, 103, 189),
        RGBColor(140, 86, 75),
    ];
    C[i % C.len()]
}

fn esc(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '"' => o.push_str("&quot;"),
            '\'' => o.push_str("&#39;"),
            c => o.push(c),
        }
    }
    o
}

/// 1234567 → "1 234 567".
fn count(n: u64) -> String {
    let s = n.to_string();
    let mut o = String::new();
    for (i, c) in s.chars().enumerate() {
        if i > 0 && (s.len() - i) % 3 == 0 {
            o.push('\u{202f}');
        }
        o.push(c);
    }
    o
}

fn pct(x: f64) -> String {
    format!("{:.1}%", 100.0 * x)
}

/// Four significant digits, plain or scientific.
fn sig(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let a = v.abs();
    if (1e-3..1e5).contains(&a) {
        let decimals = (3 - a.log10().floor() as i32).clamp(0, 6) as usize;
        format!("{v:.decimals$}")
    } else {
        format!("{v:.3e}")
    }
}

const CSS: &str = "
body{font-family:system-ui,-apple-system,'Segoe UI',Roboto,Helvetica,Arial,sans-serif;margin:1.5em auto;max-width:1700px;padding:0 1em;color:#222}
h1{font-size:1.6em;margin-bottom:.2em}h2{margin-top:1.6em;border-bottom:1px solid #ccc;padding-bottom:.2em}
table{border-collapse:collapse;font-size:.9em;margin:.5em 0}
td,th{border:1px solid #ccc;padding:.25em .5em;text-align:left;vertical-align:top}
th{background:#f3f3f3}
td.num{text-align:right;font-variant-numeric:tabular-nums}
code{font-size:.9em;background:#f6f6f6;padding:0 .2em}
code.cmd{white-space:nowrap}
.plots{display:flex;flex-wrap:wrap;gap:1em}
figure.plot{margin:0;border:1px solid #ddd;padding:.4em;background:#fff}
figure.plot svg{display:block;max-width:100%;height:auto}
figure.plot{max-width:100%;box-sizing:content-box}
figcaption{font-size:.85em;color:#444;max-width:780px;margin-top:.3em}
.note{color:#8a5a00}.bad{color:#b00020;font-weight:bold}.good{color:#1a7f37;font-weight:bold}
";

impl Page<'_> {
    fn render(&self) -> Result<(String, ReportInfo)> {
        let mut plots: Vec<String> = Vec::new();
        let mut h = String::new();
        let title = if self.metas.len() == 1 {
            format!(
                "grasp-harness report: {} ({})",
                self.metas[0].settings.scene,
                self.metas[0].mode()
            )
        } else {
            format!(
                "grasp-harness report: {} runs side by side",
                self.metas.len()
            )
        };
        let _ = write!(
            h,
            "<!DOCTYPE html>\n<html xmlns=\"http://www.w3.org/1999/xhtml\" lang=\"en\">\n<head>\n<meta charset=\"utf-8\"/>\n<title>{}</title>\n<style>{CSS}</style>\n</head>\n<body>\n<h1>{}</h1>\n<p>Made by grasp-harness {} from <code>trials.csv</code>, <code>run.json</code> and <code>summary.json</code>. Self-contained: no network access, no JavaScript; the plots are inline SVG.</p>\n",
            esc(&title),
            esc(&title),
            esc(VERSION)
        );
        self.header(&mut h);

        let mut section = |h: &mut String,
                           title: &str,
                           intro: &str,
                           figs: Vec<(String, String, String)>| {
            let _ = writeln!(h, "<h2>{}</h2>", esc(title));
            if !intro.is_empty() {
                let _ = writeln!(h, "<p>{intro}</p>");
            }
            h.push_str("<div class=\"plots\">\n");
            for (id, svg, caption) in figs {
                let width = svg_width(&svg);
                let _ = write!(
                    h,
                    "<figure class=\"plot\" id=\"plot-{id}\" style=\"width:{width}px\">\n{svg}\n<figcaption>{caption}</figcaption>\n</figure>\n"
                );
                plots.push(id);
            }
            h.push_str("</div>\n");
        };

        // Outcome maps, one per run.
        let mut figs = Vec::new();
        for (i, (m, d)) in self.metas.iter().zip(self.data).enumerate() {
            figs.push(self.map_plot(i, m, d)?);
        }
        section(
            &mut h,
            "Outcome map",
            "Top view of the table: the robot base at the origin, the placement region (ρ, φ) of the scene, and each trial's cylinder centroid coloured by outcome (failures drawn over successes). Lying and free-axis cylinders show their axis as projected on the table.",
            figs,
        );

        // Rates per bin.
        let mut figs = Vec::new();
        for (pi, p) in self.params.iter().enumerate() {
            figs.push(self.rate_plot(pi, p)?);
        }
        section(
            &mut h,
            "Success rate against each sampled parameter",
            &format!(
                "{RATE_BINS} equal bins over the scene's range of each parameter{}; points are the success rate per bin with its Wilson 95% interval (left axis), bars the trials per bin (right axis).",
                if self.metas.len() > 1 {
                    ", shared by all runs"
                } else {
                    ""
                }
            ),
            figs,
        );

        // Outcomes.
        let figs = vec![self.outcome_plot()?];
        section(&mut h, "Outcome breakdown", "", figs);

        // Candidate sweep.
        let figs = vec![self.candidate_plot()?, self.rejection_plot()?];
        section(
            &mut h,
            "Candidate sweep",
            "Which of the sweep's candidates was accepted (<i>none</i>: every candidate failed, outcome no_candidate), and why the candidates tried before it were rejected (sum of the reject_* columns over all trials).",
            figs,
        );

        // Measured columns of dynamic runs.
        if self.metas.iter().any(RunMeta::dynamic) {
            let mut figs = Vec::new();
            for mi in 0..MEASURES.len() {
                figs.push(self.measure_plot(mi)?);
            }
            section(
                &mut h,
                "Measured columns that decide dynamic outcomes",
                "Distributions over the trials that reached each phase, with the SPEC thresholds of the scene's <code>[outcome]</code> section drawn as red lines.",
                figs,
            );
        }

        self.worst_tables(&mut h);

        let info = ReportInfo {
            path: None,
            runs: self.run_infos(),
            plots,
        };
        let json = serde_json::to_string(&info)
            .map_err(|e| HarnessError::Run(format!("report data: {e}")))?
            .replace('<', "\\u003c")
            .replace('>', "\\u003e")
            .replace('&', "\\u0026");
        let _ = write!(
            h,
            "<script type=\"application/json\" id=\"bins\">{json}</script>\n</body>\n</html>\n"
        );
        Ok((h, info))
    }

    fn run_infos(&self) -> Vec<RunInfo> {
        self.metas
            .iter()
            .zip(self.data)
            .map(|(m, d)| RunInfo {
                dir: m.dir.clone(),
                label: m.label.clone(),
                scene: m.settings.scene.clone(),
                mode: m.mode().to_string(),
                trials: d.rows,
                successes: d.tally.successes(),
                complete: self.complete(m, d),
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
                map_points: d.map.heap.len() as u64,
            })
            .collect()
    }

    fn complete(&self, m: &RunMeta, d: &RunData) -> bool {
        let by_rows = d.rows == m.expected;
        match &m.summary {
            Some(s) => s.complete && by_rows,
            None => by_rows,
        }
    }

    fn header(&self, h: &mut String) {
        h.push_str("<h2>Runs</h2>\n<table>\n<tr><th></th>");
        for m in self.metas {
            let _ = write!(h, "<th>{}</th>", esc(&m.title()));
        }
        h.push_str("</tr>\n");
        let mut row = |name: &str, cells: Vec<String>| {
            let _ = write!(h, "<tr><th>{}</th>", esc(name));
            for c in cells {
                let _ = write!(h, "<td>{c}</td>");
            }
            h.push_str("</tr>\n");
        };
        let each = |f: &dyn Fn(&RunMeta, &RunData) -> String| -> Vec<String> {
            self.metas
                .iter()
                .zip(self.data)
                .map(|(m, d)| f(m, d))
                .collect()
        };
        row(
            "scene",
            each(&|m, _| {
                format!(
                    "{} <small>(<code>{}</code>, placement {})</small>",
                    esc(&m.settings.scene),
                    esc(&m.settings.scene_file),
                    esc(&m.scene.placement)
                )
            }),
        );
        row("mode", each(&|m, _| esc(m.mode())));
        row("seed", each(&|m, _| m.settings.seed.to_string()));
        row(
            "trials",
            each(&|m, d| {
                let shard = m.settings.shard.map_or(String::new(), |s| {
                    format!(" (shard {}/{})", s.index, s.count)
                });
                format!(
                    "{} of {} requested{shard}",
                    count(d.rows),
                    count(m.expected)
                )
            }),
        );
        row(
            "harness version",
            each(&|m, _| esc(&m.settings.harness_version)),
        );
        row(
            "--set overrides",
            each(&|m, _| {
                if m.settings.overrides.is_empty() {
                    "none".to_string()
                } else {
                    m.settings
                        .overrides
                        .iter()
                        .map(|o| format!("<code>{}</code>", esc(o)))
                        .collect::<Vec<_>>()
                        .join("<br/>")
                }
            }),
        );
        row(
            "success rate",
            each(&|_, d| {
                let k = d.tally.successes();
                let w = wilson(k, d.rows, Z95);
                format!(
                    "<b>{}</b> ({} / {}), Wilson 95% interval {} – {}",
                    pct(k as f64 / d.rows as f64),
                    count(k),
                    count(d.rows),
                    pct(w[0]),
                    pct(w[1])
                )
            }),
        );
        row(
            "status",
            each(&|m, d| {
                let mut s = if self.complete(m, d) {
                    "<span class=\"good\">complete</span>".to_string()
                } else {
                    format!(
                        "<span class=\"bad\">INTERRUPTED / incomplete: {} of {} trials</span>",
                        count(d.rows),
                        count(m.expected)
                    )
                };
                match &m.summary {
                    None => s.push_str(" <span class=\"note\">(no summary.json)</span>"),
                    Some(sm) if sm.trials != d.rows => {
                        let _ = write!(
                        s,
                        " <span class=\"note\">(summary.json counts {} trials, trials.csv holds {})</span>",
                        count(sm.trials),
                        count(d.rows)
                    );
                    }
                    _ => {}
                }
                if let Some(p) = &m.scene.problem {
                    let _ = write!(s, " <span class=\"note\">{}</span>", esc(p));
                }
                s
            }),
        );
        h.push_str("</table>\n");
    }

    fn map_plot(&self, i: usize, m: &RunMeta, d: &RunData) -> Result<(String, String, String)> {
        let id = format!(
            "map-{}",
            if m.label.is_empty() {
                "run".into()
            } else {
                m.label.clone()
            }
        );
        let sc = &m.scene;
        let (rmin, rmax) = sc.ranges.get("distance").copied().unwrap_or((0.0, 0.0));
        let (bmin, bmax) = sc.ranges.get("bearing_deg").copied().unwrap_or((0.0, 0.0));
        let has_region = rmax > 0.0 && bmax >= bmin;
        // View: base, region and points, with room for the legend.
        let (mut x0, mut x1, mut y0, mut y1) = (-0.15f64, 0.15f64, -0.15f64, 0.15f64);
        let mut grow = |x: f64, y: f64| {
            x0 = x0.min(x);
            x1 = x1.max(x);
            y0 = y0.min(y);
            y1 = y1.max(y);
        };
        let arc = |r: f64| -> Vec<(f64, f64)> {
            (0..=48)
                .map(|k| {
                    let a = (bmin + (bmax - bmin) * k as f64 / 48.0).to_radians();
                    (r * a.cos(), r * a.sin())
                })
                .collect()
        };
        let mut region: Vec<(f64, f64)> = Vec::new();
        if has_region {
            region = arc(rmax);
            let mut inner = arc(rmin);
            inner.reverse();
            region.extend(inner);
            region.push(region[0]);
            for &(x, y) in &region {
                grow(x, y);
            }
        }
        for p in d.map.items() {
            if p.x.is_finite() && p.y.is_finite() && p.x.abs() < 5.0 && p.y.abs() < 5.0 {
                grow(p.x + p.ax.abs(), p.y + p.ay.abs());
                grow(p.x - p.ax.abs(), p.y - p.ay.abs());
            }
        }
        let pad = 0.05;
        let (x0, x1, y0, y1) = (x0 - pad, x1 + pad, y0 - pad, y1 + pad);
        let plot_w = 640.0;
        let plot_h = (plot_w * (y1 - y0) / (x1 - x0)).clamp(250.0, 900.0);
        let size = (plot_w as u32 + 80, plot_h as u32 + 95);
        let total = d.rows;
        let drawn = d.map.heap.len() as u64;
        let axis_drawn = d.map.items().any(|p| p.ax.hypot(p.ay) > 1e-9);
        let table_col = RGBColor(245, 236, 220);
        let base_col = RGBColor(90, 90, 90).mix(0.35);

        let mut legend: Vec<(Mark, String)> = Vec::new();
        if let Some((_, s)) = sc.table {
            legend.push((
                Mark::Box(RGBColor(230, 215, 190).mix(1.0)),
                format!("table top {} × {} m", tick(s[0]), tick(s[1])),
            ));
        }
        legend.push((
            Mark::Dot(base_col),
            "robot base (r = 0.1 m, at the origin)".into(),
        ));
        if has_region {
            legend.push((
                Mark::Line(BLUE.mix(1.0)),
                format!(
                    "placement region ρ ∈ [{}, {}] m, φ ∈ [{}, {}]°",
                    tick(rmin),
                    tick(rmax),
                    tick(bmin),
                    tick(bmax)
                ),
            ));
        }
        for o in Outcome::ALL {
            let n = d.tally.outcomes.get(o.as_str()).copied().unwrap_or(0);
            if n > 0 {
                legend.push((
                    Mark::Dot(outcome_color(o).mix(1.0)),
                    format!("{} ({})", o.as_str(), count(n)),
                ));
            }
        }

        let svg = svg_plot(&id, size, &legend, 2, |root| {
            let mut chart = ChartBuilder::on(root)
                .caption(format!("Outcome map: {}", m.short()), ("sans-serif", 18))
                .margin(12)
                .x_label_area_size(42)
                .y_label_area_size(58)
                .build_cartesian_2d(x0..x1, y0..y1)?;
            chart
                .configure_mesh()
                .x_desc("x (m), forward from the robot base")
                .y_desc("y (m), to the robot's left")
                .x_label_formatter(&|v| tick(*v))
                .y_label_formatter(&|v| tick(*v))
                .light_line_style(RGBColor(240, 240, 240))
                .draw()?;
            if let Some((c, s)) = sc.table {
                let tx0 = (c[0] - s[0] / 2.0).max(x0);
                let tx1 = (c[0] + s[0] / 2.0).min(x1);
                let ty0 = (c[1] - s[1] / 2.0).max(y0);
                let ty1 = (c[1] + s[1] / 2.0).min(y1);
                if tx1 > tx0 && ty1 > ty0 {
                    chart.draw_series(std::iter::once(Rectangle::new(
                        [(tx0, ty0), (tx1, ty1)],
                        table_col.filled(),
                    )))?;
                }
            }
            let base: Vec<(f64, f64)> = (0..=40)
                .map(|k| {
                    let a = std::f64::consts::TAU * k as f64 / 40.0;
                    (0.1 * a.cos(), 0.1 * a.sin())
                })
                .collect();
            chart.draw_series(std::iter::once(Polygon::new(base, base_col.filled())))?;
            chart.draw_series(std::iter::once(PathElement::new(
                vec![(0.0, 0.0), (0.15, 0.0)],
                BLACK.stroke_width(2),
            )))?;
            chart.draw_series(std::iter::once(Text::new(
                "+x",
                (0.155, 0.012),
                ("sans-serif", 12),
            )))?;
            if has_region {
                chart.draw_series(std::iter::once(PathElement::new(
                    region.clone(),
                    BLUE.stroke_width(2),
                )))?;
            }
            for o in Outcome::ALL {
                let col = outcome_color(o);
                let pts: Vec<&MapPoint> = d
                    .map
                    .items()
                    .filter(|p| p.outcome == o && p.x.is_finite() && p.y.is_finite())
                    .collect();
                if pts.is_empty() {
                    continue;
                }
                if axis_drawn {
                    chart.draw_series(pts.iter().map(|p| {
                        PathElement::new(
                            vec![(p.x - p.ax, p.y - p.ay), (p.x + p.ax, p.y + p.ay)],
                            col.mix(0.8).stroke_width(1),
                        )
                    }))?;
                }
                let r = if drawn > 5000 { 2 } else { 3 };
                chart.draw_series(
                    pts.iter()
                        .map(|p| Circle::new((p.x, p.y), r, col.mix(0.75).filled())),
                )?;
            }
            Ok(())
        })?;
        let _ = i;
        let mut cap = format!("{} trials; legend counts are of all trials.", count(total));
        if drawn < total {
            let _ = write!(
                cap,
                " <span class=\"note\">Sampled: {} of {} trials drawn (a deterministic sample: the trials with the smallest hash of their index), to keep the page small.</span>",
                count(drawn),
                count(total)
            );
        }
        if axis_drawn {
            cap.push_str(" Segments: the cylinder axis projected on the table (length = height × horizontal part of the axis).");
        }
        Ok((id, svg, cap))
    }

    fn rate_plot(&self, pi: usize, p: &ParamSpec) -> Result<(String, String, String)> {
        let id = format!("rate-{}", p.key);
        let e = &p.edges;
        let (lo, hi) = (e[0], e[RATE_BINS]);
        let bw = (hi - lo) / RATE_BINS as f64;
        let runs: Vec<usize> = (0..self.metas.len())
            .filter(|&r| {
                let (n, _, outside) = &self.data[r].bins[pi];
                n.iter().sum::<u64>() > 0 || *outside < self.data[r].rows
            })
            .collect();
        let max_n = runs
            .iter()
            .flat_map(|&r| self.data[r].bins[pi].0.iter().copied())
            .max()
            .unwrap_or(1)
            .max(1);
        let nr = runs.len().max(1) as f64;
        let mut legend: Vec<(Mark, String)> = Vec::new();
        for &r in &runs {
            let col = run_color(r);
            let name = self.metas[r].short();
            legend.push((
                Mark::ErrBar(col.mix(1.0)),
                format!("{name}: success rate, Wilson 95%"),
            ));
            legend.push((Mark::Box(col.mix(0.25)), format!("{name}: trials per bin")));
        }
        let svg = svg_plot(&id, (520, 350), &legend, 1, |root| {
            let mut chart = ChartBuilder::on(root)
                .caption(format!("Success rate vs {}", p.key), ("sans-serif", 17))
                .margin(10)
                .x_label_area_size(40)
                .y_label_area_size(50)
                .right_y_label_area_size(55)
                .build_cartesian_2d(lo..hi, 0.0f64..105.0)?
                .set_secondary_coord(lo..hi, 0.0f64..(max_n as f64 * 1.25));
            chart
                .configure_mesh()
                .x_desc(p.axis)
                .y_desc("success rate (%)")
                .x_labels(8)
                .x_label_formatter(&|v| tick(*v))
                .y_label_formatter(&|v| tick(*v))
                .light_line_style(RGBColor(240, 240, 240))
                .draw()?;
            chart
                .configure_secondary_axes()
                .y_desc("trials per bin")
                .y_label_formatter(&|v| format!("{:.0}", v))
                .draw()?;
            for (j, &r) in runs.iter().enumerate() {
                let (n, _, _) = &self.data[r].bins[pi];
                let col = run_color(r);
                let w = bw * 0.8 / nr;
                chart.draw_secondary_series(n.iter().enumerate().map(|(b, &c)| {
                    let x = lo + bw * (b as f64 + 0.1) + w * j as f64;
                    Rectangle::new([(x, 0.0), (x + w, c as f64)], col.mix(0.18).filled())
                }))?;
            }
            for (j, &r) in runs.iter().enumerate() {
                let (n, k, _) = &self.data[r].bins[pi];
                let col = run_color(r);
                let off = (j as f64 - (nr - 1.0) / 2.0) * bw * 0.12;
                let pts: Vec<(f64, f64, f64, f64)> = (0..RATE_BINS)
                    .filter(|&b| n[b] > 0)
                    .map(|b| {
                        let w = wilson(k[b], n[b], Z95);
                        (
                            lo + bw * (b as f64 + 0.5) + off,
                            100.0 * w[0],
                            100.0 * k[b] as f64 / n[b] as f64,
                            100.0 * w[1],
                        )
                    })
                    .collect();
                chart.draw_series(pts.iter().map(|&(x, l, m, u)| {
                    ErrorBar::new_vertical(x, l, m, u, col.stroke_width(2), 8)
                }))?;
                chart.draw_series(LineSeries::new(
                    pts.iter().map(|&(x, _, m, _)| (x, m)),
                    col.mix(0.5).stroke_width(1),
                ))?;
                chart.draw_series(
                    pts.iter()
                        .map(|&(x, _, m, _)| Circle::new((x, m), 4, col.filled())),
                )?;
            }
            Ok(())
        })?;
        let mut cap = format!(
            "{}: <code>{}</code>; bins from the {} ({} to {} {}, width {} {}).",
            esc(p.axis),
            esc(p.definition),
            if p.edges_from == "scene" {
                "scene's range"
            } else {
                "data's min/max"
            },
            tick(lo),
            tick(hi),
            esc(p.unit),
            tick(bw),
            esc(p.unit)
        );
        for &r in &runs {
            let outside = self.data[r].bins[pi].2;
            if outside > 0 {
                let _ = write!(
                    cap,
                    " <span class=\"note\">{}: {} trials outside the bins.</span>",
                    esc(&self.metas[r].short()),
                    count(outside)
                );
            }
        }
        Ok((id, svg, cap))
    }

    fn outcome_plot(&self) -> Result<(String, String, String)> {
        let id = "outcomes".to_string();
        let nr = self.metas.len() as f64;
        let max_share = self
            .data
            .iter()
            .flat_map(|d| {
                d.tally
                    .outcomes
                    .values()
                    .map(move |&n| 100.0 * n as f64 / d.rows as f64)
            })
            .fold(0.0f64, f64::max);
        let mut legend: Vec<(Mark, String)> = Vec::new();
        let single = self.metas.len() == 1;
        for (r, (m, d)) in self.metas.iter().zip(self.data).enumerate() {
            if single {
                for o in Outcome::ALL {
                    let n = d.tally.outcomes.get(o.as_str()).copied().unwrap_or(0);
                    legend.push((
                        Mark::Box(outcome_color(o).mix(0.8)),
                        format!(
                            "{}: {} ({})",
                            o.as_str(),
                            count(n),
                            pct(n as f64 / d.rows as f64)
                        ),
                    ));
                }
            } else {
                legend.push((
                    Mark::Box(run_color(r).mix(0.8)),
                    format!("{} ({} trials)", m.short(), count(d.rows)),
                ));
            }
        }
        let svg = svg_plot(
            &id,
            (760, 380),
            &legend,
            if single { 3 } else { 2 },
            |root| {
                let mut chart = ChartBuilder::on(root)
                    .caption("Outcomes", ("sans-serif", 17))
                    .margin(10)
                    .x_label_area_size(40)
                    .y_label_area_size(50)
                    .build_cartesian_2d(-0.5f64..6.5, 0.0f64..(max_share * 1.15).max(1.0))?;
                chart
                    .configure_mesh()
                    .disable_x_mesh()
                    .x_labels(14)
                    .x_label_formatter(&|v| {
                        let i = v.round();
                        if (v - i).abs() < 1e-6 && (0.0..7.0).contains(&i) {
                            Outcome::ALL[i as usize].as_str().to_string()
                        } else {
                            String::new()
                        }
                    })
                    .x_desc("outcome")
                    .y_desc("share of trials (%)")
                    .y_label_formatter(&|v| tick(*v))
                    .draw()?;
                let w = 0.8 / nr;
                for (r, d) in self.data.iter().enumerate() {
                    let col = run_color(r);
                    let bars: Vec<(f64, f64, u64, Outcome)> = Outcome::ALL
                        .iter()
                        .enumerate()
                        .map(|(i, o)| {
                            let n = d.tally.outcomes.get(o.as_str()).copied().unwrap_or(0);
                            let x = i as f64 - 0.4 + w * r as f64;
                            (x, 100.0 * n as f64 / d.rows as f64, n, *o)
                        })
                        .collect();
                    chart.draw_series(bars.iter().map(|&(x, s, _, o)| {
                        let c = if single { outcome_color(o) } else { col };
                        Rectangle::new([(x, 0.0), (x + w * 0.92, s)], c.mix(0.8).filled())
                    }))?;
                    chart.draw_series(bars.iter().map(|&(x, s, n, _)| {
                        Text::new(
                            count(n),
                            (x + w * 0.1, s + max_share * 0.06),
                            ("sans-serif", 11),
                        )
                    }))?;
                }
                Ok(())
            },
        )?;
        let mut cap =
            String::from("Share of trials per outcome; the number over each bar is the count.");
        for (m, d) in self.metas.iter().zip(self.data) {
            let parts: Vec<String> = Outcome::ALL
                .iter()
                .map(|o| {
                    format!(
                        "{} {}",
                        o.as_str(),
                        count(d.tally.outcomes.get(o.as_str()).copied().unwrap_or(0))
                    )
                })
                .collect();
            let _ = write!(cap, "<br/>{}: {}", esc(&m.short()), parts.join(", "));
        }
        Ok((id, svg, cap))
    }

    fn candidate_plot(&self) -> Result<(String, String, String)> {
        let id = "candidates".to_string();
        let ncand = self
            .metas
            .iter()
            .map(|m| m.scene.candidates())
            .max()
            .unwrap_or(17) as i32;
        let max_n = self
            .data
            .iter()
            .flat_map(|d| d.tally.candidate_histogram.values().copied())
            .max()
            .unwrap_or(1)
            .max(1);
        let sc = &self.metas[0].scene;
        let kind_color = |c: i32| -> RGBColor {
            if c < 0 {
                RGBColor(127, 127, 127)
            } else if c == 0 {
                RGBColor(31, 119, 180)
            } else if (c as usize) <= sc.angle_count {
                RGBColor(255, 127, 14)
            } else {
                RGBColor(148, 103, 189)
            }
        };
        let nr = self.metas.len() as f64;
        let single = self.metas.len() == 1;
        let mut legend: Vec<(Mark, String)> = Vec::new();
        if single {
            legend.push((
                Mark::Box(kind_color(-1).mix(0.8)),
                "none: no candidate accepted".into(),
            ));
            legend.push((
                Mark::Box(kind_color(0).mix(0.8)),
                "0: primary (θ_min, standoff)".into(),
            ));
            legend.push((
                Mark::Box(kind_color(1).mix(0.8)),
                format!("1–{}: angles θ_min + k·step", sc.angle_count),
            ));
            legend.push((
                Mark::Box(kind_color(sc.angle_count as i32 + 1).mix(0.8)),
                format!(
                    "{}–{}: radii at θ_min",
                    sc.angle_count + 1,
                    sc.angle_count + sc.radii
                ),
            ));
        } else {
            for (r, (m, d)) in self.metas.iter().zip(self.data).enumerate() {
                legend.push((
                    Mark::Box(run_color(r).mix(0.8)),
                    format!("{} ({} trials)", m.short(), count(d.rows)),
                ));
            }
        }
        let svg = svg_plot(&id, (620, 360), &legend, 2, |root| {
            let mut chart = ChartBuilder::on(root)
                .caption("Accepted candidate", ("sans-serif", 17))
                .margin(10)
                .x_label_area_size(40)
                .y_label_area_size(60)
                .build_cartesian_2d(-1.5f64..(ncand as f64 - 0.5), 0.0f64..(max_n as f64 * 1.15))?;
            chart
                .configure_mesh()
                .disable_x_mesh()
                .x_labels(2 * (ncand as usize + 1))
                .x_label_formatter(&|v| {
                    let i = v.round();
                    if (v - i).abs() > 1e-6 {
                        String::new()
                    } else if i < 0.0 {
                        "none".into()
                    } else {
                        format!("{i:.0}")
                    }
                })
                .x_desc("candidate index (none = no candidate accepted)")
                .y_desc("trials")
                .y_label_formatter(&|v| format!("{v:.0}"))
                .draw()?;
            let w = 0.8 / nr;
            for (r, d) in self.data.iter().enumerate() {
                let col = run_color(r);
                let bars: Vec<(f64, u64, i32)> = d
                    .tally
                    .candidate_histogram
                    .iter()
                    .map(|(&c, &n)| (c as f64 - 0.4 + w * r as f64, n, c))
                    .collect();
                chart.draw_series(bars.iter().map(|&(x, n, c)| {
                    let colr = if single { kind_color(c) } else { col };
                    Rectangle::new([(x, 0.0), (x + w * 0.92, n as f64)], colr.mix(0.8).filled())
                }))?;
            }
            Ok(())
        })?;
        let mut cap = String::from("Trials per accepted candidate.");
        for (m, d) in self.metas.iter().zip(self.data) {
            let parts: Vec<String> = d
                .tally
                .candidate_histogram
                .iter()
                .filter(|(_, n)| **n > 0)
                .map(|(c, n)| {
                    if *c < 0 {
                        format!("none {}", count(*n))
                    } else {
                        format!("{c}: {}", count(*n))
                    }
                })
                .collect();
            let _ = write!(cap, "<br/>{}: {}", esc(&m.short()), parts.join(", "));
        }
        Ok((id, svg, cap))
    }

    fn rejection_plot(&self) -> Result<(String, String, String)> {
        let id = "rejections".to_string();
        let reasons: Vec<String> = {
            let mut v: Vec<String> = Vec::new();
            for d in self.data {
                for k in d.tally.rejections.keys() {
                    if !v.contains(k) {
                        v.push(k.clone());
                    }
                }
            }
            // Check order: ik, limits, table, cylinder, self, then anything else.
            let order = ["ik", "limits", "table", "cylinder", "self"];
            v.sort_by_key(|k| order.iter().position(|o| o == k).unwrap_or(order.len()));
            v
        };
        let nreason = reasons.len().max(1);
        let max_n = self
            .data
            .iter()
            .flat_map(|d| d.tally.rejections.values().copied())
            .max()
            .unwrap_or(1)
            .max(1);
        let nr = self.metas.len() as f64;
        let reasons_f = reasons.clone();
        let legend: Vec<(Mark, String)> = self
            .metas
            .iter()
            .zip(self.data)
            .enumerate()
            .map(|(r, (m, d))| {
                (
                    Mark::Box(run_color(r).mix(0.8)),
                    format!(
                        "{}: candidates rejected ({} trials)",
                        m.short(),
                        count(d.rows)
                    ),
                )
            })
            .collect();
        let svg = svg_plot(&id, (520, 350), &legend, 1, |root| {
            let mut chart = ChartBuilder::on(root)
                .caption("Why candidates were rejected", ("sans-serif", 17))
                .margin(10)
                .x_label_area_size(40)
                .y_label_area_size(70)
                .build_cartesian_2d(
                    -0.5f64..(nreason as f64 - 0.5),
                    0.0f64..(max_n as f64 * 1.2),
                )?;
            chart
                .configure_mesh()
                .disable_x_mesh()
                .x_labels(2 * nreason + 2)
                .x_label_formatter(&|v| {
                    let i = v.round();
                    if (v - i).abs() < 1e-6 && i >= 0.0 && (i as usize) < reasons_f.len() {
                        reasons_f[i as usize].clone()
                    } else {
                        String::new()
                    }
                })
                .x_desc("rejection reason (check order)")
                .y_desc("candidates rejected")
                .y_label_formatter(&|v| format!("{v:.0}"))
                .draw()?;
            let w = 0.8 / nr;
            for (r, d) in self.data.iter().enumerate() {
                let col = run_color(r);
                let bars: Vec<(f64, u64)> = reasons
                    .iter()
                    .enumerate()
                    .map(|(i, k)| {
                        (
                            i as f64 - 0.4 + w * r as f64,
                            d.tally.rejections.get(k).copied().unwrap_or(0),
                        )
                    })
                    .collect();
                chart.draw_series(bars.iter().map(|&(x, n)| {
                    Rectangle::new([(x, 0.0), (x + w * 0.92, n as f64)], col.mix(0.8).filled())
                }))?;
                chart.draw_series(bars.iter().map(|&(x, n)| {
                    Text::new(
                        count(n),
                        (x + w * 0.05, n as f64 + max_n as f64 * 0.07),
                        ("sans-serif", 11),
                    )
                }))?;
            }
            Ok(())
        })?;
        let mut cap = String::from(
            "Sum of the reject_* columns: ik = IK did not converge, limits = converged only outside the joint limits, table / cylinder / self = clearance below the margin.",
        );
        for (m, d) in self.metas.iter().zip(self.data) {
            let tried: u64 = d.tally.rejections.values().sum();
            let _ = write!(
                cap,
                "<br/>{}: {} rejections in {} trials ({:.2} per trial).",
                esc(&m.short()),
                count(tried),
                count(d.rows),
                tried as f64 / d.rows as f64
            );
        }
        Ok((id, svg, cap))
    }

    fn measure_plot(&self, mi: usize) -> Result<(String, String, String)> {
        let (name, unit) = MEASURES[mi];
        let id = format!("measure-{name}");
        let thr_of = |m: &RunMeta| {
            let t = m.scene.thresholds;
            match mi {
                0 => ("reach_pos", t.reach_pos),
                1 => ("knock_shift", t.knock_shift),
                2 => ("knock_tilt_deg", t.knock_tilt_deg),
                _ => ("lift_min", t.lift_min),
            }
        };
        let dyn_runs: Vec<usize> = (0..self.metas.len())
            .filter(|&r| self.metas[r].dynamic())
            .collect();
        let mut thresholds: Vec<(String, f64)> = Vec::new();
        for &r in &dyn_runs {
            let t = thr_of(&self.metas[r]);
            if !thresholds.iter().any(|(_, v)| *v == t.1) {
                thresholds.push((t.0.to_string(), t.1));
            }
        }
        // Range over all runs' values and the thresholds; log scale for wide positive spreads.
        let mut vmin = f64::INFINITY;
        let mut vmax = f64::NEG_INFINITY;
        let mut pos_min = f64::INFINITY;
        for &r in &dyn_runs {
            for &v in self.data[r].measures[mi].items() {
                vmin = vmin.min(v);
                vmax = vmax.max(v);
                if v > 0.0 {
                    pos_min = pos_min.min(v);
                }
            }
        }
        for (_, t) in &thresholds {
            vmin = vmin.min(*t);
            vmax = vmax.max(*t);
            if *t > 0.0 {
                pos_min = pos_min.min(*t);
            }
        }
        let any = vmin.is_finite();
        let log = any && vmin > 0.0 && vmax / pos_min > 200.0;
        let tf = |v: f64| if log { v.max(pos_min).log10() } else { v };
        let (mut lo, mut hi) = if any {
            (tf(vmin), tf(vmax))
        } else {
            (0.0, 1.0)
        };
        if log {
            lo = lo.floor();
            hi = (hi + 0.1).ceil();
        } else {
            let pad = (hi - lo).abs().max(1e-9) * 0.05;
            lo -= pad;
            hi += pad;
        }
        if hi <= lo {
            hi = lo + 1.0;
        }
        let bw = (hi - lo) / MEASURE_BINS as f64;
        let mut hists: Vec<(usize, Vec<f64>, u64, bool)> = Vec::new();
        for &r in &dyn_runs {
            let s = &self.data[r].measures[mi];
            let mut h = vec![0.0f64; MEASURE_BINS];
            let mut kept = 0u64;
            for &v in s.items() {
                if let Some(b) = bin_index(tf(v), lo, hi, MEASURE_BINS) {
                    h[b] += 1.0;
                    kept += 1;
                }
            }
            let total = self.data[r].measure_counts[mi];
            let sampled = s.sampled();
            if sampled && kept > 0 {
                let scale = total as f64 / s.heap.len() as f64;
                h.iter_mut().for_each(|x| *x *= scale);
            }
            hists.push((r, h, total, sampled));
        }
        let ymax = hists
            .iter()
            .flat_map(|(_, h, _, _)| h.iter().copied())
            .fold(0.0f64, f64::max)
            .max(1.0);
        let xdesc = if log {
            format!("{name} ({unit}), log scale")
        } else {
            format!("{name} ({unit})")
        };
        let nh = hists.len().max(1);
        let fill_of = |r: usize| {
            if nh == 1 {
                run_color(r).mix(0.6)
            } else {
                run_color(r).mix(0.3)
            }
        };
        let mut legend: Vec<(Mark, String)> = hists
            .iter()
            .map(|(r, _, total, _)| {
                (
                    Mark::Box(fill_of(*r)),
                    format!(
                        "{}: trials per bin ({} values)",
                        self.metas[*r].short(),
                        count(*total)
                    ),
                )
            })
            .collect();
        for (tname, t) in &thresholds {
            legend.push((
                Mark::Line(RED.mix(1.0)),
                format!("SPEC threshold {tname} = {} {unit}", tick(*t)),
            ));
        }
        let svg = svg_plot(&id, (520, 350), &legend, 1, |root| {
            let mut chart = ChartBuilder::on(root)
                .caption(format!("Distribution of {name}"), ("sans-serif", 17))
                .margin(10)
                .x_label_area_size(40)
                .y_label_area_size(55)
                .build_cartesian_2d(lo..hi, 0.0f64..ymax * 1.15)?;
            chart
                .configure_mesh()
                .x_desc(xdesc.as_str())
                .y_desc("trials")
                .x_labels(8)
                .x_label_formatter(&|v| {
                    if log {
                        let p = 10f64.powf(*v);
                        if (*v - v.round()).abs() < 1e-6 {
                            format!("1e{:.0}", v)
                        } else {
                            format!("{p:.0e}")
                        }
                    } else {
                        tick(*v)
                    }
                })
                .y_label_formatter(&|v| format!("{v:.0}"))
                .light_line_style(RGBColor(240, 240, 240))
                .draw()?;
            for (r, h, _, _) in &hists {
                let col = run_color(*r);
                let fill = fill_of(*r);
                chart.draw_series(h.iter().enumerate().filter(|(_, c)| **c > 0.0).map(
                    |(b, &c)| {
                        let x0 = lo + bw * b as f64;
                        Rectangle::new([(x0, 0.0), (x0 + bw, c)], fill.filled())
                    },
                ))?;
                if nh > 1 {
                    let mut step = vec![(lo, 0.0)];
                    for (b, &c) in h.iter().enumerate() {
                        let x0 = lo + bw * b as f64;
                        step.push((x0, c));
                        step.push((x0 + bw, c));
                    }
                    step.push((hi, 0.0));
                    chart.draw_series(std::iter::once(PathElement::new(
                        step,
                        col.stroke_width(2),
                    )))?;
                }
            }
            for (_, t) in &thresholds {
                let x = tf(*t);
                chart.draw_series(std::iter::once(PathElement::new(
                    vec![(x, 0.0), (x, ymax * 1.15)],
                    RED.stroke_width(2),
                )))?;
            }
            Ok(())
        })?;
        let what = match mi {
            0 => "TCP distance from the pre-grasp pose at the end of the pre-grasp move; above reach_pos the trial is <i>unreached</i>.",
            1 => "Cylinder centroid shift before the fingers close; above knock_shift the trial is <i>knocked</i>.",
            2 => "Cylinder axis tilt before the fingers close; above knock_tilt_deg the trial is <i>knocked</i>.",
            _ => "Cylinder centroid rise at the end of the hold; below lift_min the trial is <i>dropped</i> (held free-axis cylinders are not lifted).",
        };
        let mut cap = what.to_string();
        for (r, _, total, sampled) in &hists {
            let m = &self.metas[*r];
            let (_, t) = thr_of(m);
            let beyond = self.data[*r].measures[mi]
                .items()
                .filter(|&&v| if mi == 3 { v < t } else { v > t })
                .count();
            let kept = self.data[*r].measures[mi].heap.len();
            let _ = write!(
                cap,
                "<br/>{}: {} trials with a value, {} {} {} {}{}.",
                esc(&m.short()),
                count(*total),
                if *sampled {
                    format!("about {:.1}%", 100.0 * beyond as f64 / kept.max(1) as f64)
                } else {
                    count(beyond as u64)
                },
                if mi == 3 { "below" } else { "above" },
                tick(t),
                unit,
                if *sampled {
                    format!(
                        " <span class=\"note\">(histogram of a sample of {} values, scaled to all)</span>",
                        count(kept as u64)
                    )
                } else {
                    String::new()
                }
            );
        }
        if log {
            cap.push_str(" Values ≤ 0 are counted in the first bin.");
        }
        Ok((id, svg, cap))
    }

    fn worst_tables(&self, h: &mut String) {
        h.push_str("<h2>Worst trials</h2>\n<p>Up to 20 trials per run, failures first (unstable, dropped, missed, knocked, unreached, no_candidate, then successes), the worst of each outcome first (least lifted, fewest contacts, largest shift, largest reach error). Each can be re-run with its <code>replay</code> command.</p>\n");
        for (m, d) in self.metas.iter().zip(self.data) {
            if self.metas.len() > 1 {
                let _ = writeln!(h, "<h3>{}</h3>", esc(&m.title()));
            }
            h.push_str("<table>\n<tr><th>trial</th><th>outcome</th><th>x, y (m)</th><th>ρ (m)</th><th>φ (°)</th><th>radius (m)</th><th>height (m)</th><th>mass (kg)</th><th>candidate</th><th>tried</th><th>measured</th><th>replay</th></tr>\n");
            let dir = shell_quote(&m.dir.display().to_string());
            for w in &d.worst {
                let col = outcome_color(w.outcome);
                let _ = writeln!(
                    h,
                    "<tr><td class=\"num\">{}</td><td><span style=\"color:rgb({},{},{})\">●</span> {}</td><td class=\"num\" style=\"white-space:nowrap\">{}, {}</td><td class=\"num\">{}</td><td class=\"num\">{:.1}</td><td class=\"num\">{}</td><td class=\"num\">{}</td><td class=\"num\">{}</td><td class=\"num\">{}</td><td class=\"num\">{}</td><td>{}</td><td><code class=\"cmd\">grasp-harness replay --run {} --trial {}</code></td></tr>",
                    w.trial,
                    col.0,
                    col.1,
                    col.2,
                    w.outcome.as_str(),
                    sig(w.x),
                    sig(w.y),
                    sig(w.x.hypot(w.y)),
                    w.y.atan2(w.x).to_degrees(),
                    sig(w.radius),
                    sig(w.height),
                    sig(w.mass),
                    if w.candidate < 0 {
                        "none".to_string()
                    } else {
                        w.candidate.to_string()
                    },
                    w.tried,
                    esc(&w.detail),
                    esc(&dir),
                    w.trial
                );
            }
            h.push_str("</table>\n");
        }
    }
}

/// The `width` attribute of an SVG's root element (pixels).
fn svg_width(svg: &str) -> u32 {
    svg.find("width=\"")
        .and_then(|i| {
            let rest = &svg[i + 7..];
            rest[..rest.find('"')?].parse().ok()
        })
        .unwrap_or(600)
}

/// Quotes a path for a POSIX shell when it needs it.
fn shell_quote(s: &str) -> String {
    if !s.is_empty()
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || "/._-+=:,@".contains(c))
    {
        s.to_string()
    } else {
        format!("'{}'", s.replace('\'', "'\\''"))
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
    fn bins_close_the_last_edge() {
        assert_eq!(bin_index(0.0, 0.0, 1.0, 10), Some(0));
        assert_eq!(bin_index(1.0, 0.0, 1.0, 10), Some(9));
        assert_eq!(bin_index(0.55, 0.0, 1.0, 10), Some(5));
        assert_eq!(bin_index(1.1, 0.0, 1.0, 10), None);
        assert_eq!(bin_index(f64::NAN, 0.0, 1.0, 10), None);
    }

    #[test]
    fn overrides_change_the_ranges() {
        let text =
            "[cylinder]\ndistance = { min = 0.35, max = 0.65 }\n[outcome]\nlift_min = 0.08\n";
        let s = SceneInfo::parse(
            text,
            &[
                "cylinder.distance.max=0.7".into(),
                "outcome.lift_min=0.05".into(),
            ],
        );
        assert_eq!(s.ranges["distance"], (0.35, 0.7));
        assert_eq!(s.thresholds.lift_min, 0.05);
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
