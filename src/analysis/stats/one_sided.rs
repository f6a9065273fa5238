//! One-sided tests on per-seed paired differences d = A − B, in the Student-t model: the test of a
//! registered hypothesis that Δ (the mean difference) lies beyond a bound, and the two one-sided
//! tests (TOST) of an equivalence within ±M. Pure functions: values in, numbers out.
//!
//! Checked against `scipy.stats.ttest_rel` (with `alternative`) and statsmodels' `ttost_paired`
//! on the fixture `tests/fixtures/stats/cases.json` (its script beside it), within 1e-9.

use statrs::distribution::{ContinuousCDF, StudentsT};

/// Which side of the bound the hypothesis puts Δ.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side {
    /// H₁: Δ > bound.
    Greater,
    /// H₁: Δ < bound.
    Less,
}

/// A one-sided t test of H₁: Δ beyond `bound` (H₀: Δ on the other side or at it).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OneSided {
    pub n: usize,
    pub mean: f64,
    /// Sample standard deviation of the differences (ddof = 1).
    pub std: f64,
    /// t = (mean − bound) / (std / √n), on n − 1 degrees of freedom.
    pub t: f64,
    /// P(T ≥ t) for `Greater`, P(T ≤ t) for `Less`: NaN below two values, or when every
    /// difference equals the bound.
    pub p: f64,
}

/// The one-sided paired t test of `differences` against `bound` on `side`. With no spread (every
/// difference the same) t is ±∞ and p is 0 or 1 as the mean lies on the hypothesis's side or not
/// (NaN when it equals the bound), as scipy gives it.
pub fn one_sided_t(differences: &[f64], bound: f64, side: Side) -> OneSided {
    let n = differences.len();
    let mean = differences.iter().sum::<f64>() / n as f64;
    if n < 2 {
        return OneSided { n, mean, std: f64::NAN, t: f64::NAN, p: f64::NAN };
    }
    let std = (differences.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt();
    let t = (mean - bound) / (std / (n as f64).sqrt());
    let toward = match side {
        Side::Greater => t,
        Side::Less => -t,
    };
    let p = if toward.is_nan() {
        f64::NAN
    } else {
        // P(T ≥ toward) = F(−toward), by symmetry: exact in the tail where 1 − F(t) would round.
        StudentsT::new(0.0, 1.0, (n - 1) as f64).expect("n − 1 ≥ 1 degrees of freedom").cdf(-toward)
    };
    OneSided { n, mean, std, t, p }
}

/// The two one-sided tests of an equivalence |Δ| < M: Δ > −M and Δ < M, each at the claim's α;
/// equivalence is shown when both reject, so its p is the larger of the two.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tost {
    pub lower: OneSided,
    pub upper: OneSided,
    pub p: f64,
}

/// TOST of `differences` within ±`margin` (`margin` > 0).
pub fn tost(differences: &[f64], margin: f64) -> Tost {
    let lower = one_sided_t(differences, -margin, Side::Greater);
    let upper = one_sided_t(differences, margin, Side::Less);
    Tost { lower, upper, p: lower.p.max(upper.p) }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_two_sides_split_the_two_sided_p_and_a_bound_shifts_the_differences() {
        let d = [1.0, 2.0, 3.0, 4.0, 5.0];
        let (g, l) = (one_sided_t(&d, 0.0, Side::Greater), one_sided_t(&d, 0.0, Side::Less));
        assert!((g.p + l.p - 1.0).abs() < 1e-12, "{g:?} {l:?}");
        // t = 3 / (√2.5 / √5) = 4.2426…; P(T₄ ≥ 4.2426) = 0.0066178 (scipy's t.sf).
        assert!((g.t - 3.0 / (2.5f64.sqrt() / 5f64.sqrt())).abs() < 1e-12);
        assert!((g.p - 0.0066178).abs() < 1e-7, "{}", g.p);
        let shifted: Vec<f64> = d.iter().map(|v| v - 1.5).collect();
        assert_eq!(one_sided_t(&d, 1.5, Side::Greater).t, one_sided_t(&shifted, 0.0, Side::Greater).t);
        assert!(one_sided_t(&[1.0], 0.0, Side::Greater).p.is_nan());
        assert_eq!(one_sided_t(&[2.0, 2.0], 0.0, Side::Greater).p, 0.0, "no spread, above the bound");
        assert_eq!(one_sided_t(&[2.0, 2.0], 0.0, Side::Less).p, 1.0);
        assert!(one_sided_t(&[0.0, 0.0], 0.0, Side::Less).p.is_nan());
    }

    #[test]
    fn tost_is_the_larger_of_its_two_tests() {
        let t = tost(&[-0.4, 0.3, 1.1, -1.0, 0.2], 2.0);
        assert_eq!(t.p, t.lower.p.max(t.upper.p));
        assert!(t.p < 0.025, "small differences, a wide margin: equivalent");
        assert!(tost(&[-0.4, 0.3, 1.1, -1.0, 0.2], 0.1).p > 0.4, "a margin inside the spread: not shown (statsmodels: 0.437)");
    }
}
