//! The run summary (`summary.json`): outcome, candidate and rejection counts folded
//! incrementally from trial records (memory does not grow with the number of trials), and
//! the terminal rendering.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::analysis::stats::{wilson, Z95};
use crate::grasp::acceptance::Rejection;
use crate::outcome::Outcome;
use crate::run::culprit;
use crate::run::record::TrialRecord;

/// The harness version recorded in every output file.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

/// The category of an `unstable_reason`, for the summary: what kind of blow-up it was.
pub fn unstable_category(reason: &str) -> &'static str {
    if reason.starts_with("panic") {
        "panic"
    } else if reason.starts_with("bad input") {
        "bad_input"
    } else if reason.contains("non-finite") {
        "non_finite"
    } else if reason.contains("quarantined") {
        "quarantined"
    } else if reason.contains("angular speed") {
        "angular_speed"
    } else if reason.contains("speed") {
        "speed"
    } else if reason.contains("from the origin") {
        "left_world"
    } else {
        "other"
    }
}

/// Counts folded from trial records, in any order of arrival.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Tally {
    /// Trials counted.
    pub trials: u64,
    /// Trials per outcome (every outcome listed).
    pub outcomes: BTreeMap<String, u64>,
    /// Accepted candidate index → trials ("-1" for none).
    pub candidate_histogram: BTreeMap<i32, u64>,
    /// Rejection reason → candidates rejected for it.
    pub rejections: BTreeMap<String, u64>,
    /// Unstable reasons → trials (first word of the reason).
    #[serde(default)]
    pub unstable_reasons: BTreeMap<String, u64>,
    /// Successes whose grasp was tugged (`[robustness]` on, a tug planned).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub robust_tested: u64,
    /// ... and still held after every tug: the robust successes.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub robust_held: u64,
    /// Tugged successes with at least one planned tug the arm could not do
    /// (`robust_not_done` > 0): their `robust_held` covers only the tugs that ran.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub robust_partial: u64,
    /// Failed trials by the two words that name their culprit (`table: panda_hand`).
    #[serde(default)]
    pub culprits: BTreeMap<String, u64>,
    /// Rejected candidates by culprit (from the `rejected_by` column).
    #[serde(default)]
    pub rejection_culprits: BTreeMap<String, u64>,
}

fn is_zero(n: &u64) -> bool {
    *n == 0
}

impl Tally {
    /// An empty tally with every outcome, candidate index (−1..=16 for the default sweep)
    /// and rejection reason present at zero.
    pub fn new(candidates: usize) -> Self {
        let mut t = Tally::default();
        for o in Outcome::ALL {
            t.outcomes.insert(o.as_str().to_string(), 0);
        }
        for i in -1..candidates as i32 {
            t.candidate_histogram.insert(i, 0);
        }
        for r in Rejection::ALL {
            t.rejections.insert(r.as_str().to_string(), 0);
        }
        t
    }

    /// Adds one record.
    pub fn add(&mut self, r: &TrialRecord) {
        self.trials += 1;
        *self
            .outcomes
            .entry(r.outcome.as_str().to_string())
            .or_default() += 1;
        *self.candidate_histogram.entry(r.candidate).or_default() += 1;
        for (name, n) in [
            ("ik", r.reject_ik),
            ("limits", r.reject_limits),
            ("table", r.reject_table),
            ("cylinder", r.reject_cylinder),
            ("self", r.reject_self),
        ] {
            *self.rejections.entry(name.to_string()).or_default() += n as u64;
        }
        if let Some(held) = r.dynamic.robust_held {
            self.robust_tested += 1;
            self.robust_held += held as u64;
            self.robust_partial += (r.dynamic.robust_not_done.unwrap_or(0) > 0) as u64;
        }
        if let Some(reason) = &r.unstable_reason {
            *self
                .unstable_reasons
                .entry(unstable_category(reason).to_string())
                .or_default() += 1;
        }
        if let Some(c) = &r.culprit {
            *self.culprits.entry(culprit::key(c)).or_default() += 1;
        }
        for (k, n) in r
            .rejected_by
            .iter()
            .flat_map(|c| culprit::parse_rejected_by(c))
        {
            *self.rejection_culprits.entry(k.to_string()).or_default() += n;
        }
    }

