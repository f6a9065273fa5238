//! Sparse Mountain Car: gymnasium `MountainCarContinuous-v0` dynamics in f64, with the sparse
//! reward of Tschantz et al. (docs/design.md §4): +1 on reaching the goal, `step_reward` otherwise.
//!
//! gymnasium stores the state as float32 after every step (and mixes float32 and float64
//! arithmetic along the way, by numpy's promotion rules); Tschantz's environment, which the
//! paper's baseline ran, kept it in float64, as this one does. `tests/mountain_car_oracle.rs`
//! bounds the difference.

use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::registry::{validate_timing, EnvSettings, Envs};
use super::{clip, ActionBounds, Env, Step, TrueReward};
use crate::registry::{Settings, Typed};
use crate::rng::uniform;
use crate::settings::SettingError;

const MIN_POSITION: f64 = -1.2;
const MAX_POSITION: f64 = 0.6;
const MAX_SPEED: f64 = 0.07;
const GOAL_POSITION: f64 = 0.45;
const GOAL_VELOCITY: f64 = 0.0;
const POWER: f64 = 0.0015;

/// Manifest settings of `sparse-mountain-car`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MountainCarConfig {
    /// Episode length in raw environment steps (Tschantz: 500).
    #[serde(default = "MountainCarConfig::default_episode_steps")]
    pub episode_steps: usize,
    /// Raw steps per agent decision, rewards summed (Tschantz: 3).
    #[serde(default = "MountainCarConfig::default_action_repeat")]
    pub action_repeat: usize,
    /// Reward of every step that does not reach the goal. 0.0 in Tschantz's code and in the seed
    /// author's public fork of it; the paper's prose describes a negative one (a reading,
    /// `experiments/readings/sparse_mountain_car-step-cost.toml`).
    #[serde(default)]
    pub step_reward: f64,
}

impl MountainCarConfig {
    fn default_episode_steps() -> usize {
        500
    }
    fn default_action_repeat() -> usize {
        3
    }
}

/// `sparse-mountain-car` in the environment registry.
pub static KIND: Typed<Envs, MountainCarConfig> = Typed::new("sparse-mountain-car");

impl Settings for MountainCarConfig {
    fn validate(&self) -> Result<(), SettingError> {
        validate_timing(self.episode_steps, self.action_repeat)?;
        if !self.step_reward.is_finite() {
            return Err(SettingError::new("step_reward", format!("= {} must be a finite number", self.step_reward)));
        }
        Ok(())
    }
}

impl EnvSettings for MountainCarConfig {
    fn episode_steps(&self) -> usize {
        self.episode_steps
    }
    fn action_repeat(&self) -> usize {
        self.action_repeat
    }
    fn build(&self) -> Box<dyn Env> {
        Box::new(MountainCar::new(self.step_reward))
    }
    fn true_reward(&self) -> TrueReward {
        TrueReward::MountainCar { repeat: self.action_repeat, step_reward: self.step_reward }
    }
    fn bench_config(&self) -> &'static str {
        "sparse-mountain-car"
    }
}

/// The car in the valley: state (x, v), observation (x, v), force in [−1, 1].
#[derive(Debug, Clone)]
pub struct MountainCar {
    position: f64,
    velocity: f64,
    step_reward: f64,
    bounds: ActionBounds,
}

impl MountainCar {
    pub fn new(step_reward: f64) -> Self {
        Self { position: 0.0, velocity: 0.0, step_reward, bounds: ActionBounds { low: vec![-1.0], high: vec![1.0] } }
    }

    /// gymnasium's goal test: x ≥ 0.45 and v ≥ 0.
    pub fn at_goal(position: f64, velocity: f64) -> bool {
        position >= GOAL_POSITION && velocity >= GOAL_VELOCITY
    }
}

impl Env for MountainCar {
    fn name(&self) -> &'static str {
        "sparse-mountain-car"
    }

    fn observation_size(&self) -> usize {
        2
    }

    fn action_bounds(&self) -> &ActionBounds {
        &self.bounds
    }

    fn state_size(&self) -> usize {
        2
    }

    /// x ~ U(−0.6, −0.4), v = 0.
    fn reset(&mut self, rng: &mut ChaCha8Rng) -> Vec<f64> {
        self.position = uniform(rng, -0.6, -0.4);
        self.velocity = 0.0;
        self.state()
    }

    fn reset_to(&mut self, state: &[f64]) -> Vec<f64> {
        assert_eq!(state.len(), 2, "mountain car state is (position, velocity)");
        self.position = state[0];
        self.velocity = state[1];
        self.state()
    }

    fn state(&self) -> Vec<f64> {
        vec![self.position, self.velocity]
    }

    fn has_goal(&self) -> bool {
        true
    }

    /// gymnasium `Continuous_MountainCarEnv.step`, in f64: v += clip(a)·0.0015 − 0.0025·cos 3x,
    /// clip v to ±0.07, x += v, clip x to [−1.2, 0.6], stop at the left wall.
    fn step(&mut self, action: &[f64]) -> Step {
        let force = clip(action[0], -1.0, 1.0);
        let velocity = self.velocity + (force * POWER - 0.0025 * (3.0 * self.position).cos());
        let velocity = clip(velocity, -MAX_SPEED, MAX_SPEED);
        let position = clip(self.position + velocity, MIN_POSITION, MAX_POSITION);
        let velocity = if position == MIN_POSITION && velocity < 0.0 { 0.0 } else { velocity };
        self.position = position;
        self.velocity = velocity;
        let terminated = Self::at_goal(position, velocity);
        let reward = if terminated { 1.0 } else { self.step_reward };
        Step { obs: self.state(), reward, terminated, truncated: false }
    }
}
