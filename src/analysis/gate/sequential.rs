//! `check --sequential`: a group-sequential design on the paired trials that stops as soon
//! as the verdict is settled, at most after all N trials of the baseline entry.
//!
//! **Looks.** After n_k = ⌊k·N/K⌋ trials, k = 1 … K, with K = [`LOOKS`] (N when N < K);
//! information time t_k = n_k / N. At look k the gate knows b_k (trials lost) and c_k
//! (trials gained) among the first n_k, and m_k = b_k + c_k.
//!
//! **Fail (alpha spending).** Lan & DeMets, "Discrete sequential boundaries for clinical
//! trials", Biometrika 70 (1983), with the power-family spending function of Kim & DeMets,
//! Biometrika 74 (1987): α(t) = α·t^ρ, ρ = [`RHO`]. Under H0 (the build loses no more than it
//! gains) each discordant trial is a loss with probability ≤ ½, independently, so given the
//! discordant counts m_1 ≤ m_2 ≤ … the losses b_1, b_2, … form a binomial random walk with
//! increments Bin(m_j − m_{j−1}, ½). The boundary u_k is the smallest u with
//!   P₀[b_j ≥ u_j for some j < k] + P₀[b_j < u_j for all j < k, b_k ≥ u] < α(t_k),
//! computed exactly by dynamic programming over b ([`boundaries`]); the gate fails at look k
//! iff b_k ≥ u_k. Given any sequence of m's the chance of ever failing is < α(1) = α, so the
//! false-alarm rate is < α (and, with a single look, the test is the fixed one-sided exact
//! McNemar test at α).
//!
//! **Pass early (futility).** At a look k < K the gate passes when the one-sided 1 − β
//! Clopper–Pearson upper bound ([`clopper_pearson_upper`]) of the loss rate, from b_k lost
//! of n_k trials, is below δ, the drop the fixed design catches with 80% power
//! ([`power::Model::minimal_drop`]), β = [`BETA`]: the trials so far show, with 95%
//! confidence, that the build loses fewer than δ of its trials. A drop is at most the loss
//! rate, so a true drop ≥ δ passes early at a look with probability ≤ β. This rule only
//! ever stops a run that would otherwise go on, so it cannot raise the false-alarm rate (a
//! non-binding futility rule). An unchanged build (b = 0) passes at the first look with
//! n_k > ln β / ln(1 − δ). At the last look the boundary alone decides.

use serde::Serialize;

use crate::analysis::gate::power::{self, Test};
use crate::analysis::stats::{binomial_pmf, clopper_pearson_upper};

/// Looks of a sequential check (fewer when the baseline has fewer trials).
pub const LOOKS: u64 = 8;
/// Exponent ρ of the spending function α(t) = α·t^ρ: 1 spends like Pocock, 3 like
/// O'Brien–Fleming; 2 fails a clear regression early and keeps nearly all of α for the end.
pub const RHO: f64 = 2.0;
/// Confidence 1 − β of the early-pass bound.
pub const BETA: f64 = 0.05;

/// A sequential design for one baseline entry.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Design {
    /// Trials after each look (cumulative), the last one the baseline's N.
    pub looks: Vec<u64>,
    /// Significance level α spent over all looks.
    pub alpha: f64,
    /// δ: the early pass needs the loss rate bounded below this share of trials (0: no
    /// early pass, for a baseline too small to catch any drop with 80% power).
    pub delta: f64,
}

/// The paired counts after one look.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct Seen {
    /// Trials so far.
    pub trials: u64,
    /// Lost so far: success → failure.
    pub b: u64,
    /// Gained so far: failure → success.
    pub c: u64,
}

/// What a look decided.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Step {
    /// Run the next look.
    Continue,
    /// b reached the boundary: a regression.
    Fail,
    /// The loss rate is bounded below δ (or the last look is below the boundary): a pass.
    Pass,
}

/// The decision at a look, with the numbers behind it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Look {
    /// 1-based look.
    pub look: usize,
    /// Looks in the design.
    pub looks: usize,
    /// The counts so far.
    pub seen: Seen,
    /// The gate fails here iff b ≥ this (m + 1: no b can).
    pub boundary: u64,
    /// α(t) spent by the end of this look.
    pub alpha_spent: f64,
    /// 1 − β upper bound of the loss rate from b of the trials so far.
    pub loss_bound: f64,
    /// The decision.
    pub step: Step,
}

