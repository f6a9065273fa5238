//! The model itself: the ensemble's and the reward model's [`Architecture`]s and one flat
//! parameter buffer. Both executors (`model::inference` + `model::backprop`, the fused CPU path;
//! `model::candle_executor`, candle tensors on a device) read and train these same numbers.

use rand_chacha::ChaCha8Rng;

use super::dense::Architecture;
use super::init::{torch_linear, xavier_normal, xavier_uniform};

/// Sizes of an ensemble (Tschantz; PETS): E members, each in → H → H → H → 2·out.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EnsembleShape {
    pub members: usize,
    pub input: usize,
    pub output: usize,
    pub hidden: usize,
    pub min_logvar: f64,
    pub max_logvar: f64,
}

impl EnsembleShape {
    /// One member's network.
    pub fn member(&self) -> Architecture {
        Architecture::ensemble_member(self.input, self.hidden, self.output)
    }

    /// The reward model on the same inputs, with the same hidden width.
    pub fn reward_model(&self) -> Architecture {
        Architecture::reward_model(self.input, self.hidden)
    }
}

/// The model: its networks' architectures and every parameter in one buffer — the ensemble's
/// members one after the other (each a [`Parameters::member`] buffer: layer after layer, weights
/// [in, out] row-major, then the bias), then the reward model's, if there is one.
#[derive(Debug, Clone, PartialEq)]
pub struct Parameters {
    pub shape: EnsembleShape,
    /// One member's network ([`EnsembleShape::member`]).
    pub member: Architecture,
    /// The reward model's network ([`EnsembleShape::reward_model`]); `None` with the true reward.
    pub reward: Option<Architecture>,
    pub values: Vec<f32>,
}

impl Parameters {
    /// `values` laid out as above for `shape`, with a reward model or not.
    pub fn from_values(shape: EnsembleShape, learned_reward: bool, values: Vec<f32>) -> Self {
        let (member, reward) = (shape.member(), learned_reward.then(|| shape.reward_model()));
        assert_eq!(values.len(), shape.members * member.len() + reward.as_ref().map_or(0, Architecture::len), "parameters of the shape");
        Self { shape, member, reward, values }
    }

    /// Fresh weights from `rng`: the ensemble's hidden layers Xavier-uniform, its last layer
    /// Xavier-normal, zero biases (Tschantz), drawn layer after layer, member after member; then
    /// the reward model (with `learned_reward`) in PyTorch's default `nn.Linear` initialisation,
    /// layer after layer, weights then bias.
    pub fn init(shape: EnsembleShape, learned_reward: bool, rng: &mut ChaCha8Rng) -> Self {
        let (e, member) = (shape.members, shape.member());
        let per_member = member.len();
        let mut values = vec![0f32; e * per_member];
        let last = member.layers.len() - 1;
        for (l, &(fan_in, fan_out)) in member.layers.iter().enumerate() {
            let (w, b) = member.offsets(l);
            for m in 0..e {
                let n = fan_in * fan_out;
                let weights = if l == last { xavier_normal(rng, fan_in, fan_out, n) } else { xavier_uniform(rng, fan_in, fan_out, n) };
                values[m * per_member + w..m * per_member + b].copy_from_slice(&weights);
            }
        }
        if learned_reward {
            for (fan_in, fan_out) in shape.reward_model().layers {
                values.extend(torch_linear(rng, fan_in, fan_in * fan_out));
                values.extend(torch_linear(rng, fan_in, fan_out));
            }
        }
        Self::from_values(shape, learned_reward, values)
    }

    /// Where the reward model's parameters start.
    pub fn split(&self) -> usize {
        self.shape.members * self.member.len()
    }

    /// The ensemble's parameters, member after member.
    pub fn ensemble(&self) -> &[f32] {
        &self.values[..self.split()]
    }

    /// Member `m`'s parameters.
    pub fn member_values(&self, m: usize) -> &[f32] {
        let p = self.member.len();
        &self.values[m * p..(m + 1) * p]
    }

    /// The reward model's network and parameters, if it has one.
    pub fn reward_model(&self) -> Option<(&Architecture, &[f32])> {
        self.reward.as_ref().map(|arch| (arch, &self.values[self.split()..]))
    }
}
