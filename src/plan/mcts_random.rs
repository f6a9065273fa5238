//! The `mcts-random` planner: the tree search with uniform child and rollout actions, no
//! free-energy term (the paper's baseline).

use super::error::PlanError;
use serde::{Deserialize, Serialize};

use super::action_source::Uniform;
use super::dynamics::Dynamics;
use super::registry::{PlannerSettings, Planners};
use super::search::{search, tree_stats, SearchSpec};
use super::streams::DecisionStreams;
use super::tree_config::TreeConfig;
use super::{Decision, Explanation, Planner};
use crate::env::ActionBounds;
use crate::registry::{Settings, Typed};
use crate::settings::{at_least, SettingError};

/// The `mcts-random` kind in the planner registry.
pub static KIND: Typed<Planners, MctsRandomConfig> = Typed::new("mcts-random");

/// Manifest settings of `mcts-random`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MctsRandomConfig {
    /// Planning horizon H: rollouts look this many decisions ahead (set it to CEM's).
    #[serde(default = "MctsRandomConfig::default_horizon")]
    pub horizon: usize,
    #[serde(default)]
    pub tree: TreeConfig,
}

impl MctsRandomConfig {
    fn default_horizon() -> usize {
        15
    }
}

impl Settings for MctsRandomConfig {
    fn validate(&self) -> Result<(), SettingError> {
        at_least("horizon", self.horizon, 1)?;
        if self.tree.tree_info_gain {
            return Err(SettingError::new("tree.tree_info_gain", "has no free-energy term in mcts-random (use mcts-cem)"));
        }
        if self.tree.rollout_info_gain {
            return Err(SettingError::new("tree.rollout_info_gain", "has no free-energy term in mcts-random (use mcts-cem)"));
        }
        self.tree.validate()
    }
}

impl PlannerSettings for MctsRandomConfig {
    fn build(&self, bounds: &ActionBounds) -> Box<dyn Planner> {
        Box::new(MctsRandomPlanner::new(self.clone(), bounds.clone()))
    }
    fn decision_flops(&self, members: usize, flops_per_eval: f64) -> Vec<(&'static str, f64)> {
        vec![("tree", self.tree.flops(self.horizon, members, flops_per_eval))]
    }
}

pub struct MctsRandomPlanner {
    config: MctsRandomConfig,
    source: Uniform,
}

impl MctsRandomPlanner {
    pub fn new(config: MctsRandomConfig, bounds: ActionBounds) -> Self {
        Self { config, source: Uniform(bounds) }
    }
}

impl Planner for MctsRandomPlanner {
    fn plan(&self, obs: &[f64], model: Option<&dyn Dynamics>, streams: &mut DecisionStreams) -> Result<Decision, PlanError> {
        let model = model.ok_or(PlanError::NeedsModel("mcts-random"))?;
        let bounds = &self.source.0;
        let spec =
            SearchSpec { config: &self.config.tree, horizon: self.config.horizon, model, source: &self.source, tree_info_gain: None, rollout_info_gain: None };
        let result = search(&spec, obs, bounds.dim(), streams)?;
        let (action, stats) = (result.tree.action(result.best).to_vec(), tree_stats(&result, 0, bounds, false));
        Ok(Decision { action, stats, explanation: Explanation { cem: None, search: Some(result) } })
    }
}
