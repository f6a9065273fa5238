//! Environments in gymnasium's terms (docs/design.md §4).
//!
//! An [`Env`] steps one *raw* environment step at a time and knows nothing about episodes,
//! models or planners. Action repeat and the episode's time limit live in one place,
//! [`AgentEnv`], which is what the runner drives.

mod action_repeat;
mod check;
#[cfg(feature = "mujoco")]
mod half_cheetah;
mod mountain_car;
mod pendulum;
mod registry;
mod true_reward;

pub use action_repeat::{AgentEnv, AgentStep};
pub use check::{check_env, Check};
#[cfg(feature = "mujoco")]
pub use half_cheetah::{HalfCheetah, HalfCheetahConfig, HalfCheetahV5Config, Task};
pub use mountain_car::{MountainCar, MountainCarConfig};
pub use pendulum::{Pendulum, PendulumConfig};
pub use registry::{validate_timing, EnvConfig, EnvSettings, Envs, BUILT_IN};
pub use true_reward::TrueReward;

use rand_chacha::ChaCha8Rng;

/// The result of one raw environment step, as gymnasium's `step` returns it (no `info`).
#[derive(Debug, Clone, PartialEq)]
pub struct Step {
    pub obs: Vec<f64>,
    pub reward: f64,
    /// The MDP reached a terminal state (e.g. Mountain Car's goal).
    pub terminated: bool,
    /// The episode was cut short by something outside the MDP (a time limit).
    pub truncated: bool,
}

/// Box action bounds, one `(low, high)` pair per action component.
#[derive(Debug, Clone, PartialEq)]
pub struct ActionBounds {
    pub low: Vec<f64>,
    pub high: Vec<f64>,
}

impl ActionBounds {
    pub fn dim(&self) -> usize {
        self.low.len()
    }

    /// One action drawn uniformly inside the bounds (gymnasium's `Box.sample` for finite bounds).
    pub fn sample(&self, rng: &mut ChaCha8Rng) -> Vec<f64> {
        self.low.iter().zip(&self.high).map(|(&lo, &hi)| crate::rng::uniform(rng, lo, hi)).collect()
    }

    /// Clip each component into `[low, high]`, as `np.clip` does (NaN stays NaN).
    pub fn clip(&self, action: &[f64]) -> Vec<f64> {
        action.iter().zip(self.low.iter().zip(&self.high)).map(|(&a, (&lo, &hi))| clip(a, lo, hi)).collect()
    }
}

/// `np.clip(x, lo, hi)` for one float: `min(max(x, lo), hi)`, NaN propagating.
pub fn clip(x: f64, lo: f64, hi: f64) -> f64 {
    if x.is_nan() {
        x
    } else if x < lo {
        lo
    } else if x > hi {
        hi
    } else {
        x
    }
}

/// One environment, stepped one raw step at a time.
///
/// Every environment can be put into an explicit physical state ([`Env::reset_to`]) as well as
/// reset from a seeded stream, so its trajectories can be compared step by step with an oracle.
pub trait Env: Send {
    /// The environment's registered name (`pendulum`, `sparse-mountain-car`, …).
    fn name(&self) -> &'static str;
    fn observation_size(&self) -> usize;
    fn action_bounds(&self) -> &ActionBounds;
    /// Size of the physical state that [`Env::reset_to`] takes.
    fn state_size(&self) -> usize;
    /// Draw an initial state from the environment's reset distribution.
    fn reset(&mut self, rng: &mut ChaCha8Rng) -> Vec<f64>;
    /// Put the environment into an explicit physical state; returns the observation.
    fn reset_to(&mut self, state: &[f64]) -> Vec<f64>;
    /// The current physical state, in the layout [`Env::reset_to`] takes.
    fn state(&self) -> Vec<f64>;
    /// Apply one raw step. Actions outside the bounds are clipped by the environment.
    fn step(&mut self, action: &[f64]) -> Step;
    /// Whether the environment has a goal, reaching which is what ends an episode early
    /// (`terminated`): then an episode's `reached_goal` is recorded (Sparse Mountain Car).
    fn has_goal(&self) -> bool {
        false
    }
}
