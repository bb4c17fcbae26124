//! The statistics of success rates: the Wilson interval of a rate, and exact tail
//! probabilities: the binomial point probability and tails, the hypergeometric lower tail
//! behind the one-sided Fisher exact test (the gate's power comparison), the exact McNemar
//! tests of paired outcomes (two-sided for a sweep, one-sided for the regression gate) and
//! the Clopper–Pearson upper bound of a proportion.
//!
//! Hand-written, not `statrs`: statrs is not a dependency, and its hypergeometric CDF sums
//! pmf terms built from ln Γ (`ln_binomial`) from 0 up, which costs O(k) per call and loses
//! ~1e-8 relative accuracy at n = 1e7, where these tails are tested to 1e-12 against 40-digit
//! mpmath (and to 1e-9 against scipy).
//!
//! Probabilities are evaluated as in C. Loader, "Fast and accurate computation of binomial
//! probabilities" (2000), the method of R's dbinom/dhyper/phyper: log-factorials are written
//! ln n! = (n + ½) ln n − n + ½ ln 2π + δ(n) with the Stirling remainder δ(n) (exact table for
//! n ≤ 15, asymptotic series above), so a binomial log-probability becomes
//!   ln b(x; n, p) = δ(n) − δ(x) − δ(n−x) − D(x, np) − D(n−x, nq) − ½ ln(2π x (n−x)/n),
//! with the deviance D(x, μ) = x ln(x/μ) + μ − x computed without cancellation. Unlike a
//! plain sum of ln Γ values (each ~1e8 at n = 1e7, so ~1e-8 absolute error), every term here
//! is small, which keeps ~1e-14 relative accuracy for n up to 1e7 and beyond. Tails are
//! summed from the point probability with the exact term ratio, always over the tail below
//! the mean (the other tail by complement), stopping when a term falls below ε·sum.

/// Wilson score interval for `k` successes in `n` trials at normal quantile `z`
/// (z = 1.959964 for 95%): (p̂ + z²/2n ± z √(p̂(1−p̂)/n + z²/4n²)) / (1 + z²/n).
pub fn wilson(k: u64, n: u64, z: f64) -> [f64; 2] {
    if n == 0 {
        return [0.0, 1.0];
    }
    let n_f = n as f64;
    let p = k as f64 / n_f;
    let z2 = z * z;
    let denom = 1.0 + z2 / n_f;
    let centre = p + z2 / (2.0 * n_f);
    let half = z * (p * (1.0 - p) / n_f + z2 / (4.0 * n_f * n_f)).sqrt();
    [
        ((centre - half) / denom).max(0.0),
        ((centre + half) / denom).min(1.0),
    ]
}

/// z for a two-sided 95% interval.
pub const Z95: f64 = 1.959_963_984_540_054;

/// successes / trials, 0 for no trials.
pub fn rate(k: u64, n: u64) -> f64 {
    if n == 0 {
        0.0
    } else {
        k as f64 / n as f64
    }
}
/// ln(2π).
const LN_2PI: f64 = 1.837_877_066_409_345_5;

/// δ(n) = ln n! − (n + ½) ln n + n − ½ ln 2π for n = 0..=15 (δ(0) := 0, never used).
/// Computed with 50-digit decimal arithmetic.
const STIRLERR: [f64; 16] = [
    0.0,
    0.08106146679532726,
    0.0413406959554093,
    0.02767792568499834,
    0.020790672103765093,
    0.016644691189821193,
    0.013876128823070748,
    0.01189670994589177,
    0.010411265261972096,
    0.009255462182712733,
    0.00833056343336287,
    0.007573675487951841,
    0.00694284010720953,
    0.006408994188004207,
    0.0059513701127588475,
    0.005554733551962801,
];