impl Design {
    /// The design for a baseline of `successes` in `trials` at `alpha`: [`LOOKS`] looks and
    /// δ the fixed design's 80%-power drop for a change that only loses trials.
    pub fn new(successes: u64, trials: u64, alpha: f64) -> Design {
        let k = LOOKS.min(trials).max(1);
        let model = power::Model::new(successes, trials, 0.0, alpha);
        Design {
            looks: (1..=k).map(|i| i * trials / k).collect(),
            alpha,
            delta: model.minimal_drop(Test::McNemar).unwrap_or(0.0),
        }
    }

    /// The trials an unchanged build (nothing lost) runs before it passes.
    pub fn trials_if_unchanged(&self) -> u64 {
        let seen: Vec<Seen> = self
            .looks
            .iter()
            .map(|&n| Seen {
                trials: n,
                b: 0,
                c: 0,
            })
            .collect();
        (1..=seen.len())
            .find(|&k| self.judge(&seen[..k]).step != Step::Continue)
            .map_or(0, |k| self.looks[k - 1])
    }

    /// The decision at the last of the looks `seen` (one entry per look so far, in order;
    /// at most [`Design::looks`] of them, each with the trial count of its look).
    pub fn judge(&self, seen: &[Seen]) -> Look {
        assert!(
            (1..=self.looks.len()).contains(&seen.len()),
            "judge: {} looks of a {}-look design",
            seen.len(),
            self.looks.len()
        );
        let mut run = self.start();
        let mut last = None;
        for &s in seen {
            last = Some(run.look(s));
        }
        last.expect("at least one look")
    }

    /// A sequential check of this design, look by look.
    pub fn start(&self) -> Run<'_> {
        Run {
            design: self,
            spending: Spending::new(self.alpha),
            done: 0,
        }
    }
}

/// A sequential check in progress: the looks judged so far.
pub struct Run<'a> {
    design: &'a Design,
    spending: Spending,
    done: usize,
}

impl Run<'_> {
    /// Judges the next look from the counts `now` after it (cumulative, with the trial
    /// count of that look). Panics past the design's last look.
    pub fn look(&mut self, now: Seen) -> Look {
        let d = self.design;
        let k = self.done + 1;
        assert!(
            k <= d.looks.len(),
            "look {k} of a {}-look design",
            d.looks.len()
        );
        self.done = k;
        let n = *d.looks.last().expect("at least one look") as f64;
        let t = d.looks[k - 1] as f64 / n;
        let boundary = self.spending.boundary(now.b + now.c, t);
        let loss_bound = clopper_pearson_upper(now.b, now.trials, BETA);
        let step = if now.b >= boundary {
            Step::Fail
        } else if k == d.looks.len() || loss_bound < d.delta {
            Step::Pass
        } else {
            Step::Continue
        };
        Look {
            look: k,
            looks: d.looks.len(),
            seen: now,
            boundary,
            alpha_spent: spent(d.alpha, t),
            loss_bound,
            step,
        }
    }
}

/// α(t) = α·t^ρ, the α spent by information time t.
pub fn spent(alpha: f64, t: f64) -> f64 {
    alpha * t.powf(RHO)
}

/// The exact conditional law of b under H0 across looks: the chance of each b among the
/// paths that have not failed yet, and the chance of having failed.
pub struct Spending {
    alpha: f64,
    /// dist[i] = P0[b = i and not failed yet]; its length is m + 1 of the last look.
    dist: Vec<f64>,
    failed: f64,
}

impl Spending {
    /// Before the first look.
    pub fn new(alpha: f64) -> Spending {
        Spending {
            alpha,
            dist: vec![1.0],
            failed: 0.0,
        }
    }

    /// The boundary of the next look, with `m` discordant pairs in all at information time
    /// `t`: the smallest u with P0[failed before] + P0[not failed before, b ≥ u] < α(t).
    /// Panics if `m` is below the last look's.
    pub fn boundary(&mut self, m: u64, t: f64) -> u64 {
        let prev = self.dist.len() as u64 - 1;
        assert!(m >= prev, "discordant pairs fell from {prev} to {m}");
        self.dist = add_pairs(&self.dist, m - prev);
        let budget = spent(self.alpha, t);
        let (mut u, mut tail) = (self.dist.len(), 0.0);
        while u > 0 && self.failed + tail + self.dist[u - 1] < budget {
            u -= 1;
            tail += self.dist[u];
        }
        self.failed += tail;
        self.dist[u..].iter_mut().for_each(|p| *p = 0.0);
        u as u64
    }
}

/// The boundaries u_1 … u_k (fail at look j iff b_j ≥ u_j) for the cumulative discordant
/// counts `m` at information times `t` (see the module doc).
pub fn boundaries(m: &[u64], t: &[f64], alpha: f64) -> Vec<u64> {
    let mut s = Spending::new(alpha);
    m.iter().zip(t).map(|(&m, &t)| s.boundary(m, t)).collect()
}

