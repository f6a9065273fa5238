//! The `[[planners]]` entries of a manifest, resolved to typed settings.

use serde::{Deserialize, Serialize};

use super::{Planner, RandomConfig, RandomPlanner};
use crate::env::ActionBounds;
use crate::settings::{deserialize_table, SettingError};

/// One planner's hyperparameters, tagged by its kind.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum PlannerConfig {
    Random(RandomConfig),
}

impl PlannerConfig {
    /// Every planner kind a manifest may use.
    pub const KINDS: &'static [&'static str] = &["random"];

    pub fn kind(&self) -> &'static str {
        match self {
            PlannerConfig::Random(_) => "random",
        }
    }

    /// Typed settings of planner `kind` from its manifest table (`kind` and `label` removed),
    /// validated.
    pub fn from_table(kind: &str, table: toml::Table) -> Result<Self, SettingError> {
        let config = match kind {
            "random" => deserialize_table(table).map(PlannerConfig::Random),
            other => Err(SettingError::unknown_variant("kind", other, Self::KINDS)),
        }?;
        config.validate()?;
        Ok(config)
    }

    /// Checks serde cannot express (sizes, orderings between keys).
    fn validate(&self) -> Result<(), SettingError> {
        match self {
            PlannerConfig::Random(_) => Ok(()),
        }
    }

    pub fn build(&self, bounds: &ActionBounds) -> Box<dyn Planner> {
        match self {
            PlannerConfig::Random(_) => Box::new(RandomPlanner::new(bounds.clone())),
        }
    }
}
