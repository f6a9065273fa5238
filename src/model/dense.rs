//! The fused CPU executor's network: an [`Architecture`] and its flat parameter buffer, evaluated
//! on plain row-major f32 buffers, per layer one gemm call, then one fused pass adding the bias
//! and applying the activation in place. No tensors, no temporaries. The one forward pass of
//! planning and of training (which keeps the pre-activations for `model::backprop`).
//!
//! The matmul is candle's `x.matmul(w)?` bit for bit for a depth k ≤ 512 (the same `gemm` with the
//! same strides; the whole depth is one panel whatever the row count, thread count and CPU). A
//! deeper product is cut into depth chunks of [`DEPTH_CHUNK`], summed in order: gemm's own depth
//! blocking above 512 follows the L1 cache's geometry (1,250 deep: 2 × 625 on a 48 KiB 12-way L1,
//! 3 × 417 on a 32 KiB 8-way one), which would make the reward model's gradient over E·B rows,
//! and so every result after it, differ between CPUs;
//! the activation is `model::elementwise`'s (a vectorised e^x, within 2 ulp of candle's libm
//! one), so the layer agrees with candle's `broadcast_add(b)?.silu()` to a few ulp.

use gemm::{gemm, Parallelism};

use super::elementwise::swish;

#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Activation {
    /// swish: z·sigmoid(z), computed as z / (1 + e^(−z)) (`elementwise::swish`).
    Silu,
    Relu,
    Identity,
}

/// A matrix operand of [`matmul`]: row-major as stored, or the transpose of what is stored.
#[derive(Clone, Copy)]
pub struct Operand<'a> {
    pub data: &'a [f32],
    pub transposed: bool,
}

impl<'a> Operand<'a> {
    pub fn plain(data: &'a [f32]) -> Self {
        Self { data, transposed: false }
    }
    pub fn transposed(data: &'a [f32]) -> Self {
        Self { data, transposed: true }
    }
    /// (row stride, column stride) of the `rows × cols` matrix this operand stands for.
    fn strides(&self, rows: usize, cols: usize) -> (isize, isize) {
        if self.transposed {
            (1, rows as isize)
        } else {
            (cols as isize, 1)
        }
    }
}

/// The deepest product gemm sums in one pass on every CPU: its depth block is `k` itself up to
/// 512 (`gemm_common::cache::kernel_params` takes the larger of 512 and an L1-derived size,
/// capped at `k`), so a chunk of at most this depth sums in the same order everywhere.
pub const DEPTH_CHUNK: usize = 512;

/// `dst` [m, n] = lhs [m, k] · rhs [k, n] (or `+=` with `accumulate`), row-major, through
/// gemm (the kernel candle calls; for k ≤ [`DEPTH_CHUNK`] with `accumulate = false` it is
/// candle's call exactly). A deeper product is summed chunk by chunk of the depth, in order, so
/// the bits do not depend on the CPU's caches. `threads` > 1 lets gemm split the work over the
/// current rayon pool: same bits either way.
#[allow(clippy::too_many_arguments)]
pub fn matmul(dst: &mut [f32], m: usize, n: usize, k: usize, lhs: Operand, rhs: Operand, accumulate: bool, threads: usize) {
    assert!(dst.len() == m * n && lhs.data.len() == m * k && rhs.data.len() == k * n, "matmul shapes");
    if m == 0 || n == 0 {
        return;
    }
    let parallelism = if threads > 1 { Parallelism::Rayon(threads) } else { Parallelism::None };
    let ((lhs_rs, lhs_cs), (rhs_rs, rhs_cs)) = (lhs.strides(m, k), rhs.strides(k, n));
    let mut start = 0;
    loop {
        let depth = (k - start).min(DEPTH_CHUNK);
        // The first chunk writes (or adds to) `dst` as asked; every later one adds to it.
        let add = accumulate || start > 0;
        // SAFETY: the lengths are checked above against the strides' extents, and the chunk's
        // columns of lhs (rows of rhs) `start .. start + depth` lie inside them; `dst` is a
        // unique borrow, so it aliases neither operand.
        unsafe {
            gemm(
                m,
                n,
                depth,
                dst.as_mut_ptr(),
                1,
                n as isize,
                add,
                lhs.data.as_ptr().offset(start as isize * lhs_cs),
                lhs_cs,
                lhs_rs,
                rhs.data.as_ptr().offset(start as isize * rhs_rs),
                rhs_cs,
                rhs_rs,
                if add { 1.0 } else { 0.0 },
                1.0,
                false,
                false,
                false,
                parallelism,
            );
        }
        start += depth;
        if start >= k {
            break;
        }
    }
}

