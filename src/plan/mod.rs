//! Planners: given the current observation (and the learned model), choose the next action
//! (seed paper §4).
//!
//! A planner never knows about the runner or the results files; it gets an observation, the
//! model as a [`Dynamics`], and the decision's random streams ([`DecisionStreams`]), and returns a [`Decision`].

mod action_source;
mod cem;
mod cem_planner;
mod colored_noise;
mod dynamics;
mod error;
mod icem;
pub mod info_gain;
mod mcts_cem;
mod mcts_random;
mod mppi;
mod normals;
mod random;
mod registry;
mod search;
mod streams;
mod tree;
mod tree_config;
mod warm_start;

pub use action_source::{ActionSource, Marginals, Uniform};
pub use cem::{fit as cem_fit, ActionClip, CemConfig, CemFit, CemIteration, SequenceGaussian};
pub use cem_planner::CemPlanner;
pub use colored_noise::ColoredNoise;
pub use dynamics::{next_states, Dynamics, RewardOnNextState, WithTrueReward};
pub use error::PlanError;
pub use icem::{fit as icem_fit, fit_with_normals as icem_fit_with_normals, IcemConfig, IcemFit, IcemMemory, IcemSettings};
pub use mcts_cem::{MctsCemConfig, MctsCemPlanner, RootFit, OFF_MEAN};
pub use mcts_random::{MctsRandomConfig, MctsRandomPlanner};
pub use mppi::{fit as mppi_fit, fit_with_normals as mppi_fit_with_normals, MppiConfig, MppiMemory};
pub use normals::{CandidateStream, Normals, Recorded};
pub use random::{RandomConfig, RandomPlanner};
pub use registry::{PlannerConfig, PlannerSettings, Planners, BUILT_IN};
pub use search::{search, SearchResult, SearchSpec};
pub use streams::{DecisionStreams, PURPOSES};
pub use tree::{NodeId, Tree, ROOT};
pub use tree_config::{QNormalization, TreeConfig};

/// What a researcher wants to inspect about one decision.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct DecisionStats {
    /// The planner's predicted return of the plan it chose (model-based planners).
    pub predicted_return: Option<f64>,
    /// Its reward part (CEM: the elite's Σ_t r; trees: the chosen child's Q less its EV part).
    pub predicted_reward: Option<f64>,
    /// Its information part, λ·Σ_t EV_t (CEM with λ > 0; trees with `tree_info_gain` or
    /// `rollout_info_gain`).
    pub predicted_ev: Option<f64>,
    /// Mean information gain per step of the chosen plan (when λ > 0).
    pub info_gain: Option<f64>,
    /// σ₀: the root Gaussian's first-step std, mean over action dimensions (CEM, MCTS-CEM).
    pub sigma0: Option<f64>,
    /// MCTS-CEM: ‖(a − μ₀) / (high − low)‖₂, the chosen action's distance from CEM's mean.
    pub mu0_distance: Option<f64>,
    /// MCTS-CEM: whether that distance exceeds `mcts::OFF_MEAN` (0.1 of the action range).
    pub off_mean: Option<bool>,
    /// Tree planners: std of the root children's actions (units of the action range, mean
    /// over dimensions).
    pub child_action_std: Option<f64>,
    /// Tree planners: std of the root children's Q.
    pub child_q_std: Option<f64>,
    /// Member-forward model evaluations spent on the decision (one member, one state).
    pub model_evals: u64,
    /// Candidate returns that came out NaN (counted, set to 0: a NaN is a bug to report).
    pub nan_returns: u64,
    /// Nodes of the search tree (tree planners).
    pub tree_nodes: Option<f64>,
    /// Depth of the deepest node (tree planners).
    pub tree_depth: Option<f64>,
}

/// The action chosen for one agent step.
#[derive(Debug, Clone, PartialEq)]
pub struct Decision {
    pub action: Vec<f64>,
    pub stats: DecisionStats,
    /// What the planner computed on the way, for `mcts-cem explain` (moved, never copied:
    /// the runner drops it).
    pub explanation: Explanation,
}

/// A decision's inside: the CEM fit (its iterations) and the search tree, where the planner has
/// them.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Explanation {
    pub cem: Option<CemFit>,
    pub search: Option<SearchResult>,
}

/// What a planner carries from one decision to the next within an episode (iCEM's shifted mean
/// and kept elites): opaque to the runner, which hands it back to the next decision. There is
/// none at an episode's start, so a checkpoint (taken between episodes) never holds any, and a
/// decision re-runs exactly from its episode's start (`mcts-cem explain` replays decisions 0 … S).
pub type Memory = Box<dyn std::any::Any + Send>;

/// A planner is stateless between decisions (`&self`): a decision is a function of the
/// observation, the model, its streams and — for a planner that [`remembers`](Planner::remembers)
/// — the [`Memory`] of the episode's earlier decisions.
pub trait Planner: Send + Sync {
    /// Choose an action for `obs` (as the first decision of an episode, for a planner with
    /// memory). Model-based planners fail without a `model`.
    fn plan(&self, obs: &[f64], model: Option<&dyn Dynamics>, streams: &mut DecisionStreams) -> Result<Decision, PlanError>;

    /// Whether a decision depends on the episode's earlier ones (then the runner carries the
    /// memory [`plan_with_memory`](Planner::plan_with_memory) returns). By default not.
    fn remembers(&self) -> bool {
        false
    }

    /// Choose an action for `obs` given the `memory` of this episode's earlier decisions (`None`
    /// at its start), and return the memory for the next decision. By default: [`plan`](Planner::plan),
    /// and no memory.
    fn plan_with_memory(
        &self,
        obs: &[f64],
        model: Option<&dyn Dynamics>,
        streams: &mut DecisionStreams,
        memory: Option<Memory>,
    ) -> Result<(Decision, Option<Memory>), PlanError> {
        let _ = memory;
        self.plan(obs, model, streams).map(|decision| (decision, None))
    }
}
