//! What a planner asks of a model: per-member one-step predictions and rewards, on flat f32
//! buffers so that a hand-made model (in tests) is as easy to plug in as the learned one.

use super::error::PlanError;
use super::info_gain::DeltaNormalizer;
use crate::env::TrueReward;
use crate::model::{Executor, LearnedModel};

/// A model of the environment, as the planners see it. E members, each with its own particle.
pub trait Dynamics {
    fn members(&self) -> usize;
    fn state_dim(&self) -> usize;
    /// Per-member propagation (docs/design.md §2): `states` [E, N, S] (member m's particles), `actions`
    /// [N, A] (the same for every member) → the predicted state *changes*: delta means and delta
    /// variances, [E, N, S] each, raw units. Callers add the state (`next_states`), so the delta
    /// the information gain sees is exactly the model's, not `next − state` in f32.
    fn step(&self, states: &[f32], actions: &[f32], n: usize) -> Result<(Vec<f32>, Vec<f32>), PlanError>;
    /// Reward of (s_t, a_t) for each member's particle, [E, N]; `next` [E, N, S] is the
    /// member's predicted next state (used only by the true-reward ablation).
    fn reward(&self, states: &[f32], actions: &[f32], next: &[f32], n: usize) -> Result<Vec<f32>, PlanError>;
    /// The members' mean reward of (s_t, a_t) for `n` states that every member shares (a tree
    /// node's): `states` `[N, S]`, `next` `[E, N, S]` → `[N]`. By default every member's particle is
    /// scored and averaged; a model whose reward does not depend on the member scores each state
    /// once (the same number: the mean of E equal values is exact).
    fn shared_reward(&self, states: &[f32], actions: &[f32], next: &[f32], n: usize) -> Result<Vec<f64>, PlanError> {
        let particles: Vec<f32> = (0..self.members()).flat_map(|_| states.iter().copied()).collect();
        Ok(member_mean(&self.reward(&particles, actions, next, n)?, self.members(), n))
    }
    /// The model's delta normaliser: information gain is measured in its units, as Tschantz
    /// measures it in normalised deltas.
    fn delta_normalizer(&self) -> DeltaNormalizer;
}

/// The mean over members of [E, N] values → [N], in f64, members in order.
pub fn member_mean(values: &[f32], e: usize, n: usize) -> Vec<f64> {
    (0..n).map(|c| (0..e).map(|m| values[m * n + c] as f64).sum::<f64>() / e as f64).collect()
}

/// `states + deltas`, element by element in f32: the particles after a step.
pub fn next_states(states: &[f32], deltas: &[f32]) -> Vec<f32> {
    states.iter().zip(deltas).map(|(s, d)| s + d).collect()
}

impl LearnedModel {
    /// The reward model on `states` [R, S] with `actions` [N, A] repeated over the rows, by this
    /// model's executor → [R].
    fn learned_reward(&self, states: &[f32], actions: &[f32], n: usize) -> Result<Vec<f32>, PlanError> {
        let rewards = match &self.executor {
            Executor::Fused(fused) => fused.reward(&self.params, states, actions, n),
            Executor::Candle(candle) => candle.reward(states, actions, n)?,
        };
        rewards.ok_or(PlanError::NoRewardModel)
    }
}

impl Dynamics for LearnedModel {
    fn members(&self) -> usize {
        LearnedModel::members(self)
    }

    fn state_dim(&self) -> usize {
        LearnedModel::state_dim(self)
    }

    fn step(&self, states: &[f32], actions: &[f32], n: usize) -> Result<(Vec<f32>, Vec<f32>), PlanError> {
        match &self.executor {
            Executor::Fused(fused) => Ok(fused.step(&self.params, states, actions, n)),
            Executor::Candle(candle) => Ok(candle.step(states, actions, n)?),
        }
    }

    fn reward(&self, states: &[f32], actions: &[f32], _next: &[f32], n: usize) -> Result<Vec<f32>, PlanError> {
        self.learned_reward(states, actions, n)
    }

    fn shared_reward(&self, states: &[f32], actions: &[f32], _next: &[f32], n: usize) -> Result<Vec<f64>, PlanError> {
        Ok(self.learned_reward(states, actions, n)?.into_iter().map(f64::from).collect())
    }

    fn delta_normalizer(&self) -> DeltaNormalizer {
        DeltaNormalizer::new(self.norm.delta.mean().to_vec(), self.norm.delta.std())
    }
}

