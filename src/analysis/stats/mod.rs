//! The statistics of the report: a mean with its 95% Student-t interval over seeds (ddof = 1),
//! paired differences per seed, and a stratified percentile bootstrap for seeds pooled across
//! environments (as rliable does); the one-sided tests and TOST (`one_sided`), Holm's adjustment
//! and Stouffer's combination (`multiplicity`) that confirmations are judged by; the sign-flip
//! permutation test and the Clopper–Pearson interval (`exact`); power, seeds needed and the
//! minimum detectable effect in the noncentral t model (`power`).

mod exact;
mod multiplicity;
mod one_sided;
mod power;

pub use exact::{clopper_pearson, sign_flip_p, EXACT_UP_TO, SAMPLED_PATTERNS};
pub use multiplicity::{holm, stouffer, stouffer_weights};
pub use one_sided::{one_sided_t, tost, OneSided, Side, Tost};
pub use power::{minimum_detectable, nct_cdf, power, seeds_needed, seeds_needed_tost, tost_power};

use rand::RngExt;
use statrs::distribution::{ContinuousCDF, StudentsT};

/// A mean over seeds with its sample standard deviation and 95% confidence interval.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Interval {
    pub n: usize,
    pub mean: f64,
    /// Sample standard deviation (ddof = 1); NaN for one value.
    pub std: f64,
    pub low: f64,
    pub high: f64,
}

impl Interval {
    /// Whether the whole interval lies above (`Some(true)`) or below (`Some(false)`) zero.
    pub fn sign(&self) -> Option<bool> {
        if self.low > 0.0 {
            Some(true)
        } else if self.high < 0.0 {
            Some(false)
        } else {
            None
        }
    }
}

/// An interval as the report's files keep it: no NaN (JSON has none), an absent bound instead.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Difference {
    pub n: usize,
    pub mean: f64,
    pub ci_low: Option<f64>,
    pub ci_high: Option<f64>,
}

/// Where a difference's 95% interval lies: "higher" (above 0), "lower" (below), "no difference
/// detected" (across 0), or "one seed, no interval".
pub fn direction(d: &Difference) -> &'static str {
    match (d.ci_low, d.ci_high) {
        (Some(l), _) if l > 0.0 => "higher",
        (_, Some(h)) if h < 0.0 => "lower",
        (Some(_), Some(_)) => "no difference detected",
        _ => "one seed, no interval",
    }
}

impl From<Interval> for Difference {
    fn from(i: Interval) -> Difference {
        let finite = |x: f64| x.is_finite().then_some(x);
        Difference { n: i.n, mean: i.mean, ci_low: finite(i.low), ci_high: finite(i.high) }
    }
}

/// `v` with `decimals` places, or as many more (up to three) as it takes not to print a value
/// that is not 0 as "0.0" or "-0.0" (an interval's end just below 0 must not read as 0); smaller
/// still, in scientific notation. An exact 0 (either sign) prints as 0.
fn places(v: f64, decimals: usize) -> String {
    if v == 0.0 {
        return format!("{:.decimals$}", 0.0);
    }
    match (decimals..=decimals + 3).find(|&d| v.abs() >= 0.5 * 10f64.powi(-(d as i32))) {
        Some(d) => format!("{v:.d$}"),
        None => format!("{v:.1e}"),
    }
}

impl Difference {
    /// "mean [low, high] (n = …)" with `decimals` places (no interval: said so); the mean and an
    /// end that are not 0 get the places they need not to print as 0, and `signed` puts a "+"
    /// before a positive mean (an exact 0 has none).
    pub fn words(&self, decimals: usize, signed: bool) -> String {
        let mean = places(self.mean, decimals);
        let mean = if signed && self.mean > 0.0 { format!("+{mean}") } else { mean };
        match (self.ci_low, self.ci_high) {
            (Some(l), Some(h)) => format!("{mean} [{}, {}] (n = {})", places(l, decimals), places(h, decimals), self.n),
            _ => format!("{mean} (n = {}, no interval)", self.n),
        }
    }
}

