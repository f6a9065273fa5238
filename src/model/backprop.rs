//! Hand-written gradients of the two training losses for this fixed architecture: the
//! ensemble's Gaussian NLL (docs/design.md §2) and the reward model's MSE, forward and backward on
//! plain f32 buffers with `model::matmul` (gemm, the same bits on every CPU), the ensemble's members in parallel.
//! candle's autograd computes the same gradients and is the reference: tests/model.rs compares
//! them, and candle's `Ensemble::nll_per_member` the losses.
//!
//! Parameters live in one flat buffer per model, layer after layer: the weights [in, out]
//! (row-major), then the bias [out]. The ensemble's buffer is its members' buffers one after the
//! other, so that each member's parameters and gradients are one contiguous slice.

use rayon::prelude::*;

use super::dense::{Activation, Architecture, Workspace};
use super::elementwise::{exp, sigmoid, swish_grad};
use super::matmul::{matmul, Operand};
use super::widest::{widest, widest_fn};

/// d activation / dz at z (σ(z)(1 + z(1 − σ(z))) for swish).
#[inline(always)]
fn derivative(activation: Activation, z: f32) -> f32 {
    match activation {
        Activation::Silu => swish_grad(z),
        Activation::Relu => {
            if z > 0.0 {
                1.0
            } else {
                0.0
            }
        }
        Activation::Identity => 1.0,
    }
}

widest_fn! {
    /// ∂/∂z = ∂/∂a · a'(z), element by element, in place.
    pub(super) fn times_derivative(grad: &mut [f32], pre: &[f32], activation: Activation) {
        grad.iter_mut().zip(pre).for_each(|(g, &z)| *g *= derivative(activation, z));
    }
}

widest_fn! {
    /// `sum` += every row of `rows` [R, sum.len()], rows in order (∂b = Σ_rows ∂z).
    pub(super) fn add_rows(sum: &mut [f32], rows: &[f32]) {
        for row in rows.chunks_exact(sum.len()) {
            sum.iter_mut().zip(row).for_each(|(d, &g)| *d += g);
        }
    }
}

/// The backward pass after [`Architecture::forward`] (pre-activations kept) on the same `x`: `d_out` [rows, out] is ∂loss/∂output;
/// the parameter gradients are added to `grads`.
#[allow(clippy::too_many_arguments)]
fn backward(arch: &Architecture, params: &[f32], x: &[f32], rows: usize, d_out: &[f32], ws: &mut Workspace, grads: &mut [f32], threads: usize) {
    let n = arch.layers.len();
    let Workspace { pre, post, grad, below, .. } = ws;
    grad.clear();
    grad.extend_from_slice(d_out);
    for l in (0..n).rev() {
        let (fan_in, fan_out) = arch.layers[l];
        let activation = arch.activation(l);
        // ∂/∂z = ∂/∂a · a'(z)
        if activation != Activation::Identity {
            times_derivative(widest(), grad, &pre[l], activation);
        }
        let (w, b) = arch.offsets(l);
        let input: &[f32] = if l == 0 { x } else { &post[l - 1] };
        // ∂W = inputᵀ · ∂z, ∂b = Σ_rows ∂z.
        matmul(&mut grads[w..b], fan_in, fan_out, rows, Operand::transposed(input), Operand::plain(grad), true, threads);
        add_rows(widest(), &mut grads[b..b + fan_out], grad);
        if l > 0 {
            // ∂input = ∂z · Wᵀ
            below.resize(rows * fan_in, 0.0);
            matmul(below, rows, fan_in, fan_out, Operand::plain(grad), Operand::transposed(&params[w..b]), false, threads);
            std::mem::swap(grad, below);
        }
    }
}

/// The ensemble's training loss and its gradient.
pub struct EnsembleLoss {
    pub arch: Architecture,
    pub members: usize,
    /// The state dimension: the network outputs S means then S raw log-variances.
    pub state: usize,
    pub min_logvar: f32,
    pub max_logvar: f32,
}

impl EnsembleLoss {
    /// Per-member NLL (mean over the batch and dimensions of (μ − y)²·e^(−lv) + lv, with
    /// lv = min + (max − min)·σ(raw)) on `x` [E, B, in], `y` [E, B, S]; the gradient of their
    /// sum is added to `grads` (laid out as `params`). One workspace per member.
    pub fn loss_and_grad(&self, params: &[f32], x: &[f32], y: &[f32], batch: usize, grads: &mut [f32], ws: &mut [Workspace]) -> Vec<f64> {
        let (p, s, width) = (self.arch.len(), self.state, self.arch.input());
        let span = self.max_logvar - self.min_logvar;
        let scale = 1.0 / (batch * s) as f32;
        let mut losses = vec![0.0; self.members];
        (params.par_chunks(p), grads.par_chunks_mut(p), ws.par_iter_mut(), losses.par_iter_mut()).into_par_iter().enumerate().for_each(
            |(m, (params, grads, ws, loss))| {
                let x = &x[m * batch * width..(m + 1) * batch * width];
                let y = &y[m * batch * s..(m + 1) * batch * s];
                let out = self.arch.forward(params, x, batch, ws, 1, true);
                let mut d_out = vec![0f32; batch * 2 * s];
                let mut total = 0.0f64;
                for (b, (row, d)) in out.chunks_exact(2 * s).zip(d_out.chunks_exact_mut(2 * s)).enumerate() {
                    for k in 0..s {
                        let sigmoid = sigmoid(row[s + k]);
                        let logvar = self.min_logvar + span * sigmoid;
                        let inv_var = exp(-logvar);
                        let err = row[k] - y[b * s + k];
                        let sq = err * err * inv_var;
                        total += (sq + logvar) as f64;
                        d[k] = 2.0 * err * inv_var * scale;
                        // ∂/∂lv of sq + lv is 1 − sq; lv'(raw) = span·σ(1 − σ).
                        d[s + k] = (1.0 - sq) * scale * span * sigmoid * (1.0 - sigmoid);
                    }
                }
                *loss = total / (batch * s) as f64;
                backward(&self.arch, params, x, batch, &d_out, ws, grads, 1);
            },
        );
        losses
    }
}

/// The reward model's MSE on `x` `[M, in]`, `y` `[M]`; its gradient is added to `grads`.
pub fn reward_loss_and_grad(arch: &Architecture, params: &[f32], x: &[f32], y: &[f32], grads: &mut [f32], ws: &mut Workspace, threads: usize) -> f64 {
    let rows = y.len();
    let out = arch.forward(params, x, rows, ws, threads, true);
    let mut total = 0.0f64;
    let d_out: Vec<f32> = out
        .iter()
        .zip(y)
        .map(|(&o, &t)| {
            let err = o - t;
            total += (err * err) as f64;
            2.0 * err / rows as f32
        })
        .collect();
    backward(arch, params, x, rows, &d_out, ws, grads, threads);
    total / rows as f64
}
