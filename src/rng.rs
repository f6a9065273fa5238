//! All randomness: ChaCha8 streams derived from a key and a purpose (docs/design.md §5).
//!
//! One stream per purpose, so that adding a draw in one component never shifts another
//! (Sacred's rule). A stream is a pure function of its key, which makes resuming a trial
//! exact: nothing about a stream has to be remembered except which key it had.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use sha2::{Digest, Sha256};

/// Version tag mixed into every stream key; bump it only to change every stream at once.
const STREAM_DOMAIN: &str = "mcts-cem/stream/v1";

/// A stream keyed on `parts` (joined unambiguously) and seeded by their SHA-256.
pub fn stream(parts: &[&str]) -> ChaCha8Rng {
    let mut hasher = Sha256::new();
    hasher.update(STREAM_DOMAIN.as_bytes());
    for part in parts {
        hasher.update((part.len() as u64).to_le_bytes());
        hasher.update(part.as_bytes());
    }
    ChaCha8Rng::from_seed(hasher.finalize().into())
}

/// `low + (high − low)·U[0, 1)`: one uniform draw, written out so the stream use is explicit.
pub fn uniform(rng: &mut ChaCha8Rng, low: f64, high: f64) -> f64 {
    low + (high - low) * rng.random::<f64>()
}

/// One standard normal draw by the Box–Muller transform (two uniforms, the cosine branch):
/// `sqrt(−2 ln u₁)·cos(2π u₂)` with u₁ ∈ (0, 1]. Written out, not taken from a distribution
/// crate, so the stream's use is fixed by this file alone.
pub fn standard_normal(rng: &mut ChaCha8Rng) -> f64 {
    let u1 = 1.0 - rng.random::<f64>();
    let u2 = rng.random::<f64>();
    (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
}

/// Standard normal draws into `out`, two per pair of uniforms (Box–Muller, both branches: the
/// cosine one, then the sine one), so a draw costs half a logarithm; an odd last draw takes the
/// cosine branch alone, as [`standard_normal`].
pub fn fill_standard_normals(rng: &mut ChaCha8Rng, out: &mut [f64]) {
    let mut pairs = out.chunks_exact_mut(2);
    for pair in &mut pairs {
        let u1 = 1.0 - rng.random::<f64>();
        let u2 = rng.random::<f64>();
        let r = (-2.0 * u1.ln()).sqrt();
        let (sin, cos) = (2.0 * std::f64::consts::PI * u2).sin_cos();
        pair[0] = r * cos;
        pair[1] = r * sin;
    }
    if let [last] = pairs.into_remainder() {
        *last = standard_normal(rng);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::Rng;

    #[test]
    fn standard_normal_has_mean_0_and_variance_1() {
        let mut rng = stream(&["normal"]);
        let n = 200_000;
        let xs: Vec<f64> = (0..n).map(|_| standard_normal(&mut rng)).collect();
        let mean = xs.iter().sum::<f64>() / n as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64;
        let tail = xs.iter().filter(|x| x.abs() > 1.959964).count() as f64 / n as f64;
        // Standard errors: mean 0.0022, variance 0.0032, two-sided 5% tail 0.0005.
        assert!(mean.abs() < 0.01 && (var - 1.0).abs() < 0.015 && (tail - 0.05).abs() < 0.003, "{mean} {var} {tail}");
    }

    #[test]
    fn paired_normals_are_standard_normal_and_uncorrelated_within_a_pair() {
        let mut xs = vec![0.0; 200_001];
        fill_standard_normals(&mut stream(&["pairs"]), &mut xs);
        let n = xs.len() as f64;
        let mean = xs.iter().sum::<f64>() / n;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n;
        let pairs = xs.chunks_exact(2).map(|p| p[0] * p[1]).sum::<f64>() / (n / 2.0).floor();
        assert!(mean.abs() < 0.01 && (var - 1.0).abs() < 0.015 && pairs.abs() < 0.01, "{mean} {var} {pairs}");
    }

    #[test]
    fn streams_depend_on_every_part_and_its_boundaries() {
        let a = stream(&["ab", "c"]).next_u64();
        assert_eq!(a, stream(&["ab", "c"]).next_u64());
        assert_ne!(a, stream(&["a", "bc"]).next_u64());
        assert_ne!(a, stream(&["ab", "d"]).next_u64());
    }
}