/// Mean ± t(0.975, n − 1)·s/√n of `values` (NaN bounds for fewer than two).
pub fn t_interval(values: &[f64]) -> Interval {
    let n = values.len();
    let mean = values.iter().sum::<f64>() / n as f64;
    if n < 2 {
        return Interval { n, mean, std: f64::NAN, low: f64::NAN, high: f64::NAN };
    }
    let std = (values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt();
    let t = StudentsT::new(0.0, 1.0, (n - 1) as f64).expect("n − 1 ≥ 1 degrees of freedom").inverse_cdf(0.975);
    let half = t * std / (n as f64).sqrt();
    Interval { n, mean, std, low: mean - half, high: mean + half }
}

/// Bootstrap replicates of the report (fixed, so the report is deterministic).
pub const BOOTSTRAP_SAMPLES: usize = 10_000;

/// A statistic of `strata` with its 95% percentile interval over [`BOOTSTRAP_SAMPLES`]
/// stratified-bootstrap replicates: each replicate draws every stratum's items with replacement
/// (as many as it has), strata in order, from `rng`; the interval's ends are the replicates at
/// ⌊0.025·B⌋ and ⌊0.975·B⌋ in sorted order. Returns (statistic, low, high); replicates where the
/// statistic is NaN sort last (`total_cmp`), so a NaN end says some replicate had none.
pub fn stratified_bootstrap<T: Clone>(strata: &[Vec<T>], statistic: impl Fn(&[Vec<T>]) -> f64, rng: &mut rand_chacha::ChaCha8Rng) -> (f64, f64, f64) {
    let point = statistic(strata);
    let mut replicates: Vec<f64> = (0..BOOTSTRAP_SAMPLES)
        .map(|_| {
            let resampled: Vec<Vec<T>> = strata.iter().map(|s| (0..s.len()).map(|_| s[rng.random_range(0..s.len())].clone()).collect()).collect();
            statistic(&resampled)
        })
        .collect();
    replicates.sort_by(f64::total_cmp);
    let at = |q: f64| replicates[((q * BOOTSTRAP_SAMPLES as f64) as usize).min(BOOTSTRAP_SAMPLES - 1)];
    (point, at(0.025), at(0.975))
}

/// The mean over `groups` (environments) of each group's mean (its seeds), with a 95%
/// percentile-bootstrap interval ([`stratified_bootstrap`], stratified by environment) from a
/// fixed stream keyed on `key`.
pub fn pooled_bootstrap(groups: &[Vec<f64>], key: &str) -> Interval {
    let statistic = |g: &[Vec<f64>]| g.iter().map(|g| g.iter().sum::<f64>() / g.len() as f64).sum::<f64>() / g.len() as f64;
    let n = groups.iter().map(Vec::len).sum();
    let (mean, low, high) = stratified_bootstrap(groups, statistic, &mut crate::rng::stream(&["bootstrap", key]));
    Interval { n, mean, std: f64::NAN, low, high }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_interval_end_just_below_zero_never_prints_as_zero() {
        let d = |low: f64, high: f64| Difference { n: 5, mean: 3.7, ci_low: Some(low), ci_high: Some(high) }.words(1, true);
        assert_eq!(d(-0.0123, 7.36), "+3.7 [-0.01, 7.4] (n = 5)");
        assert_eq!(d(-0.2, 1.44), "+3.7 [-0.2, 1.4] (n = 5)", "ends that print as they are keep their places");
        assert_eq!(d(0.0, 0.0), "+3.7 [0.0, 0.0] (n = 5)", "an exact 0 stays 0.0");
        assert_eq!(d(-0.0, 1.0), "+3.7 [0.0, 1.0] (n = 5)", "−0 is 0");
        assert_eq!(d(-2e-9, 1.0), "+3.7 [-2.0e-9, 1.0] (n = 5)", "beyond three more places, scientific");
    }

    #[test]
    fn a_mean_that_is_not_zero_never_prints_as_zero_and_zero_has_no_sign() {
        let d = |mean: f64, signed: bool| Difference { n: 5, mean, ci_low: Some(-1.0), ci_high: Some(1.0) }.words(1, signed);
        assert_eq!(d(0.0, true), "0.0 [-1.0, 1.0] (n = 5)", "an exact 0 is neither + nor −");
        assert_eq!(d(-0.0, true), "0.0 [-1.0, 1.0] (n = 5)");
        assert_eq!(d(0.03, true), "+0.03 [-1.0, 1.0] (n = 5)");
        assert_eq!(d(-0.03, false), "-0.03 [-1.0, 1.0] (n = 5)");
        assert_eq!(d(3.7, false), "3.7 [-1.0, 1.0] (n = 5)");
        assert_eq!(d(-3.7, true), "-3.7 [-1.0, 1.0] (n = 5)");
    }

    #[test]
    fn the_t_interval_matches_a_hand_computation() {
        // 1..5: mean 3, s = √2.5 = 1.5811; t(0.975, 4) = 2.776445; half-width 1.9632.
        let i = t_interval(&[1.0, 2.0, 3.0, 4.0, 5.0]);
        assert!((i.mean - 3.0).abs() < 1e-12 && (i.std - 2.5f64.sqrt()).abs() < 1e-12);
        assert!((i.high - i.mean - 2.776445 * 2.5f64.sqrt() / 5f64.sqrt()).abs() < 1e-5, "{i:?}");
        assert_eq!(i.sign(), Some(true));
        assert!(t_interval(&[1.0]).low.is_nan());
    }

    #[test]
    fn the_pooled_bootstrap_matches_the_exact_bootstrap_distribution_of_a_small_case() {
        // Two strata of three values: every resample of a stratum is one of 3³ = 27 equally likely
        // draws, so the statistic (the mean of the strata's means) has an exact bootstrap
        // distribution over 27² outcomes. The 10,000-sample percentiles must sit at its 2.5% and
        // 97.5% quantiles, give or take the Monte Carlo error (the exact CDF there within ±1%).
        let groups = vec![vec![0.0, 1.0, 5.0], vec![-2.0, 0.5, 4.0]];
        let means = |g: &[f64]| -> Vec<f64> {
            let mut out = Vec::new();
            for i in 0..3 {
                for j in 0..3 {
                    for k in 0..3 {
                        out.push((g[i] + g[j] + g[k]) / 3.0);
                    }
                }
            }
            out
        };
        let (a, b) = (means(&groups[0]), means(&groups[1]));
        let exact: Vec<f64> = a.iter().flat_map(|x| b.iter().map(move |y| (x + y) / 2.0)).collect();
        let cdf = |v: f64| exact.iter().filter(|&&x| x <= v + 1e-12).count() as f64 / exact.len() as f64;
        let below = |v: f64| exact.iter().filter(|&&x| x < v - 1e-12).count() as f64 / exact.len() as f64;
        let i = pooled_bootstrap(&groups, "exact");
        assert!((i.mean - (2.0 + 2.5 / 3.0) / 2.0).abs() < 1e-12, "{i:?}");
        // The exact distribution puts its 2.5% quantile at `low`: P(X < low) ≤ 3.5% and P(X ≤ low) ≥ 1.5%.
        assert!(below(i.low) <= 0.035 && cdf(i.low) >= 0.015, "low {}: P(<) {} P(≤) {}", i.low, below(i.low), cdf(i.low));
        assert!(below(i.high) <= 0.985 && cdf(i.high) >= 0.965, "high {}: P(<) {} P(≤) {}", i.high, below(i.high), cdf(i.high));
    }

    #[test]
    fn the_bootstrap_is_deterministic_and_covers_the_mean() {
        let groups = vec![vec![1.0, 2.0, 3.0, 4.0, 5.0], vec![-1.0, 0.0, 1.0, 2.0, 3.0]];
        let (a, again) = (pooled_bootstrap(&groups, "t"), pooled_bootstrap(&groups, "t"));
        assert_eq!((a.mean, a.low, a.high), (again.mean, again.low, again.high));
        assert!((a.mean - 2.0).abs() < 1e-12 && a.low < 2.0 && a.high > 2.0 && a.high - a.low < 3.0, "{a:?}");
        // A constant sample has a zero-width interval.
        let c = pooled_bootstrap(&[vec![2.0; 5]], "c");
        assert_eq!((c.low, c.high), (2.0, 2.0));
    }
}
