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
    /// Best return of any *planned* episode so far, this one included (what PETS-style papers
    /// plot); none for seed episodes, whose random luck must not count for a planner.
    pub running_max: Option<f64>,
    /// Whether the episode reached the goal (environments with one: Sparse Mountain Car).
    pub reached_goal: Option<bool>,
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

/// A planner's per-decision statistics (`plan::DecisionStats`), over one episode: each the
/// mean over the episode's decisions (empty where the planner does not report it).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct PlannerSummary {
    /// The planner's predicted return of its plan.
    pub predicted_return: Option<f64>,
    /// Its reward part.
    pub predicted_reward: Option<f64>,
    /// Its information part, λ·Σ_t EV_t.
    pub predicted_ev: Option<f64>,
    /// The chosen plan's information gain per step (λ > 0 only).
    pub info_gain: Option<f64>,
    /// σ₀, the root Gaussian's first-step std (CEM, MCTS-CEM).
    pub sigma0: Option<f64>,
    /// MCTS-CEM: distance of the chosen action from μ₀, in units of the action range.
    pub mu0_distance: Option<f64>,
    /// MCTS-CEM: the fraction of decisions whose action is more than 0.1 of the action range
    /// from μ₀.
    pub off_mean_fraction: Option<f64>,
    /// Tree planners: std of the root children's actions (units of the action range).
    pub child_action_std: Option<f64>,
    /// Tree planners: std of the root children's Q.
    pub child_q_std: Option<f64>,
    /// Member-forward model evaluations per decision (compute, comparable across planners).
    pub model_evals: f64,
    /// Candidate returns that were NaN over the episode (a sum; set to 0 by CEM; should be 0).
    pub nan_returns: u64,
    /// Search-tree size (nodes) per decision (tree planners).
    pub tree_nodes: Option<f64>,
    /// Depth of the deepest node per decision (tree planners).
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

/// An optional figure: empty when absent.
fn opt(x: Option<f64>) -> String {
    x.map(|v| v.to_string()).unwrap_or_default()
}

/// The columns of `seed-<k>.csv`, in order: name and how a record renders it. Floats print as
/// the shortest decimal that reads back to the same f64. Other tools read these names: keep
/// them (`experiments/README.md` documents each).
#[allow(clippy::type_complexity)]
const EPISODE_COLUMNS: &[(&str, fn(&EpisodeRecord) -> String)] = &[
    ("episode", |r| r.episode.to_string()),
    ("phase", |r| r.phase.as_str().to_string()),
    ("return", |r| r.ret.to_string()),
    ("steps", |r| r.steps.to_string()),
    ("running_max", |r| opt(r.running_max)),
    ("reached_goal", |r| r.reached_goal.map(|g| (g as u8).to_string()).unwrap_or_default()),
    ("train_nll", |r| opt(r.train_nll)),
    ("reward_mse", |r| opt(r.reward_mse)),
    ("model_error", |r| opt(r.model_error)),
    ("predicted_return", |r| opt(r.planner.predicted_return)),
    ("predicted_reward", |r| opt(r.planner.predicted_reward)),
    ("predicted_ev", |r| opt(r.planner.predicted_ev)),
    ("info_gain", |r| opt(r.planner.info_gain)),
    ("sigma0", |r| opt(r.planner.sigma0)),
    ("mu0_distance", |r| opt(r.planner.mu0_distance)),
    ("off_mean_fraction", |r| opt(r.planner.off_mean_fraction)),
    ("child_action_std", |r| opt(r.planner.child_action_std)),
    ("child_q_std", |r| opt(r.planner.child_q_std)),
    ("model_evals", |r| r.planner.model_evals.to_string()),
    ("nan_returns", |r| r.planner.nan_returns.to_string()),
    ("tree_nodes", |r| opt(r.planner.tree_nodes)),
    ("tree_depth", |r| opt(r.planner.tree_depth)),
];

/// The header of `seed-<k>.csv`.
pub fn episode_header() -> String {
    EPISODE_COLUMNS.iter().map(|(name, _)| *name).collect::<Vec<_>>().join(",")
}

/// Header of `timing-<k>.csv`.
pub const TIMING_HEADER: &str = "episode,episode_seconds,plan_seconds,train_seconds";

/// `seed-<k>.csv`.
pub fn episodes_csv(records: &[EpisodeRecord]) -> String {
    let mut out = episode_header() + "\n";
    for r in records {
        let row: Vec<String> = EPISODE_COLUMNS.iter().map(|(_, cell)| cell(r)).collect();
        writeln!(out, "{}", row.join(",")).unwrap();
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
