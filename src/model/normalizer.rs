//! Running mean and standard deviation per dimension (Welford), as Tschantz normalises states,
//! actions and state deltas: population std, clamped below at 1e-8.

use serde::{Deserialize, Serialize};

/// Smallest standard deviation used to divide by (a constant dimension normalises to 0).
pub const MIN_STD: f64 = 1e-8;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Normalizer {
    count: u64,
    mean: Vec<f64>,
    /// Sum of squared deviations from the running mean (Welford's M2).
    m2: Vec<f64>,
}

impl Normalizer {
    pub fn new(dim: usize) -> Self {
        Self { count: 0, mean: vec![0.0; dim], m2: vec![0.0; dim] }
    }

    /// Welford's update with one observation.
    pub fn update(&mut self, x: &[f64]) {
        assert_eq!(x.len(), self.mean.len());
        self.count += 1;
        let n = self.count as f64;
        for ((mean, m2), &xi) in self.mean.iter_mut().zip(self.m2.iter_mut()).zip(x) {
            let delta = xi - *mean;
            *mean += delta / n;
            *m2 += delta * (xi - *mean);
        }
    }

    pub fn count(&self) -> u64 {
        self.count
    }

    pub fn mean(&self) -> &[f64] {
        &self.mean
    }

    /// Population standard deviation, at least `MIN_STD` (and exactly that before any data).
    pub fn std(&self) -> Vec<f64> {
        let n = self.count.max(1) as f64;
        self.m2.iter().map(|m2| (m2 / n).sqrt().max(MIN_STD)).collect()
    }

    /// `(x − mean) / std`, written into `out`.
    pub fn normalize_into(&self, x: &[f64], std: &[f64], out: &mut Vec<f32>) {
        out.extend(x.iter().zip(&self.mean).zip(std).map(|((x, m), s)| ((x - m) / s) as f32));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn welford_agrees_with_a_two_pass_mean_and_std() {
        let mut rng = crate::rng::stream(&["normalizer"]);
        // Offsets far from zero make the naive one-pass formula lose digits; Welford must not.
        let data: Vec<[f64; 3]> = (0..5000)
            .map(|_| {
                let u = |r: &mut _| crate::rng::uniform(r, -1.0, 1.0);
                [1e6 + u(&mut rng), 3.0 * crate::rng::standard_normal(&mut rng), 0.25]
            })
            .collect();
        let mut norm = Normalizer::new(3);
        data.iter().for_each(|x| norm.update(x));
        let n = data.len() as f64;
        for d in 0..3 {
            let mean = data.iter().map(|x| x[d]).sum::<f64>() / n;
            let var = data.iter().map(|x| (x[d] - mean).powi(2)).sum::<f64>() / n;
            let std = var.sqrt().max(MIN_STD);
            assert!((norm.mean()[d] - mean).abs() <= 1e-12 * mean.abs().max(1.0), "mean {d}");
            assert!((norm.std()[d] - std).abs() <= 1e-9 * std, "std {d}: {} vs {std}", norm.std()[d]);
        }
        assert_eq!(norm.std()[2], MIN_STD, "a constant dimension gets the floor");
    }
}