    /// Adds another tally (shard merge).
    pub fn merge(&mut self, other: &Tally) {
        self.trials += other.trials;
        for (k, v) in &other.outcomes {
            *self.outcomes.entry(k.clone()).or_default() += v;
        }
        for (k, v) in &other.candidate_histogram {
            *self.candidate_histogram.entry(*k).or_default() += v;
        }
        for (k, v) in &other.rejections {
            *self.rejections.entry(k.clone()).or_default() += v;
        }
        for (mine, theirs) in [
            (&mut self.unstable_reasons, &other.unstable_reasons),
            (&mut self.culprits, &other.culprits),
            (&mut self.rejection_culprits, &other.rejection_culprits),
        ] {
            for (k, v) in theirs {
                *mine.entry(k.clone()).or_default() += v;
            }
        }
        self.robust_tested += other.robust_tested;
        self.robust_held += other.robust_held;
        self.robust_partial += other.robust_partial;
    }

    /// Successful trials.
    pub fn successes(&self) -> u64 {
        self.outcomes.get("success").copied().unwrap_or(0)
    }
}

/// `summary.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// Harness version that wrote it.
    pub harness_version: String,
    /// Scene name.
    pub scene: String,
    /// Scene file as given.
    pub scene_file: String,
    /// `dynamic` or `kinematic`.
    pub mode: String,
    /// Run seed.
    pub seed: u64,
    /// Trials in the run (all shards).
    pub trials_requested: u64,
    /// Shard `I/N`, if this is one.
    pub shard: Option<String>,
    /// Trials completed and written.
    pub trials: u64,
    /// Successful trials.
    pub successes: u64,
    /// successes / trials.
    pub success_rate: f64,
    /// Wilson 95% interval of the success rate.
    pub wilson95: [f64; 2],
    /// True when every requested trial (of this shard) was written.
    pub complete: bool,
    /// Outcome counts, all listed.
    pub outcomes: BTreeMap<String, u64>,
    /// Accepted candidate → trials ("-1" for none).
    pub candidate_histogram: BTreeMap<i32, u64>,
    /// Rejection reason → count.
    pub rejections: BTreeMap<String, u64>,
    /// Unstable reason → count.
    pub unstable_reasons: BTreeMap<String, u64>,
    /// Successes that were tugged (`[robustness]` on); absent when none.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub robust_tested: u64,
    /// Tugged successes still held after every tug: the robust successes.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub robust_held: u64,
    /// Tugged successes with a planned tug the arm could not do; absent when none.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub robust_partial: u64,
    /// Failed trials by culprit (the first two words of the `culprit` column).
    #[serde(default)]
    pub culprits: BTreeMap<String, u64>,
    /// Rejected candidates by culprit (summed from the `rejected_by` column).
    #[serde(default)]
    pub rejection_culprits: BTreeMap<String, u64>,
    /// `--set` overrides applied.
    pub overrides: Vec<String>,
    /// Threads used (not part of the result).
    pub threads: usize,
    /// Wall-clock seconds of this process's work (not part of the result).
    pub wall_seconds: f64,
    /// Trials per wall-clock second (not part of the result).
    pub trials_per_second: f64,
}

impl Summary {
    /// Fills the derived numbers from a tally.
    pub fn set_tally(&mut self, t: &Tally) {
        self.trials = t.trials;
        self.successes = t.successes();
        self.success_rate = if t.trials == 0 {
            0.0
        } else {
            self.successes as f64 / t.trials as f64
        };
        self.wilson95 = wilson(self.successes, t.trials, Z95);
        self.outcomes = t.outcomes.clone();
        self.candidate_histogram = t.candidate_histogram.clone();
        self.rejections = t.rejections.clone();
        self.unstable_reasons = t.unstable_reasons.clone();
        self.robust_tested = t.robust_tested;
        self.robust_held = t.robust_held;
        self.robust_partial = t.robust_partial;
        self.culprits = t.culprits.clone();
        self.rejection_culprits = t.rejection_culprits.clone();
    }

    /// Sets the wall-clock seconds and the rate of `trials_run` trials over them (0 when no
    /// time passed).
    pub fn set_timing(&mut self, wall_seconds: f64, trials_run: u64) {
        self.wall_seconds = wall_seconds;
        self.trials_per_second = if wall_seconds > 0.0 {
            trials_run as f64 / wall_seconds
        } else {
            0.0
        };
    }

    /// The tally these counts came from.
    pub fn tally(&self) -> Tally {
        Tally {
            trials: self.trials,
            outcomes: self.outcomes.clone(),
            candidate_histogram: self.candidate_histogram.clone(),
            rejections: self.rejections.clone(),
            unstable_reasons: self.unstable_reasons.clone(),
            robust_tested: self.robust_tested,
            robust_held: self.robust_held,
            robust_partial: self.robust_partial,
            culprits: self.culprits.clone(),
            rejection_culprits: self.rejection_culprits.clone(),
        }
    }