/// Stirling remainder δ(n): table for n ≤ 15, else the series
/// δ(n) = 1/(12n) − 1/(360n³) + 1/(1260n⁵) − 1/(1680n⁷) + 1/(1188n⁹) − …, truncated by n.
fn stirlerr(n: f64) -> f64 {
    const S0: f64 = 1.0 / 12.0;
    const S1: f64 = 1.0 / 360.0;
    const S2: f64 = 1.0 / 1260.0;
    const S3: f64 = 1.0 / 1680.0;
    const S4: f64 = 1.0 / 1188.0;
    if n <= 15.0 {
        return STIRLERR[n as usize];
    }
    let nn = n * n;
    if n > 500.0 {
        (S0 - S1 / nn) / n
    } else if n > 80.0 {
        (S0 - (S1 - S2 / nn) / nn) / n
    } else if n > 35.0 {
        (S0 - (S1 - (S2 - S3 / nn) / nn) / nn) / n
    } else {
        (S0 - (S1 - (S2 - (S3 - S4 / nn) / nn) / nn) / nn) / n
    }
}

/// Deviance D(x, μ) = x ln(x/μ) + μ − x. Near x = μ it uses the series
/// D = (x−μ)v + 2x Σ_{j≥1} v^{2j+1}/(2j+1) with v = (x−μ)/(x+μ), free of cancellation.
fn bd0(x: f64, mu: f64) -> f64 {
    if (x - mu).abs() < 0.1 * (x + mu) {
        let mut v = (x - mu) / (x + mu);
        let mut s = (x - mu) * v;
        if s.abs() < f64::MIN_POSITIVE {
            return s;
        }
        let mut ej = 2.0 * x * v;
        v *= v;
        for j in 1..1000 {
            ej *= v;
            let s1 = s + ej / (2 * j + 1) as f64;
            if s1 == s {
                return s1;
            }
            s = s1;
        }
    }
    x * (x / mu).ln() + mu - x
}

/// ln P[X = x], X ~ Bin(n, p), q = 1 − p given separately for accuracy (Loader's formula).
fn ln_dbinom(x: f64, n: f64, p: f64, q: f64) -> f64 {
    if x < 0.0 || x > n {
        return f64::NEG_INFINITY;
    }
    if p == 0.0 {
        return if x == 0.0 { 0.0 } else { f64::NEG_INFINITY };
    }
    if q == 0.0 {
        return if x == n { 0.0 } else { f64::NEG_INFINITY };
    }
    if x == 0.0 {
        if n == 0.0 {
            return 0.0;
        }
        // n ln q, via the deviance when q is near 1.
        return if p < 0.1 {
            -bd0(n, n * q) - n * p
        } else {
            n * q.ln()
        };
    }
    if x == n {
        return if q < 0.1 {
            -bd0(n, n * p) - n * q
        } else {
            n * p.ln()
        };
    }
    let lc = stirlerr(n) - stirlerr(x) - stirlerr(n - x) - bd0(x, n * p) - bd0(n - x, n * q);
    let lf = LN_2PI + x.ln() + (-x / n).ln_1p();
    lc - 0.5 * lf
}

/// ln P[X = x], X ~ Hypergeometric(r successes, b failures, m draws), as in R's dhyper:
/// h(x) = b(x; r, p) · b(m−x; b, p) / b(m; r+b, p) with p = m/(r+b), which holds for any p.
fn ln_dhyper(x: f64, r: f64, b: f64, m: f64) -> f64 {
    if x < 0.0 || x > r || x > m || m - x > b {
        return f64::NEG_INFINITY;
    }
    if m == 0.0 {
        return 0.0;
    }
    let total = r + b;
    let p = m / total;
    let q = (total - m) / total;
    ln_dbinom(x, r, p, q) + ln_dbinom(m - x, b, p, q) - ln_dbinom(m, total, p, q)
}

/// P[X ≤ x] for X ~ Hypergeometric(r, b, m) (R's phyper/pdhyper): the tail below the mean is
/// h(x)·(1 + Σ_j Π ratios), with h(x−1)/h(x) = x (b−m+x) / ((m+1−x)(r+1−x)); the tail above
/// the mean is obtained by swapping successes and failures and taking the complement.
fn hyper_cdf(x: u64, r: u64, b: u64, m: u64) -> f64 {
    let (mut x, mut r, mut b, m) = (x as f64, r as f64, b as f64, m as f64);
    let mut lower = true;
    if x * (r + b) > m * r {
        std::mem::swap(&mut r, &mut b);
        x = m - x - 1.0;
        lower = false;
    }
    let (zero, one) = if lower { (0.0, 1.0) } else { (1.0, 0.0) };
    if x < 0.0 || x < m - b {
        return zero;
    }
    if x >= r || x >= m {
        return one;
    }
    let ld = ln_dhyper(x, r, b, m);
    tail_sum(
        ld,
        x,
        |j| j * (b - m + j) / (m + 1.0 - j) / (r + 1.0 - j),
        lower,
    )
}

