//! The verdict as text for the terminal: `PASS` / `REGRESSION` and why first, then both
//! rates with Wilson 95% intervals, the test, the floor, the outcomes that grew and the
//! settings that changed.

use crate::analysis::format::{p_value as fmt_p, pct};
use crate::analysis::gate::verdict::Verdict;

impl Verdict {
    /// A multi-line report: the verdict (`PASS` / `REGRESSION`) and its reasons first, then
    /// both rates with Wilson 95% intervals, the p-value, α and floor, the outcomes that grew
    /// and the changed settings (`settings_changes`, e.g. from
    /// [`Entry::changes`](crate::analysis::gate::baseline::Entry::changes)).
    pub fn report(&self, settings_changes: &[String]) -> String {
        let mut s = self.headline(settings_changes.len());
        s.push_str(&rate_line(
            "baseline:",
            self.base_successes,
            self.base_trials,
            self.base_rate,
            self.base_wilson,
        ));
        s.push_str(&rate_line(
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
        s.push_str(&list(
            "outcomes that grew",
            "outcomes that grew (baseline → new):",
            &self.outcome_changes,
        ));
        s.push_str(&list(
            "settings changed",
            "settings changed (baseline → new):",
            settings_changes,
        ));
        s
    }

    /// The verdict line; for a regression also the most grown outcome and how many
    /// settings changed.
    fn headline(&self, settings_changed: usize) -> String {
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
            if settings_changed > 0 {
                s.push_str(&format!(
                    "  {settings_changed} setting(s) changed, see below\n"
                ));
            }
        }
        s
    }
}

/// `baseline: 800 / 1000 = 80.0%  (Wilson 95% 77.4% – 82.4%)`.
fn rate_line(name: &str, k: u64, n: u64, r: f64, w: [f64; 2]) -> String {
    format!(
        "{name:<9} {k} / {n} = {}  (Wilson 95% {} – {})\n",
        pct(r),
        pct(w[0]),
        pct(w[1])
    )
}

/// `"{name}: none"`, or the heading and one indented line per item.
fn list(name: &str, heading: &str, items: &[String]) -> String {
    if items.is_empty() {
        return format!("{name}: none\n");
    }
    let mut s = format!("{heading}\n");
    for c in items {
        s.push_str(&format!("  {c}\n"));
    }
    s
}
