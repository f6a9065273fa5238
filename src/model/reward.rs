//! The candle executor's reward model (Tschantz): (s, a) → H → relu → H → relu → 1 on raw inputs, trained by
//! MSE on the reward summed over the action repeat.

use candle_core::{Device, Result, Tensor, Var};

use super::parameters::Parameters;

pub struct RewardModel {
    layers: Vec<(Var, Var)>,
}

impl RewardModel {
    /// The reward model of `params` as candle variables on `device`; `None` without one.
    pub fn from_parameters(params: &Parameters, device: &Device) -> Result<Option<Self>> {
        let Some((arch, flat)) = params.reward_model() else { return Ok(None) };
        let mut layers = Vec::with_capacity(arch.layers.len());
        for (l, &(fan_in, fan_out)) in arch.layers.iter().enumerate() {
            let (w, b) = arch.offsets(l);
            let weight = Tensor::from_slice(&flat[w..b], (fan_in, fan_out), device)?;
            let bias = Tensor::from_slice(&flat[b..b + fan_out], (1, fan_out), device)?;
            layers.push((Var::from_tensor(&weight)?, Var::from_tensor(&bias)?));
        }
        Ok(Some(Self { layers }))
    }

    pub fn vars(&self) -> Vec<Var> {
        self.layers.iter().flat_map(|(w, b)| [w.clone(), b.clone()]).collect()
    }

    /// The parameters as a flat `Architecture` buffer.
    pub fn flat(&self) -> Result<Vec<f32>> {
        let mut out = Vec::new();
        for (w, b) in &self.layers {
            out.extend(w.as_tensor().flatten_all()?.to_vec1::<f32>()?);
            out.extend(b.as_tensor().flatten_all()?.to_vec1::<f32>()?);
        }
        Ok(out)
    }

    /// `x` [M, in] → rewards [M, 1].
    pub fn forward(&self, x: &Tensor) -> Result<Tensor> {
        let mut h = x.clone();
        for (i, (w, b)) in self.layers.iter().enumerate() {
            h = super::candle_matmul::product(&h, w.as_tensor())?.broadcast_add(b.as_tensor())?;
            if i < 2 {
                h = h.relu()?;
            }
        }
        Ok(h)
    }

    /// Mean squared error against `y` [M, 1].
    pub fn mse(&self, x: &Tensor, y: &Tensor) -> Result<Tensor> {
        (self.forward(x)? - y)?.sqr()?.mean_all()
    }

    /// [`Self::mse`] over row chunks of at most [`super::DEPTH_CHUNK`], their squared errors
    /// summed in order: the weight gradient autograd builds is then a sum of products no deeper
    /// than that, which gemm sums alike on every CPU (the fused path's rule, `model::matmul`).
    /// One chunk (≤ 512 rows) is `mse` bit for bit.
    pub fn mse_in_chunks(&self, x: &Tensor, y: &Tensor) -> Result<Tensor> {
        let rows = x.dim(0)?;
        let mut sum: Option<Tensor> = None;
        for start in (0..rows).step_by(super::DEPTH_CHUNK) {
            let len = super::DEPTH_CHUNK.min(rows - start);
            let chunk = (self.forward(&x.narrow(0, start, len)?)? - y.narrow(0, start, len)?)?.sqr()?.sum_all()?;
            sum = Some(match sum {
                None => chunk,
                Some(acc) => (acc + chunk)?,
            });
        }
        match sum {
            Some(s) => s / rows as f64,
            None => self.mse(x, y),
        }
    }
}
