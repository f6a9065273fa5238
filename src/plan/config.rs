//! The `[[planners]]` entries of a manifest, resolved to typed settings.

use serde::{Deserialize, Serialize};

use super::info_gain::K;
use super::{CemConfig, CemPlanner, MctsCemConfig, MctsCemPlanner, MctsRandomConfig, MctsRandomPlanner, Planner, RandomConfig, RandomPlanner};
use crate::env::ActionBounds;
use crate::model::ModelConfig;
use crate::settings::{deserialize_table, SettingError};

/// One planner's hyperparameters, tagged by its kind.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum PlannerConfig {
    Random(RandomConfig),
    Cem(CemConfig),
    MctsRandom(MctsRandomConfig),
    MctsCem(MctsCemConfig),
}

impl PlannerConfig {
    /// Every planner kind a manifest may use.
    pub const KINDS: &'static [&'static str] = &["random", "cem", "mcts-random", "mcts-cem"];

    pub fn kind(&self) -> &'static str {
        match self {
            PlannerConfig::Random(_) => "random",
            PlannerConfig::Cem(_) => "cem",
            PlannerConfig::MctsRandom(_) => "mcts-random",
            PlannerConfig::MctsCem(_) => "mcts-cem",
        }
    }

    /// Whether the planner plans through the learned model (the manifest then needs `[model]`
    /// and at least one seed episode).
    pub fn needs_model(&self) -> bool {
        !matches!(self, PlannerConfig::Random(_))
    }

    /// Checks between the planner's settings and the model's.
    pub fn validate_with_model(&self, model: &ModelConfig) -> Result<(), SettingError> {
        match self {
            PlannerConfig::Cem(c) | PlannerConfig::MctsCem(MctsCemConfig { cem: c, .. })
                if c.lambda > 0.0 && model.ensemble_size * c.samples_per_member <= K =>
            {
                let why = format!(
                    "with lambda > 0 the information gain needs more than {K} samples: ensemble_size ({}) × samples_per_member ({}) must exceed {K}",
                    model.ensemble_size, c.samples_per_member
                );
                Err(SettingError::new("samples_per_member", why))
            }
            _ => Ok(()),
        }
    }

    /// Typed settings of planner `kind` from its manifest table (`kind` and `label` removed),
    /// validated.
    pub fn from_table(kind: &str, table: toml::Table) -> Result<Self, SettingError> {
        let config = match kind {
            "random" => deserialize_table(table).map(PlannerConfig::Random),
            "cem" => deserialize_table(table).map(PlannerConfig::Cem),
            "mcts-random" => deserialize_table(table).map(PlannerConfig::MctsRandom),
            "mcts-cem" => deserialize_table(table).map(PlannerConfig::MctsCem),
            other => Err(SettingError::unknown_variant("kind", other, Self::KINDS)),
        }?;
        config.validate()?;
        Ok(config)
    }

    /// Checks serde cannot express (sizes, orderings between keys).
    fn validate(&self) -> Result<(), SettingError> {
        match self {
            PlannerConfig::Random(_) => Ok(()),
            PlannerConfig::Cem(c) => c.validate(),
            PlannerConfig::MctsRandom(c) => c.validate(),
            PlannerConfig::MctsCem(c) => c.validate(),
        }
    }

    pub fn build(&self, bounds: &ActionBounds) -> Box<dyn Planner> {
        match self {
            PlannerConfig::Random(_) => Box::new(RandomPlanner::new(bounds.clone())),
            PlannerConfig::Cem(c) => Box::new(CemPlanner::new(c.clone(), bounds.dim())),
            PlannerConfig::MctsRandom(c) => Box::new(MctsRandomPlanner::new(c.clone(), bounds.clone())),
            PlannerConfig::MctsCem(c) => Box::new(MctsCemPlanner::new(c.clone(), bounds.clone())),
        }
    }
}
