//! The `random` planner: uniform actions in the bounds. A baseline and the harness's
//! exercise planner; it also chooses the actions of seed episodes.

use super::error::PlanError;
use serde::{Deserialize, Serialize};

use super::registry::{PlannerSettings, Planners};
use super::{Decision, DecisionStats, DecisionStreams, Dynamics, Planner};
use crate::env::ActionBounds;
use crate::registry::{Settings, Typed};
use crate::settings::SettingError;

/// The `random` kind in the planner registry.
pub static KIND: Typed<Planners, RandomConfig> = Typed::new("random");

/// Manifest settings of `random` (it has none).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RandomConfig {}

pub struct RandomPlanner {
    bounds: ActionBounds,
}

impl RandomPlanner {
    pub fn new(bounds: ActionBounds) -> Self {
        Self { bounds }
    }
}

impl Planner for RandomPlanner {
    fn plan(&self, _obs: &[f64], _model: Option<&dyn Dynamics>, streams: &mut DecisionStreams) -> Result<Decision, PlanError> {
        Ok(Decision { action: self.bounds.sample(&mut streams.action), stats: DecisionStats::default(), explanation: Default::default() })
    }
}

impl Settings for RandomConfig {
    fn validate(&self) -> Result<(), SettingError> {
        Ok(())
    }
}

impl PlannerSettings for RandomConfig {
    fn needs_model(&self) -> bool {
        false
    }
    fn build(&self, bounds: &ActionBounds) -> Box<dyn Planner> {
        Box::new(RandomPlanner::new(bounds.clone()))
    }
}
