//! The reward model (Tschantz): (s, a) → H → relu → H → relu → 1 on raw inputs, trained by
//! MSE on the reward summed over the action repeat.

use candle_core::{Device, Result, Tensor, Var};
use rand_chacha::ChaCha8Rng;

use super::dense::{Activation, Architecture};
use super::init::torch_linear;

pub struct RewardModel {
    layers: Vec<(Var, Var)>,
}

impl RewardModel {
    /// PyTorch's default `nn.Linear` initialisation (Tschantz leaves it at the default).
    pub fn new(input: usize, hidden: usize, rng: &mut ChaCha8Rng) -> Result<Self> {
        let mut layers = Vec::with_capacity(3);
        for (fan_in, fan_out) in Architecture::reward_model(input, hidden).layers {
            let w = Tensor::from_vec(torch_linear(rng, fan_in, fan_in * fan_out), (fan_in, fan_out), &Device::Cpu)?;
            let b = Tensor::from_vec(torch_linear(rng, fan_in, fan_out), (1, fan_out), &Device::Cpu)?;
            layers.push((Var::from_tensor(&w)?, Var::from_tensor(&b)?));
        }
        Ok(Self { layers })
    }

    pub fn vars(&self) -> Vec<Var> {
        self.layers.iter().flat_map(|(w, b)| [w.clone(), b.clone()]).collect()
    }

    pub fn architecture(&self) -> Architecture {
        let layers = self.layers.iter().map(|(w, _)| w.as_tensor().dims2()).collect::<Result<_>>().expect("2-D weights");
        Architecture { layers, hidden: Activation::Relu }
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

    /// The inverse of [`RewardModel::flat`].
    pub fn set_flat(&self, params: &[f32]) -> Result<()> {
        let arch = self.architecture();
        assert_eq!(params.len(), arch.len(), "reward-model parameters");
        for (l, (w, b)) in self.layers.iter().enumerate() {
            let (wo, bo) = arch.offsets(l);
            w.set(&Tensor::from_slice(&params[wo..bo], w.shape(), &Device::Cpu)?)?;
            b.set(&Tensor::from_slice(&params[bo..bo + arch.layers[l].1], b.shape(), &Device::Cpu)?)?;
        }
        Ok(())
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
