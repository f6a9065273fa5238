//! The manifest's `[model]` table: the ensemble, the reward model and their training.

use serde::{Deserialize, Serialize};

use crate::settings::{at_least, SettingError};

/// Where planners get rewards from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RewardSource {
    /// The learned reward model (Tschantz; the default).
    Learned,
    /// The environment's own reward function (an ablation): no reward model is trained.
    True,
}

/// What the planners score the learned reward model on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum RewardInput {
    /// r(s_t, a_t), as Algorithm 1 writes it and as the model is trained (the default).
    State,
    /// r(s_{t+1}, a_t), as rl-inference's planner scores it (a parity switch).
    NextState,
}

/// Which executor trains the model and evaluates it for the planners (`model::parameters`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ExecutorKind {
    /// The fused CPU path (`model::inference`, `model::backprop`, `model::adam`): the default.
    Fused,
    /// candle tensors end to end (`model::candle_executor`): its own results, within float
    /// rounding of the fused path's, and the route to a GPU.
    Candle,
}

/// Whether each training starts from fresh weights.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Retrain {
    /// Fresh weights before every planned episode (Tschantz's protocol).
    Scratch,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelConfig {
    /// Members of the ensemble, E (Tschantz: 10 Pendulum, 25 Mountain Car, 15 HalfCheetah).
    #[serde(default = "ModelConfig::default_ensemble_size")]
    pub ensemble_size: usize,
    /// Width of the hidden layers of the ensemble and of the reward model (64 / 200 / 400).
    #[serde(default = "ModelConfig::default_hidden")]
    pub hidden: usize,
    /// Passes over the whole buffer per training (Tschantz: 100; 400 in his Pendulum config).
    #[serde(default = "ModelConfig::default_epochs")]
    pub epochs: usize,
    /// Transitions per member per gradient step (Tschantz: 50).
    #[serde(default = "ModelConfig::default_batch_size")]
    pub batch_size: usize,
    /// Adam's learning rate (Tschantz: 1e-3).
    #[serde(default = "ModelConfig::default_learning_rate")]
    pub learning_rate: f64,
    /// Adam's ε (Tschantz: 1e-8).
    #[serde(default = "ModelConfig::default_adam_eps")]
    pub adam_eps: f64,
    /// Largest global gradient norm; larger gradients are scaled down (Tschantz: 1000).
    #[serde(default = "ModelConfig::default_grad_clip")]
    pub grad_clip: f64,
    /// Lower bound of the predicted log-variance (Tschantz: −5).
    #[serde(default = "ModelConfig::default_min_logvar")]
    pub min_logvar: f64,
    /// Upper bound of the predicted log-variance (Tschantz: −1).
    #[serde(default = "ModelConfig::default_max_logvar")]
    pub max_logvar: f64,
    /// `"learned"` (a reward model) or `"true"` (the environment's reward function, an ablation).
    #[serde(default = "ModelConfig::default_reward")]
    pub reward: RewardSource,
    /// `"scratch"`: fresh weights before every planned episode (Tschantz's protocol).
    #[serde(default = "ModelConfig::default_retrain")]
    pub retrain: Retrain,
    /// `"state"`: planners score the reward model on (s_t, a_t) (Algorithm 1); `"next-state"`:
    /// on the predicted (s_{t+1}, a_t), as rl-inference's planner does (a parity ablation).
    /// Left out of the configuration hash at its default.
    #[serde(default = "ModelConfig::default_reward_input", skip_serializing_if = "ModelConfig::scores_state")]
    pub reward_input: RewardInput,
    /// `"fused"` (the default) or `"candle"`: which executor trains and evaluates the model.
    /// Left out of the configuration hash at its default.
    #[serde(default = "ModelConfig::default_executor", skip_serializing_if = "ModelConfig::is_fused")]
    pub executor: ExecutorKind,
}

impl ModelConfig {
    fn default_ensemble_size() -> usize {
        10
    }
    fn default_hidden() -> usize {
        64
    }
    fn default_epochs() -> usize {
        100
    }
    fn default_batch_size() -> usize {
        50
    }
    fn default_learning_rate() -> f64 {
        1e-3
    }
    fn default_adam_eps() -> f64 {
        1e-8
    }
    fn default_grad_clip() -> f64 {
        1000.0
    }
    fn default_min_logvar() -> f64 {
        -5.0
    }
    fn default_max_logvar() -> f64 {
        -1.0
    }
    fn default_reward() -> RewardSource {
        RewardSource::Learned
    }
    fn default_retrain() -> Retrain {
        Retrain::Scratch
    }
    fn default_reward_input() -> RewardInput {
        RewardInput::State
    }
    fn scores_state(input: &RewardInput) -> bool {
        *input == RewardInput::State
    }
    fn default_executor() -> ExecutorKind {
        ExecutorKind::Fused
    }
    fn is_fused(executor: &ExecutorKind) -> bool {
        *executor == ExecutorKind::Fused
    }

    pub fn from_table(table: toml::Table) -> Result<Self, SettingError> {
        let config: Self = crate::settings::deserialize_table(table)?;
        config.validate()?;
        Ok(config)
    }

    fn validate(&self) -> Result<(), SettingError> {
        at_least("ensemble_size", self.ensemble_size, 1)?;
        at_least("hidden", self.hidden, 1)?;
        at_least("epochs", self.epochs, 1)?;
        at_least("batch_size", self.batch_size, 1)?;
        for (key, value) in [("learning_rate", self.learning_rate), ("adam_eps", self.adam_eps), ("grad_clip", self.grad_clip)] {
            if !(value.is_finite() && value > 0.0) {
                return Err(SettingError::new(key, format!("= {value} must be a positive number")));
            }
        }
        if self.reward_input == RewardInput::NextState && self.reward == RewardSource::True {
            return Err(SettingError::new("reward_input", "= \"next-state\" scores the learned reward model: it needs `reward = \"learned\"`"));
        }
        if !(self.min_logvar.is_finite() && self.max_logvar.is_finite() && self.min_logvar < self.max_logvar) {
            let why = format!("= {} must be finite and below `max_logvar` = {}", self.min_logvar, self.max_logvar);
            return Err(SettingError::new("min_logvar", why));
        }
        Ok(())
    }
}
