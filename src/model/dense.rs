//! The fused CPU executor's network: an [`Architecture`] and its flat parameter buffer, evaluated
//! on plain row-major f32 buffers, per layer one product (`model::matmul`: gemm, the same bits on
//! every CPU), then one fused pass adding the bias and applying the activation in place, at the
//! CPU's vector width (`model::widest`: the same bits at any width). No tensors, no temporaries. The one forward pass of planning and of training (which keeps the
//! pre-activations for `model::backprop`).
//!
//! The product is candle's `x.matmul(w)?` bit for bit on an x86-v3 CPU (the same gemm call); the
//! activation is `model::elementwise`'s (a vectorised e^x, within 2 ulp of candle's libm
//! one), so the layer agrees with candle's `broadcast_add(b)?.silu()` to a few ulp.

use super::elementwise::swish;
use super::matmul::{matmul, Operand};
use super::widest::{widest, widest_fn};

#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Activation {
    /// swish: z·sigmoid(z), computed as z / (1 + e^(−z)) (`elementwise::swish`).
    Silu,
    Relu,
    Identity,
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
#[inline(always)]
fn activate(activation: Activation, z: f32) -> f32 {
    match activation {
        Activation::Silu => swish(z),
        Activation::Relu => z.max(0.0),
        Activation::Identity => z,
    }
}

widest_fn! {
    /// A layer's product `out` [rows, out] → its activation, in place: the bias added and the
    /// activation applied in one pass.
    pub(super) fn bias_activation(out: &mut [f32], bias: &[f32], activation: Activation) {
        for row in out.chunks_exact_mut(bias.len()) {
            match activation {
                Activation::Silu => row.iter_mut().zip(bias).for_each(|(v, &c)| *v = swish(*v + c)),
                Activation::Relu => row.iter_mut().zip(bias).for_each(|(v, &c)| *v = (*v + c).max(0.0)),
                Activation::Identity => row.iter_mut().zip(bias).for_each(|(v, &c)| *v += c),
            }
        }
    }
}

widest_fn! {
    /// [`bias_activation`] that keeps the pre-activations (bias added) in `z` for the backward pass.
    pub(super) fn bias_keep_activation(out: &mut [f32], bias: &[f32], activation: Activation, z: &mut Vec<f32>) {
        z.clear();
        for row in out.chunks_exact_mut(bias.len()) {
            row.iter_mut().zip(bias).for_each(|(v, &c)| *v += c);
            z.extend_from_slice(row);
            row.iter_mut().for_each(|v| *v = activate(activation, *v));
        }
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
    /// → its output [rows, out], the fused executor's one forward pass: per layer one product, then
    /// one pass adding the bias and applying the activation. With `keep_pre_activations` the
    /// pre-activations stay in `ws` for `model::backprop`'s backward pass (same bits either
    /// way). `threads` > 1 lets the products split the work over the current rayon pool (same bits).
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
            match pre.as_deref_mut() {
                Some(pre) => bias_keep_activation(widest(), out, bias, activation, &mut pre[l]),
                None => bias_activation(widest(), out, bias, activation),
            }
        }
        &post[n - 1]
    }
}
