//! The reward model (Tschantz): (s, a) → H → relu → H → relu → 1 on raw inputs, trained by
//! MSE on the reward summed over the action repeat.

use candle_core::{Device, Result, Tensor, Var};
use rand_chacha::ChaCha8Rng;

use super::init::torch_linear;

pub struct RewardModel {
    layers: Vec<(Var, Var)>,
}

impl RewardModel {
    /// PyTorch's default `nn.Linear` initialisation (Tschantz leaves it at the default).
    pub fn new(input: usize, hidden: usize, rng: &mut ChaCha8Rng) -> Result<Self> {
        let mut layers = Vec::with_capacity(3);
        for (fan_in, fan_out) in [(input, hidden), (hidden, hidden), (hidden, 1)] {
            let w = Tensor::from_vec(torch_linear(rng, fan_in, fan_in * fan_out), (fan_in, fan_out), &Device::Cpu)?;
            let b = Tensor::from_vec(torch_linear(rng, fan_in, fan_out), (1, fan_out), &Device::Cpu)?;
            layers.push((Var::from_tensor(&w)?, Var::from_tensor(&b)?));
        }
        Ok(Self { layers })
    }

    pub fn vars(&self) -> Vec<Var> {
        self.layers.iter().flat_map(|(w, b)| [w.clone(), b.clone()]).collect()
    }

    /// `x` [M, in] → rewards [M, 1].
    pub fn forward(&self, x: &Tensor) -> Result<Tensor> {
        let mut h = x.clone();
        for (i, (w, b)) in self.layers.iter().enumerate() {
            h = h.matmul(w.as_tensor())?.broadcast_add(b.as_tensor())?;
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
}
