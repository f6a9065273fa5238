//! Weight initialisation from our own ChaCha streams (candle's CPU RNG cannot be seeded,
//! docs/design.md §5), in the distributions of Tschantz's ensemble and of PyTorch's `nn.Linear`.

use rand::RngExt;
use rand_chacha::ChaCha8Rng;

use crate::rng::standard_normal;

/// Glorot & Bengio (2010) uniform: U(−a, a), a = √(6 / (fan_in + fan_out)); `n` draws.
pub fn xavier_uniform(rng: &mut ChaCha8Rng, fan_in: usize, fan_out: usize, n: usize) -> Vec<f32> {
    let a = (6.0 / (fan_in + fan_out) as f64).sqrt();
    (0..n).map(|_| (a * (2.0 * rng.random::<f64>() - 1.0)) as f32).collect()
}

/// Glorot & Bengio (2010) normal: N(0, 2 / (fan_in + fan_out)); `n` draws.
pub fn xavier_normal(rng: &mut ChaCha8Rng, fan_in: usize, fan_out: usize, n: usize) -> Vec<f32> {
    let std = (2.0 / (fan_in + fan_out) as f64).sqrt();
    (0..n).map(|_| (std * standard_normal(rng)) as f32).collect()
}

/// PyTorch's default `nn.Linear` init, for weights and biases alike: U(−1/√fan_in, 1/√fan_in).
pub fn torch_linear(rng: &mut ChaCha8Rng, fan_in: usize, n: usize) -> Vec<f32> {
    let a = 1.0 / (fan_in as f64).sqrt();
    (0..n).map(|_| (a * (2.0 * rng.random::<f64>() - 1.0)) as f32).collect()
}