/// The layer sizes (fan-in, fan-out) of one MLP and its hidden activation (the last layer is
/// linear). Its parameters, as a flat buffer: layer after layer, the weights [in, out]
/// (row-major), then the bias `[out]`.
#[derive(Debug, Clone, PartialEq)]
pub struct Architecture {
    pub layers: Vec<(usize, usize)>,
    pub hidden: Activation,
}

impl Architecture {
    /// One member of Tschantz's ensemble (docs/design.md §2): in → H → H → H → 2·out (delta mean and
    /// log-variance), swish on the hidden layers. The one definition of the network's shape.
    pub fn ensemble_member(input: usize, hidden: usize, output: usize) -> Self {
        Self { layers: vec![(input, hidden), (hidden, hidden), (hidden, hidden), (hidden, 2 * output)], hidden: Activation::Silu }
    }

    /// The reward model: (s, a) → H → relu → H → relu → 1.
    pub fn reward_model(input: usize, hidden: usize) -> Self {
        Self { layers: vec![(input, hidden), (hidden, hidden), (hidden, 1)], hidden: Activation::Relu }
    }

    /// Matmul FLOPs of one row through the network (2 per multiply-add), what the cost models
    /// of `experiment::estimate` and the benches count.
    pub fn flops_per_row(&self) -> f64 {
        self.layers.iter().map(|&(i, o)| 2.0 * (i * o) as f64).sum()
    }

    /// Parameters of one MLP.
    pub fn len(&self) -> usize {
        self.layers.iter().map(|&(i, o)| i * o + o).sum()
    }

    pub fn is_empty(&self) -> bool {
        self.layers.is_empty()
    }

    pub fn input(&self) -> usize {
        self.layers[0].0
    }

    pub fn output(&self) -> usize {
        self.layers[self.layers.len() - 1].1
    }

    /// Where layer `l`'s weights and bias start in the MLP's buffer.
    pub fn offsets(&self, l: usize) -> (usize, usize) {
        let start: usize = self.layers[..l].iter().map(|&(i, o)| i * o + o).sum();
        let (i, o) = self.layers[l];
        (start, start + i * o)
    }
}

/// The buffers a forward pass (and the backward pass after it) works in, one per layer so that
/// their sizes stay put; kept by the caller so that repeated calls allocate nothing once grown.
#[derive(Default)]
pub struct Workspace {
    /// The network's input, for callers that build it here ([rows, first input]).
    pub input: Vec<f32>,
    /// Pre-activations z_l of every layer, kept only for a backward pass ([rows, out_l] each).
    pub(super) pre: Vec<Vec<f32>>,
    /// Activations a_l of every layer ([rows, out_l] each); the last is the output.
    pub(super) post: Vec<Vec<f32>>,
    /// The backward pass's gradient flowing down, and the one below it.
    pub(super) grad: Vec<f32>,
    pub(super) below: Vec<f32>,
}

/// The activation applied to layer `l`'s pre-activation `z`.
fn activate(activation: Activation, z: f32) -> f32 {
    match activation {
        Activation::Silu => swish(z),
        Activation::Relu => z.max(0.0),
        Activation::Identity => z,
    }
}

impl Architecture {
    /// Layer `l`'s activation: the hidden one, the last layer linear.
    pub fn activation(&self, l: usize) -> Activation {
        if l + 1 < self.layers.len() {
            self.hidden
        } else {
            Activation::Identity
        }
    }

