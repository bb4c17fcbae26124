//! The gate's rule on paired trials, with the reasons, the trials that changed and the
//! outcomes whose share grew.
//!
//! Trial k of the baseline and of the new run started from the same trial RNG (same seed),
//! so they are compared pair by pair: b trials went success → failure, c went failure →
//! success. **Regression iff** the one-sided exact McNemar p = P[Bin(b + c, ½) ≥ b] is < α
//! ([`mcnemar_one_sided`]; with `--sequential`, iff b reached the design's boundary at a
//! look, [`crate::analysis::gate::sequential`]), **or** a floor `min_rate` is given and the
//! new success rate of the trials judged is below it. Both comparisons are strict. A change
//! that flips a few trials both ways (another CPU, a reordered float operation) has b ≈ c
//! and passes.

use std::collections::BTreeMap;

use serde::Serialize;

use crate::analysis::format::{p_value as fmt_p, pct};
use crate::analysis::gate::baseline::outcome_counts;
use crate::analysis::gate::error::{invalid, GateError};
use crate::analysis::gate::power::{Model, Test};
use crate::analysis::gate::sequential::{Look, Step};
use crate::analysis::stats::{discordant_pairs, mcnemar_one_sided, rate};
use crate::outcome::Outcome;

/// Default significance level of the one-sided test.
pub const DEFAULT_ALPHA: f64 = 0.01;
/// The background flip rate (each way) of the second minimal drop the report quotes.
pub const NOISY: f64 = 0.01;

/// One trial whose success changed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct Flip {
    /// Trial index.
    pub trial: u64,
    /// Its outcome in the baseline.
    pub from: Outcome,
    /// Its outcome now.
    pub to: Outcome,
}

/// The same trials in the baseline and in the new run, pair by pair.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Pairs {
    /// Trials compared (trials 0 … trials − 1).
    pub trials: u64,
    /// Successes of the baseline among them.
    pub base_successes: u64,
    /// Successes of the new run.
    pub new_successes: u64,
    /// b: success → failure.
    pub b: u64,
    /// c: failure → success.
    pub c: u64,
    /// The b trials, in trial order.
    pub lost: Vec<Flip>,
    /// The c trials, in trial order.
    pub gained: Vec<Flip>,
    /// Baseline trials per outcome, every outcome listed.
    pub base_outcomes: BTreeMap<String, u64>,
    /// New trials per outcome, every outcome listed.
    pub new_outcomes: BTreeMap<String, u64>,
}

impl Pairs {
    /// Pairs trial i of `base` with trial i of `new` for the trials `new` holds (`base`
    /// holds at least as many).
    pub fn of(base: &[Outcome], new: &[Outcome]) -> Pairs {
        let base = &base[..new.len()];
        let ok = |o: &Outcome| *o == Outcome::Success;
        let (b, c) = discordant_pairs(base.iter().map(ok).zip(new.iter().map(ok)));
        let flips = |from_success: bool| -> Vec<Flip> {
            (0u64..)
                .zip(base.iter().zip(new))
                .filter(|(_, (x, y))| ok(x) == from_success && ok(y) != from_success)
                .map(|(trial, (&from, &to))| Flip { trial, from, to })
                .collect()
        };
        Pairs {
            trials: new.len() as u64,
            base_successes: base.iter().filter(|o| ok(o)).count() as u64,
            new_successes: new.iter().filter(|o| ok(o)).count() as u64,
            b,
            c,
            lost: flips(true),
            gained: flips(false),
            base_outcomes: outcome_counts(base),
            new_outcomes: outcome_counts(new),
        }
    }
}

/// The smallest drops the gate catches with 80% power (exact, [`Model::minimal_drop`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Sensitivity {
    /// Trials of the full design (the baseline entry's).
    pub trials: u64,
    /// Baseline successes among them.
    pub successes: u64,
    /// For a change that only loses trials (share of trials; `None`: none caught).
    pub drop: Option<f64>,
    /// With [`NOISY`] of the trials also flipping each way.
    pub drop_noisy: Option<f64>,
}

