//! Planners: given the current observation, choose the next action (seed paper §4).
//!
//! A planner never knows about the runner or the results files; it gets an observation and
//! an explicit random stream, and returns a [`Decision`].

mod config;
pub mod info_gain;
mod random;

pub use config::PlannerConfig;
pub use random::{RandomConfig, RandomPlanner};

use rand_chacha::ChaCha8Rng;

/// The action chosen for one agent step.
#[derive(Debug, Clone, PartialEq)]
pub struct Decision {
    pub action: Vec<f64>,
}

pub trait Planner: Send {
    fn plan(&mut self, obs: &[f64], rng: &mut ChaCha8Rng) -> Decision;
}
