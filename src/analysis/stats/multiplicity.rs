//! Many tests at once: Holm's step-down adjustment of a family's p-values, and Stouffer's weighted
//! combination of independent one-sided p-values. Pure functions.
//!
//! Checked against statsmodels' `multipletests(method="holm")` and
//! `scipy.stats.combine_pvalues(method="stouffer", weights=…)` on the fixture
//! `tests/fixtures/stats/cases.json`, within 1e-9.

use statrs::distribution::{ContinuousCDF, Normal};

/// Holm's adjusted p-values, in the order given: sorted ascending p₍₁₎ ≤ … ≤ p₍ₘ₎,
/// p̃₍ᵢ₎ = max over j ≤ i of min(1, (m − j + 1)·p₍ⱼ₎). A test is rejected at family-wise level α
/// when its adjusted p is at most α. A NaN p (a test that could not be run) is left out of the
/// family and stays NaN.
pub fn holm(p: &[f64]) -> Vec<f64> {
    let mut order: Vec<usize> = (0..p.len()).filter(|&i| !p[i].is_nan()).collect();
    order.sort_by(|&a, &b| p[a].total_cmp(&p[b]).then(a.cmp(&b)));
    let m = order.len();
    let mut adjusted = vec![f64::NAN; p.len()];
    let mut running: f64 = 0.0;
    for (rank, &i) in order.iter().enumerate() {
        running = running.max(((m - rank) as f64 * p[i]).min(1.0));
        adjusted[i] = running;
    }
    adjusted
}

/// Stouffer's combination of one-sided p-values `p` with weights `w`:
/// Z = Σ wᵢ Φ⁻¹(1 − pᵢ) / √(Σ wᵢ²), combined p = 1 − Φ(Z). Returns (Z, p).
pub fn stouffer(p: &[f64], w: &[f64]) -> (f64, f64) {
    assert_eq!(p.len(), w.len(), "one weight per p-value");
    let normal = Normal::new(0.0, 1.0).expect("the standard normal");
    // Φ⁻¹(1 − p) = −Φ⁻¹(p): exact for small p, where 1 − p would round.
    let z = p.iter().zip(w).map(|(p, w)| -w * normal.inverse_cdf(*p)).sum::<f64>() / w.iter().map(|w| w * w).sum::<f64>().sqrt();
    (z, normal.cdf(-z))
}

/// Stouffer's weights for samples of sizes `n`: √(nᵢ / N), N = Σ nᵢ.
pub fn stouffer_weights(n: &[usize]) -> Vec<f64> {
    let total = n.iter().sum::<usize>() as f64;
    n.iter().map(|&k| (k as f64 / total).sqrt()).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn holm_steps_down_and_stays_monotone() {
        // m = 4, sorted 0.01, 0.03, 0.04, 0.2: 4·0.01 = 0.04; 3·0.03 = 0.09; 2·0.04 = 0.08, raised
        // to 0.09 (monotone); 1·0.2.
        let adj = holm(&[0.04, 0.01, 0.2, 0.03]);
        let want = [0.09, 0.04, 0.2, 0.09];
        for (a, w) in adj.iter().zip(want) {
            assert!((a - w).abs() < 1e-15, "{adj:?}");
        }
        assert_eq!(holm(&[0.9, 0.8]), vec![1.0, 1.0], "capped at 1");
        let with_nan = holm(&[0.01, f64::NAN, 0.04]);
        assert!(with_nan[1].is_nan() && (with_nan[0] - 0.02).abs() < 1e-15 && (with_nan[2] - 0.04).abs() < 1e-15);
    }

    #[test]
    fn stouffer_of_one_p_is_that_p_and_equal_weights_add_evidence() {
        let (_, p) = stouffer(&[0.03], &[1.0]);
        assert!((p - 0.03).abs() < 1e-9, "{p}");
        let (z, p) = stouffer(&[0.05, 0.05], &[1.0, 1.0]);
        assert!((z - 1.6448536269514722 * 2f64.sqrt()).abs() < 1e-9 && p < 0.05);
        let w = stouffer_weights(&[5, 15]);
        assert!((w[0] - 0.5).abs() < 1e-15 && (w[1] - 0.75f64.sqrt()).abs() < 1e-15);
    }
}