/// One-sided Fisher exact test: the p-value of H1 "the new success probability is lower than
/// the baseline's", from the 2×2 table
///
/// ```text
///            success          failure
/// baseline   k_base           n_base − k_base
/// new        k_new            n_new − k_new
/// ```
///
/// Given the margins, the new run's successes X follow the hypergeometric law
/// P[X = x] = C(K, x) C(N−K, n_new−x) / C(N, n_new) with K = k_base + k_new, N = n_base + n_new,
/// and the p-value is P[X ≤ k_new] (tables with as few or fewer new successes). This equals
/// `scipy.stats.fisher_exact([[k_base, n_base-k_base], [k_new, n_new-k_new]],
/// alternative="greater").pvalue`. With `n_new == 0` or `n_base == 0` it is 1.
///
/// Panics if `k_base > n_base` or `k_new > n_new`.
pub fn fisher_one_sided_lower(k_base: u64, n_base: u64, k_new: u64, n_new: u64) -> f64 {
    assert!(
        k_base <= n_base && k_new <= n_new,
        "fisher_one_sided_lower: successes exceed trials ({k_base}/{n_base}, {k_new}/{n_new})"
    );
    let successes = k_base + k_new;
    let failures = (n_base - k_base) + (n_new - k_new);
    hyper_cdf(k_new, successes, failures, n_new)
}

/// Binomial lower tail P[X ≤ k], X ~ Bin(n, p): b(k)·(1 + Σ_j Π ratios) with
/// b(x−1)/b(x) = x q / ((n−x+1) p), summed on the side of the mean (else 1 − upper tail, the
/// upper tail being the lower tail of n − X ~ Bin(n, 1 − p)). Equals
/// `scipy.stats.binom.cdf(k, n, p)`.
///
/// Panics if `p` is not in [0, 1].
pub fn binomial_lower_tail(k: u64, n: u64, p: f64) -> f64 {
    assert!(
        (0.0..=1.0).contains(&p),
        "binomial_lower_tail: p = {p} is not a probability"
    );
    if k >= n || p == 0.0 {
        return 1.0;
    }
    if p == 1.0 {
        return 0.0;
    }
    let nf = n as f64;
    let (mut x, mut p, mut q) = (k as f64, p, 1.0 - p);
    let mut lower = true;
    if x > nf * p {
        // P[X ≤ k] = 1 − P[n − X ≤ n − k − 1], n − X ~ Bin(n, q).
        x = nf - x - 1.0;
        std::mem::swap(&mut p, &mut q);
        lower = false;
    }
    let ld = ln_dbinom(x, nf, p, q);
    tail_sum(ld, x, |j| j * q / ((nf - j + 1.0) * p), lower)
}

/// Exact two-sided McNemar test of paired binary outcomes: with b pairs that went
/// success → failure and c that went failure → success, under H0 (no change) the b of the
/// n = b + c discordant pairs follow X ~ Bin(n, ½), and
///   p = min(1, 2 · P[X ≤ min(b, c)]),
/// the doubled smaller tail (as `scipy.stats.binomtest(b, b + c, 0.5).pvalue`, which is the
/// same for the symmetric Bin(n, ½)). No discordant pairs (n = 0) give p = 1.
pub fn mcnemar_exact(b: u64, c: u64) -> f64 {
    let n = b + c;
    if n == 0 {
        return 1.0;
    }
    (2.0 * binomial_lower_tail(b.min(c), n, 0.5)).min(1.0)
}

/// Exact one-sided McNemar test of paired binary outcomes: the p-value of H1 "the new
/// build turns more trials from success into failure (b) than from failure into success
/// (c)". Under H0 (no change, or a change that helps) each of the n = b + c discordant
/// pairs is a b with probability ≤ ½ (McNemar 1947; conditional exact form as in Agresti,
/// *Categorical Data Analysis*, 3rd ed., §11.1), so
///   p = P[X ≥ b] = P[X ≤ c],  X ~ Bin(n, ½),
/// (equal by the symmetry of Bin(n, ½); `scipy.stats.binomtest(b, b + c, 0.5,
/// alternative="greater").pvalue`). No discordant pairs (n = 0) give p = 1.
pub fn mcnemar_one_sided(b: u64, c: u64) -> f64 {
    binomial_lower_tail(c, b + c, 0.5)
}

