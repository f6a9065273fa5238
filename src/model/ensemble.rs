//! The candle executor's ensemble (Tschantz et al. 2020; PETS): the members of a [`Parameters`]
//! as candle variables, each in → H → H → H → 2·out, evaluated together as batched matmuls over
//! the member axis, differentiated by candle's autograd.
//!
//! Inputs are normalised (state, action); outputs are the normalised state delta's mean and
//! log-variance, the log-variance squashed into [min, max] by `min + (max − min)·sigmoid(raw)`.

use candle_core::{Device, Result, Tensor, Var, D};

use super::parameters::{EnsembleShape, Parameters};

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
    /// The ensemble of `params` as candle variables on `device`: per layer the members' weights
    /// [E, in, out] and biases [E, 1, out].
    pub fn from_parameters(params: &Parameters, device: &Device) -> Result<Self> {
        let (shape, arch) = (params.shape, &params.member);
        let e = shape.members;
        let mut layers = Vec::with_capacity(arch.layers.len());
        for (l, &(fan_in, fan_out)) in arch.layers.iter().enumerate() {
            let (w, b) = arch.offsets(l);
            let weights: Vec<f32> = (0..e).flat_map(|m| params.member_values(m)[w..b].iter().copied()).collect();
            let biases: Vec<f32> = (0..e).flat_map(|m| params.member_values(m)[b..b + fan_out].iter().copied()).collect();
            let weight = Var::from_tensor(&Tensor::from_vec(weights, (e, fan_in, fan_out), device)?)?;
            let bias = Var::from_tensor(&Tensor::from_vec(biases, (e, 1, fan_out), device)?)?;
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
            h = super::candle_matmul::product(&h, layer.weight.as_tensor())?.broadcast_add(layer.bias.as_tensor())?;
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

    /// Gaussian negative log-likelihood per member (docs/design.md §2, constants dropped):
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
    /// Every member's parameters as the flat buffer of [`Parameters::ensemble`], member after member.
    pub fn member_major(&self) -> Result<Vec<f32>> {
        let e = self.shape.members;
        let per_layer: Vec<(Vec<f32>, Vec<f32>)> = self
            .layers
            .iter()
            .map(|l| Ok((l.weight.as_tensor().flatten_all()?.to_vec1::<f32>()?, l.bias.as_tensor().flatten_all()?.to_vec1::<f32>()?)))
            .collect::<Result<_>>()?;
        let mut out = Vec::with_capacity(e * self.shape.member().len());
        for m in 0..e {
            for (w, b) in &per_layer {
                let (wn, bn) = (w.len() / e, b.len() / e);
                out.extend_from_slice(&w[m * wn..(m + 1) * wn]);
                out.extend_from_slice(&b[m * bn..(m + 1) * bn]);
            }
        }
        Ok(out)
    }
}
