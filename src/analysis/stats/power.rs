//! Power of the one-sided paired t test in the noncentral t model: the power at an effect, the
//! seeds needed for a power at an effect, and the minimum detectable effect at a number of
//! seeds; and the power of TOST (an equivalence within ±M) and the seeds it needs. Effects and
//! margins are in standard deviations of the paired differences (Cohen's d).
//!
//! Checked against statsmodels' `TTestPower` (`power`, `solve_power`), scipy's `nct` and, for
//! TOST, a simulation of 10⁵ draws, on the fixture `tests/fixtures/stats/cases.json`.

use statrs::distribution::{ContinuousCDF, Normal, StudentsT};
use statrs::function::beta::beta_reg;
use statrs::function::gamma::ln_gamma;

/// P(T ≤ t) for T noncentral t with `df` degrees of freedom and noncentrality `delta`: Lenth's
/// series (Applied Statistics algorithm AS 243), P = Φ(−δ) + ½ Σⱼ [pⱼ I_x(j + ½, ν/2) +
/// qⱼ I_x(j + 1, ν/2)], x = t²/(t² + ν), with Poisson weights pⱼ and qⱼ of δ²/2, summed until the
/// remaining weight is below 1e-16; for t < 0, 1 − P(T ≤ −t) at −δ.
pub fn nct_cdf(t: f64, df: f64, delta: f64) -> f64 {
    if t < 0.0 {
        return 1.0 - nct_cdf(-t, df, -delta);
    }
    let normal = Normal::new(0.0, 1.0).expect("the standard normal");
    let x = t * t / (t * t + df);
    let lambda = delta * delta / 2.0;
    let mut sum = 0.0;
    let mut weight_left = 1.0;
    for j in 0..10_000 {
        let j = j as f64;
        let p = (-lambda + j * lambda.ln() - ln_gamma(j + 1.0)).exp();
        let q = delta.signum() * (-lambda + (j + 0.5) * lambda.ln() - ln_gamma(j + 1.5)).exp();
        let (p, q) = if lambda == 0.0 { (if j == 0.0 { 1.0 } else { 0.0 }, 0.0) } else { (p, q) };
        sum += p * beta_reg(j + 0.5, df / 2.0, x) + q * beta_reg(j + 1.0, df / 2.0, x);
        weight_left -= p;
        // Past the Poisson weights' mode the terms fall faster than geometrically: stop when what
        // is left, or the term itself, is below 1e-17 (1 − Σp may never get there in floating
        // point; the term does).
        if j > lambda && (weight_left < 1e-17 || p < 1e-17) {
            break;
        }
    }
    (normal.cdf(-delta) + sum / 2.0).clamp(0.0, 1.0)
}

/// The power of the one-sided paired t test at level `alpha` with `n` seeds against an effect
/// of `d` standard deviations in the tested direction: P(T' > t₁₋α(n − 1)), T' noncentral t
/// with noncentrality d·√n.
pub fn power(d: f64, n: usize, alpha: f64) -> f64 {
    let df = (n - 1) as f64;
    let critical = StudentsT::new(0.0, 1.0, df).expect("n ≥ 2").inverse_cdf(1.0 - alpha);
    1.0 - nct_cdf(critical, df, d * (n as f64).sqrt())
}

/// The fewest seeds (≥ 2) at which the test has at least `target` power against `d` > 0, up
/// to 100,000 (`None` beyond).
pub fn seeds_needed(d: f64, alpha: f64, target: f64) -> Option<usize> {
    if d.is_nan() || d <= 0.0 {
        return None;
    }
    fewest_seeds(|n| power(d, n, alpha), target)
}

/// The power of TOST with `n` seeds, each one-sided test at `alpha`, against a margin of ±`m`
/// when the true difference is `d`: the noncentral-t closed form P(T(δ₋) < −t_c) − P(T(δ₊) ≤ t_c),
/// δ± = (d ± m)·√n, t_c = t₁₋α(n − 1), floored at 0. It leaves out the chance that both tests
/// fail at once, so it is a lower bound on the power (Bonferroni) and the seeds it asks for
/// are never too few: within the simulation's error from 10 seeds on, 0.02 under it at 6.
pub fn tost_power(d: f64, m: f64, n: usize, alpha: f64) -> f64 {
    let df = (n - 1) as f64;
    let critical = StudentsT::new(0.0, 1.0, df).expect("n ≥ 2").inverse_cdf(1.0 - alpha);
    let root = (n as f64).sqrt();
    (nct_cdf(-critical, df, (d - m) * root) - nct_cdf(critical, df, (d + m) * root)).max(0.0)
}

/// The fewest seeds (≥ 2) at which TOST within ±`m` has at least `target` power ([`tost_power`])
/// when the true difference is `d`, up to 100,000; `None` beyond, or where |d| ≥ m (no number of
/// seeds shows an equivalence the truth does not hold).
pub fn seeds_needed_tost(d: f64, m: f64, alpha: f64, target: f64) -> Option<usize> {
    if d.is_nan() || m.is_nan() || d.abs() >= m {
        return None;
    }
    fewest_seeds(|n| tost_power(d, m, n, alpha), target)
}

/// The fewest n ≥ 2, up to 100,000, with `power(n)` ≥ `target`, for a power that rises with n:
/// doubling to a bracket, then bisecting on whole seeds.
fn fewest_seeds(power: impl Fn(usize) -> f64, target: f64) -> Option<usize> {
    let (mut lo, mut hi) = (2usize, 2usize);
    while power(hi) < target {
        if hi > 100_000 {
            return None;
        }
        lo = hi;
        hi *= 2;
    }
    if power(lo) >= target {
        return Some(lo);
    }
    while hi - lo > 1 {
        let mid = (lo + hi) / 2;
        if power(mid) >= target {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    Some(hi)
}

/// The minimum detectable effect: the d (in standard deviations) the test detects with
/// `target` power at `n` seeds (bisection to 1e-12).
pub fn minimum_detectable(n: usize, alpha: f64, target: f64) -> f64 {
    let (mut lo, mut hi) = (0.0, 1.0);
    while power(hi, n, alpha) < target {
        lo = hi;
        hi *= 2.0;
    }
    while hi - lo > 1e-12 * hi.max(1.0) {
        let mid = (lo + hi) / 2.0;
        if power(mid, n, alpha) < target {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    (lo + hi) / 2.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn at_zero_noncentrality_it_is_students_t_and_five_seeds_detect_about_1_68_sd() {
        let t = StudentsT::new(0.0, 1.0, 4.0).unwrap();
        for x in [-3.0, -0.5, 0.0, 0.7, 2.5] {
            assert!((nct_cdf(x, 4.0, 0.0) - t.cdf(x)).abs() < 1e-13, "{x}");
        }
        // The figure the statistics issue quotes: at n = 5, one-sided α = 0.025, 80% power.
        let mde = minimum_detectable(5, 0.025, 0.8);
        assert!((mde - 1.68).abs() < 0.01, "{mde}");
        assert!((power(mde, 5, 0.025) - 0.8).abs() < 1e-9);
        assert_eq!(seeds_needed(mde * 1.001, 0.025, 0.8), Some(5), "just above the 5-seed MDE, 5 seeds");
        assert_eq!(seeds_needed(mde * 0.999, 0.025, 0.8), Some(6), "just below it, 6");
        assert!((power(0.0, 10, 0.025) - 0.025).abs() < 1e-12, "no effect: the level");
    }
}
