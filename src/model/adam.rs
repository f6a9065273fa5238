//! Adam (Kingma & Ba 2015, Algorithm 1) fused with global gradient-norm clipping, in one pass
//! over a flat parameter buffer, in place.
//!
//! candle-nn's AdamW (weight decay 0) is the same algorithm (tests/model.rs checks both against
//! Algorithm 1 written out), but builds about ten temporary tensors per parameter per step.
//! The update is element-wise and the norm a sum of fixed blocks added in order, so the result
//! does not depend on the thread count.

use rayon::prelude::*;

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
        let blocks: Vec<f64> = grads.par_chunks(BLOCK).map(|g| g.iter().map(|&x| x as f64 * x as f64).sum::<f64>()).collect();
        let norm = blocks.iter().sum::<f64>().sqrt();
        self.t += 1;
        let coef = (max_norm / (norm + 1e-6)).min(1.0) as f32;
        let (b1, b2) = (self.beta1 as f32, self.beta2 as f32);
        let bc1 = (1.0 - self.beta1.powi(self.t)) as f32;
        let bc2 = (1.0 - self.beta2.powi(self.t)) as f32;
        let (lr, eps) = (self.lr as f32, self.eps as f32);
        (params.par_chunks_mut(BLOCK), grads.par_chunks(BLOCK), self.m.par_chunks_mut(BLOCK), self.v.par_chunks_mut(BLOCK)).into_par_iter().for_each(
            |(theta, grad, m, v)| {
                for (((theta, &g), m), v) in theta.iter_mut().zip(grad).zip(m.iter_mut()).zip(v.iter_mut()) {
                    let gi = g * coef;
                    *m = b1 * *m + (1.0 - b1) * gi;
                    *v = b2 * *v + (1.0 - b2) * gi * gi;
                    *theta -= lr * (*m / bc1) / ((*v / bc2).sqrt() + eps);
                }
            },
        );
        norm
    }
}
