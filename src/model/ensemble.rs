//! The probabilistic ensemble (Tschantz et al. 2020; PETS): E members, each
//! in → H → H → H → 2·out, evaluated together as batched matmuls over the member axis.
//!
//! Inputs are normalised (state, action); outputs are the normalised state delta's mean and
//! log-variance, the log-variance squashed into [min, max] by `min + (max − min)·sigmoid(raw)`.

use candle_core::{DType, Device, Result, Tensor, Var, D};
use rand_chacha::ChaCha8Rng;

use super::dense::Architecture;
use super::init::{xavier_normal, xavier_uniform};

/// Sizes of an ensemble.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EnsembleShape {
    pub members: usize,
    pub input: usize,
    pub output: usize,
    pub hidden: usize,
    pub min_logvar: f64,
    pub max_logvar: f64,
}

/// One dense layer per member: weights [E, in, out], biases [E, 1, out].
struct Layer {
    weight: Var,
    bias: Var,
}

pub struct Ensemble {
    pub shape: EnsembleShape,
    layers: Vec<Layer>,
}

impl Ensemble {
    /// Xavier-uniform weights for the hidden layers, Xavier-normal for the last, zero biases
    /// (Tschantz), drawn member after member, layer after layer, from `rng`.
    pub fn new(shape: EnsembleShape, rng: &mut ChaCha8Rng) -> Result<Self> {
        let e = shape.members;
        let sizes = [(shape.input, shape.hidden), (shape.hidden, shape.hidden), (shape.hidden, shape.hidden), (shape.hidden, 2 * shape.output)];
        let mut layers = Vec::with_capacity(4);
        for (i, &(fan_in, fan_out)) in sizes.iter().enumerate() {
            let mut w = Vec::with_capacity(e * fan_in * fan_out);
            for _ in 0..e {
                let n = fan_in * fan_out;
                w.extend(if i == 3 { xavier_normal(rng, fan_in, fan_out, n) } else { xavier_uniform(rng, fan_in, fan_out, n) });
            }
            let weight = Var::from_tensor(&Tensor::from_vec(w, (e, fan_in, fan_out), &Device::Cpu)?)?;
            let bias = Var::from_tensor(&Tensor::zeros((e, 1, fan_out), DType::F32, &Device::Cpu)?)?;
            layers.push(Layer { weight, bias });
        }
        Ok(Self { shape, layers })
    }

    pub fn vars(&self) -> Vec<Var> {
        self.layers.iter().flat_map(|l| [l.weight.clone(), l.bias.clone()]).collect()
    }

    /// `x` [E, B, in] (normalised) → (mean, log-variance), each [E, B, out] (normalised deltas).
    pub fn forward(&self, x: &Tensor) -> Result<(Tensor, Tensor)> {
        let mut h = x.clone();
        for (i, layer) in self.layers.iter().enumerate() {
            h = h.matmul(layer.weight.as_tensor())?.broadcast_add(layer.bias.as_tensor())?;
            if i < 3 {
                h = h.silu()?; // swish: x·sigmoid(x)
            }
        }
        let out = self.shape.output;
        let mean = h.narrow(D::Minus1, 0, out)?;
        let raw = h.narrow(D::Minus1, out, out)?;
        let (lo, hi) = (self.shape.min_logvar, self.shape.max_logvar);
        let logvar = ((candle_nn::ops::sigmoid(&raw)? * (hi - lo))? + lo)?;
        Ok((mean, logvar))
    }

    /// Gaussian negative log-likelihood per member (DESIGN.md §2, constants dropped):
    /// mean over batch and dimensions of (μ − y)²/σ² + log σ². `x` [E, B, in], `y` [E, B, out];
    /// returns `[E]`.
    pub fn nll_per_member(&self, x: &Tensor, y: &Tensor) -> Result<Tensor> {
        let (mean, logvar) = self.forward(x)?;
        let inv_var = logvar.neg()?.exp()?;
        let per_element = ((mean - y)?.sqr()?.mul(&inv_var)? + logvar)?;
        per_element.mean(D::Minus1)?.mean(D::Minus1)
    }
}

impl Ensemble {
    /// One member's network.
    pub fn architecture(&self) -> Architecture {
        Architecture::ensemble_member(self.shape.input, self.shape.hidden, self.shape.output)
    }

    /// Every member's parameters as a flat `Architecture` buffer, member after member (the
    /// layout of `model::backprop` and `model::inference`).
    pub fn member_major(&self) -> Result<Vec<f32>> {
        let e = self.shape.members;
        let per_layer: Vec<(Vec<f32>, Vec<f32>)> = self
            .layers
            .iter()
            .map(|l| Ok((l.weight.as_tensor().flatten_all()?.to_vec1::<f32>()?, l.bias.as_tensor().flatten_all()?.to_vec1::<f32>()?)))
            .collect::<Result<_>>()?;
        let mut out = Vec::with_capacity(e * self.architecture().len());
        for m in 0..e {
            for (w, b) in &per_layer {
                let (wn, bn) = (w.len() / e, b.len() / e);
                out.extend_from_slice(&w[m * wn..(m + 1) * wn]);
                out.extend_from_slice(&b[m * bn..(m + 1) * bn]);
            }
        }
        Ok(out)
    }

    /// The inverse of [`Ensemble::member_major`]: these parameters into this ensemble.
    pub fn set_member_major(&self, params: &[f32]) -> Result<()> {
        let (e, arch) = (self.shape.members, self.architecture());
        let p = arch.len();
        assert_eq!(params.len(), e * p, "ensemble parameters");
        for (l, layer) in self.layers.iter().enumerate() {
            let (w, b) = arch.offsets(l);
            let fan_out = arch.layers[l].1;
            let weights: Vec<f32> = (0..e).flat_map(|m| params[m * p + w..m * p + b].iter().copied()).collect();
            let biases: Vec<f32> = (0..e).flat_map(|m| params[m * p + b..m * p + b + fan_out].iter().copied()).collect();
            layer.weight.set(&Tensor::from_vec(weights, layer.weight.shape(), &Device::Cpu)?)?;
            layer.bias.set(&Tensor::from_vec(biases, layer.bias.shape(), &Device::Cpu)?)?;
        }
        Ok(())
    }

    /// Every weight and bias, flattened in layer order (for determinism checks).
    pub fn parameters_flat(&self) -> Result<Vec<f32>> {
        let mut out = Vec::new();
        for l in &self.layers {
            out.extend(l.weight.as_tensor().flatten_all()?.to_vec1::<f32>()?);
            out.extend(l.bias.as_tensor().flatten_all()?.to_vec1::<f32>()?);
        }
        Ok(out)
    }
}
