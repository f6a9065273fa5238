//! The `[[envs]]` entries of a manifest, resolved to typed settings.

use serde::{Deserialize, Serialize};

use super::{AgentEnv, Env, HalfCheetah, HalfCheetahConfig, HalfCheetahV5Config, MountainCar, MountainCarConfig, Pendulum, PendulumConfig, Task};
use crate::settings::{at_least, deserialize_table, SettingError};

/// One environment and its settings, tagged by its registered name.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "name", rename_all = "kebab-case")]
pub enum EnvConfig {
    Pendulum(PendulumConfig),
    SparseMountainCar(MountainCarConfig),
    #[serde(rename = "halfcheetah-run")]
    HalfCheetahRun(HalfCheetahConfig),
    #[serde(rename = "halfcheetah-flip")]
    HalfCheetahFlip(HalfCheetahConfig),
    #[serde(rename = "halfcheetah-v5")]
    HalfCheetahV5(HalfCheetahV5Config),
}

impl EnvConfig {
    /// Every environment name a manifest may use.
    pub const NAMES: &'static [&'static str] = &["pendulum", "sparse-mountain-car", "halfcheetah-run", "halfcheetah-flip", "halfcheetah-v5"];

    pub fn name(&self) -> &'static str {
        match self {
            EnvConfig::Pendulum(_) => "pendulum",
            EnvConfig::SparseMountainCar(_) => "sparse-mountain-car",
            EnvConfig::HalfCheetahRun(_) => "halfcheetah-run",
            EnvConfig::HalfCheetahFlip(_) => "halfcheetah-flip",
            EnvConfig::HalfCheetahV5(_) => "halfcheetah-v5",
        }
    }

    /// Typed settings of environment `name` from its manifest table (`name` removed),
    /// validated.
    pub fn from_table(name: &str, table: toml::Table) -> Result<Self, SettingError> {
        let config = match name {
            "pendulum" => deserialize_table(table).map(EnvConfig::Pendulum),
            "sparse-mountain-car" => deserialize_table(table).map(EnvConfig::SparseMountainCar),
            "halfcheetah-run" => deserialize_table(table).map(EnvConfig::HalfCheetahRun),
            "halfcheetah-flip" => deserialize_table(table).map(EnvConfig::HalfCheetahFlip),
            "halfcheetah-v5" => deserialize_table(table).map(EnvConfig::HalfCheetahV5),
            other => Err(SettingError::unknown_variant("name", other, Self::NAMES)),
        }?;
        config.validate()?;
        Ok(config)
    }

    pub fn episode_steps(&self) -> usize {
        match self {
            EnvConfig::Pendulum(c) => c.episode_steps,
            EnvConfig::SparseMountainCar(c) => c.episode_steps,
            EnvConfig::HalfCheetahRun(c) | EnvConfig::HalfCheetahFlip(c) => c.episode_steps,
            EnvConfig::HalfCheetahV5(c) => c.episode_steps,
        }
    }

    pub fn action_repeat(&self) -> usize {
        match self {
            EnvConfig::Pendulum(c) => c.action_repeat,
            EnvConfig::SparseMountainCar(c) => c.action_repeat,
            EnvConfig::HalfCheetahRun(c) | EnvConfig::HalfCheetahFlip(c) => c.action_repeat,
            EnvConfig::HalfCheetahV5(c) => c.action_repeat,
        }
    }

    /// Size checks serde cannot express.
    fn validate(&self) -> Result<(), SettingError> {
        at_least("episode_steps", self.episode_steps(), 1)?;
        at_least("action_repeat", self.action_repeat(), 1)?;
        if let EnvConfig::SparseMountainCar(c) = self {
            if !c.step_reward.is_finite() {
                return Err(SettingError::new("step_reward", format!("= {} must be a finite number", c.step_reward)));
            }
        }
        Ok(())
    }

    pub fn build(&self) -> Box<dyn Env> {
        match self {
            EnvConfig::Pendulum(_) => Box::new(Pendulum::new()),
            EnvConfig::SparseMountainCar(c) => Box::new(MountainCar::new(c.step_reward)),
            EnvConfig::HalfCheetahRun(_) => Box::new(HalfCheetah::new(Task::Run)),
            EnvConfig::HalfCheetahFlip(_) => Box::new(HalfCheetah::new(Task::Flip)),
            EnvConfig::HalfCheetahV5(_) => Box::new(HalfCheetah::new(Task::V5)),
        }
    }

    pub fn build_agent_env(&self) -> AgentEnv {
        AgentEnv::new(self.build(), self.action_repeat(), self.episode_steps())
    }
}
