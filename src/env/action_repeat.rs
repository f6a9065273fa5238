//! The agent's view of an environment: action repeat and the time limit, in one place.

use super::{ActionBounds, Env, Step};
use rand_chacha::ChaCha8Rng;

/// What one agent decision did: `repeat` raw steps (fewer at the end), rewards summed.
#[derive(Debug, Clone, PartialEq)]
pub struct AgentStep {
    pub obs: Vec<f64>,
    /// Sum of the raw rewards over the repeated steps (Tschantz's reward target).
    pub reward: f64,
    /// Raw environment steps this decision took.
    pub raw_steps: usize,
    pub terminated: bool,
    /// The episode's raw-step budget ran out.
    pub truncated: bool,
}

impl AgentStep {
    pub fn done(&self) -> bool {
        self.terminated || self.truncated
    }
}

/// An environment driven at the agent's rate: each action is applied `action_repeat` times,
/// and the episode is truncated after `episode_steps` raw steps (gymnasium's TimeLimit, in
/// raw steps, as Tschantz counts them: the last decision may be cut short).
pub struct AgentEnv {
    env: Box<dyn Env>,
    action_repeat: usize,
    episode_steps: usize,
    elapsed: usize,
}

impl AgentEnv {
    pub fn new(env: Box<dyn Env>, action_repeat: usize, episode_steps: usize) -> Self {
        assert!(action_repeat >= 1 && episode_steps >= 1);
        Self { env, action_repeat, episode_steps, elapsed: 0 }
    }

    pub fn observation_size(&self) -> usize {
        self.env.observation_size()
    }

    pub fn action_bounds(&self) -> &ActionBounds {
        self.env.action_bounds()
    }

    pub fn reset(&mut self, rng: &mut ChaCha8Rng) -> Vec<f64> {
        self.elapsed = 0;
        self.env.reset(rng)
    }

    /// Put the environment into an explicit physical state at the start of an episode.
    pub fn reset_to(&mut self, state: &[f64]) -> Vec<f64> {
        self.elapsed = 0;
        self.env.reset_to(state)
    }

    /// The physical state (`Env::state`).
    pub fn state(&self) -> Vec<f64> {
        self.env.state()
    }

    pub fn has_goal(&self) -> bool {
        self.env.has_goal()
    }

    /// Raw steps taken since the last reset.
    pub fn elapsed(&self) -> usize {
        self.elapsed
    }

    pub fn step(&mut self, action: &[f64]) -> AgentStep {
        assert!(self.elapsed < self.episode_steps, "step after the episode ended");
        let mut reward = 0.0;
        let mut raw_steps = 0;
        let mut last: Option<Step> = None;
        while raw_steps < self.action_repeat && self.elapsed < self.episode_steps {
            let step = self.env.step(action);
            reward += step.reward;
            raw_steps += 1;
            self.elapsed += 1;
            let terminated = step.terminated;
            last = Some(step);
            if terminated {
                break;
            }
        }
        let last = last.expect("at least one raw step");
        AgentStep {
            obs: last.obs,
            reward,
            raw_steps,
            terminated: last.terminated,
            truncated: !last.terminated && (last.truncated || self.elapsed >= self.episode_steps),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::env::Pendulum;

    #[test]
    fn a_goal_reached_inside_a_repeat_ends_the_decision_there() {
        // Sparse Mountain Car with the paper's step cost (−1), repeat 3, from x = 0.44, v = 0.004
        // at full throttle: the first raw step ends at x ≈ 0.4449 (no goal, −1), the second at
        // x ≈ 0.4507 ≥ 0.45 with v > 0 (the goal, +1): two raw steps, terminated, reward 0.
        let mut env = AgentEnv::new(Box::new(crate::env::MountainCar::new(-1.0)), 3, 500);
        env.reset_to(&[0.44, 0.004]);
        let step = env.step(&[1.0]);
        assert_eq!((step.raw_steps, step.terminated, step.truncated, step.reward), (2, true, false, 0.0));
        assert!(step.obs[0] >= 0.45 && step.obs[1] >= 0.0, "{:?}", step.obs);
        assert_eq!(env.elapsed(), 2);
    }

    #[test]
    fn repeat_sums_raw_rewards_and_cuts_the_last_decision_at_the_time_limit() {
        let state = [0.7, -0.3];
        let mut inner = Pendulum::new();
        inner.reset_to(&state);
        let mut env = AgentEnv::new(Box::new(inner), 3, 7);
        let first = env.step(&[0.5]);
        assert_eq!(first.raw_steps, 3);
        // The same three raw steps, rewards summed in the same order.
        let mut rep = Pendulum::new();
        rep.reset_to(&state);
        let expected: f64 = (0..3).map(|_| rep.step(&[0.5]).reward).sum();
        assert_eq!(first.reward, expected);
        assert!(!first.done());
        let second = env.step(&[0.5]);
        assert_eq!((second.raw_steps, second.truncated), (3, false));
        let third = env.step(&[0.5]);
        assert_eq!((third.raw_steps, third.truncated, third.terminated), (1, true, false));
        assert_eq!(env.elapsed(), 7);
    }
}
