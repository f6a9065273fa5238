//! The environment registry: every environment a manifest may name. An environment is one
//! file — its dynamics (an [`Env`]), its settings (implementing [`EnvSettings`]) and its `KIND`
//! — plus one line in [`BUILT_IN`] (ARCHITECTURE.md, "To add an environment").

use std::sync::RwLock;

#[cfg(feature = "mujoco")]
use super::half_cheetah;
use super::{mountain_car, pendulum, AgentEnv, Env, TrueReward};
use crate::registry::{Boxes, Family, Kind, Settings, Tagged};
use crate::settings::{at_least, SettingError};

/// What an environment's settings (an `[[envs]]` entry less `name`) can do.
pub trait EnvSettings: Settings {
    /// Episode length in raw environment steps.
    fn episode_steps(&self) -> usize;
    /// Raw steps per agent decision.
    fn action_repeat(&self) -> usize;
    /// A fresh environment.
    fn build(&self) -> Box<dyn Env>;
    /// Its reward as a function of an agent-level transition (the `reward = "true"` ablation).
    fn true_reward(&self) -> TrueReward;
    /// The cost model of `experiment::estimate`: the `make bench` configuration (model sizes)
    /// whose sustained rates stand for this environment's planning and training.
    fn bench_config(&self) -> &'static str;
}

/// The checks every environment's settings share: a positive length and action repeat.
pub fn validate_timing(episode_steps: usize, action_repeat: usize) -> Result<(), SettingError> {
    at_least("episode_steps", episode_steps, 1)?;
    at_least("action_repeat", action_repeat, 1)
}

/// The environment family.
pub struct Envs;

/// The environments this crate ships, in the order messages list them.
#[cfg(feature = "mujoco")]
pub static BUILT_IN: [&'static dyn Kind<Envs>; 5] = [&pendulum::KIND, &mountain_car::KIND, &half_cheetah::RUN, &half_cheetah::FLIP, &half_cheetah::V5];
/// The environments this crate ships (built without the `mujoco` feature: no HalfCheetah).
#[cfg(not(feature = "mujoco"))]
pub static BUILT_IN: [&'static dyn Kind<Envs>; 2] = [&pendulum::KIND, &mountain_car::KIND];

static EXTRA: RwLock<Vec<&'static dyn Kind<Envs>>> = RwLock::new(Vec::new());

impl Family for Envs {
    type Settings = dyn EnvSettings;
    const TAG: &'static str = "name";
    fn built_in() -> &'static [&'static dyn Kind<Self>] {
        &BUILT_IN
    }
    fn extra() -> &'static RwLock<Vec<&'static dyn Kind<Self>>> {
        &EXTRA
    }
    fn unknown_hint(name: &str) -> Option<&'static str> {
        (cfg!(not(feature = "mujoco")) && name.starts_with("halfcheetah"))
            .then_some("HalfCheetah needs MuJoCo: this binary was built without the `mujoco` feature (build with default features, `make build`)")
    }
}

impl<C: EnvSettings> Boxes<C> for Envs {
    fn boxed(settings: C) -> Box<dyn EnvSettings> {
        Box::new(settings)
    }
}

/// One environment's resolved settings, tagged by its name: serialised as `{"name": …, …}`.
pub type EnvConfig = Tagged<Envs>;

impl Tagged<Envs> {
    /// Every environment name a manifest may use.
    pub fn names() -> Vec<&'static str> {
        crate::registry::names::<Envs>()
    }

    pub fn episode_steps(&self) -> usize {
        self.settings().episode_steps()
    }

    pub fn action_repeat(&self) -> usize {
        self.settings().action_repeat()
    }

    pub fn build(&self) -> Box<dyn Env> {
        self.settings().build()
    }

    pub fn build_agent_env(&self) -> AgentEnv {
        AgentEnv::new(self.build(), self.action_repeat(), self.episode_steps())
    }

    pub fn true_reward(&self) -> TrueReward {
        self.settings().true_reward()
    }
}
