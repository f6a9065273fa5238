//! The `mppi` planner: model-predictive path integral control as facebookresearch/mbrl-lib's
//! `MPPIOptimizer` implements it (PDDM-style; docs/design.md §9): per refinement, truncated
//! normal perturbations of the mean filtered in time by β, clipped to the bounds, and the mean
//! replaced by the return-weighted mean, weights exp(γ(R − max R)); the mean's first action
//! executed, the mean shifted one step and carried to the next decision (its [`Memory`]). Scored
//! as CEM is, Σ_t r + λ·EV. A baseline beyond the paper: no claim of the paper is judged on it.

use serde::{Deserialize, Serialize};

use super::cem::{rollout, CemConfig, CemFit, CemIteration, Scores, SequenceGaussian};
use super::dynamics::Dynamics;
use super::error::PlanError;
use super::info_gain::Estimator;
use super::normals::{CandidateStream, Normals};
use super::registry::{PlannerSettings, Planners};
use super::streams::DecisionStreams;
use super::warm_start::{WarmStartFit, WarmStarted};
use super::Planner;
use crate::env::{clip, ActionBounds};
use crate::model::ModelConfig;
use crate::registry::{Settings, Typed};
use crate::settings::{at_least, SettingError};

/// The `mppi` kind in the planner registry.
pub static KIND: Typed<Planners, MppiConfig> = Typed::new("mppi");

/// Manifest settings of `mppi` (defaults from mbrl-lib's `pets_mppi_halfcheetah.yaml`; the
/// reference's σ is left out: as written it has no effect, docs/design.md §9).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MppiConfig {
    /// Planning horizon H in decisions (set it to the CEM horizon of the comparison).
    #[serde(default = "MppiConfig::default_horizon")]
    pub horizon: usize,
    /// Refinements of the mean per decision (reference: 5).
    #[serde(default = "MppiConfig::default_iterations")]
    pub iterations: usize,
    /// Perturbed sequences per refinement (reference: 350).
    #[serde(default = "MppiConfig::default_population")]
    pub population: usize,
    /// γ of the weights exp(γ(R − max R)) (reference: 0.9).
    #[serde(default = "MppiConfig::default_gamma")]
    pub gamma: f64,
    /// β of the temporal filter a_{t+1} = β(m_{t+1} + ε_{t+1}) + (1 − β)·a_t (reference: 0.9).
    #[serde(default = "MppiConfig::default_beta")]
    pub beta: f64,
    /// Weight λ of the information gain, as CEM's.
    #[serde(default = "MppiConfig::default_lambda")]
    pub lambda: f64,
    /// Entropy estimator, as CEM's.
    #[serde(default = "MppiConfig::default_estimator")]
    pub estimator: Estimator,
    /// Samples per member for the information gain, as CEM's.
    #[serde(default = "MppiConfig::default_samples_per_member")]
    pub samples_per_member: usize,
    /// Propagate each member's mean prediction instead of a sample, as CEM's.
    #[serde(default)]
    pub use_mean: bool,
}

impl MppiConfig {
    fn default_horizon() -> usize {
        15
    }
    fn default_iterations() -> usize {
        5
    }
    fn default_population() -> usize {
        350
    }
    fn default_gamma() -> f64 {
        0.9
    }
    fn default_beta() -> f64 {
        0.9
    }
    fn default_lambda() -> f64 {
        1.0
    }
    fn default_samples_per_member() -> usize {
        1
    }
    fn default_estimator() -> Estimator {
        Estimator::Kl
    }

    /// The objective as a CEM configuration, for CEM's rollout (its sizes unused).
    fn objective(&self) -> CemConfig {
        CemConfig {
            horizon: self.horizon,
            lambda: self.lambda,
            estimator: self.estimator,
            samples_per_member: self.samples_per_member,
            use_mean: self.use_mean,
            ..CemConfig::default()
        }
    }

