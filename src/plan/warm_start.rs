//! The planners whose decision is one fit warm-started from the episode's previous decision
//! (`icem`, `mppi`): the [`Planner`] plumbing they share — `plan` is an episode's first decision,
//! the memory handed back and forth, the action the fit chose, the fit's statistics recorded.

use super::cem::CemFit;
use super::cem_planner::fit_stats;
use super::dynamics::Dynamics;
use super::error::PlanError;
use super::streams::DecisionStreams;
use super::{Decision, Explanation, Memory, Planner};
use crate::env::ActionBounds;

/// One warm-started fit: its settings are the planner.
pub(super) trait WarmStartFit: Send + Sync {
    /// What the fit carries to the episode's next decision.
    type Memory: Send + 'static;
    /// The planner's kind, for its errors.
    const KIND: &'static str;
    /// λ of the objective (the information gain is recorded where λ > 0).
    fn lambda(&self) -> f64;
    /// One decision from `obs`: the fit, the action to execute and the memory for the next.
    fn fit(
        &self,
        model: &dyn Dynamics,
        obs: &[f64],
        bounds: &ActionBounds,
        streams: &mut DecisionStreams,
        memory: Option<&Self::Memory>,
    ) -> Result<(CemFit, Vec<f64>, Self::Memory), PlanError>;
}

/// A [`WarmStartFit`] as a planner, for an environment with these bounds.
pub(super) struct WarmStarted<F> {
    pub config: F,
    pub bounds: ActionBounds,
}

impl<F: WarmStartFit> Planner for WarmStarted<F> {
    fn plan(&self, obs: &[f64], model: Option<&dyn Dynamics>, streams: &mut DecisionStreams) -> Result<Decision, PlanError> {
        self.plan_with_memory(obs, model, streams, None).map(|(decision, _)| decision)
    }

    fn remembers(&self) -> bool {
        true
    }

    fn plan_with_memory(
        &self,
        obs: &[f64],
        model: Option<&dyn Dynamics>,
        streams: &mut DecisionStreams,
        memory: Option<Memory>,
    ) -> Result<(Decision, Option<Memory>), PlanError> {
        let model = model.ok_or(PlanError::NeedsModel(F::KIND))?;
        let memory = memory.and_then(|m| m.downcast::<F::Memory>().ok());
        let (fit, action, memory) = self.config.fit(model, obs, &self.bounds, streams, memory.as_deref())?;
        let decision = Decision { action, stats: fit_stats(&fit, self.config.lambda()), explanation: Explanation { cem: Some(fit), search: None } };
        Ok((decision, Some(Box::new(memory))))
    }
}