    /// The network with parameters `params` (this architecture's flat buffer) on `x` [rows, in]
    /// → its output [rows, out], the fused executor's one forward pass: per layer one gemm, then
    /// one pass adding the bias and applying the activation. With `keep_pre_activations` the
    /// pre-activations stay in `ws` for `model::backprop`'s backward pass (same bits either
    /// way). `threads` > 1 lets gemm split the work over the current rayon pool (same bits).
    pub fn forward<'w>(&self, params: &[f32], x: &[f32], rows: usize, ws: &'w mut Workspace, threads: usize, keep_pre_activations: bool) -> &'w [f32] {
        let pre = keep_pre_activations.then_some(&mut ws.pre);
        self.run(params, x, rows, &mut ws.post, pre, threads)
    }

    /// [`Architecture::forward`] on the input the caller built in `ws.input`.
    pub fn forward_input<'w>(&self, params: &[f32], rows: usize, ws: &'w mut Workspace, threads: usize) -> &'w [f32] {
        let Workspace { input, post, .. } = ws;
        self.run(params, input, rows, post, None, threads)
    }

    fn run<'w>(&self, params: &[f32], x: &[f32], rows: usize, post: &'w mut Vec<Vec<f32>>, mut pre: Option<&mut Vec<Vec<f32>>>, threads: usize) -> &'w [f32] {
        debug_assert_eq!(params.len(), self.len(), "parameters of the architecture");
        let n = self.layers.len();
        post.resize_with(n, Vec::new);
        if let Some(pre) = pre.as_deref_mut() {
            pre.resize_with(n, Vec::new);
        }
        for (l, &(fan_in, fan_out)) in self.layers.iter().enumerate() {
            let (w, b) = self.offsets(l);
            let (done, rest) = post.split_at_mut(l);
            let input: &[f32] = if l == 0 { x } else { &done[l - 1] };
            let activation = self.activation(l);
            let bias = &params[b..b + fan_out];
            let out = &mut rest[0];
            out.resize(rows * fan_out, 0.0);
            matmul(out, rows, fan_out, fan_in, Operand::plain(input), Operand::plain(&params[w..b]), false, threads);
            if let Some(pre) = pre.as_deref_mut() {
                let z = &mut pre[l];
                z.clear();
                for row in out.chunks_exact_mut(fan_out) {
                    row.iter_mut().zip(bias).for_each(|(v, &c)| *v += c);
                    z.extend_from_slice(row);
                    row.iter_mut().for_each(|v| *v = activate(activation, *v));
                }
            } else {
                // One pass: bias and activation, vectorised (the e^x is plain arithmetic).
                for row in out.chunks_exact_mut(fan_out) {
                    match activation {
                        Activation::Silu => row.iter_mut().zip(bias).for_each(|(v, &c)| *v = swish(*v + c)),
                        Activation::Relu => row.iter_mut().zip(bias).for_each(|(v, &c)| *v = (*v + c).max(0.0)),
                        Activation::Identity => row.iter_mut().zip(bias).for_each(|(v, &c)| *v += c),
                    }
                }
            }
        }
        &post[n - 1]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A deterministic, sign-mixed test matrix.
    fn filled(len: usize, salt: u32) -> Vec<f32> {
        (0..len as u32).map(|i| ((i.wrapping_mul(2_654_435_761) ^ salt) % 2001) as f32 / 1000.0 - 1.0).collect()
    }

    #[test]
    fn a_deep_product_is_the_in_order_sum_of_its_512_deep_chunks() {
        // The reward model's first-layer weight gradient at Sparse Mountain Car's size: inputᵀ
        // [3, E·B = 1250] · grad [1250, 200], lhs given transposed as backprop gives it.
        let (m, n, k) = (3, 200, 1250);
        let (input, grad) = (filled(k * m, 1), filled(k * n, 2));
        let mut got = vec![0.0; m * n];
        matmul(&mut got, m, n, k, Operand::transposed(&input), Operand::plain(&grad), false, 1);
        // The chunks 0..512, 512..1024, 1024..1250 as separate contiguous products, added in order.
        let mut want = vec![0.0; m * n];
        for (i, start) in [0, 512, 1024].into_iter().enumerate() {
            let depth = (k - start).min(DEPTH_CHUNK);
            let chunk_input = input[start * m..(start + depth) * m].to_vec();
            let chunk_grad = grad[start * n..(start + depth) * n].to_vec();
            matmul(&mut want, m, n, depth, Operand::transposed(&chunk_input), Operand::plain(&chunk_grad), i > 0, 1);
        }
        assert_eq!(got, want);
        // Two threads: the same bits; accumulating adds the whole product once more.
        let mut two = vec![0.0; m * n];
        matmul(&mut two, m, n, k, Operand::transposed(&input), Operand::plain(&grad), false, 2);
        assert_eq!(two, got);
        let mut again = got.clone();
        matmul(&mut again, m, n, k, Operand::transposed(&input), Operand::plain(&grad), true, 1);
        let close = again.iter().zip(&got).all(|(a, g)| (a - 2.0 * g).abs() <= 1e-4 * g.abs().max(1.0));
        assert!(close, "accumulate adds the product to dst");
        // A product no deeper than a chunk is one gemm call, as before.
        let mut shallow = vec![0.0; m * n];
        matmul(&mut shallow, m, n, 512, Operand::transposed(&input[..512 * m]), Operand::plain(&grad[..512 * n]), false, 1);
        assert_eq!(shallow, want_first_chunk(&input, &grad, m, n));
    }

    /// The first 512-deep chunk computed by gemm directly (no chunking).
    fn want_first_chunk(input: &[f32], grad: &[f32], m: usize, n: usize) -> Vec<f32> {
        let mut dst = vec![0.0f32; m * n];
        // SAFETY: dst is [m, n]; input is stored [512, m] (read transposed), grad [512, n].
        unsafe {
            gemm(
                m,
                n,
                512,
                dst.as_mut_ptr(),
                1,
                n as isize,
                false,
                input.as_ptr(),
                m as isize,
                1,
                grad.as_ptr(),
                1,
                n as isize,
                0.0,
                1.0,
                false,
                false,
                false,
                Parallelism::None,
            );
        }
        dst
    }
}