    /// Matmul FLOPs of one decision: every perturbed sequence's rollout.
    pub fn flops(&self, members: usize, flops_per_eval: f64) -> f64 {
        (self.iterations * self.population * self.horizon * members) as f64 * flops_per_eval
    }
}

impl Default for MppiConfig {
    fn default() -> Self {
        crate::settings::deserialize_table(toml::Table::new()).expect("every MPPI setting has a default")
    }
}

impl Settings for MppiConfig {
    fn validate(&self) -> Result<(), SettingError> {
        at_least("horizon", self.horizon, 1)?;
        at_least("iterations", self.iterations, 1)?;
        at_least("population", self.population, 1)?;
        at_least("samples_per_member", self.samples_per_member, 1)?;
        if !(self.gamma.is_finite() && self.gamma > 0.0) {
            return Err(SettingError::new("gamma", format!("= {} must be a finite number > 0", self.gamma)));
        }
        if !(self.beta > 0.0 && self.beta <= 1.0) {
            return Err(SettingError::new("beta", format!("= {} must lie in (0, 1]", self.beta)));
        }
        if !(self.lambda.is_finite() && self.lambda >= 0.0) {
            return Err(SettingError::new("lambda", format!("= {} must be a finite number ≥ 0", self.lambda)));
        }
        Ok(())
    }
}

impl PlannerSettings for MppiConfig {
    fn validate_with_model(&self, model: &ModelConfig) -> Result<(), SettingError> {
        self.objective().validate_with_model(model)
    }
    fn build(&self, bounds: &ActionBounds) -> Box<dyn Planner> {
        Box::new(WarmStarted { config: self.clone(), bounds: bounds.clone() })
    }
    fn decision_flops(&self, members: usize, flops_per_eval: f64) -> Vec<(&'static str, f64)> {
        vec![("cem", self.flops(members, flops_per_eval))]
    }
}

/// What MPPI carries to the episode's next decision: its mean [H × A], not yet shifted.
#[derive(Debug, Clone, PartialEq)]
pub struct MppiMemory {
    pub mean: Vec<f64>,
}

/// Standard normals truncated to [−2, 2] as mbrl-lib's `truncated_normal_` draws them: all at
/// once, then every value outside drawn again, in index order, until none is.
fn truncated_normals(streams: &mut DecisionStreams, normals: &mut dyn Normals, n: usize) -> Vec<f64> {
    let mut z: Vec<f64> = (0..n).map(|_| normals.one(streams)).collect();
    loop {
        let outside: Vec<usize> = (0..n).filter(|&i| z[i].abs() > 2.0).collect();
        if outside.is_empty() {
            return z;
        }
        for i in outside {
            z[i] = normals.one(streams);
        }
    }
}

/// One MPPI decision from `obs`, from `memory` (the episode's previous decision; `None` at its
/// start: the mean at the bounds' midpoint — the reference's zeros, for the symmetric bounds of
/// every environment here). Returns the fit (the final mean; the weighted spread as its std, for
/// the record), the action (the mean's first) and the memory.
pub fn fit(
    config: &MppiConfig,
    model: &dyn Dynamics,
    obs: &[f64],
    bounds: &ActionBounds,
    streams: &mut DecisionStreams,
    memory: Option<&MppiMemory>,
) -> Result<(CemFit, Vec<f64>, MppiMemory), PlanError> {
    fit_with_normals(config, model, obs, bounds, streams, memory, &mut CandidateStream)
}

