//! The verdicts as text for the terminal: for one entry `PASS` / `REGRESSION` and why
//! first, then both rates, the paired test, what the gate can see, the sequential look, the
//! floor, the trials that changed (with their `replay` commands), the outcomes that grew and
//! the settings that changed; for several entries a table of all of them first.

use std::path::PathBuf;

use crate::analysis::format::{p_value as fmt_p, pct};
use crate::analysis::gate::sequential::Step;
use crate::analysis::gate::verdict::{points, Flip, Verdict, NOISY};
use crate::analysis::stats::{rate, wilson, Z95};

/// Changed trials listed per direction; the rest are counted.
pub const LISTED: usize = 10;

/// Where a verdict's trials were run, for the `replay` commands: run folders with the first
/// trial each holds, in trial order (one folder, or one per sequential look).
pub type Folders = [(u64, PathBuf)];

/// What the report of one entry says besides its verdict.
pub struct Context<'a> {
    /// The settings that changed, e.g. from
    /// [`Entry::changes`](crate::analysis::gate::baseline::Entry::changes).
    pub changes: &'a [String],
    /// The run folders of the trials.
    pub folders: &'a Folders,
}

impl Verdict {
    /// A multi-line report: the verdict (`PASS` / `REGRESSION`) and its reasons first, then
    /// both rates with Wilson 95% intervals, the test, what the gate sees, the sequential
    /// look, the floor, the changed trials, the outcomes that grew and the changed settings.
    pub fn report(&self, cx: &Context) -> String {
        let p = &self.pairs;
        let mut s = self.headline(cx.changes.len());
        s.push_str(&rate_line("baseline:", p.base_successes, p.trials));
        s.push_str(&rate_line("new:", p.new_successes, p.trials));
        s.push_str(&format!(
            "test:     paired on the same {} trials: b = {} success → failure, c = {} failure → success; one-sided exact McNemar p = P[Bin(b + c, ½) ≥ b] = {}, α = {}, regression if p < α\n",
            p.trials, p.b, p.c, fmt_p(self.p_value), self.alpha
        ));
        s.push_str(&self.sees());
        if let Some(l) = &self.sequential {
            let m = l.seen.b + l.seen.c;
            let fails = if l.boundary > m {
                format!(
                    "fails only if b ≥ {}, more than the {m} trial(s) that changed",
                    l.boundary
                )
            } else {
                format!("fails if b ≥ {}", l.boundary)
            };
            s.push_str(&format!(
                "sequential: look {} of {} after {} of {} trials: {fails} (α spent {:.3e} of {}); passes early if the 95% bound on lost trials is below {}%: it is {}\n",
                l.look,
                l.looks,
                p.trials,
                self.sensitivity.trials,
                l.alpha_spent,
                self.alpha,
                points(self.sensitivity.drop.unwrap_or(0.0)),
                pct(l.loss_bound)
            ));
        }
        s.push_str(&format!(
            "floor:    {}\n",
            self.min_rate
                .map_or("none (--min-rate not given)".to_string(), |f| format!(
                    "{} (regression if new rate < floor)",
                    pct(f)
                ))
        ));
        s.push_str(&flips("lost (success → failure)", &p.lost, cx.folders));
        s.push_str(&flips("gained (failure → success)", &p.gained, cx.folders));
        s.push_str(&list(
            "outcomes that grew",
            "outcomes that grew (baseline → new):",
            &self.outcome_changes,
        ));
        s.push_str(&list(
            "settings changed",
            "settings changed (baseline → new):",
            cx.changes,
        ));
        s
    }

    /// `sees:` the smallest drops the full design catches with 80% power.
    fn sees(&self) -> String {
        let z = &self.sensitivity;
        let head = format!(
            "sees:     with {} trials ({} baseline successes) at α = {}",
            z.trials, z.successes, self.alpha
        );
        match (z.drop, z.drop_noisy) {
            (Some(d), noisy) => format!(
                "{head} this gate catches a drop of ≥ {} points with 80% power (exact, for a change that only loses trials; {})\n",
                points(d),
                noisy.map_or(format!("none if {} of trials also flip each way", pct(NOISY)), |n| format!(
                    "≥ {} if {} of trials also flip each way",
                    points(n),
                    pct(NOISY)
                ))
            ),
            (None, _) => format!("{head} no drop is caught with 80% power: record more trials\n"),
        }
    }

