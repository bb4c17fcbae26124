//! What the gate can see: the exact power of its paired test (and, for comparison, of the
//! unpaired Fisher test it replaced) against a drop of d points, and the smallest drop it
//! catches with 80% power at a trial count and α.
//!
//! The model is conditional on the baseline, as the gate is: the baseline has S successes
//! and F failures in N = S + F trials; the new build turns each baseline success into a
//! failure with probability r and each baseline failure into a success with probability g,
//! independently. With a background of f·N trials flipping each way (noise a harmless change
//! brings) and a drop of d·N more trials lost,
//!   r = (d + f)·N / S,   g = f·N / F,
//! so b ~ Bin(S, r) and c ~ Bin(F, g) are independent. The power of a test that rejects on
//! a region R of (b, c) is then the finite sum P[(b, c) ∈ R] (the exact unconditional power
//! of S. Suissa & J. J. Shuster, "The 2 × 2 matched-pairs trial: exact unconditional design
//! and analysis", Biometrics 47, 1991, here conditional on the baseline's margins):
//! - paired, one-sided exact McNemar ([`mcnemar_one_sided`]): R = {b ≥ b*(c)} with b*(c)
//!   the smallest b whose p-value is < α, so power = Σ_c P(c) · P(b ≥ b*(c));
//! - unpaired Fisher on the counts S against S − b + c ([`fisher_one_sided_lower`]):
//!   R = {b − c ≥ D*}, D* the smallest net loss whose p is < α.
//!
//! [`Model::minimal_drop`] finds the drop with 80% power by bisection (power grows with d).

use crate::analysis::stats::{
    binomial_pmf, binomial_upper_tail, fisher_one_sided_lower, mcnemar_one_sided,
};

/// The power the minimal detectable drop is quoted at.
pub const POWER: f64 = 0.8;

/// Which test rejects.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Test {
    /// Paired: one-sided exact McNemar on the discordant trials (the gate).
    McNemar,
    /// Unpaired: one-sided Fisher exact on the two success counts (the gate before pairing).
    Fisher,
}

/// A baseline and the noise of a change: what the power is computed for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Model {
    /// Baseline successes S.
    pub successes: u64,
    /// Baseline trials N.
    pub trials: u64,
    /// Background flip rate f: the share of all trials that flip each way without a drop.
    pub noise: f64,
    /// Significance level α of the test.
    pub alpha: f64,
}

impl Model {
    /// A baseline of `successes` in `trials`, a change with `noise` of the trials flipping
    /// each way, a test at `alpha`.
    pub fn new(successes: u64, trials: u64, noise: f64, alpha: f64) -> Model {
        Model {
            successes,
            trials,
            noise,
            alpha,
        }
    }

    /// Baseline failures F.
    fn failures(&self) -> u64 {
        self.trials.saturating_sub(self.successes)
    }

    /// (r, g) for a drop of `d` (a share of all trials), or `None` if the baseline cannot
    /// lose that much (r or g above 1).
    pub fn flip_probabilities(&self, d: f64) -> Option<(f64, f64)> {
        let n = self.trials as f64;
        let (s, f) = (self.successes as f64, self.failures() as f64);
        let r = if s > 0.0 {
            (d + self.noise) * n / s
        } else {
            0.0
        };
        let g = if f > 0.0 { self.noise * n / f } else { 0.0 };
        let possible = (s > 0.0 || d + self.noise == 0.0) && (f > 0.0 || self.noise == 0.0);
        (possible && r <= 1.0 && g <= 1.0).then_some((r, g))
    }

    /// The largest drop the model allows (every baseline success lost beyond the noise).
    pub fn max_drop(&self) -> f64 {
        (self.successes as f64 / self.trials as f64 - self.noise).max(0.0)
    }

    /// The exact power of `test` against a drop of `d` (0 if the baseline cannot lose that
    /// much).
    pub fn power(&self, test: Test, d: f64) -> f64 {
        let Some((r, g)) = self.flip_probabilities(d) else {
            return 0.0;
        };
        let (s, f) = (self.successes, self.failures());
        let mut needed = Needed::new(test, self);
        let mut power = 0.0;
        let mut mass = 0.0;
        for c in 0..=f {
            let pc = binomial_pmf(c, f, g);
            mass += pc;
            // b*(c) only grows with c: once no b ≤ S rejects, no larger c does.
            let Some(b) = needed.b_at(c).filter(|&b| b <= s) else {
                break;
            };
            power += pc * binomial_upper_tail(b, s, r);
            if mass > 1.0 - 1e-13 {
                break;
            }
        }
        power.min(1.0)
    }