impl Sensitivity {
    /// The paired test's sensitivity for `successes` of `trials` at `alpha`.
    pub fn of(successes: u64, trials: u64, alpha: f64) -> Sensitivity {
        let at = |noise| Model::new(successes, trials, noise, alpha).minimal_drop(Test::McNemar);
        Sensitivity {
            trials,
            successes,
            drop: at(0.0),
            drop_noisy: at(NOISY),
        }
    }
}

/// The gate's decision on one baseline entry and the numbers behind it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Verdict {
    /// `scene/mode` of the baseline entry.
    pub entry: String,
    /// True iff the paired test (or the sequential boundary) fails, or the rate is below
    /// the floor.
    pub regression: bool,
    /// The pairs judged.
    pub pairs: Pairs,
    /// One-sided exact McNemar p-value of the pairs judged.
    pub p_value: f64,
    /// Significance level.
    pub alpha: f64,
    /// Absolute floor on the new rate, if any.
    pub min_rate: Option<f64>,
    /// What the full design can see.
    pub sensitivity: Sensitivity,
    /// With `--sequential`: the look it stopped at.
    pub sequential: Option<Look>,
    /// Why: for a regression, each rule it broke; for a pass, why each rule held.
    pub reasons: Vec<String>,
    /// Non-success outcomes whose share grew, largest growth first:
    /// `"dropped: 0 → 13 (0.0% → 6.5%)"`.
    pub outcome_changes: Vec<String>,
}

/// Checks a significance level: `0 < alpha < 1` (so finite). The error says what was expected.
pub fn check_alpha(alpha: f64) -> Result<(), String> {
    if alpha > 0.0 && alpha < 1.0 {
        Ok(())
    } else {
        Err(format!("must be in (0, 1), got {alpha}"))
    }
}

/// Checks a floor on the success rate: `0 ≤ min_rate ≤ 1`. The error says what was expected.
pub fn check_min_rate(min_rate: f64) -> Result<(), String> {
    if (0.0..=1.0).contains(&min_rate) {
        Ok(())
    } else {
        Err(format!("must be in [0, 1], got {min_rate}"))
    }
}

/// What a verdict is asked to judge.
pub struct Judge<'a> {
    /// `scene/mode` of the entry.
    pub entry: String,
    /// The baseline's outcomes, trial by trial (all of its trials).
    pub base: &'a [Outcome],
    /// The new run's outcomes of trials 0 … (all of them, or the looks run so far).
    pub new: &'a [Outcome],
    /// Significance level.
    pub alpha: f64,
    /// Floor on the new rate.
    pub min_rate: Option<f64>,
    /// With `--sequential`: the decision at the last look run.
    pub look: Option<Look>,
}

impl Judge<'_> {
    /// The verdict (see the module doc for the rule). `alpha` must be in (0, 1), `min_rate`
    /// in [0, 1]; the new run must hold trials, no more than the baseline.
    pub fn verdict(self) -> Result<Verdict, GateError> {
        check_alpha(self.alpha).map_err(|m| invalid("--alpha", m))?;
        if let Some(f) = self.min_rate {
            check_min_rate(f).map_err(|m| invalid("--min-rate", m))?;
        }
        if self.new.is_empty() || self.new.len() > self.base.len() {
            return Err(invalid(
                "run",
                format!(
                    "{} trials to pair with the baseline's {}",
                    self.new.len(),
                    self.base.len()
                ),
            ));
        }
        let pairs = Pairs::of(self.base, self.new);
        let p_value = mcnemar_one_sided(pairs.b, pairs.c);
        let failed = match &self.look {
            Some(l) => l.step == Step::Fail,
            None => p_value < self.alpha,
        };
        let new_rate = rate(pairs.new_successes, pairs.trials);
        let below_floor = self.min_rate.is_some_and(|f| new_rate < f);
        let full_successes = self.base.iter().filter(|&&o| o == Outcome::Success).count();
        let sensitivity =
            Sensitivity::of(full_successes as u64, self.base.len() as u64, self.alpha);
        let mut v = Verdict {
            entry: self.entry,
            regression: failed || below_floor,
            outcome_changes: grown_outcomes(&pairs),
            pairs,
            p_value,
            alpha: self.alpha,
            min_rate: self.min_rate,
            sensitivity,
            sequential: self.look,
            reasons: Vec::new(),
        };
        v.reasons = v.reasons_of(failed, below_floor);
        Ok(v)
    }
}

