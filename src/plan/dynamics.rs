//! What a planner asks of a model: per-member one-step predictions and rewards, on flat f32
//! buffers so that a hand-made model (in tests) is as easy to plug in as the learned one.

use crate::env::TrueReward;
use crate::model::LearnedModel;

/// A model of the environment, as the planners see it. E members, each with its own particle.
pub trait Dynamics {
    fn members(&self) -> usize;
    fn state_dim(&self) -> usize;
    /// Per-member propagation (DESIGN.md §2): `states` [E, N, S] (member m's particles), `actions`
    /// [N, A] (the same for every member) → next-state means and delta variances, [E, N, S] each,
    /// raw units.
    fn step(&self, states: &[f32], actions: &[f32], n: usize) -> Result<(Vec<f32>, Vec<f32>), String>;
    /// Reward of (s_t, a_t) for each member's particle, [E, N]; `next` [E, N, S] is the
    /// member's predicted next state (used only by the true-reward ablation).
    fn reward(&self, states: &[f32], actions: &[f32], next: &[f32], n: usize) -> Result<Vec<f32>, String>;
    /// The members' mean reward of (s_t, a_t) for `n` states that every member shares (a tree
    /// node's): `states` [N, S], `next` [E, N, S] → [N]. By default every member's particle is
    /// scored and averaged; a model whose reward does not depend on the member scores each state
    /// once (the same number: the mean of E equal values is exact).
    fn shared_reward(&self, states: &[f32], actions: &[f32], next: &[f32], n: usize) -> Result<Vec<f64>, String> {
        let e = self.members();
        let particles: Vec<f32> = (0..e).flat_map(|_| states.iter().copied()).collect();
        let rewards = self.reward(&particles, actions, next, n)?;
        Ok((0..n).map(|c| (0..e).map(|m| rewards[m * n + c] as f64).sum::<f64>() / e as f64).collect())
    }
    /// The scale of each state dimension's delta (the normaliser's std): information gain is
    /// measured in these units, as Tschantz measures it in normalised deltas.
    fn delta_scale(&self) -> Vec<f64>;
}

impl Dynamics for LearnedModel {
    fn members(&self) -> usize {
        self.ensemble.shape.members
    }

    fn state_dim(&self) -> usize {
        self.ensemble.shape.output
    }

    fn step(&self, states: &[f32], actions: &[f32], n: usize) -> Result<(Vec<f32>, Vec<f32>), String> {
        Ok(self.inference.step(states, actions, n))
    }

    fn reward(&self, states: &[f32], actions: &[f32], _next: &[f32], n: usize) -> Result<Vec<f32>, String> {
        self.inference.reward(states, actions, n).ok_or_else(|| "the model has no reward model (reward = \"true\"): plan with WithTrueReward".into())
    }

    fn shared_reward(&self, states: &[f32], actions: &[f32], _next: &[f32], n: usize) -> Result<Vec<f64>, String> {
        let rewards = self.inference.reward(states, actions, n).ok_or("the model has no reward model (reward = \"true\"): plan with WithTrueReward")?;
        Ok(rewards.into_iter().map(f64::from).collect())
    }

    fn delta_scale(&self) -> Vec<f64> {
        self.norm.delta.std()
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

    fn step(&self, states: &[f32], actions: &[f32], n: usize) -> Result<(Vec<f32>, Vec<f32>), String> {
        self.model.step(states, actions, n)
    }

    fn reward(&self, states: &[f32], actions: &[f32], next: &[f32], n: usize) -> Result<Vec<f32>, String> {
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

    fn delta_scale(&self) -> Vec<f64> {
        self.model.delta_scale()
    }
}