    /// The smallest drop (a share of all trials, to 1e-5) that `test` catches with
    /// [`POWER`]; `None` if even losing every baseline success is caught less often.
    pub fn minimal_drop(&self, test: Test) -> Option<f64> {
        let hi0 = self.max_drop();
        if hi0 <= 0.0 || self.power(test, hi0) < POWER {
            return None;
        }
        let (mut lo, mut hi) = (0.0, hi0);
        while hi - lo > 1e-5 {
            let mid = 0.5 * (lo + hi);
            if self.power(test, mid) >= POWER {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        Some(hi)
    }
}

/// The rejection region of a test as the fewest successes lost, b*(c), given c gained;
/// asked for c = 0, 1, 2, … in turn (b*(c) grows with c, so each search starts at the last).
struct Needed {
    test: Test,
    alpha: f64,
    successes: u64,
    /// Fisher: the smallest net loss D* that rejects (`None`: none does).
    net_loss: Option<u64>,
    /// McNemar: b*(c) of the last c asked.
    last: u64,
}

impl Needed {
    fn new(test: Test, m: &Model) -> Needed {
        let (s, n) = (m.successes, m.trials);
        let net_loss = match test {
            Test::Fisher => (0..=s).find(|&d| fisher_one_sided_lower(s, n, s - d, n) < m.alpha),
            Test::McNemar => None,
        };
        Needed {
            test,
            alpha: m.alpha,
            successes: s,
            net_loss,
            last: 0,
        }
    }

    /// b*(c): the fewest successes lost that reject when `c` failures turned into
    /// successes; `None` if no b ≤ S does.
    fn b_at(&mut self, c: u64) -> Option<u64> {
        match self.test {
            Test::Fisher => self.net_loss.map(|d| d + c),
            Test::McNemar => {
                let b =
                    (self.last..=self.successes).find(|&b| mcnemar_one_sided(b, c) < self.alpha)?;
                self.last = b;
                Some(b)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn model(s: u64, n: u64, noise: f64) -> Model {
        Model::new(s, n, noise, 0.01)
    }

    /// With no noise the paired test needs 7 lost trials and none gained (2^-7 < 0.01 <
    /// 2^-6), so its power is P[Bin(S, r) ≥ 7]; checked against that closed form.
    #[test]
    fn pure_loss_power_is_a_binomial_tail() {
        let m = model(160, 200, 0.0);
        for d in [0.01, 0.03, 0.05, 0.1] {
            let r = d * 200.0 / 160.0;
            let want = binomial_upper_tail(7, 160, r);
            let got = m.power(Test::McNemar, d);
            assert!((got - want).abs() < 1e-12, "d {d}: {got} vs {want}");
        }
        assert_eq!(m.power(Test::McNemar, 0.0), 0.0);
        // Fisher needs a net loss of D* = 22 at 160/200 (exact: p = 0.00788 at 138/200,
        // 0.01054 at 139/200).
        assert!(fisher_one_sided_lower(160, 200, 138, 200) < 0.01);
        assert!(fisher_one_sided_lower(160, 200, 139, 200) >= 0.01);
        let want = binomial_upper_tail(22, 160, 0.1 * 200.0 / 160.0);
        assert!((m.power(Test::Fisher, 0.1) - want).abs() < 1e-12);
    }

    /// The power grows with the drop, falls with noise, and the paired test is the more
    /// powerful; the minimal drop has 80% power and a drop 0.1 point smaller has less.
    #[test]
    fn minimal_drop_is_where_power_reaches_eighty_percent() {
        for (s, n) in [(80, 100), (160, 200), (400, 500), (800, 1000)] {
            for noise in [0.0, 0.01] {
                let m = model(s, n, noise);
                let mc = m.minimal_drop(Test::McNemar).unwrap();
                let fi = m.minimal_drop(Test::Fisher).unwrap();
                assert!(
                    mc < fi,
                    "{s}/{n} noise {noise}: McNemar {mc} vs Fisher {fi}"
                );
                assert!(m.power(Test::McNemar, mc) >= POWER);
                assert!(m.power(Test::McNemar, mc - 0.001) < POWER);
                let noisier = model(s, n, noise + 0.01);
                assert!(noisier.minimal_drop(Test::McNemar).unwrap() > mc);
            }
        }
        // Too few trials: not even losing every success is caught.
        assert_eq!(model(5, 10, 0.0).minimal_drop(Test::McNemar), None);
        assert!(model(5, 10, 0.0).flip_probabilities(0.6).is_none());
    }
}
