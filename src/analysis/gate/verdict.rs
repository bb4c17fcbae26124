//! The gate's rule: one-sided Fisher exact `p < alpha`, or the new rate below `min_rate`,
//! is a regression; with the reasons and the outcomes whose share grew.

use std::collections::BTreeSet;

use serde::Serialize;

use crate::analysis::format::{p_value as fmt_p, pct};
use crate::analysis::gate::baseline::Entry;
use crate::analysis::gate::counts::Counts;
use crate::analysis::gate::error::{invalid, GateError};
use crate::analysis::stats::{fisher_one_sided_lower, rate};
use crate::analysis::stats::{wilson, Z95};

/// Default significance level of the one-sided test.
pub const DEFAULT_ALPHA: f64 = 0.01;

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
    let base = checked_counts(entry, new, alpha, min_rate)?;
    let p_value = fisher_one_sided_lower(base.successes, base.trials, new.successes, new.trials);
    let base_rate = rate(base.successes, base.trials);
    let new_rate = rate(new.successes, new.trials);
    let significant = p_value < alpha;
    let below_floor = min_rate.is_some_and(|f| new_rate < f);
    let rates = Rates {
        base_rate,
        new_rate,
        p_value,
        alpha,
        min_rate,
    };
    Ok(Verdict {
        regression: significant || below_floor,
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
        reasons: rates.reasons(),
        outcome_changes: grown_outcomes(&base, new),
    })
}

/// Validates the arguments and both sides; returns the baseline's counts.
fn checked_counts(
    entry: &Entry,
    new: &Counts,
    alpha: f64,
    min_rate: Option<f64>,
) -> Result<Counts, GateError> {
    check_alpha(alpha).map_err(|m| invalid("--alpha", m))?;
    if let Some(f) = min_rate {
        check_min_rate(f).map_err(|m| invalid("--min-rate", m))?;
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
    Ok(base)
}

/// The numbers the reasons are written from.
struct Rates {
    base_rate: f64,
    new_rate: f64,
    p_value: f64,
    alpha: f64,
    min_rate: Option<f64>,
}

impl Rates {
    /// For a regression, each rule it broke; for a pass, why each rule held.
    fn reasons(&self) -> Vec<String> {
        let significant = self.p_value < self.alpha;
        let below_floor = self.min_rate.is_some_and(|f| self.new_rate < f);
        let (base, new) = (pct(self.base_rate), pct(self.new_rate));
        let test = format!(
            "one-sided Fisher exact p = {} {} α = {}",
            fmt_p(self.p_value),
            if significant { "<" } else { "≥" },
            self.alpha
        );
        let mut reasons = Vec::new();
        if significant || below_floor {
            if significant {
                reasons.push(format!(
                    "success rate fell significantly: {base} → {new} ({test})"
                ));
            }
            if below_floor {
                reasons.push(format!(
                    "success rate {new} is below the floor {} (--min-rate)",
                    pct(self.min_rate.unwrap_or(0.0))
                ));
            }
        } else {
            reasons.push(format!("no significant drop: {base} → {new} ({test})"));
            if let Some(f) = self.min_rate {
                reasons.push(format!(
                    "success rate {new} is at or above the floor {} (--min-rate)",
                    pct(f)
                ));
            }
        }
        reasons
    }
}

/// Non-success outcomes whose share grew, largest growth first (ties in name order):
/// `"dropped: 12 → 41 (1.2% → 4.1%)"`.
fn grown_outcomes(base: &Counts, new: &Counts) -> Vec<String> {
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
    grown.into_iter().map(|(_, s)| s).collect()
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
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::gate::baseline::fixtures::entry;

    fn close(got: f64, want: f64, what: &str) {
        let tol = 1e-9 * want.abs().max(f64::MIN_POSITIVE);
        assert!(
            (got - want).abs() <= tol,
            "{what}: got {got:e}, want {want:e}"
        );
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
}