    /// The verdict line; for a regression also the most grown outcome and how many
    /// settings changed.
    fn headline(&self, settings_changed: usize) -> String {
        let mut s = String::from(if self.regression {
            "REGRESSION: "
        } else {
            "PASS: "
        });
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

    /// One row of the table of several entries.
    fn row(&self) -> String {
        let p = &self.pairs;
        let verdict = match &self.sequential {
            _ if self.regression => "REGRESSION",
            Some(l) if l.step == Step::Pass && l.look < l.looks => "pass (early)",
            _ => "pass",
        };
        format!(
            "{:<28} {:>11} {:>15} {:>5} {:>6} {:>11}  {verdict}\n",
            self.entry,
            format!("{}/{}", p.trials, self.sensitivity.trials),
            format!("{} → {}", p.base_successes, p.new_successes),
            p.b,
            p.c,
            fmt_p(self.p_value)
        )
    }
}

/// The report of several verdicts: the overall line, a table with one row per entry, then
/// each entry's report under `== scene/mode ==`. One verdict is just its report.
pub fn reports(verdicts: &[(Verdict, String)]) -> String {
    if let [(_, one)] = verdicts {
        return one.clone();
    }
    let failed: Vec<&str> = verdicts
        .iter()
        .filter(|(v, _)| v.regression)
        .map(|(v, _)| v.entry.as_str())
        .collect();
    let mut s = if failed.is_empty() {
        format!("PASS: all {} baseline entries\n", verdicts.len())
    } else {
        format!(
            "REGRESSION: {} of {} baseline entries regressed: {}\n",
            failed.len(),
            verdicts.len(),
            failed.join(", ")
        )
    };
    s.push_str(&format!(
        "{:<28} {:>11} {:>15} {:>5} {:>6} {:>11}  verdict\n",
        "entry", "trials", "successes", "lost", "gained", "p"
    ));
    for (v, _) in verdicts {
        s.push_str(&v.row());
    }
    for (v, text) in verdicts {
        s.push_str(&format!("\n== {} ==\n{text}", v.entry));
    }
    s
}

/// `baseline: 160 / 200 = 80.0%  (Wilson 95% 73.9% – 85.0%)`.
fn rate_line(name: &str, k: u64, n: u64) -> String {
    let w = wilson(k, n, Z95);
    format!(
        "{name:<9} {k} / {n} = {}  (Wilson 95% {} – {})\n",
        pct(rate(k, n)),
        pct(w[0]),
        pct(w[1])
    )
}

/// The changed trials of one direction: the first [`LISTED`] with their `replay` commands.
fn flips(name: &str, items: &[Flip], folders: &Folders) -> String {
    if items.is_empty() {
        return format!("{name}: none\n");
    }
    let shown = if items.len() > LISTED {
        format!(", the first {LISTED}")
    } else {
        String::new()
    };
    let mut s = format!("{name}: {} trial(s){shown}:\n", items.len());
    for f in items.iter().take(LISTED) {
        let dir = folders
            .iter()
            .rev()
            .find(|(first, _)| *first <= f.trial)
            .map_or_else(|| "RUN".to_string(), |(_, d)| d.display().to_string());
        s.push_str(&format!(
            "  trial {}: {} → {}   grasp-harness replay --run {dir} --trial {}\n",
            f.trial,
            f.from.as_str(),
            f.to.as_str(),
            f.trial
        ));
    }
    s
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::gate::baseline::fixtures::outcomes;
    use crate::analysis::gate::verdict::Judge;
    use crate::outcome::Outcome;

    #[test]
    fn report_names_the_lost_trials_with_replay_commands() {
        let base = outcomes(160, 200);
        let mut new = base.clone();
        new[..13].fill(Outcome::Dropped);
        let v = Judge {
            entry: "default/dynamic".into(),
            base: &base,
            new: &new,
            alpha: 0.01,
            min_rate: None,
            look: None,
        }
        .verdict()
        .unwrap();
        let folders = [(0, PathBuf::from("results/check-default-dynamic"))];
        let changes = vec!["physics.finger_friction: 0.9 → 0.2".to_string()];
        let r = v.report(&Context {
            changes: &changes,
            folders: &folders,
        });
        assert!(r.starts_with("REGRESSION: 13 trial(s) went from success to failure and 0 the other way (one-sided exact McNemar p = 1.221e-4 < α = 0.01)"), "{r}");
        assert!(r.contains("  most grown outcome: dropped: 40 → 53"), "{r}");
        assert!(r.contains("new:      147 / 200 = 73.5%"), "{r}");
        assert!(r.contains("lost (success → failure): 13 trial(s), the first 10:\n  trial 0: success → dropped   grasp-harness replay --run results/check-default-dynamic --trial 0\n"), "{r}");
        assert!(!r.contains("--trial 10\n"), "{r}");
        assert!(r.contains("gained (failure → success): none"), "{r}");
        assert!(r.contains("sees:     with 200 trials (160 baseline successes) at α = 0.01 this gate catches a drop of ≥ "), "{r}");
        assert!(r.contains("  physics.finger_friction: 0.9 → 0.2"), "{r}");
        let table = reports(&[(v.clone(), r.clone()), (v, r.clone())]);
        assert!(table.starts_with("REGRESSION: 2 of 2 baseline entries regressed: default/dynamic, default/dynamic\nentry "), "{table}");
        assert!(
            table.contains("\n== default/dynamic ==\nREGRESSION: "),
            "{table}"
        );
    }
}
