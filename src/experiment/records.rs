//! The rows of the results files: what one episode produced.

use serde::{Deserialize, Serialize};
use std::fmt::Write;

/// Whether an episode's actions were uniform random (the model's first data) or planned.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Phase {
    Seed,
    Plan,
}

impl Phase {
    pub fn as_str(self) -> &'static str {
        match self {
            Phase::Seed => "seed",
            Phase::Plan => "plan",
        }
    }
}

/// One row of `seed-<k>.csv`: deterministic figures only, so files compare byte for byte.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EpisodeRecord {
    pub episode: usize,
    pub phase: Phase,
    /// Sum of the raw environment rewards over the episode (action repeat included).
    #[serde(rename = "return")]
    pub ret: f64,
    /// Raw environment steps.
    pub steps: usize,
    /// Best return of any episode so far, this one included (what PETS-style papers plot).
    pub running_max: f64,
    /// Final training NLL (mean per member, last epoch) of the model this episode planned with.
    pub train_nll: Option<f64>,
    /// Final reward-model MSE of that model (none with the true reward).
    pub reward_mse: Option<f64>,
    /// That model's one-step error on this episode's transitions, which it was not trained on,
    /// in units of the delta variance (`LearnedModel::one_step_error`).
    pub model_error: Option<f64>,
    /// What the planner reported, averaged over the episode's decisions.
    #[serde(flatten)]
    pub planner: PlannerSummary,
}

/// A planner's per-decision statistics (`plan::DecisionStats`), over one episode.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct PlannerSummary {
    /// Mean over decisions of the planner's predicted return of its plan.
    pub predicted_return: Option<f64>,
    /// Mean over decisions of the chosen plan's information gain per step (λ > 0 only).
    pub info_gain: Option<f64>,
    /// Mean member-forward model evaluations per decision (compute, comparable across planners).
    pub model_evals: f64,
    /// Candidate returns that were NaN over the episode (set to 0 by CEM; should be 0).
    pub nan_returns: u64,
    /// Mean search-tree size (nodes) per decision (tree planners).
    pub tree_nodes: Option<f64>,
    /// Mean depth of the deepest node per decision (tree planners).
    pub tree_depth: Option<f64>,
}

/// One row of `timing-<k>.csv`: wall seconds, the only non-deterministic figures.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TimingRecord {
    pub episode: usize,
    pub episode_seconds: f64,
    /// Seconds inside the planner over the episode (0 for seed episodes).
    pub plan_seconds: f64,
    /// Seconds training the model before the episode (0 without one).
    pub train_seconds: f64,
}

/// Header of `seed-<k>.csv`. Other tools read these names: keep them.
pub const EPISODE_HEADER: &str =
    "episode,phase,return,steps,running_max,train_nll,reward_mse,model_error,predicted_return,info_gain,model_evals,nan_returns,tree_nodes,tree_depth";
/// Header of `timing-<k>.csv`.
pub const TIMING_HEADER: &str = "episode,episode_seconds,plan_seconds,train_seconds";

/// An optional figure: empty when absent.
fn opt(x: Option<f64>) -> String {
    x.map(|v| v.to_string()).unwrap_or_default()
}

/// `seed-<k>.csv`. Floats print as the shortest decimal that reads back to the same f64.
pub fn episodes_csv(records: &[EpisodeRecord]) -> String {
    let mut out = format!("{EPISODE_HEADER}\n");
    for r in records {
        let (nll, mse, err) = (opt(r.train_nll), opt(r.reward_mse), opt(r.model_error));
        let p = &r.planner;
        let (pred, ig) = (opt(p.predicted_return), opt(p.info_gain));
        let (nodes, depth) = (opt(p.tree_nodes), opt(p.tree_depth));
        writeln!(
            out,
            "{},{},{},{},{},{nll},{mse},{err},{pred},{ig},{},{},{nodes},{depth}",
            r.episode,
            r.phase.as_str(),
            r.ret,
            r.steps,
            r.running_max,
            p.model_evals,
            p.nan_returns
        )
        .unwrap();
    }
    out
}

/// `timing-<k>.csv`.
pub fn timing_csv(records: &[TimingRecord]) -> String {
    let mut out = format!("{TIMING_HEADER}\n");
    for r in records {
        writeln!(out, "{},{},{},{}", r.episode, r.episode_seconds, r.plan_seconds, r.train_seconds).unwrap();
    }
    out
}