/// The discordant pairs of paired success flags `(reference, new)`: b, the pairs that went
/// success → failure, and c, the pairs that went failure → success.
pub fn discordant_pairs(pairs: impl IntoIterator<Item = (bool, bool)>) -> (u64, u64) {
    let (mut b, mut c) = (0u64, 0u64);
    for pair in pairs {
        match pair {
            (true, false) => b += 1,
            (false, true) => c += 1,
            _ => {}
        }
    }
    (b, c)
}

/// Binomial point probability P[X = k], X ~ Bin(n, p) (Loader's saddle-point form, as
/// `scipy.stats.binom.pmf(k, n, p)`); 0 for k > n.
///
/// Panics if `p` is not in [0, 1].
pub fn binomial_pmf(k: u64, n: u64, p: f64) -> f64 {
    assert!(
        (0.0..=1.0).contains(&p),
        "binomial_pmf: p = {p} is not a probability"
    );
    ln_dbinom(k as f64, n as f64, p, 1.0 - p).exp()
}

/// Binomial upper tail P[X ≥ k], X ~ Bin(n, p), as the lower tail of n − X ~ Bin(n, 1 − p)
/// (so a small upper tail keeps its relative accuracy); 1 for k = 0, 0 for k > n.
///
/// Panics if `p` is not in [0, 1].
pub fn binomial_upper_tail(k: u64, n: u64, p: f64) -> f64 {
    if k == 0 {
        return 1.0;
    }
    if k > n {
        return 0.0;
    }
    binomial_lower_tail(n - k, n, 1.0 - p)
}