impl Verdict {
    /// For a regression, each rule it broke; for a pass, why each rule held.
    fn reasons_of(&self, failed: bool, below_floor: bool) -> Vec<String> {
        let p = &self.pairs;
        let flips = format!(
            "{} trial(s) went from success to failure and {} the other way",
            p.b, p.c
        );
        let test = format!(
            "one-sided exact McNemar p = {} {} α = {}",
            fmt_p(self.p_value),
            if self.p_value < self.alpha {
                "<"
            } else {
                "≥"
            },
            self.alpha
        );
        let mut reasons = Vec::new();
        match &self.sequential {
            Some(l) if l.step == Step::Fail => reasons.push(format!(
                "{flips} in the first {} trials, reaching the boundary {} of look {} of {} ({test})",
                p.trials, l.boundary, l.look, l.looks
            )),
            Some(l) if l.look < l.looks && l.step == Step::Pass => reasons.push(format!(
                "passed early after {} of {} trials: {} lost, so with 95% confidence under {} of the trials are lost, below the {}-point drop this gate is built to catch",
                p.trials,
                self.sensitivity.trials,
                p.b,
                pct(l.loss_bound),
                points(self.sensitivity.drop.unwrap_or(0.0))
            )),
            Some(l) => reasons.push(format!(
                "no significant loss: {flips}, below the boundary {} of the last look ({test})",
                l.boundary
            )),
            _ if failed => reasons.push(format!("{flips} ({test})")),
            _ => reasons.push(format!("no significant loss: {flips} ({test})")),
        }
        let new_rate = pct(rate(p.new_successes, p.trials));
        match self.min_rate {
            Some(f) if below_floor => reasons.push(format!(
                "success rate {new_rate} is below the floor {} (--min-rate)",
                pct(f)
            )),
            Some(f) if !failed => reasons.push(format!(
                "success rate {new_rate} is at or above the floor {} (--min-rate)",
                pct(f)
            )),
            _ => {}
        }
        reasons
    }

    /// The process exit code of `check`: 0 pass, 1 regression (errors are 2).
    pub fn exit_code(&self) -> i32 {
        i32::from(self.regression)
    }
}

/// A share of trials in points, one decimal, rounded up (so "catches ≥ 4.6 points" holds).
pub fn points(share: f64) -> String {
    format!("{:.1}", ((share * 1000.0 - 1e-9).ceil() / 10.0).max(0.0))
}

