//! One episode: reset, then decide and step until the environment says stop.

use rand_chacha::ChaCha8Rng;
use std::time::Instant;

use super::records::PlannerSummary;
use crate::env::AgentEnv;
use crate::model::{ReplayBuffer, Transition};
use crate::plan::{Dynamics, Planner};

/// What an episode produced, before it becomes a results row.
#[derive(Debug, Clone, PartialEq)]
pub struct EpisodeOutcome {
    /// Sum of raw rewards.
    pub ret: f64,
    pub raw_steps: usize,
    pub plan_seconds: f64,
    /// Means over the episode's decisions of what the planner reported (when it did).
    pub planner: PlannerSummary,
}

fn mean(values: &[f64]) -> Option<f64> {
    (!values.is_empty()).then(|| values.iter().sum::<f64>() / values.len() as f64)
}

/// Run one episode with `planner` (planning through `model` if it has one), appending every
/// agent-level transition to `buffer`. `reset_rng` draws the initial state, `action_rng`
/// feeds the planner.
pub fn run_episode(
    env: &mut AgentEnv,
    planner: &mut dyn Planner,
    model: Option<&dyn Dynamics>,
    reset_rng: &mut ChaCha8Rng,
    action_rng: &mut ChaCha8Rng,
    buffer: &mut ReplayBuffer,
) -> Result<EpisodeOutcome, String> {
    let mut obs = env.reset(reset_rng);
    let (mut ret, mut plan_seconds, mut decisions) = (0.0, 0.0, 0);
    let (mut predicted, mut gains, mut evals, mut nans) = (Vec::new(), Vec::new(), 0u64, 0u64);
    let (mut nodes, mut depths) = (Vec::new(), Vec::new());
    loop {
        let started = Instant::now();
        let decision = planner.plan(&obs, model, action_rng).map_err(|e| format!("decision {decisions}: {e}"))?;
        plan_seconds += started.elapsed().as_secs_f64();
        decisions += 1;
        predicted.extend(decision.stats.predicted_return);
        gains.extend(decision.stats.info_gain);
        evals += decision.stats.model_evals;
        nans += decision.stats.nan_returns;
        nodes.extend(decision.stats.tree_nodes);
        depths.extend(decision.stats.tree_depth);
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
    Ok(EpisodeOutcome {
        ret,
        raw_steps: env.elapsed(),
        plan_seconds,
        planner: PlannerSummary {
            predicted_return: mean(&predicted),
            info_gain: mean(&gains),
            model_evals: evals as f64 / decisions as f64,
            nan_returns: nans,
            tree_nodes: mean(&nodes),
            tree_depth: mean(&depths),
        },
    })
}