/// One-sided upper confidence bound of a binomial proportion (Clopper & Pearson, "The use of
/// confidence or fiducial limits illustrated in the case of the binomial", Biometrika 26,
/// 1934): the p_U with P[Bin(n, p_U) ≤ k] = `beta`, so P(p_U < p) ≤ `beta` for every true p.
/// Closed form 1 − β^(1/n) for k = 0; otherwise found by bisection (the tail falls as p
/// grows) to 1e-12. 1 for k ≥ n or n = 0.
///
/// Panics unless 0 < `beta` < 1.
pub fn clopper_pearson_upper(k: u64, n: u64, beta: f64) -> f64 {
    assert!(
        beta > 0.0 && beta < 1.0,
        "clopper_pearson_upper: beta = {beta} is not in (0, 1)"
    );
    if k >= n {
        return 1.0;
    }
    if k == 0 {
        return 1.0 - beta.powf(1.0 / n as f64);
    }
    let (mut lo, mut hi) = (k as f64 / n as f64, 1.0);
    while hi - lo > 1e-12 {
        let mid = 0.5 * (lo + hi);
        if binomial_lower_tail(k, n, mid) > beta {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    hi
}

/// A lower tail P[X ≤ x] = d(x) · (1 + Σ_{j ≤ x} Π ratio) from the log-density `ld` at x
/// and the ratio d(j − 1) / d(j) of neighbouring terms, summed downwards until the terms
/// stop mattering; `lower = false` returns the complement.
fn tail_sum(ld: f64, x: f64, ratio: impl Fn(f64) -> f64, lower: bool) -> f64 {
    let (mut sum, mut term, mut j) = (0.0f64, 1.0f64, x);
    while j > 0.0 && term >= f64::EPSILON * sum {
        term *= ratio(j);
        if term == 0.0 {
            break;
        }
        sum += term;
        j -= 1.0;
    }
    let tail = (ld + sum.ln_1p()).exp();
    if lower {
        tail.min(1.0)
    } else {
        (1.0 - tail).max(0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(got: f64, want: f64, what: &str) {
        let tol = 1e-9 * want.abs().max(f64::MIN_POSITIVE);
        assert!(
            (got - want).abs() <= tol,
            "{what}: got {got:e}, scipy {want:e}, rel err {:e}",
            ((got - want) / want).abs()
        );
    }

    /// (k_base, n_base, k_new, n_new, p) with p from scipy 1.17.1:
    /// `scipy.stats.fisher_exact([[k_base, n_base-k_base], [k_new, n_new-k_new]],
    /// alternative="greater").pvalue` (identical to `alternative="less"` on the rows swapped,
    /// and to `scipy.stats.hypergeom.cdf(k_new, n_base+n_new, k_base+k_new, n_new)`).
    const FISHER_REFS: &[(u64, u64, u64, u64, f64)] = &[
        (800, 1000, 500, 1000, 5.490825046811721e-46),
        (500, 1000, 500, 1000, 0.5178345519517917), // equal rates
        (0, 10, 0, 10, 1.0),                        // 0 successes
        (10, 10, 10, 10, 1.0),                      // all successes
        (10, 10, 0, 10, 5.412544112234515e-06),     // all → none: 1/C(20,10)
        (0, 10, 10, 10, 1.0),
        (1, 1, 0, 1, 0.5), // n = 1
        (0, 1, 1, 1, 1.0),
        (90000, 100000, 89700, 100000, 0.013415768453867457), // large n
        (50000, 100000, 50400, 100000, 0.9635409138368176),   // new higher
        (12, 20, 3, 15, 0.020336825722036343),
        (9500, 10000, 9450, 10000, 0.0601329515932754),
        (5, 1000, 0, 1000, 0.0310937892581744),
        (700, 1000, 3300, 5000, 0.007613814958525195), // unequal trial counts
        (3, 4, 1, 1, 1.0),
        (0, 5, 0, 1, 1.0),
    ];

    /// (k, n, p, P[X ≤ k]) with the value from scipy 1.17.1 `scipy.stats.binom.cdf(k, n, p)`.
    const BINOM_REFS: &[(u64, u64, f64, f64)] = &[
        (0, 10, 0.5, 0.0009765625),
        (10, 10, 0.3, 1.0),
        (0, 1, 0.3, 0.7),
        (500, 1000, 0.5, 0.5126125090891802),
        (49500, 100000, 0.5, 0.0007911799394257577),
        (79000, 100000, 0.8, 2.009887062041828e-15),
        (3, 100, 0.1, 0.00783648712118442),
        (0, 100000, 1e-05, 0.3678776017665722),
        (4_999_000, 10_000_000, 0.5, 0.26364792810335774),
        (95, 100, 0.99, 0.0034323215877545333),
        (1, 1, 0.5, 1.0),
        (7, 20, 0.6, 0.021028927477771155),
    ];

    /// Hand values: no discordant pairs; 1 vs 9 (2·(1 + 10)/1024); a tie.
    #[test]
    fn mcnemar_hand_values() {
        assert_eq!(mcnemar_exact(0, 0), 1.0);
        close(mcnemar_exact(1, 9), 0.021484375, "mcnemar(1, 9)");
        close(mcnemar_exact(9, 1), 0.021484375, "mcnemar(9, 1)");
        assert_eq!(mcnemar_exact(5, 5), 1.0);
        close(mcnemar_exact(0, 10), 2.0 / 1024.0, "mcnemar(0, 10)");
    }

    /// One-sided McNemar: exact binomial fractions (the sweep's friction 0.2 and 0.1 pairs,
    /// 13 and 21 trials lost and none gained, give 2^-13 and 2^-21).
    #[test]
    fn mcnemar_one_sided_hand_values() {
        assert_eq!(mcnemar_one_sided(0, 0), 1.0);
        close(mcnemar_one_sided(13, 0), 2f64.powi(-13), "13 vs 0");
        close(mcnemar_one_sided(21, 0), 2f64.powi(-21), "21 vs 0");
        close(mcnemar_one_sided(9, 1), 11.0 / 1024.0, "9 vs 1");
        close(mcnemar_one_sided(3, 5), 219.0 / 256.0, "3 vs 5");
        close(mcnemar_one_sided(0, 4), 1.0, "0 vs 4");
        // Half the two-sided p whenever b > c.
        close(
            2.0 * mcnemar_one_sided(9, 1),
            mcnemar_exact(9, 1),
            "two-sided",
        );
        assert_eq!(
            discordant_pairs([(true, false), (false, true), (true, true), (true, false)]),
            (2, 1)
        );
    }

    /// (k, n, p, value) against 40-digit mpmath 1.3.0 sums of C(n, i) p^i (1−p)^(n−i), to
    /// 1e-12 relative.
    const PMF_MPMATH: &[(u64, u64, f64, f64)] = &[
        (7, 20, 0.3, 0.164_261_985_217_236_5),
        (0, 1000, 0.001, 0.367_695_424_770_964_04),
        (500, 1000, 0.5, 0.025_225_018_178_360_802),
        (160, 200, 0.8, 0.070_369_599_041_686_68),
        (3, 10, 0.5, 0.117_187_5),
    ];
    const UPPER_MPMATH: &[(u64, u64, f64, f64)] = &[
        (7, 160, 0.025, 0.108_025_020_115_609_84),
        (13, 200, 0.05, 0.203_515_654_011_543_53),
        (950, 1000, 0.9, 5.995_167_632_379_62e-9),
        (1, 10, 0.01, 0.095_617_924_991_195_51),
    ];
    /// (k, n, beta, p_U) with p_U found by 200 bisection steps on the 40-digit mpmath tail.
    const CLOPPER_PEARSON_MPMATH: &[(u64, u64, f64, f64)] = &[
        (0, 100, 0.05, 0.029_513_049_607_039_935),
        (3, 50, 0.05, 0.147_837_176_364_181_24),
        (1, 200, 0.05, 0.023_498_470_434_950_709),
        (10, 75, 0.01, 0.250_666_569_287_878_9),
    ];

    #[test]
    fn pmf_upper_tail_and_clopper_pearson_match_mpmath() {
        let rel = |got: f64, want: f64, what: String, tol: f64| {
            let r = ((got - want) / want).abs();
            assert!(r < tol, "{what}: {got:e} vs {want:e}, rel {r:e}");
        };
        for &(k, n, p, want) in PMF_MPMATH {
            rel(
                binomial_pmf(k, n, p),
                want,
                format!("pmf({k}, {n}, {p})"),
                1e-12,
            );
        }
        for &(k, n, p, want) in UPPER_MPMATH {
            let got = binomial_upper_tail(k, n, p);
            rel(got, want, format!("upper({k}, {n}, {p})"), 1e-12);
        }
        for &(k, n, b, want) in CLOPPER_PEARSON_MPMATH {
            let got = clopper_pearson_upper(k, n, b);
            rel(got, want, format!("cp({k}, {n}, {b})"), 1e-9);
        }
        assert_eq!(binomial_upper_tail(0, 5, 0.3), 1.0);
        assert_eq!(binomial_upper_tail(6, 5, 0.3), 0.0);
        assert_eq!(binomial_pmf(6, 5, 0.3), 0.0);
        assert_eq!(clopper_pearson_upper(5, 5, 0.05), 1.0);
    }

    #[test]
    fn fisher_matches_scipy() {
        for &(kb, nb, kn, nn, want) in FISHER_REFS {
            let got = fisher_one_sided_lower(kb, nb, kn, nn);
            close(got, want, &format!("fisher({kb}/{nb} vs {kn}/{nn})"));
        }
    }

    /// Cases checked against 40-digit mpmath 1.3.0 (pmf from `mpmath.loggamma`, tail summed by
    /// the term ratio at 40 digits), to 1e-12 relative: (k_base, n_base, k_new, n_new, p).
    /// At n = 1e7 scipy 1.17.1 itself is off by 2.4e-9 relative:
    /// `fisher_exact([[8000000, 2000000], [7998000, 2002000]], alternative="greater")` gives
    /// 0.13194040218546907, the 40-digit value is 0.13194040187322963791.
    const FISHER_MPMATH: &[(u64, u64, u64, u64, f64)] = &[
        (
            8_000_000,
            10_000_000,
            7_998_000,
            10_000_000,
            0.131_940_401_873_229_64,
        ),
        (90000, 100000, 89700, 100000, 0.013_415_768_453_570_087),
        (800, 1000, 500, 1000, 5.490_825_046_811_734e-46),
        (700, 1000, 3300, 5000, 0.007_613_814_958_525_203),
        (9500, 10000, 9450, 10000, 0.060_132_951_593_275_3),
    ];

    /// (k, n, p, P[X ≤ k]) against 40-digit mpmath as above, to 1e-12 relative.
    const BINOM_MPMATH: &[(u64, u64, f64, f64)] = &[
        (4_999_000, 10_000_000, 0.5, 0.263_647_928_103_321_9),
        (49500, 100000, 0.5, 0.000_791_179_939_425_797_8),
        (79000, 100000, 0.8, 2.009_887_062_041_380_5e-15),
    ];

    #[test]
    fn statistics_match_40_digit_references() {
        for &(kb, nb, kn, nn, want) in FISHER_MPMATH {
            let got = fisher_one_sided_lower(kb, nb, kn, nn);
            let rel = ((got - want) / want).abs();
            assert!(
                rel < 1e-12,
                "fisher({kb}/{nb} vs {kn}/{nn}): {got:e} vs {want:e}, rel {rel:e}"
            );
        }
        for &(k, n, p, want) in BINOM_MPMATH {
            let got = binomial_lower_tail(k, n, p);
            let rel = ((got - want) / want).abs();
            assert!(
                rel < 1e-12,
                "binom({k}, {n}, {p}): {got:e} vs {want:e}, rel {rel:e}"
            );
        }
        // And scipy's value at n = 1e7 is within its own 2.4e-9 of ours.
        let got = fisher_one_sided_lower(8_000_000, 10_000_000, 7_998_000, 10_000_000);
        assert!(((got - 0.13194040218546907) / got).abs() < 3e-9);
    }

    #[test]
    fn binomial_matches_scipy() {
        for &(k, n, p, want) in BINOM_REFS {
            close(
                binomial_lower_tail(k, n, p),
                want,
                &format!("binom.cdf({k}, {n}, {p})"),
            );
        }
    }

    #[test]
    fn statistics_edge_cases() {
        // No trials on either side: nothing can be concluded.
        assert_eq!(fisher_one_sided_lower(5, 10, 0, 0), 1.0);
        assert_eq!(fisher_one_sided_lower(0, 0, 3, 10), 1.0);
        assert_eq!(binomial_lower_tail(3, 10, 0.0), 1.0);
        assert_eq!(binomial_lower_tail(3, 10, 1.0), 0.0);
        assert_eq!(binomial_lower_tail(0, 0, 0.5), 1.0);
        // A p-value far below f64's range underflows to 0, which still reads as p < alpha.
        let p = fisher_one_sided_lower(1_000_000, 1_000_000, 0, 1_000_000);
        assert!((0.0..1e-300).contains(&p));
        // Fisher's p is monotone in the new successes and always a probability.
        let mut last = 0.0;
        for kn in 0..=50 {
            let p = fisher_one_sided_lower(40, 50, kn, 50);
            assert!((0.0..=1.0).contains(&p) && p >= last, "kn = {kn}: {p}");
            last = p;
        }
        assert_eq!(last, 1.0);
    }

    #[test]
    fn binomial_tail_sums_to_one() {
        // P[X ≤ k] − P[X ≤ k−1] summed over k is 1; checks both tail branches agree.
        let n = 40;
        let p = 0.3;
        let mut prev = 0.0;
        let mut total = 0.0;
        for k in 0..=n {
            let c = binomial_lower_tail(k, n, p);
            total += c - prev;
            prev = c;
        }
        assert!((total - 1.0).abs() < 1e-14);
    }

    /// Values from statsmodels `proportion_confint(k, n, alpha=0.05, method="wilson")`.
    #[test]
    fn wilson_matches_known_values() {
        let cases = [
            (50u64, 100u64, [0.403_831_7, 0.596_168_3]),
            (0, 10, [0.0, 0.277_532_8]),
            (10, 10, [0.722_467_2, 1.0]),
            (81, 263, [0.255_288_5, 0.366_209_6]),
        ];
        for (k, n, want) in cases {
            let got = wilson(k, n, Z95);
            assert!(
                (got[0] - want[0]).abs() < 1e-6,
                "{k}/{n}: {got:?} vs {want:?}"
            );
            assert!(
                (got[1] - want[1]).abs() < 1e-6,
                "{k}/{n}: {got:?} vs {want:?}"
            );
        }
    }
}
