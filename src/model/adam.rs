//! Adam (Kingma & Ba 2015, Algorithm 1) fused with global gradient-norm clipping, in one pass
//! over a flat parameter buffer, in place.
//!
//! candle-nn's AdamW (weight decay 0) is the same algorithm (tests/model.rs checks both against
//! Algorithm 1 written out), but builds about ten temporary tensors per parameter per step.
//! The update is element-wise (at the CPU's vector width, `model::widest`) and the norm a sum of
//! fixed blocks added in order, so the result depends neither on the thread count nor on the CPU.

use rayon::prelude::*;

use super::widest::{widest, widest_fn};

/// Elements per parallel block.
const BLOCK: usize = 1 << 14;

pub struct Adam {
    lr: f64,
    beta1: f64,
    beta2: f64,
    eps: f64,
    t: i32,
    /// First and second moment estimates, one per parameter.
    m: Vec<f32>,
    v: Vec<f32>,
}

impl Adam {
    /// For `n` parameters. β₁ = 0.9, β₂ = 0.999 (PyTorch's and candle's defaults, which
    /// Tschantz keeps).
    pub fn new(n: usize, lr: f64, eps: f64) -> Self {
        Self { lr, beta1: 0.9, beta2: 0.999, eps, t: 0, m: vec![0.0; n], v: vec![0.0; n] }
    }

    /// One step on `grads`, first scaled as PyTorch's `clip_grad_norm_(max_norm)` scales them:
    /// by max / (‖g‖ + 1e-6) when the global norm ‖g‖ exceeds `max_norm`. Returns ‖g‖.
    pub fn step_clipped(&mut self, params: &mut [f32], grads: &[f32], max_norm: f64) -> f64 {
        assert_eq!((params.len(), grads.len()), (self.m.len(), self.m.len()), "Adam buffer sizes");
        let norm = block_squares(grads).iter().sum::<f64>().sqrt();
        self.t += 1;
        let coef = (max_norm / (norm + 1e-6)).min(1.0) as f32;
        let (b1, b2) = (self.beta1 as f32, self.beta2 as f32);
        let bc1 = (1.0 - self.beta1.powi(self.t)) as f32;
        let bc2 = (1.0 - self.beta2.powi(self.t)) as f32;
        let (lr, eps) = (self.lr as f32, self.eps as f32);
        (params.par_chunks_mut(BLOCK), grads.par_chunks(BLOCK), self.m.par_chunks_mut(BLOCK), self.v.par_chunks_mut(BLOCK))
            .into_par_iter()
            .for_each(|(theta, grad, m, v)| update(widest(), theta, grad, m, v, Step { coef, b1, b2, bc1, bc2, lr, eps }));
        norm
    }
}

/// Blocks summed at once by one thread in [`block_squares`].
const LANES: usize = 8;

/// Σ x² over each [`BLOCK`] of `grads` in turn (the last one shorter), each block summed in f64
/// in order from its first element. Eight blocks go through one loop together, each with its own
/// accumulator, so that eight independent chains of additions keep the FPU busy where one chain
/// waits on each addition's latency: every block's sum is the in-order sum still, bit for bit.
fn block_squares(grads: &[f32]) -> Vec<f64> {
    let group = |g: &[f32]| -> Vec<f64> {
        if g.len() < LANES * BLOCK {
            return g.chunks(BLOCK).map(|b| b.iter().map(|&x| x as f64 * x as f64).sum()).collect();
        }
        // From +0.0 where `sum` starts from −0.0: the same sums, every term being a square
        // (+0 or more, or NaN) and no block empty.
        let mut sums = [0f64; LANES];
        for i in 0..BLOCK {
            for (j, sum) in sums.iter_mut().enumerate() {
                let x = g[j * BLOCK + i] as f64;
                *sum += x * x;
            }
        }
        sums.to_vec()
    };
    grads.par_chunks(LANES * BLOCK).flat_map_iter(group).collect()
}

/// One step's constants: the clipping coefficient, the decay rates β, their bias corrections
/// 1 − β^t, the learning rate and ε (f32, as the update computes).
#[derive(Clone, Copy)]
pub(super) struct Step {
    pub(super) coef: f32,
    pub(super) b1: f32,
    pub(super) b2: f32,
    pub(super) bc1: f32,
    pub(super) bc2: f32,
    pub(super) lr: f32,
    pub(super) eps: f32,
}

widest_fn! {
    /// Algorithm 1's update of one block, element by element, on the clipped gradient.
    pub(super) fn update(theta: &mut [f32], grad: &[f32], m: &mut [f32], v: &mut [f32], k: Step) {
        for (((theta, &g), m), v) in theta.iter_mut().zip(grad).zip(m.iter_mut()).zip(v.iter_mut()) {
            let gi = g * k.coef;
            *m = k.b1 * *m + (1.0 - k.b1) * gi;
            *v = k.b2 * *v + (1.0 - k.b2) * gi * gi;
            *theta -= k.lr * (*m / k.bc1) / ((*v / k.bc2).sqrt() + k.eps);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_block_sums_are_each_blocks_in_order_sum_whatever_the_grouping() {
        // 8 full blocks, then 3 and a short one: both of `block_squares`'s loops.
        let n = (LANES + 3) * BLOCK + 1234;
        let grads: Vec<f32> = (0..n).map(|i| ((i as f32 * 0.618_034) % 1.0 - 0.5) * (1.0 + (i % 97) as f32)).collect();
        // The expression `block_squares` replaced.
        let want: Vec<u64> = grads.chunks(BLOCK).map(|g| g.iter().map(|&x| x as f64 * x as f64).sum::<f64>().to_bits()).collect();
        let got: Vec<u64> = block_squares(&grads).iter().map(|s| s.to_bits()).collect();
        assert_eq!(got, want);
    }
}
