//! One episode: reset, then decide and step until the environment says stop.

use rand_chacha::ChaCha8Rng;
use std::time::Instant;

use crate::env::AgentEnv;
use crate::model::{ReplayBuffer, Transition};
use crate::plan::Planner;

/// What an episode produced, before it becomes a results row.
#[derive(Debug, Clone, PartialEq)]
pub struct EpisodeOutcome {
    /// Sum of raw rewards.
    pub ret: f64,
    pub raw_steps: usize,
    pub plan_seconds: f64,
}

/// Run one episode with `planner`, appending every agent-level transition to `buffer`.
/// `reset_rng` draws the initial state, `action_rng` feeds the planner.
pub fn run_episode(
    env: &mut AgentEnv,
    planner: &mut dyn Planner,
    reset_rng: &mut ChaCha8Rng,
    action_rng: &mut ChaCha8Rng,
    buffer: &mut ReplayBuffer,
) -> EpisodeOutcome {
    let mut obs = env.reset(reset_rng);
    let mut ret = 0.0;
    let mut plan_seconds = 0.0;
    loop {
        let started = Instant::now();
        let decision = planner.plan(&obs, action_rng);
        plan_seconds += started.elapsed().as_secs_f64();
        let step = env.step(&decision.action);
        ret += step.reward;
        buffer.push(Transition {
            state: std::mem::take(&mut obs),
            action: decision.action,
            reward: step.reward,
            next_state: step.obs.clone(),
        });
        obs = step.obs.clone();
        if step.done() {
            break;
        }
    }
    EpisodeOutcome { ret, raw_steps: env.elapsed(), plan_seconds }
}
