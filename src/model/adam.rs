//! Adam (Kingma & Ba 2015, Algorithm 1) fused with global gradient-norm clipping, in one pass
//! over plain f32 buffers per parameter.
//!
//! candle-nn's AdamW (weight decay 0) is the same algorithm, but builds about ten temporary
//! tensors per parameter per step: at HalfCheetah sizes that was 134 ms of a 240 ms training
//! step, this takes a few. The update is deterministic (a fixed sequential order).

use candle_core::{backprop::GradStore, Result, Tensor, Var};

pub struct Adam {
    lr: f64,
    beta1: f64,
    beta2: f64,
    eps: f64,
    t: i32,
    /// Each parameter with its first and second moment estimates.
    params: Vec<(Var, Vec<f32>, Vec<f32>)>,
}

impl Adam {
    /// β₁ = 0.9, β₂ = 0.999 (PyTorch's and candle's defaults, which Tschantz keeps).
    pub fn new(vars: Vec<Var>, lr: f64, eps: f64) -> Self {
        let params = vars.into_iter().map(|v| (v.clone(), vec![0.0; v.elem_count()], vec![0.0; v.elem_count()])).collect();
        Self { lr, beta1: 0.9, beta2: 0.999, eps, t: 0, params }
    }

    /// One step on `grads`, first scaled as PyTorch's `clip_grad_norm_(max_norm)` scales them:
    /// by max / (‖g‖ + 1e-6) when the global norm ‖g‖ exceeds `max_norm`. Returns ‖g‖.
    pub fn step_clipped(&mut self, grads: &GradStore, max_norm: f64) -> Result<f64> {
        let flat: Vec<Option<Vec<f32>>> = self
            .params
            .iter()
            .map(|(var, _, _)| grads.get(var).map(|g| g.flatten_all().and_then(|g| g.to_vec1::<f32>())).transpose())
            .collect::<Result<_>>()?;
        let norm = flat.iter().flatten().flat_map(|g| g.iter()).map(|&x| x as f64 * x as f64).sum::<f64>().sqrt();
        let coef = (max_norm / (norm + 1e-6)).min(1.0) as f32;
        self.t += 1;
        let (b1, b2) = (self.beta1 as f32, self.beta2 as f32);
        let bc1 = (1.0 - self.beta1.powi(self.t)) as f32;
        let bc2 = (1.0 - self.beta2.powi(self.t)) as f32;
        let (lr, eps) = (self.lr as f32, self.eps as f32);
        for ((var, m, v), g) in self.params.iter_mut().zip(flat) {
            let Some(g) = g else { continue };
            let mut theta = var.as_tensor().flatten_all()?.to_vec1::<f32>()?;
            for i in 0..theta.len() {
                let gi = g[i] * coef;
                m[i] = b1 * m[i] + (1.0 - b1) * gi;
                v[i] = b2 * v[i] + (1.0 - b2) * gi * gi;
                theta[i] -= lr * (m[i] / bc1) / ((v[i] / bc2).sqrt() + eps);
            }
            var.set(&Tensor::from_vec(theta, var.shape(), var.device())?)?;
        }
        Ok(norm)
    }
}
