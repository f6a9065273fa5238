//! The planner registry: every planner kind a manifest may name. A planner is one file — its
//! settings (implementing [`PlannerSettings`]), its [`Planner`] and its `KIND` — plus one line in
//! [`BUILT_IN`] (ARCHITECTURE.md, "To add a planner").

use std::sync::RwLock;

use super::{cem_planner, icem, mcts_cem, mcts_random, mppi, random, Planner};
use crate::env::ActionBounds;
use crate::model::ModelConfig;
use crate::registry::{Boxes, Family, Kind, Settings, Tagged};
use crate::settings::SettingError;

/// What a planner's settings (a `[[planners]]` entry less `kind` and `label`) can do.
pub trait PlannerSettings: Settings {
    /// Whether the planner plans through the learned model (the manifest then needs `[model]`
    /// and at least one seed episode).
    fn needs_model(&self) -> bool {
        true
    }
    /// Checks between the planner's settings and the model's.
    fn validate_with_model(&self, _model: &ModelConfig) -> Result<(), SettingError> {
        Ok(())
    }
    /// The planner, for an environment with these action bounds.
    fn build(&self, bounds: &ActionBounds) -> Box<dyn Planner>;
    /// The cost model of `experiment::estimate`: matmul FLOPs of one decision by the benchmark
    /// work they are timed as (`"cem"` fits, `"tree"` search), given E members and the FLOPs of
    /// one member evaluation (`Architecture::flops_per_row`).
    fn decision_flops(&self, _members: usize, _flops_per_eval: f64) -> Vec<(&'static str, f64)> {
        Vec::new()
    }
}

/// The planner family.
pub struct Planners;

/// The planners this crate ships, in the order messages list them.
pub static BUILT_IN: [&'static dyn Kind<Planners>; 6] = [&random::KIND, &cem_planner::KIND, &mcts_random::KIND, &mcts_cem::KIND, &icem::KIND, &mppi::KIND];

static EXTRA: RwLock<Vec<&'static dyn Kind<Planners>>> = RwLock::new(Vec::new());

impl Family for Planners {
    type Settings = dyn PlannerSettings;
    const TAG: &'static str = "kind";
    fn built_in() -> &'static [&'static dyn Kind<Self>] {
        &BUILT_IN
    }
    fn extra() -> &'static RwLock<Vec<&'static dyn Kind<Self>>> {
        &EXTRA
    }
}

impl<C: PlannerSettings> Boxes<C> for Planners {
    fn boxed(settings: C) -> Box<dyn PlannerSettings> {
        Box::new(settings)
    }
}

/// One planner's resolved settings, tagged by its kind: serialised as `{"kind": …, …}`.
pub type PlannerConfig = Tagged<Planners>;

impl Tagged<Planners> {
    /// Every planner kind a manifest may use.
    pub fn kinds() -> Vec<&'static str> {
        crate::registry::names::<Planners>()
    }

    pub fn kind(&self) -> &'static str {
        self.name()
    }

    pub fn needs_model(&self) -> bool {
        self.settings().needs_model()
    }

    pub fn validate_with_model(&self, model: &ModelConfig) -> Result<(), SettingError> {
        self.settings().validate_with_model(model)
    }

    pub fn build(&self, bounds: &ActionBounds) -> Box<dyn Planner> {
        self.settings().build(bounds)
    }
}