/// [`fit`] with its standard normals from `normals` (tests/mppi_oracle.rs injects the reference's).
pub fn fit_with_normals(
    config: &MppiConfig,
    model: &dyn Dynamics,
    obs: &[f64],
    bounds: &ActionBounds,
    streams: &mut DecisionStreams,
    memory: Option<&MppiMemory>,
    normals: &mut dyn Normals,
) -> Result<(CemFit, Vec<f64>, MppiMemory), PlanError> {
    let (h, a, p) = (config.horizon, bounds.dim(), config.population);
    let ha = h * a;
    let objective = config.objective();
    let mut mean: Vec<f64> = match memory {
        Some(m) => m.mean.clone(),
        None => (0..ha).map(|j| (bounds.high[j % a] + bounds.low[j % a]) / 2.0).collect(),
    };
    // The shift, one step, the last entry repeated. As mbrl-lib writes it, the "past action"
    // the filter starts from is read through a view the shift overwrites: the shifted mean's
    // first entry.
    mean.copy_within(a.., 0);
    let past: Vec<f64> = mean[..a].to_vec();
    let (mut model_evals, mut nan_returns) = (0u64, 0u64);
    let mut iterations = Vec::with_capacity(config.iterations);
    let mut spread = vec![0.0; ha];
    let (mut predicted_return, mut predicted_reward, mut predicted_gain) = (0.0, 0.0, 0.0);
    for _ in 0..config.iterations {
        let noise = truncated_normals(streams, normals, p * ha);
        let mut population = vec![0.0; p * ha];
        for c in 0..p {
            for j in 0..ha {
                // Step t = j / a of dimension j % a follows step t − 1 (the past action at t = 0).
                let before = if j < a { past[j] } else { population[c * ha + j - a] };
                population[c * ha + j] = config.beta * (mean[j] + noise[c * ha + j]) + (1.0 - config.beta) * before;
            }
        }
        // Clipped after the whole filter has run, as the reference does.
        for (i, x) in population.iter_mut().enumerate() {
            *x = clip(*x, bounds.low[i % a], bounds.high[i % a]);
        }
        let Scores { mut returns, rewards, gains } = rollout(&objective, model, obs, &population, h, a, streams)?;
        model_evals += (p * h * model.members()) as u64;
        for r in returns.iter_mut().filter(|r| r.is_nan()) {
            *r = -1e-10;
            nan_returns += 1;
        }
        let best = returns.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let weights: Vec<f64> = returns.iter().map(|r| (config.gamma * (r - best)).exp()).collect();
        let norm = weights.iter().sum::<f64>() + 1e-10;
        for j in 0..ha {
            mean[j] = (0..p).map(|c| population[c * ha + j] * weights[c]).sum::<f64>() / norm;
            spread[j] = ((0..p).map(|c| weights[c] * (population[c * ha + j] - mean[j]).powi(2)).sum::<f64>() / norm).sqrt();
        }
        let weighted = |x: &[f64]| (0..p).map(|c| weights[c] * x[c]).sum::<f64>() / norm;
        (predicted_return, predicted_reward, predicted_gain) = (weighted(&returns), weighted(&rewards), weighted(&gains));
        // Every sequence's return, best first, for the record (`explain`).
        let mut order: Vec<usize> = (0..p).collect();
        order.sort_by(|&x, &y| returns[y].total_cmp(&returns[x]).then(x.cmp(&y)));
        iterations.push(CemIteration {
            mean: mean.clone(),
            std: spread.clone(),
            elite_returns: order.iter().map(|&c| returns[c]).collect(),
            elite_rewards: order.iter().map(|&c| rewards[c]).collect(),
            elite_ev: order.iter().map(|&c| config.lambda * gains[c]).collect(),
        });
    }
    let fit = CemFit {
        gaussian: SequenceGaussian { horizon: h, action_dim: a, mean: mean.clone(), std: spread },
        predicted_return,
        predicted_reward,
        predicted_ev: config.lambda * predicted_gain,
        info_gain: predicted_gain / h as f64,
        model_evals,
        nan_returns,
        iterations,
    };
    let action = mean[..a].to_vec();
    Ok((fit, action, MppiMemory { mean }))
}

