//! Planners: given the current observation (and the learned model), choose the next action
//! (seed paper §4).
//!
//! A planner never knows about the runner or the results files; it gets an observation, the
//! model as a [`Dynamics`], and an explicit random stream, and returns a [`Decision`].

mod cem;
mod config;
mod dynamics;
pub mod info_gain;
mod mcts;
mod random;
mod tree;

pub use cem::{fit as cem_fit, CemConfig, CemFit, SequenceGaussian};
pub use config::PlannerConfig;
pub use dynamics::{Dynamics, WithTrueReward};
pub use mcts::{search, ActionSource, Marginals, MctsCemConfig, MctsCemPlanner, MctsRandomConfig, MctsRandomPlanner, QNormalization, SearchResult, TreeConfig, Uniform};
pub use random::{RandomConfig, RandomPlanner};
pub use tree::{NodeId, Tree, ROOT};

use rand_chacha::ChaCha8Rng;

/// What a researcher wants to inspect about one decision.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct DecisionStats {
    /// The planner's predicted return of the plan it chose (model-based planners).
    pub predicted_return: Option<f64>,
    /// Mean information gain per step of the chosen plan (when λ > 0).
    pub info_gain: Option<f64>,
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
}

pub trait Planner: Send {
    /// Choose an action for `obs`. Model-based planners fail without a `model`.
    fn plan(&mut self, obs: &[f64], model: Option<&dyn Dynamics>, rng: &mut ChaCha8Rng) -> Result<Decision, String>;
}

/// The `cem` planner: a CEM fit per decision, the first action of its mean.
pub struct CemPlanner {
    config: CemConfig,
    action_dim: usize,
}

impl CemPlanner {
    pub fn new(config: CemConfig, action_dim: usize) -> Self {
        Self { config, action_dim }
    }
}

impl Planner for CemPlanner {
    fn plan(&mut self, obs: &[f64], model: Option<&dyn Dynamics>, rng: &mut ChaCha8Rng) -> Result<Decision, String> {
        let model = model.ok_or("the cem planner needs a trained model")?;
        let fit = cem_fit(&self.config, model, obs, self.action_dim, rng)?;
        Ok(Decision {
            action: fit.gaussian.mean[..self.action_dim].to_vec(),
            stats: DecisionStats {
                predicted_return: Some(fit.predicted_return),
                info_gain: (self.config.lambda > 0.0).then_some(fit.info_gain),
                model_evals: fit.model_evals,
                nan_returns: fit.nan_returns,
                ..DecisionStats::default()
            },
        })
    }
}
