//! Where a tree's child and rollout actions come from: uniform in the bounds (MCTS-Random) or the
//! marginals of the root Gaussian fitted by CEM (MCTS-CEM).

use rand_chacha::ChaCha8Rng;

use super::cem::{ActionClip, SequenceGaussian};
use crate::env::ActionBounds;
use crate::rng::standard_normal;

/// Where child and rollout actions come from, by step from the root (0 = the root's children).
pub trait ActionSource {
    fn sample(&self, step: usize, rng: &mut ChaCha8Rng) -> Vec<f64>;
}

/// MCTS-Random: uniform in the action bounds, whatever the step.
pub struct Uniform(pub ActionBounds);

impl ActionSource for Uniform {
    fn sample(&self, _step: usize, rng: &mut ChaCha8Rng) -> Vec<f64> {
        self.0.sample(rng)
    }
}

/// MCTS-CEM: step t's marginal N(μ_t, σ_t) of the root Gaussian (the last step's beyond H),
/// clipped to the bounds where the root fit's `action_clip` says so (by default not, like CEM's
/// candidates: the environment clips).
pub struct Marginals {
    pub gaussian: SequenceGaussian,
    pub clip: ActionClip,
    pub bounds: ActionBounds,
}

impl ActionSource for Marginals {
    fn sample(&self, step: usize, rng: &mut ChaCha8Rng) -> Vec<f64> {
        let g = &self.gaussian;
        let t = step.min(g.horizon - 1);
        (0..g.action_dim)
            .map(|k| {
                let x = g.mean[t * g.action_dim + k] + g.std[t * g.action_dim + k] * standard_normal(rng);
                self.clip.apply(x, &self.bounds, k)
            })
            .collect()
    }
}
