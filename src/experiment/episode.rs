//! One episode: reset, then decide and step until the environment says stop.

use super::error::EpisodeError;
use rand_chacha::ChaCha8Rng;
use std::time::Instant;

use super::records::PlannerSummary;
use super::trajectory::TrajectoryStep;
use crate::env::AgentEnv;
use crate::model::{ReplayBuffer, Transition};
use crate::plan::{DecisionStats, DecisionStreams, Dynamics, Planner};

/// What an episode produced, before it becomes a results row.
#[derive(Debug, Clone, PartialEq)]
pub struct EpisodeOutcome {
    /// Sum of raw rewards.
    pub ret: f64,
    pub raw_steps: usize,
    /// Whether it reached the goal (environments with one).
    pub reached_goal: Option<bool>,
    pub plan_seconds: f64,
    /// Means over the episode's decisions of what the planner reported (when it did).
    pub planner: PlannerSummary,
    /// Every step, the final observation last (`trajectory-<k>.csv`).
    pub trajectory: Vec<TrajectoryStep>,
}

/// The mean over decisions of one statistic; none when no decision reported it.
fn mean_of(stats: &[DecisionStats], field: impl Fn(&DecisionStats) -> Option<f64>) -> Option<f64> {
    let values: Vec<f64> = stats.iter().filter_map(field).collect();
    (!values.is_empty()).then(|| values.iter().sum::<f64>() / values.len() as f64)
}

/// An episode's decisions, summarised (each statistic's mean over the decisions).
fn summarise(stats: &[DecisionStats]) -> PlannerSummary {
    PlannerSummary {
        predicted_return: mean_of(stats, |s| s.predicted_return),
        predicted_reward: mean_of(stats, |s| s.predicted_reward),
        predicted_ev: mean_of(stats, |s| s.predicted_ev),
        info_gain: mean_of(stats, |s| s.info_gain),
        sigma0: mean_of(stats, |s| s.sigma0),
        mu0_distance: mean_of(stats, |s| s.mu0_distance),
        off_mean_fraction: mean_of(stats, |s| s.off_mean.map(|o| o as u8 as f64)),
        child_action_std: mean_of(stats, |s| s.child_action_std),
        child_q_std: mean_of(stats, |s| s.child_q_std),
        model_evals: stats.iter().map(|s| s.model_evals).sum::<u64>() as f64 / stats.len() as f64,
        nan_returns: stats.iter().map(|s| s.nan_returns).sum(),
        tree_nodes: mean_of(stats, |s| s.tree_nodes),
        tree_depth: mean_of(stats, |s| s.tree_depth),
    }
}

/// Run one episode with `planner` (planning through `model` if it has one), appending every
/// agent-level transition to `buffer`. `reset_rng` draws the initial state; `streams(step)`
/// gives the streams of the decision at agent step `step` (docs/design.md §5: keyed per decision).
pub fn run_episode(
    env: &mut AgentEnv,
    planner: &dyn Planner,
    model: Option<&dyn Dynamics>,
    reset_rng: &mut ChaCha8Rng,
    streams: &dyn Fn(usize) -> DecisionStreams,
    buffer: &mut ReplayBuffer,
) -> Result<EpisodeOutcome, EpisodeError> {
    let mut obs = env.reset(reset_rng);
    let (mut ret, mut plan_seconds) = (0.0, 0.0);
    let mut stats = Vec::new();
    let mut trajectory = Vec::new();
    // What the planner carries between this episode's decisions (none at its start).
    let mut memory = None;
    let terminated = loop {
        crate::faults::await_signal_before_decision();
        if crate::interrupt::requested() {
            return Err(EpisodeError::Interrupted);
        }
        let started = Instant::now();
        let step_index = stats.len();
        let (decision, next) = planner
            .plan_with_memory(&obs, model, &mut streams(step_index), memory.take())
            .map_err(|source| EpisodeError::Decision { step: step_index, source })?;
        memory = next;
        plan_seconds += started.elapsed().as_secs_f64();
        stats.push(decision.stats);
        let state = env.state();
        let step = env.step(&decision.action);
        ret += step.reward;
        trajectory.push(TrajectoryStep {
            obs: obs.clone(),
            state,
            action: Some(decision.action.clone()),
            reward: Some(step.reward),
            raw_steps: Some(step.raw_steps),
        });
        buffer.push(Transition { state: std::mem::take(&mut obs), action: decision.action, reward: step.reward, next_state: step.obs.clone() });
        obs = step.obs.clone();
        if step.done() {
            break step.terminated;
        }
    };
    trajectory.push(TrajectoryStep { obs, state: env.state(), action: None, reward: None, raw_steps: None });
    Ok(EpisodeOutcome {
        ret,
        raw_steps: env.elapsed(),
        reached_goal: env.has_goal().then_some(terminated),
        plan_seconds,
        planner: summarise(&stats),
        trajectory,
    })
}