impl WarmStartFit for MppiConfig {
    type Memory = MppiMemory;
    const KIND: &'static str = "mppi";
    fn lambda(&self) -> f64 {
        self.lambda
    }
    fn fit(
        &self,
        model: &dyn Dynamics,
        obs: &[f64],
        bounds: &ActionBounds,
        streams: &mut DecisionStreams,
        memory: Option<&MppiMemory>,
    ) -> Result<(CemFit, Vec<f64>, MppiMemory), PlanError> {
        fit(self, model, obs, bounds, streams, memory)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plan::info_gain::DeltaNormalizer;

    /// The state never moves; the reward is −(a₀ − target)² per step for every member.
    struct Quadratic {
        target: f64,
    }

    impl Dynamics for Quadratic {
        fn members(&self) -> usize {
            2
        }
        fn state_dim(&self) -> usize {
            1
        }
        fn step(&self, _states: &[f32], _actions: &[f32], n: usize) -> Result<(Vec<f32>, Vec<f32>), PlanError> {
            Ok((vec![0.0; 2 * n], vec![0.01; 2 * n]))
        }
        fn reward(&self, _states: &[f32], actions: &[f32], _next: &[f32], n: usize) -> Result<Vec<f32>, PlanError> {
            let a = actions.len() / n;
            Ok((0..2 * n).map(|i| -((actions[(i % n) * a] as f64 - self.target).powi(2)) as f32).collect())
        }
        fn delta_normalizer(&self) -> DeltaNormalizer {
            DeltaNormalizer::identity(1)
        }
    }

    fn config() -> MppiConfig {
        MppiConfig { horizon: 3, iterations: 5, population: 200, gamma: 10.0, lambda: 0.0, use_mean: true, ..MppiConfig::default() }
    }

    fn unit() -> ActionBounds {
        ActionBounds { low: vec![-1.0], high: vec![1.0] }
    }

    #[test]
    fn truncated_normals_stay_within_two_and_are_drawn_again_where_outside() {
        let z = truncated_normals(&mut DecisionStreams::new(&["mppi-truncated"]), &mut CandidateStream, 20_000);
        assert!(z.iter().all(|x| x.abs() <= 2.0));
        let mean = z.iter().sum::<f64>() / z.len() as f64;
        let var = z.iter().map(|x| x * x).sum::<f64>() / z.len() as f64;
        // N(0, 1) truncated to [−2, 2]: variance 1 − 4φ(2)/(2Φ(2) − 1) = 0.7737.
        assert!(mean.abs() < 0.03 && (var - 0.7737).abs() < 0.03, "mean {mean}, variance {var}");
    }

    #[test]
    fn mppi_moves_its_mean_to_the_optimum_and_its_memory_is_the_mean() {
        let (fit, action, memory) = fit(&config(), &Quadratic { target: 0.5 }, &[0.0], &unit(), &mut DecisionStreams::new(&["mppi-quadratic"]), None).unwrap();
        assert!((action[0] - 0.5).abs() < 0.15, "{action:?}");
        assert_eq!(memory.mean, fit.gaussian.mean);
        assert_eq!(fit.model_evals, 5 * 200 * 3 * 2);
        // The next decision starts from it, shifted: a warm start moves the first refinement.
        let warm = super::fit(&config(), &Quadratic { target: 0.5 }, &[0.0], &unit(), &mut DecisionStreams::new(&["mppi-next"]), Some(&memory)).unwrap();
        let cold = super::fit(&config(), &Quadratic { target: 0.5 }, &[0.0], &unit(), &mut DecisionStreams::new(&["mppi-next"]), None).unwrap();
        assert_ne!(warm.0.iterations[0].mean, cold.0.iterations[0].mean);
    }

    #[test]
    fn every_perturbed_sequence_is_clipped_to_the_bounds() {
        let (fit, action, _) = fit(&config(), &Quadratic { target: 4.0 }, &[0.0], &unit(), &mut DecisionStreams::new(&["mppi-clip"]), None).unwrap();
        assert!(action[0] <= 1.0 && action[0] > 0.8, "{action:?}");
        assert!(fit.iterations.iter().all(|it| it.mean.iter().all(|m| m.abs() <= 1.0)));
    }
}
