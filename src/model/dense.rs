//! A dense layer on plain row-major f32 buffers: one gemm call, then one fused pass adding the
//! bias and applying the activation in place. No tensors, no temporaries.
//!
//! Bit-identical to candle's `x.matmul(w)?.broadcast_add(b)?` followed by `silu()` / `relu()`:
//! candle's CPU matmul calls the same `gemm` with the same strides, for every k we use
//! (≤ 512) the whole depth is one panel whatever the row count and thread count, and the
//! element-wise formulas below are candle's, in f32, in the same order.

use gemm::{gemm, Parallelism};

#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Activation {
    /// swish: z·sigmoid(z), as candle computes it: z / (1 + e^(−z)).
    Silu,
    Relu,
    Identity,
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

    /// `x` [rows, input] → `out` [rows, output] (resized); `exp_buffer` is working space for the
    /// activation. `threads` > 1 lets gemm split the
    /// rows and columns over the current rayon pool (same bits either way).
    pub fn forward(&self, x: &[f32], rows: usize, out: &mut Vec<f32>, exp_buffer: &mut Vec<f32>, threads: usize) {
        assert_eq!(x.len(), rows * self.input);
        out.resize(rows * self.output, 0.0);
        if rows == 0 {
            return;
        }
        let parallelism = if threads > 1 { Parallelism::Rayon(threads) } else { Parallelism::None };
        let (k, n) = (self.input as isize, self.output as isize);
        // SAFETY: the three buffers hold rows×output, rows×input and input×output f32s, row-major,
        // as the strides say; `out` does not alias `x` or the weights.
        unsafe {
            gemm(
                rows,
                self.output,
                self.input,
                out.as_mut_ptr(),
                1,
                n,
                false,
                x.as_ptr(),
                1,
                k,
                self.weight.as_ptr(),
                1,
                n,
                0.0,
                1.0,
                false,
                false,
                false,
                parallelism,
            );
        }
        for row in out.chunks_exact_mut(self.output) {
            for (v, &b) in row.iter_mut().zip(&self.bias) {
                *v += b;
            }
        }
        match self.activation {
            // Three passes so that the add and the divide vectorise around the scalar e^(−z).
            Activation::Silu => {
                exp_buffer.clear();
                exp_buffer.extend(out.iter().map(|&v| (-v).exp()));
                for (v, &t) in out.iter_mut().zip(exp_buffer.iter()) {
                    *v /= 1.0 + t;
                }
            }
            Activation::Relu => out.iter_mut().for_each(|v| *v = v.max(0.0)),
            Activation::Identity => {}
        }
    }
}

/// Dense layers applied in turn.
pub struct Mlp {
    pub layers: Vec<Dense>,
}

/// The buffers one forward pass works in, one per layer so that their sizes stay put; kept by
/// the caller so that repeated calls allocate nothing once the buffers have grown.
#[derive(Default)]
pub struct Scratch {
    pub input: Vec<f32>,
    layers: Vec<Vec<f32>>,
    exp: Vec<f32>,
}

impl Mlp {
    /// `scratch.input` [rows, first input] → the last layer's output [rows, last output].
    pub fn forward<'s>(&self, rows: usize, scratch: &'s mut Scratch, threads: usize) -> &'s [f32] {
        let Scratch { input, layers, exp } = scratch;
        layers.resize_with(self.layers.len(), Vec::new);
        for (i, layer) in self.layers.iter().enumerate() {
            let (before, after) = layers.split_at_mut(i);
            let x: &[f32] = if i == 0 { input } else { &before[i - 1] };
            layer.forward(x, rows, &mut after[0], exp, threads);
        }
        layers.last().map_or(input.as_slice(), |v| v.as_slice())
    }
}