    /// The robust-success line (empty when nothing was tugged).
    fn robust_line(&self) -> String {
        if self.robust_tested == 0 {
            return String::new();
        }
        let pct = |x: f64| format!("{:.1}%", 100.0 * x);
        let w = wilson(self.robust_held, self.trials, Z95);
        let rate = self.robust_held as f64 / self.trials.max(1) as f64;
        let partial = match self.robust_partial {
            0 => String::new(),
            n => format!(" ({n} with tugs the arm could not do: robust_not_done)"),
        };
        format!(
            "robust success: {} / {} = {}  (95% Wilson interval {} – {}); {} of {} tugged successes still held{}\n",
            self.robust_held,
            self.trials,
            pct(rate),
            pct(w[0]),
            pct(w[1]),
            self.robust_held,
            self.robust_tested,
            partial,
        )
    }

    /// A human-readable summary for the terminal.
    pub fn human(&self) -> String {
        let mut s = String::new();
        let pct = |x: f64| format!("{:.1}%", 100.0 * x);
        s.push_str(&format!(
            "grasp-harness {} | scene {} | mode {} | seed {}{}\n",
            self.harness_version,
            self.scene,
            self.mode,
            self.seed,
            self.shard
                .as_ref()
                .map(|x| format!(" | shard {x}"))
                .unwrap_or_default()
        ));
        if !self.overrides.is_empty() {
            s.push_str(&format!("overrides: {}\n", self.overrides.join(", ")));
        }
        s.push_str(&format!(
            "success: {} / {} = {}  (95% Wilson interval {} – {}){}\n",
            self.successes,
            self.trials,
            pct(self.success_rate),
            pct(self.wilson95[0]),
            pct(self.wilson95[1]),
            if self.complete { "" } else { "  [INCOMPLETE]" }
        ));
        s.push_str(&self.robust_line());
        s.push_str("outcomes:\n");
        for o in Outcome::ALL {
            let n = self.outcomes.get(o.as_str()).copied().unwrap_or(0);
            let share = if self.trials == 0 {
                0.0
            } else {
                n as f64 / self.trials as f64
            };
            s.push_str(&format!(
                "  {:<13} {:>8}  {:>6}\n",
                o.as_str(),
                n,
                pct(share)
            ));
        }
        s.push_str("candidate used (index: trials):\n  ");
        let hist: Vec<String> = self
            .candidate_histogram
            .iter()
            .filter(|(_, n)| **n > 0)
            .map(|(k, n)| {
                if *k < 0 {
                    format!("none: {n}")
                } else {
                    format!("{k}: {n}")
                }
            })
            .collect();
        s.push_str(&hist.join(", "));
        s.push('\n');
        s.push_str("candidate rejections: ");
        let rej: Vec<String> = self
            .rejections
            .iter()
            .map(|(k, n)| format!("{k} {n}"))
            .collect();
        s.push_str(&rej.join(", "));
        s.push('\n');
        s.push_str(&most_frequent("failed trials by culprit", &self.culprits));
        s.push_str(&most_frequent(
            "rejections by culprit",
            &self.rejection_culprits,
        ));
        if !self.unstable_reasons.is_empty() {
            let u: Vec<String> = self
                .unstable_reasons
                .iter()
                .map(|(k, n)| format!("{k} {n}"))
                .collect();
            s.push_str(&format!("unstable reasons: {}\n", u.join(", ")));
        }
        s.push_str(&format!(
            "{:.1} trials/s on {} thread(s), {:.1} s\n",
            self.trials_per_second, self.threads, self.wall_seconds
        ));
        s
    }
}

/// How many culprits the terminal summary lists before "N more".
const CULPRITS_SHOWN: usize = 6;

/// The entries of `counts`, most frequent first (ties by name).
pub fn by_frequency(counts: &BTreeMap<String, u64>) -> Vec<(&String, &u64)> {
    let mut v: Vec<(&String, &u64)> = counts.iter().collect();
    v.sort_by(|a, b| b.1.cmp(a.1).then(a.0.cmp(b.0)));
    v
}

/// `title: a 12, b 3, ... (N more)`, most frequent first (ties by name); empty for none.
fn most_frequent(title: &str, counts: &BTreeMap<String, u64>) -> String {
    if counts.is_empty() {
        return String::new();
    }
    let v = by_frequency(counts);
    let shown: Vec<String> = v
        .iter()
        .take(CULPRITS_SHOWN)
        .map(|(k, n)| format!("{k} {n}"))
        .collect();
    let more = v.len().saturating_sub(CULPRITS_SHOWN);
    let tail = if more > 0 {
        format!(" ({more} more in summary.json)")
    } else {
        String::new()
    };
    format!("{title}: {}{tail}\n", shown.join(", "))
}
