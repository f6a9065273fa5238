//! Adam (Kingma & Ba 2015, Algorithm 1) fused with global gradient-norm clipping, in one pass
//! per parameter, in place.
//!
//! candle-nn's AdamW (weight decay 0) is the same algorithm, but builds about ten temporary
//! tensors per parameter per step: at HalfCheetah sizes that was 134 ms of a 240 ms training
//! step. Here the gradients are read where autograd left them and the parameters updated in
//! their own storage (a candle in-place op): no copies. The update is deterministic (a fixed
//! sequential order).

use std::cell::RefCell;

use rayon::prelude::*;

use candle_core::{backprop::GradStore, CpuStorage, InplaceOp2, Layout, Result, Storage, Tensor, Var};

pub struct Adam {
    lr: f64,
    beta1: f64,
    beta2: f64,
    eps: f64,
    t: i32,
    /// Each parameter with its first and second moment estimates.
    params: Vec<(Var, RefCell<Moments>)>,
}

struct Moments {
    m: Vec<f32>,
    v: Vec<f32>,
}

/// A contiguous f32 CPU tensor's values, borrowed.
fn with_values<T>(tensor: &Tensor, f: impl FnOnce(&[f32]) -> T) -> Result<T> {
    let (storage, layout) = tensor.storage_and_layout();
    match (&*storage, layout.contiguous_offsets()) {
        (Storage::Cpu(CpuStorage::F32(values)), Some((start, end))) => Ok(f(&values[start..end])),
        _ => Err(candle_core::Error::Msg("Adam expects contiguous f32 CPU tensors".into())),
    }
}

/// One parameter's update, applied to its storage by candle (`Tensor::inplace_op2`).
struct Update<'a> {
    moments: &'a RefCell<Moments>,
    coef: f32,
    b1: f32,
    b2: f32,
    bc1: f32,
    bc2: f32,
    lr: f32,
    eps: f32,
}

impl InplaceOp2 for Update<'_> {
    fn name(&self) -> &'static str {
        "adam-update"
    }

    fn cpu_fwd(&self, theta: &mut CpuStorage, theta_l: &Layout, grad: &CpuStorage, grad_l: &Layout) -> Result<()> {
        let (CpuStorage::F32(theta), CpuStorage::F32(grad)) = (theta, grad) else {
            return Err(candle_core::Error::Msg("Adam expects f32 parameters".into()));
        };
        let (Some((t0, t1)), Some((g0, g1))) = (theta_l.contiguous_offsets(), grad_l.contiguous_offsets()) else {
            return Err(candle_core::Error::Msg("Adam expects contiguous parameters".into()));
        };
        let Moments { m, v } = &mut *self.moments.borrow_mut();
        let (theta, grad) = (&mut theta[t0..t1], &grad[g0..g1]);
        // Element-wise, so the blocks may run on any thread in any order: same bits.
        const BLOCK: usize = 1 << 14;
        let Self { coef, b1, b2, bc1, bc2, lr, eps, .. } = *self;
        theta.par_chunks_mut(BLOCK).zip(grad.par_chunks(BLOCK)).zip(m.par_chunks_mut(BLOCK)).zip(v.par_chunks_mut(BLOCK)).for_each(
            |(((theta, grad), m), v)| {
                for (((theta, &g), m), v) in theta.iter_mut().zip(grad).zip(m.iter_mut()).zip(v.iter_mut()) {
                    let gi = g * coef;
                    *m = b1 * *m + (1.0 - b1) * gi;
                    *v = b2 * *v + (1.0 - b2) * gi * gi;
                    *theta -= lr * (*m / bc1) / ((*v / bc2).sqrt() + eps);
                }
            },
        );
        Ok(())
    }
}

impl Adam {
    /// β₁ = 0.9, β₂ = 0.999 (PyTorch's and candle's defaults, which Tschantz keeps).
    pub fn new(vars: Vec<Var>, lr: f64, eps: f64) -> Self {
        let params = vars
            .into_iter()
            .map(|v| {
                let n = v.elem_count();
                (v, RefCell::new(Moments { m: vec![0.0; n], v: vec![0.0; n] }))
            })
            .collect();
        Self { lr, beta1: 0.9, beta2: 0.999, eps, t: 0, params }
    }

    /// One step on `grads`, first scaled as PyTorch's `clip_grad_norm_(max_norm)` scales them:
    /// by max / (‖g‖ + 1e-6) when the global norm ‖g‖ exceeds `max_norm`. Returns ‖g‖.
    pub fn step_clipped(&mut self, grads: &GradStore, max_norm: f64) -> Result<f64> {
        // One running sum over every component in parameter order (not per-parameter partial
        // sums): the order decides the last bits of the norm.
        let mut squares = 0.0f64;
        for (var, _) in &self.params {
            if let Some(g) = grads.get(var) {
                with_values(g, |g| g.iter().for_each(|&x| squares += x as f64 * x as f64))?;
            }
        }
        let norm = squares.sqrt();
        self.t += 1;
        let update = |moments| Update {
            moments,
            coef: (max_norm / (norm + 1e-6)).min(1.0) as f32,
            b1: self.beta1 as f32,
            b2: self.beta2 as f32,
            bc1: (1.0 - self.beta1.powi(self.t)) as f32,
            bc2: (1.0 - self.beta2.powi(self.t)) as f32,
            lr: self.lr as f32,
            eps: self.eps as f32,
        };
        for (var, moments) in &self.params {
            if let Some(g) = grads.get(var) {
                var.as_tensor().inplace_op2(g, &update(moments))?;
            }
        }
        Ok(norm)
    }
}