/// The distribution of b after `step` more discordant pairs, each a loss with probability ½.
fn add_pairs(dist: &[f64], step: u64) -> Vec<f64> {
    if step == 0 {
        return dist.to_vec();
    }
    let inc: Vec<f64> = (0..=step).map(|j| binomial_pmf(j, step, 0.5)).collect();
    let mut out = vec![0.0; dist.len() + step as usize];
    for (i, &p) in dist.iter().enumerate().filter(|(_, &p)| p > 0.0) {
        for (j, &q) in inc.iter().enumerate() {
            out[i + j] += p * q;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::stats::mcnemar_one_sided;

    /// With one look the boundary is the fixed one-sided exact McNemar test at α: the
    /// smallest b of m discordant pairs with p < α.
    #[test]
    fn one_look_is_the_fixed_test() {
        for m in 0..=300u64 {
            let u = boundaries(&[m], &[1.0], 0.01)[0];
            let fixed = (0..=m)
                .find(|&b| mcnemar_one_sided(b, m - b) < 0.01)
                .unwrap_or(m + 1);
            assert_eq!(u, fixed, "m = {m}");
        }
    }

    /// The chance of failing at some look, by enumerating every path of b (the walk of
    /// fair coin flips between looks), is below α(t) at every look, for several m paths.
    #[test]
    fn exact_spending_by_enumeration() {
        let times = [0.25, 0.5, 0.75, 1.0];
        for m in [
            [3u64, 9, 12, 20],
            [10, 10, 22, 40],
            [0, 0, 0, 7],
            [25, 50, 75, 100],
        ] {
            let u = boundaries(&m, &times, 0.01);
            // P[failed by look k] by brute-force over the increments' distribution.
            let mut paths: Vec<(u64, f64, bool)> = vec![(0, 1.0, false)];
            let mut prev = 0;
            for (k, &mk) in m.iter().enumerate() {
                let step = mk - prev;
                let mut next = Vec::new();
                for &(b, p, failed) in &paths {
                    for j in 0..=step {
                        let q = p * binomial_pmf(j, step, 0.5);
                        let nb = b + j;
                        next.push((nb, q, failed || nb >= u[k]));
                    }
                }
                // merge equal states to keep the enumeration small
                next.sort_by_key(|a| (a.0, a.2));
                paths = next
                    .chunk_by(|a, b| a.0 == b.0 && a.2 == b.2)
                    .map(|g| (g[0].0, g.iter().map(|x| x.1).sum(), g[0].2))
                    .collect();
                let p_failed: f64 = paths.iter().filter(|x| x.2).map(|x| x.1).sum();
                assert!(
                    p_failed < spent(0.01, times[k]) + 1e-15,
                    "m {m:?} look {k}: {p_failed} ≥ {}",
                    spent(0.01, times[k])
                );
                prev = mk;
            }
        }
    }

    #[test]
    fn unchanged_build_passes_early_and_a_clear_loss_fails_early() {
        let d = Design::new(160, 200, 0.01);
        assert_eq!(d.looks, vec![25, 50, 75, 100, 125, 150, 175, 200]);
        assert!(d.delta > 0.04 && d.delta < 0.05, "δ = {}", d.delta);
        // b = 0: passes at the first look with n > ln β / ln(1 − δ).
        let need = (BETA.ln() / (1.0 - d.delta).ln()).floor() as u64 + 1;
        let first = *d.looks.iter().find(|&&n| n >= need).unwrap();
        assert_eq!(d.trials_if_unchanged(), first);
        assert!(first < 200);
        // 14 of the first 25 trials lost: fails at look 1.
        let look = d.judge(&[Seen {
            trials: 25,
            b: 14,
            c: 0,
        }]);
        assert_eq!(look.step, Step::Fail, "{look:?}");
        // Flips both ways, one each per look: goes on, and passes at the end below the
        // boundary (8 lost of 200 keeps the loss bound above δ).
        let mut seen = Vec::new();
        for (i, &n) in d.looks.iter().enumerate() {
            let k = i as u64 + 1;
            seen.push(Seen {
                trials: n,
                b: k,
                c: k,
            });
            let look = d.judge(&seen);
            let want = if i + 1 == d.looks.len() {
                Step::Pass
            } else {
                Step::Continue
            };
            assert_eq!(look.step, want, "{look:?}");
        }
        // Few trials: one look per trial, and no early pass when no drop can be seen.
        let small = Design::new(3, 5, 0.01);
        assert_eq!(small.looks, vec![1, 2, 3, 4, 5]);
        assert_eq!(small.delta, 0.0);
        assert_eq!(small.trials_if_unchanged(), 5);
    }
}