/// Non-success outcomes whose share grew, largest growth first (ties in name order):
/// `"dropped: 12 → 41 (1.2% → 4.1%)"`.
fn grown_outcomes(p: &Pairs) -> Vec<String> {
    let mut grown: Vec<(u64, String)> = Vec::new();
    for (name, &b) in &p.base_outcomes {
        let n = p.new_outcomes[name];
        if name != "success" && n > b {
            let share = |k| pct(rate(k, p.trials));
            grown.push((
                n - b,
                format!("{name}: {b} → {n} ({} → {})", share(b), share(n)),
            ));
        }
    }
    // Largest growth first; ties keep name order (stable sort).
    grown.sort_by_key(|g| std::cmp::Reverse(g.0));
    grown.into_iter().map(|(_, s)| s).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::gate::baseline::fixtures::outcomes;

    fn judge(base: &[Outcome], new: &[Outcome], alpha: f64, min_rate: Option<f64>) -> Verdict {
        Judge {
            entry: "default/dynamic".into(),
            base,
            new,
            alpha,
            min_rate,
            look: None,
        }
        .verdict()
        .unwrap()
    }

    #[test]
    fn the_same_trials_do_not_regress() {
        let base = outcomes(800, 1000);
        let v = judge(&base, &base, DEFAULT_ALPHA, None);
        assert!(!v.regression);
        assert_eq!(v.exit_code(), 0);
        assert_eq!((v.pairs.b, v.pairs.c, v.p_value), (0, 0, 1.0));
        assert!(v.outcome_changes.is_empty());
        assert!(
            v.reasons[0].starts_with("no significant loss"),
            "{:?}",
            v.reasons
        );
    }

    /// 7 trials lost and none gained: p = 2^-7 < 0.01, a regression that Fisher's test of
    /// 800/1000 against 793/1000 (p = 0.36) could not see; 6 lost is not (2^-6 > 0.01).
    #[test]
    fn seven_lost_trials_regress_six_do_not() {
        let base = outcomes(800, 1000);
        let mut new = base.clone();
        for t in [3, 50, 99, 400, 401, 402, 799] {
            new[t] = Outcome::Dropped;
        }
        let v = judge(&base, &new, DEFAULT_ALPHA, None);
        assert!(v.regression);
        assert_eq!(v.exit_code(), 1);
        assert_eq!((v.pairs.b, v.pairs.c), (7, 0));
        assert!((v.p_value - 2f64.powi(-7)).abs() < 1e-15);
        assert_eq!(v.pairs.lost.len(), 7);
        assert_eq!(
            v.pairs.lost[0],
            Flip {
                trial: 3,
                from: Outcome::Success,
                to: Outcome::Dropped
            }
        );
        assert_eq!(
            v.outcome_changes,
            vec!["dropped: 200 → 207 (20.0% → 20.7%)"]
        );
        new[799] = Outcome::Success;
        assert!(!judge(&base, &new, DEFAULT_ALPHA, None).regression);
    }

    /// Flips both ways (a harmless change) pass even when many trials changed.
    #[test]
    fn flips_both_ways_pass() {
        let base = outcomes(800, 1000);
        let mut new = base.clone();
        for t in 0..10 {
            new[t] = Outcome::Missed; // lost
            new[900 + t] = Outcome::Success; // gained
        }
        let v = judge(&base, &new, DEFAULT_ALPHA, None);
        assert!(!v.regression, "{:?}", v.reasons);
        assert_eq!((v.pairs.b, v.pairs.c), (10, 10));
        assert_eq!(v.pairs.gained[0].trial, 900);
        assert_eq!(v.pairs.gained[0].from, Outcome::Dropped);
    }

    #[test]
    fn floor_violation_regresses_without_significance() {
        let base = outcomes(500, 1000);
        let v = judge(&base, &base, DEFAULT_ALPHA, Some(0.6));
        assert!(v.regression);
        assert!(
            v.reasons[1].contains("below the floor 60.0%"),
            "{:?}",
            v.reasons
        );
        // Exactly at the floor passes.
        assert!(!judge(&base, &base, DEFAULT_ALPHA, Some(0.5)).regression);
    }

    /// p == alpha is not a regression (the rule is the strict p < alpha).
    #[test]
    fn alpha_boundary_is_strict() {
        let base = outcomes(800, 1000);
        let mut new = base.clone();
        new[0] = Outcome::Dropped;
        new[1] = Outcome::Dropped;
        let p = 0.25; // 2 lost, 0 gained: P[Bin(2, ½) ≥ 2]
        assert!(!judge(&base, &new, p, None).regression);
        assert!(judge(&base, &new, p.next_up(), None).regression);
    }

    #[test]
    fn bad_arguments_are_errors() {
        let base = outcomes(8, 10);
        let j = |alpha, min_rate, new: &[Outcome]| {
            Judge {
                entry: "x".into(),
                base: &base,
                new,
                alpha,
                min_rate,
                look: None,
            }
            .verdict()
        };
        assert_eq!(
            j(0.0, None, &base).unwrap_err().to_string(),
            "--alpha: must be in (0, 1), got 0"
        );
        assert!(j(0.01, Some(1.5), &base).is_err());
        assert!(j(0.01, None, &[]).is_err());
        assert!(j(0.01, None, &outcomes(8, 11)).is_err());
    }

    #[test]
    fn points_round_up_to_a_tenth() {
        assert_eq!(points(0.04561), "4.6");
        assert_eq!(points(0.046), "4.6");
        assert_eq!(points(0.0), "0.0");
    }
}
