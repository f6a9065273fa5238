//! The `cem` planner (Tschantz et al. 2020's planner, the paper's baseline): a CEM fit per
//! decision (reward + λ·EV), the first action of its mean.

use super::cem::{fit as cem_fit, CemConfig, CemFit};
use super::dynamics::Dynamics;
use super::error::PlanError;
use super::registry::{PlannerSettings, Planners};
use super::streams::DecisionStreams;
use super::{Decision, DecisionStats, Explanation, Planner};
use crate::env::ActionBounds;
use crate::model::ModelConfig;
use crate::registry::{Settings, Typed};
use crate::settings::SettingError;

/// The `cem` kind in the planner registry.
pub static KIND: Typed<Planners, CemConfig> = Typed::new("cem");

impl Settings for CemConfig {
    fn validate(&self) -> Result<(), SettingError> {
        CemConfig::validate(self)
    }
}

impl PlannerSettings for CemConfig {
    fn validate_with_model(&self, model: &ModelConfig) -> Result<(), SettingError> {
        CemConfig::validate_with_model(self, model)
    }
    fn build(&self, bounds: &ActionBounds) -> Box<dyn Planner> {
        Box::new(CemPlanner::new(self.clone(), bounds.clone()))
    }
    fn decision_flops(&self, members: usize, flops_per_eval: f64) -> Vec<(&'static str, f64)> {
        vec![("cem", self.flops(members, flops_per_eval))]
    }
}

/// The `cem` planner: a CEM fit per decision, the first action of its mean.
pub struct CemPlanner {
    config: CemConfig,
    bounds: ActionBounds,
}

impl CemPlanner {
    pub fn new(config: CemConfig, bounds: ActionBounds) -> Self {
        Self { config, bounds }
    }
}

impl Planner for CemPlanner {
    fn plan(&self, obs: &[f64], model: Option<&dyn Dynamics>, streams: &mut DecisionStreams) -> Result<Decision, PlanError> {
        let model = model.ok_or(PlanError::NeedsModel("cem"))?;
        let fit = cem_fit(&self.config, model, obs, &self.bounds, streams)?;
        let action = fit.gaussian.mean[..self.bounds.dim()].to_vec();
        Ok(Decision { action, stats: fit_stats(&fit, self.config.lambda), explanation: Explanation { cem: Some(fit), search: None } })
    }
}

/// A CEM-family fit's statistics for the decision's record (iCEM's too): the predicted return
/// and its parts, the information gain where λ > 0, σ₀, the model evaluations and NaN returns.
pub(super) fn fit_stats(fit: &CemFit, lambda: f64) -> DecisionStats {
    let informed = lambda > 0.0;
    DecisionStats {
        predicted_return: Some(fit.predicted_return),
        predicted_reward: Some(fit.predicted_reward),
        predicted_ev: informed.then_some(fit.predicted_ev),
        info_gain: informed.then_some(fit.info_gain),
        sigma0: Some(fit.gaussian.first_step_std()),
        model_evals: fit.model_evals,
        nan_returns: fit.nan_returns,
        ..DecisionStats::default()
    }
}
