//! The gate's decisions by Monte Carlo simulation of the model of [`power`]: how often the
//! paired test, the unpaired Fisher test and the sequential design fail a build, and how
//! many trials the sequential design runs. With no drop this is the false-alarm rate; with
//! a drop, the power (checking the exact sums of [`power::Model::power`]).
//!
//! One simulated check: a baseline of exactly S successes at random trial indices; each
//! success lost with probability r, each failure gained with probability g (as in
//! [`power`]); then every test decides on the same simulated trials. ChaCha8 from a fixed
//! seed, so a simulation is reproducible.

use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::analysis::gate::power::{self, Model};
use crate::analysis::gate::sequential::{Design, Seen, Step};
use crate::analysis::stats::{fisher_one_sided_lower, mcnemar_one_sided};

/// How often each test failed the simulated builds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rates {
    /// Simulated checks.
    pub runs: u32,
    /// Share failed by the paired one-sided exact McNemar test on all N trials.
    pub mcnemar: f64,
    /// Share failed by the unpaired one-sided Fisher test on all N trials.
    pub fisher: f64,
    /// Share failed by the sequential design ([`Design`]).
    pub sequential: f64,
    /// Mean trials the sequential design ran.
    pub sequential_trials: f64,
}

impl Rates {
    /// The Monte Carlo standard error of a share `p` of these runs.
    pub fn standard_error(&self, p: f64) -> f64 {
        (p * (1.0 - p) / self.runs as f64).sqrt()
    }
}

/// Simulates `runs` checks of a build that drops `drop` (a share of trials) under `model`,
/// from `seed`. Panics if the model cannot lose that much
/// ([`power::Model::flip_probabilities`]).
pub fn simulate(model: &Model, drop: f64, runs: u32, seed: u64) -> Rates {
    let (r, g) = model
        .flip_probabilities(drop)
        .expect("a drop the baseline can lose");
    let (s, n) = (model.successes, model.trials);
    let design = Design::new(s, n, model.alpha);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut base: Vec<bool> = (0..n).map(|i| i < s).collect();
    let (mut mc, mut fi, mut sq, mut trials) = (0u32, 0u32, 0u32, 0u64);
    for _ in 0..runs {
        base.shuffle(&mut rng);
        // +1 lost, -1 gained, 0 unchanged, per trial.
        let change: Vec<i8> = base
            .iter()
            .map(|&ok| match ok {
                true if rng.random::<f64>() < r => 1,
                false if rng.random::<f64>() < g => -1,
                _ => 0,
            })
            .collect();
        let (b, c) = counts(&change);
        mc += u32::from(mcnemar_one_sided(b, c) < model.alpha);
        fi += u32::from(fisher_one_sided_lower(s, n, s + c - b, n) < model.alpha);
        let (failed, ran) = sequential(&design, &change);
        sq += u32::from(failed);
        trials += ran;
    }
    let share = |k: u32| k as f64 / runs as f64;
    Rates {
        runs,
        mcnemar: share(mc),
        fisher: share(fi),
        sequential: share(sq),
        sequential_trials: trials as f64 / runs as f64,
    }
}

/// (b, c) of per-trial changes.
fn counts(change: &[i8]) -> (u64, u64) {
    let b = change.iter().filter(|&&x| x == 1).count() as u64;
    let c = change.iter().filter(|&&x| x == -1).count() as u64;
    (b, c)
}

/// The sequential design on per-trial changes: (failed, trials run).
fn sequential(design: &Design, change: &[i8]) -> (bool, u64) {
    let mut run = design.start();
    for &n in &design.looks {
        let (b, c) = counts(&change[..n as usize]);
        let look = run.look(Seen { trials: n, b, c });
        if look.step != Step::Continue {
            return (look.step == Step::Fail, n);
        }
    }
    unreachable!("the last look always decides")
}

/// The smallest drop the sequential design fails with [`power::POWER`] in simulation (`runs`
/// checks per drop, the same seed at every drop), to 0.05 points; `None` if it is not
/// reached by the largest drop the model allows.
pub fn sequential_minimal_drop(model: &Model, runs: u32, seed: u64) -> Option<f64> {
    let power = |d: f64| simulate(model, d, runs, seed).sequential;
    let hi0 = model.max_drop();
    if power(hi0) < power::POWER {
        return None;
    }
    let (mut lo, mut hi) = (0.0, hi0);
    while hi - lo > 0.0005 {
        let mid = 0.5 * (lo + hi);
        if power(mid) >= power::POWER {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    Some(hi)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::gate::power::Test;

    /// The false-alarm rate: builds that lose no more than they gain (noise only, from
    /// none to a tenth of the trials flipping each way) fail the paired test and the
    /// sequential design in at most α = 1% of 10 000 simulated checks at 200 trials and
    /// 2 000 at 1000 (plus 3 standard errors of Monte Carlo noise). The example
    /// `gate_power` runs more.
    #[test]
    fn false_alarm_rate_is_at_most_alpha() {
        for (s, n) in [(160, 200), (800, 1000)] {
            for noise in [0.0, 0.005, 0.02, 0.05, 0.1] {
                let m = Model::new(s, n, noise, 0.01);
                let runs = if n > 500 { 2_000 } else { 10_000 };
                let r = simulate(&m, 0.0, runs, 7);
                for (name, rate) in [("McNemar", r.mcnemar), ("sequential", r.sequential)] {
                    let limit = 0.01 + 3.0 * r.standard_error(0.01);
                    assert!(
                        rate <= limit,
                        "{s}/{n}, noise {noise}: {name} false alarms {rate} > {limit}"
                    );
                }
            }
        }
    }

    /// The simulated power of the fixed tests agrees with the exact sums within 4
    /// standard errors, and the unchanged build (no noise) runs only the trials the
    /// design needs.
    #[test]
    fn simulated_power_matches_the_exact_power() {
        let m = Model::new(160, 200, 0.01, 0.01);
        for d in [0.02, 0.05, 0.1] {
            let r = simulate(&m, d, 4_000, 11);
            for (test, sim) in [(Test::McNemar, r.mcnemar), (Test::Fisher, r.fisher)] {
                let exact = m.power(test, d);
                let tol = 4.0 * r.standard_error(exact).max(1e-3);
                assert!(
                    (sim - exact).abs() <= tol,
                    "d {d} {test:?}: simulated {sim}, exact {exact}"
                );
            }
        }
        let still = simulate(&Model::new(160, 200, 0.0, 0.01), 0.0, 100, 1);
        let design = Design::new(160, 200, 0.01);
        assert_eq!(still.sequential_trials, design.trials_if_unchanged() as f64);
        assert_eq!(still.sequential, 0.0);
    }
}
