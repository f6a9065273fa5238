//! The `random` planner: uniform actions in the bounds. A baseline and the harness's
//! exercise planner; it also chooses the actions of seed episodes.

use serde::{Deserialize, Serialize};

use super::{Decision, DecisionStats, DecisionStreams, Dynamics, Planner};
use crate::env::ActionBounds;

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
    fn plan(&self, _obs: &[f64], _model: Option<&dyn Dynamics>, streams: &mut DecisionStreams) -> Result<Decision, String> {
        Ok(Decision { action: self.bounds.sample(&mut streams.action), stats: DecisionStats::default() })
    }
}
