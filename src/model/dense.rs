//! A dense layer on plain row-major f32 buffers: one gemm call, then one fused pass adding the
//! bias and applying the activation in place. No tensors, no temporaries.
//!
//! The matmul is candle's `x.matmul(w)?` bit for bit (the same `gemm` with the same strides; for
//! every k we use, ≤ 512, the whole depth is one panel whatever the row count and thread count);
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

/// `dst` [m, n] = lhs [m, k] · rhs [k, n] (or `+=` with `accumulate`), row-major, through
/// gemm (the kernel candle calls; `accumulate = false` is candle's call exactly). `threads` > 1
/// lets gemm split the work over the current rayon pool: same bits either way.
#[allow(clippy::too_many_arguments)]
pub fn matmul(dst: &mut [f32], m: usize, n: usize, k: usize, lhs: Operand, rhs: Operand, accumulate: bool, threads: usize) {
    assert!(dst.len() == m * n && lhs.data.len() == m * k && rhs.data.len() == k * n, "matmul shapes");
    if m == 0 || n == 0 {
        return;
    }
    let parallelism = if threads > 1 { Parallelism::Rayon(threads) } else { Parallelism::None };
    let ((lhs_rs, lhs_cs), (rhs_rs, rhs_cs)) = (lhs.strides(m, k), rhs.strides(k, n));
    let alpha = if accumulate { 1.0 } else { 0.0 };
    // SAFETY: the lengths are checked above against the strides' extents; `dst` is a unique
    // borrow, so it aliases neither operand.
    unsafe {
        gemm(
            m,
            n,
            k,
            dst.as_mut_ptr(),
            1,
            n as isize,
            accumulate,
            lhs.data.as_ptr(),
            lhs_cs,
            lhs_rs,
            rhs.data.as_ptr(),
            rhs_cs,
            rhs_rs,
            alpha,
            1.0,
            false,
            false,
            false,
            parallelism,
        );
    }
}

pub struct Dense {
    pub input: usize,
    pub output: usize,
    /// [input, output], row-major.
    weight: Vec<f32>,
    bias: Vec<f32>,
    activation: Activation,
}

impl Dense {
    pub fn new(input: usize, output: usize, weight: Vec<f32>, bias: Vec<f32>, activation: Activation) -> Self {
        assert_eq!((weight.len(), bias.len()), (input * output, output), "dense layer shapes");
        Self { input, output, weight, bias, activation }
    }

    /// `x` [rows, input] → `out` [rows, output] (resized). `threads` > 1 lets gemm split the
    /// rows and columns over the current rayon pool (same bits either way).
    pub fn forward(&self, x: &[f32], rows: usize, out: &mut Vec<f32>, threads: usize) {
        out.resize(rows * self.output, 0.0);
        matmul(out, rows, self.output, self.input, Operand::plain(x), Operand::plain(&self.weight), false, threads);
        // One pass: bias and activation, vectorised (the e^x is plain arithmetic).
        for row in out.chunks_exact_mut(self.output) {
            match self.activation {
                Activation::Silu => row.iter_mut().zip(&self.bias).for_each(|(v, &b)| *v = swish(*v + b)),
                Activation::Relu => row.iter_mut().zip(&self.bias).for_each(|(v, &b)| *v = (*v + b).max(0.0)),
                Activation::Identity => row.iter_mut().zip(&self.bias).for_each(|(v, &b)| *v += b),
            }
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
    /// One member of Tschantz's ensemble (DESIGN.md §2): in → H → H → H → 2·out (delta mean and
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

/// Dense layers applied in turn.
pub struct Mlp {
    pub layers: Vec<Dense>,
}

impl Mlp {
    /// The network `arch` with the parameters of a flat buffer.
    pub fn from_flat(arch: &Architecture, params: &[f32]) -> Self {
        assert_eq!(params.len(), arch.len(), "parameters of the architecture");
        let n = arch.layers.len();
        let layers = arch
            .layers
            .iter()
            .enumerate()
            .map(|(l, &(fan_in, fan_out))| {
                let (w, b) = arch.offsets(l);
                let activation = if l + 1 < n { arch.hidden } else { Activation::Identity };
                Dense::new(fan_in, fan_out, params[w..b].to_vec(), params[b..b + fan_out].to_vec(), activation)
            })
            .collect();
        Self { layers }
    }
}

/// The buffers one forward pass works in, one per layer so that their sizes stay put; kept by
/// the caller so that repeated calls allocate nothing once the buffers have grown.
#[derive(Default)]
pub struct Scratch {
    pub input: Vec<f32>,
    layers: Vec<Vec<f32>>,
}

impl Mlp {
    /// `scratch.input` [rows, first input] → the last layer's output [rows, last output].
    pub fn forward<'s>(&self, rows: usize, scratch: &'s mut Scratch, threads: usize) -> &'s [f32] {
        let Scratch { input, layers } = scratch;
        layers.resize_with(self.layers.len(), Vec::new);
        for (i, layer) in self.layers.iter().enumerate() {
            let (before, after) = layers.split_at_mut(i);
            let x: &[f32] = if i == 0 { input } else { &before[i - 1] };
            layer.forward(x, rows, &mut after[0], threads);
        }
        layers.last().map_or(input.as_slice(), |v| v.as_slice())
    }
}
