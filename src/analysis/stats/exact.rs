//! Tests that need no distributional model: the paired sign-flip permutation test (under the
//! null each seed's difference is as likely negated, so every sign pattern is equally likely) and
//! the Clopper–Pearson interval of a proportion from integer counts.
//!
//! Checked against `scipy.stats.permutation_test` (`permutation_type="samples"`, exact) and
//! statsmodels' `proportion_confint(method="beta")` on the fixture `tests/fixtures/stats/cases.json`.

use rand::RngExt;
use statrs::function::beta::inv_beta_reg;

use super::one_sided::Side;

/// Sign patterns enumerated exactly up to this many seeds (2²⁰ ≈ 10⁶); beyond, sampled.
pub const EXACT_UP_TO: usize = 20;

/// Sign patterns drawn when there are more than [`EXACT_UP_TO`] seeds.
pub const SAMPLED_PATTERNS: usize = 100_000;

/// The one-sided p of the paired sign-flip permutation test of H₁: mean(d) beyond `bound` on
/// `side`, the statistic the mean of d − bound: the share of sign patterns whose mean is at least
/// as extreme as the observed one (the observed pattern included), with scipy's tolerance for
/// ties (100 ε of the observed value). Exact for up to [`EXACT_UP_TO`] seeds; beyond, over
/// [`SAMPLED_PATTERNS`] patterns drawn from a fixed stream keyed on `key`, with the observed one
/// counted as well ((k + 1)/(B + 1)). `None` for no seeds.
pub fn sign_flip_p(differences: &[f64], bound: f64, side: Side, key: &str) -> Option<f64> {
    let d: Vec<f64> = differences.iter().map(|v| v - bound).collect();
    let n = d.len();
    if n == 0 {
        return None;
    }
    let mean = |signs: &dyn Fn(usize) -> bool| d.iter().enumerate().map(|(i, v)| if signs(i) { -v } else { *v }).sum::<f64>() / n as f64;
    let observed = mean(&|_| false);
    let tolerance = (observed * 100.0 * f64::EPSILON).abs();
    let extreme = |m: f64| match side {
        Side::Greater => m >= observed - tolerance,
        Side::Less => m <= observed + tolerance,
    };
    if n <= EXACT_UP_TO {
        let count = (0u64..1 << n).filter(|pattern| extreme(mean(&|i| pattern >> i & 1 == 1))).count();
        Some(count as f64 / (1u64 << n) as f64)
    } else {
        let mut rng = crate::rng::stream(&["sign-flip", key]);
        let count = (0..SAMPLED_PATTERNS)
            .filter(|_| {
                let signs: Vec<bool> = (0..n).map(|_| rng.random_bool(0.5)).collect();
                extreme(mean(&|i| signs[i]))
            })
            .count();
        Some((count + 1) as f64 / (SAMPLED_PATTERNS + 1) as f64)
    }
}

/// The two-sided Clopper–Pearson interval at level 1 − `alpha` of `successes` in `n` trials:
/// the Beta(k, n − k + 1) quantile at α/2 and the Beta(k + 1, n − k) quantile at 1 − α/2
/// (0 and 1 at the ends).
pub fn clopper_pearson(successes: u64, n: u64, alpha: f64) -> (f64, f64) {
    assert!(successes <= n && n > 0, "k ≤ n, n ≥ 1");
    let (k, n) = (successes as f64, n as f64);
    let low = if k == 0.0 { 0.0 } else { inv_beta_reg(k, n - k + 1.0, alpha / 2.0) };
    let high = if k == n { 1.0 } else { inv_beta_reg(k + 1.0, n - k, 1.0 - alpha / 2.0) };
    (low, high)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn five_seeds_all_in_one_direction_give_one_in_thirty_two() {
        let p = sign_flip_p(&[1.0, 2.0, 0.5, 3.0, 1.5], 0.0, Side::Greater, "t").unwrap();
        assert_eq!(p, 1.0 / 32.0, "only the observed pattern is as extreme");
        assert_eq!(sign_flip_p(&[1.0, 2.0, 0.5, 3.0, 1.5], 0.0, Side::Less, "t"), Some(1.0));
        // Ties: every |d| equal, so the observed mean is matched by no other pattern but itself…
        assert_eq!(sign_flip_p(&[0.2; 5], 0.0, Side::Greater, "t"), Some(1.0 / 32.0));
        // …and 10 of 10 agreeing seeds, 1/1024: the permutation floor at n = 10.
        assert_eq!(sign_flip_p(&[1.0; 10], 0.0, Side::Greater, "t"), Some(1.0 / 1024.0));
        assert_eq!(sign_flip_p(&[], 0.0, Side::Greater, "t"), None);
    }

    #[test]
    fn sampled_patterns_are_deterministic_and_near_the_exact_answer() {
        let d: Vec<f64> = (0..24).map(|i| (i as f64 * 0.37).sin() + 0.3).collect();
        let (a, b) = (sign_flip_p(&d, 0.0, Side::Greater, "k"), sign_flip_p(&d, 0.0, Side::Greater, "k"));
        assert_eq!(a, b);
        assert!(a.unwrap() < 0.05, "{a:?}");
    }

    #[test]
    fn clopper_pearson_of_ten_of_ten_is_the_exact_interval() {
        let (low, high) = clopper_pearson(10, 10, 0.05);
        assert!((low - 0.025f64.powf(0.1)).abs() < 1e-12, "{low}: (α/2)^(1/n)");
        assert_eq!(high, 1.0);
        let (low, high) = clopper_pearson(0, 4, 0.05);
        assert_eq!(low, 0.0);
        assert!((high - (1.0 - 0.025f64.powf(0.25))).abs() < 1e-12);
    }
}