/// The learned dynamics with the environment's own reward function (`reward = "true"`).
pub struct WithTrueReward<'a> {
    pub model: &'a LearnedModel,
    pub reward: &'a TrueReward,
}

impl Dynamics for WithTrueReward<'_> {
    fn members(&self) -> usize {
        self.model.members()
    }

    fn state_dim(&self) -> usize {
        self.model.state_dim()
    }

    fn step(&self, states: &[f32], actions: &[f32], n: usize) -> Result<(Vec<f32>, Vec<f32>), PlanError> {
        self.model.step(states, actions, n)
    }

    fn reward(&self, states: &[f32], actions: &[f32], next: &[f32], n: usize) -> Result<Vec<f32>, PlanError> {
        let (s, a) = (self.state_dim(), actions.len() / n);
        let f = |x: &[f32]| x.iter().map(|&v| v as f64).collect::<Vec<f64>>();
        Ok((0..self.members() * n)
            .map(|i| {
                let c = i % n;
                let r = self.reward.reward(&f(&states[i * s..(i + 1) * s]), &f(&actions[c * a..(c + 1) * a]), &f(&next[i * s..(i + 1) * s]));
                r as f32
            })
            .collect())
    }

    fn delta_normalizer(&self) -> DeltaNormalizer {
        self.model.delta_normalizer()
    }
}

/// rl-inference's scoring (a parity switch, `[model] reward_input = "next-state"`): its planner
/// scores the reward model on (s_{t+1}, a_t), though the model is trained on (s_t, a_t) → r_t
/// and Algorithm 1 writes r(s_t, a_t) (docs/design.md §2). Every member's own predicted next state
/// is scored, so states the members share are no shortcut here.
pub struct RewardOnNextState<'a>(pub &'a dyn Dynamics);

impl Dynamics for RewardOnNextState<'_> {
    fn members(&self) -> usize {
        self.0.members()
    }

    fn state_dim(&self) -> usize {
        self.0.state_dim()
    }

    fn step(&self, states: &[f32], actions: &[f32], n: usize) -> Result<(Vec<f32>, Vec<f32>), PlanError> {
        self.0.step(states, actions, n)
    }

    fn reward(&self, _states: &[f32], actions: &[f32], next: &[f32], n: usize) -> Result<Vec<f32>, PlanError> {
        self.0.reward(next, actions, next, n)
    }

    fn shared_reward(&self, _states: &[f32], actions: &[f32], next: &[f32], n: usize) -> Result<Vec<f64>, PlanError> {
        Ok(member_mean(&self.0.reward(next, actions, next, n)?, self.members(), n))
    }

    fn delta_normalizer(&self) -> DeltaNormalizer {
        self.0.delta_normalizer()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// One member; reward = the first state coordinate it is given, whatever the action.
    struct StateReward;

    impl Dynamics for StateReward {
        fn members(&self) -> usize {
            1
        }
        fn state_dim(&self) -> usize {
            1
        }
        fn step(&self, _states: &[f32], actions: &[f32], n: usize) -> Result<(Vec<f32>, Vec<f32>), PlanError> {
            Ok((actions[..n].to_vec(), vec![0.0; n]))
        }
        fn reward(&self, states: &[f32], _actions: &[f32], _next: &[f32], n: usize) -> Result<Vec<f32>, PlanError> {
            Ok(states[..n].to_vec())
        }
        fn delta_normalizer(&self) -> DeltaNormalizer {
            DeltaNormalizer::identity(1)
        }
    }

    #[test]
    fn reward_on_next_state_scores_the_predicted_next_state_instead_of_the_current_one() {
        // rl-inference's r(s_{t+1}, a_t): from s = 2 with Δ = a = 0.5, the learned reward of the
        // state is 2 and of the next state 2.5.
        let (states, actions) = ([2.0f32], [0.5f32]);
        let (delta, _) = StateReward.step(&states, &actions, 1).unwrap();
        let next = next_states(&states, &delta);
        assert_eq!(StateReward.reward(&states, &actions, &next, 1).unwrap(), [2.0]);
        assert_eq!(RewardOnNextState(&StateReward).reward(&states, &actions, &next, 1).unwrap(), [2.5]);
        assert_eq!(RewardOnNextState(&StateReward).shared_reward(&states, &actions, &next, 1).unwrap(), [2.5]);
    }
}
