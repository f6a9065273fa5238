//! The hand-made model of the planners' oracle fixtures (tests/fixtures/icem/make_fixture.py
//! writes its twin in numpy).

use mcts_cem::plan::info_gain::DeltaNormalizer;
use mcts_cem::plan::{Dynamics, PlanError};

/// The fixtures' hand-made model: the state is a clock (each step adds 1, for every member); the
/// reward of action a at clock s is −Σ_k (a_k − c_k(s))², c_k(s) = 0.2·s − 0.4 + 0.3·k, in f32.
pub struct Clock {
    pub members: usize,
}

impl Dynamics for Clock {
    fn members(&self) -> usize {
        self.members
    }
    fn state_dim(&self) -> usize {
        1
    }
    fn step(&self, states: &[f32], _actions: &[f32], _n: usize) -> Result<(Vec<f32>, Vec<f32>), PlanError> {
        Ok((vec![1.0; states.len()], vec![0.0; states.len()]))
    }
    fn reward(&self, states: &[f32], actions: &[f32], _next: &[f32], n: usize) -> Result<Vec<f32>, PlanError> {
        let a = actions.len() / n;
        let reward = |i: usize| {
            let (s, action) = (states[i], &actions[(i % n) * a..(i % n + 1) * a]);
            let mut total = 0f32;
            for (k, &ak) in action.iter().enumerate() {
                let c = 0.2f32 * s - 0.4f32 + 0.3f32 * k as f32;
                let d = ak - c;
                total -= d * d;
            }
            total
        };
        Ok((0..states.len()).map(reward).collect())
    }
    fn delta_normalizer(&self) -> DeltaNormalizer {
        DeltaNormalizer::identity(1)
    }
}
