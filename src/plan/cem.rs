//! The CEM planner with Tschantz's rollout (seed paper §4.1.1, Eq. 3; docs/design.md §2).
//!
//! Each decision fits one diagonal Gaussian over H-step action sequences, from mean 0 and std 1:
//! sample candidates (not clipped, the environment clipping what is executed, unless
//! `action_clip = "bounds"`), roll each out through the ensemble with per-member particles, score
//! it by Σ_t [r_t + λ·EV_t], refit mean and (population) std to the top k (Eq. 3 with a diagonal
//! covariance, as Tschantz), repeat; act with the final mean's first action.
//!
//! The sign: the paper writes G = Σ_t [−r + λ·EV] (Eq. 22) and minimises it, which as printed
//! would *avoid* information. Its text, active inference's expected free energy and Tschantz's
//! code all seek information, so we maximise Σ_t r + λ·EV (docs/design.md §1).

use super::error::PlanError;
use serde::{Deserialize, Serialize};

use super::dynamics::{member_mean, next_states, Dynamics};
use super::info_gain::{Estimator, InfoGain, K};
use super::streams::DecisionStreams;
use crate::env::ActionBounds;
use crate::model::ModelConfig;
use crate::rng::fill_standard_normals;
use crate::settings::{at_least, SettingError};

/// Manifest settings of `cem` (and of MCTS-CEM's root fit).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CemConfig {
    /// Planning horizon H in decisions (Tschantz: 5 Pendulum, 30 Mountain Car, 15 HalfCheetah).
    #[serde(default = "CemConfig::default_horizon")]
    pub horizon: usize,
    /// CEM iterations per decision (Tschantz: 5; 7 HalfCheetah).
    #[serde(default = "CemConfig::default_iterations")]
    pub iterations: usize,
    /// Candidate sequences per iteration (Tschantz: 500; 700 HalfCheetah).
    #[serde(default = "CemConfig::default_candidates")]
    pub candidates: usize,
    /// Elite candidates the Gaussian is refitted to (Tschantz: 50; 70 HalfCheetah).
    #[serde(default = "CemConfig::default_top_k")]
    pub top_k: usize,
    /// Weight λ of the information gain against the reward (Tschantz's expl_scale², so
    /// 1.0 Pendulum and Mountain Car, 0.01 HalfCheetah). 0 turns it off.
    #[serde(default = "CemConfig::default_lambda")]
    pub lambda: f64,
    /// Entropy estimator: `"kl"` (Eq. 20, consistent constants), `"paper-literal"`, `"tschantz"`.
    #[serde(default = "CemConfig::default_estimator")]
    pub estimator: Estimator,
    /// Samples drawn from each member's Gaussian to estimate the aggregate's entropy (Tschantz: 1).
    #[serde(default = "CemConfig::default_samples_per_member")]
    pub samples_per_member: usize,
    /// Propagate each member's mean prediction instead of a sample (Tschantz: HalfCheetah yes).
    #[serde(default)]
    pub use_mean: bool,
    /// `"none"` (Tschantz: candidates are not clipped, the environment clips) or `"bounds"`:
    /// every sampled action clipped to the environment's bounds before the model scores it, so
    /// the refit, the executed mean and (in MCTS-CEM) every tree action drawn from the root
    /// Gaussian stay in bounds. The refit is to the clipped elite (as iCEM's), so σ falls to 0 on
    /// a dimension where every elite sits at the same bound. Left out of the configuration hash
    /// at its default.
    #[serde(default, skip_serializing_if = "ActionClip::is_none")]
    pub action_clip: ActionClip,
}

/// Whether sampled actions are clipped to the action bounds before the model sees them.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ActionClip {
    /// Unclipped draws, as Tschantz's CEM (the control cost is charged on them; MuJoCo clamps).
    #[default]
    None,
    /// Clipped to `[low, high]` per dimension (as iCEM and MPPI do).
    Bounds,
}

impl ActionClip {
    fn is_none(&self) -> bool {
        *self == ActionClip::None
    }

    /// `action` clipped per dimension where this says so (dimension `k` of `bounds`).
    pub fn apply(self, action: f64, bounds: &ActionBounds, k: usize) -> f64 {
        match self {
            ActionClip::None => action,
            ActionClip::Bounds => crate::env::clip(action, bounds.low[k], bounds.high[k]),
        }
    }
}

impl CemConfig {
    fn default_horizon() -> usize {
        15
    }
    fn default_iterations() -> usize {
        5
    }
    fn default_candidates() -> usize {
        500
    }
    fn default_top_k() -> usize {
        50
    }
    fn default_lambda() -> f64 {
        1.0
    }
    fn default_estimator() -> Estimator {
        Estimator::Kl
    }
    fn default_samples_per_member() -> usize {
        1
    }

    pub fn validate(&self) -> Result<(), SettingError> {
        at_least("horizon", self.horizon, 1)?;
        at_least("iterations", self.iterations, 1)?;
        at_least("candidates", self.candidates, 1)?;
        at_least("top_k", self.top_k, 1)?;
        at_least("samples_per_member", self.samples_per_member, 1)?;
        if self.top_k > self.candidates {
            let why = format!("= {} must not exceed `candidates` = {}", self.top_k, self.candidates);
            return Err(SettingError::new("top_k", why));
        }
        if !(self.lambda.is_finite() && self.lambda >= 0.0) {
            return Err(SettingError::new("lambda", format!("= {} must be a finite number ≥ 0", self.lambda)));
        }
        Ok(())
    }

    /// With λ > 0 the information gain needs more samples than the k-NN estimator's k.
    pub fn validate_with_model(&self, model: &ModelConfig) -> Result<(), SettingError> {
        if self.lambda > 0.0 {
            self.validate_samples(model, "with lambda > 0")?;
        }
        Ok(())
    }

    /// Where the information gain is measured (`when` says why), the k-NN estimator needs more
    /// than k samples of the aggregate: `ensemble_size × samples_per_member > k`.
    pub fn validate_samples(&self, model: &ModelConfig, when: &str) -> Result<(), SettingError> {
        if model.ensemble_size * self.samples_per_member <= K {
            let why = format!(
                "{when} the information gain needs more than {K} samples: ensemble_size ({}) × samples_per_member ({}) must exceed {K}",
                model.ensemble_size, self.samples_per_member
            );
            return Err(SettingError::new("samples_per_member", why));
        }
        Ok(())
    }

    /// Matmul FLOPs of one fit: every candidate's rollout through every member.
    pub fn flops(&self, members: usize, flops_per_eval: f64) -> f64 {
        (self.iterations * self.candidates * self.horizon * members) as f64 * flops_per_eval
    }
}

impl Default for CemConfig {
    fn default() -> Self {
        crate::settings::deserialize_table(toml::Table::new()).expect("every CEM setting has a default")
    }
}

/// A fitted diagonal Gaussian over H-step sequences, [H × A] row-major.
#[derive(Debug, Clone, PartialEq)]
pub struct SequenceGaussian {
    pub horizon: usize,
    pub action_dim: usize,
    pub mean: Vec<f64>,
    pub std: Vec<f64>,
}

/// What one CEM fit found, for the decision's statistics.
#[derive(Debug, Clone, PartialEq)]
pub struct CemFit {
    pub gaussian: SequenceGaussian,
    /// Mean predicted return Σ_t r + λ·EV of the final iteration's elite.
    pub predicted_return: f64,
    /// Its reward part: the elite's mean Σ_t mean_m r(s_t, a_t).
    pub predicted_reward: f64,
    /// Its information part: the elite's mean λ·Σ_t EV_t (0 when λ = 0).
    pub predicted_ev: f64,
    /// Mean information gain per step of the final elite (0 when λ = 0: not computed).
    pub info_gain: f64,
    /// Member-forward evaluations (one member, one candidate, one step).
    pub model_evals: u64,
    /// Candidates whose return was NaN (set to 0, as Tschantz does: a NaN is a bug to report).
    pub nan_returns: u64,
    /// Every iteration's refitted Gaussian and its elite's returns (`mcts-cem explain`).
    pub iterations: Vec<CemIteration>,
}

/// One CEM iteration: the Gaussian refitted to its elite, and the elite's returns (best first)
/// with their reward and information parts.
#[derive(Debug, Clone, PartialEq)]
pub struct CemIteration {
    pub mean: Vec<f64>,
    pub std: Vec<f64>,
    pub elite_returns: Vec<f64>,
    pub elite_rewards: Vec<f64>,
    /// λ·Σ_t EV_t of each elite candidate.
    pub elite_ev: Vec<f64>,
}

impl SequenceGaussian {
    /// σ₀: the first step's standard deviation, mean over action dimensions.
    pub fn first_step_std(&self) -> f64 {
        self.std[..self.action_dim].iter().sum::<f64>() / self.action_dim as f64
    }
}

/// Per candidate: the return Σ_t r_t + λ·EV_t, and its parts Σ_t r_t and Σ_t EV_t.
pub(super) struct Scores {
    pub returns: Vec<f64>,
    pub rewards: Vec<f64>,
    pub gains: Vec<f64>,
}

/// Fit the sequence Gaussian from `obs` (seed paper §4.1.1). Candidates come from
/// `streams.candidates`, sampled particles from `streams.particles`, the information gain's
/// draws from `streams.ev_samples`: changing λ or the estimator moves no other draw. `bounds`
/// are the environment's action bounds (used where `action_clip = "bounds"`).
pub fn fit(config: &CemConfig, model: &dyn Dynamics, obs: &[f64], bounds: &ActionBounds, streams: &mut DecisionStreams) -> Result<CemFit, PlanError> {
    let (h, a, n) = (config.horizon, bounds.dim(), config.candidates);
    let mut gaussian = SequenceGaussian { horizon: h, action_dim: a, mean: vec![0.0; h * a], std: vec![1.0; h * a] };
    let (mut model_evals, mut nan_returns) = (0u64, 0u64);
    let (mut predicted_return, mut predicted_reward, mut predicted_ev, mut info_gain) = (0.0, 0.0, 0.0, 0.0);
    let mut iterations = Vec::with_capacity(config.iterations);
    for _ in 0..config.iterations {
        // Candidates [N × H × A], candidate-major.
        let mut candidates = vec![0.0; n * h * a];
        fill_standard_normals(&mut streams.candidates, &mut candidates);
        for (i, x) in candidates.iter_mut().enumerate() {
            let j = i % (h * a);
            *x = config.action_clip.apply(gaussian.mean[j] + gaussian.std[j] * *x, bounds, j % a);
        }
        let Scores { mut returns, rewards, gains } = rollout(config, model, obs, &candidates, h, a, streams)?;
        model_evals += (n * h * model.members()) as u64;
        if crate::faults::nan_returns() {
            returns[0] = f64::NAN;
        }
        for r in returns.iter_mut().filter(|r| r.is_nan()) {
            *r = 0.0;
            nan_returns += 1;
        }
        // Top k by return, ties to the earlier candidate.
        let mut order: Vec<usize> = (0..n).collect();
        order.sort_by(|&i, &j| returns[j].total_cmp(&returns[i]).then(i.cmp(&j)));
        let elite = &order[..config.top_k];
        let k = elite.len() as f64;
        for j in 0..h * a {
            let mean = elite.iter().map(|&c| candidates[c * h * a + j]).sum::<f64>() / k;
            let var = elite.iter().map(|&c| (candidates[c * h * a + j] - mean).powi(2)).sum::<f64>() / k;
            gaussian.mean[j] = mean;
            gaussian.std[j] = var.sqrt();
        }
        let elite_mean = |x: &[f64]| elite.iter().map(|&c| x[c]).sum::<f64>() / k;
        predicted_return = elite_mean(&returns);
        predicted_reward = elite_mean(&rewards);
        let elite_gain = elite_mean(&gains);
        predicted_ev = config.lambda * elite_gain;
        info_gain = elite_gain / h as f64;
        iterations.push(CemIteration {
            mean: gaussian.mean.clone(),
            std: gaussian.std.clone(),
            elite_returns: elite.iter().map(|&c| returns[c]).collect(),
            elite_rewards: elite.iter().map(|&c| rewards[c]).collect(),
            elite_ev: elite.iter().map(|&c| config.lambda * gains[c]).collect(),
        });
    }
    Ok(CemFit { gaussian, predicted_return, predicted_reward, predicted_ev, info_gain, model_evals, nan_returns, iterations })
}

/// Tschantz's rollout: per candidate Σ_t mean_m r(s_t, a_t) + λ·EV_t, with EV_t measured on the
/// members' predicted state changes at step t (seed Eq. 18; docs/design.md §2).
pub(super) fn rollout(
    config: &CemConfig,
    model: &dyn Dynamics,
    obs: &[f64],
    candidates: &[f64],
    h: usize,
    a: usize,
    streams: &mut DecisionStreams,
) -> Result<Scores, PlanError> {
    let (e, s, n) = (model.members(), model.state_dim(), candidates.len() / (h * a));
    let norm = model.delta_normalizer();
    let mut states: Vec<f32> = (0..e * n).flat_map(|_| obs.iter().map(|&x| x as f32)).collect();
    let mut scores = Scores { returns: vec![0.0; n], rewards: vec![0.0; n], gains: vec![0.0; n] };
    let mut actions = vec![0f32; n * a];
    let mut gain = InfoGain::new(config.estimator, config.samples_per_member);
    let mut noise = Vec::new();
    for t in 0..h {
        for c in 0..n {
            for k in 0..a {
                actions[c * a + k] = candidates[c * h * a + t * a + k] as f32;
            }
        }
        let (delta, var) = model.step(&states, &actions, n)?;
        let next = next_states(&states, &delta);
        let rewards = model.reward(&states, &actions, &next, n)?;
        for (c, r) in member_mean(&rewards, e, n).into_iter().enumerate() {
            scores.returns[c] += r;
            scores.rewards[c] += r;
        }
        if config.lambda > 0.0 {
            for c in 0..n {
                for m in 0..e {
                    let at = (m * n + c) * s;
                    gain.push_member(&delta[at..at + s], &var[at..at + s], &norm);
                }
                let ev = gain.value(s, &mut streams.ev_samples);
                scores.returns[c] += config.lambda * ev;
                scores.gains[c] += ev;
            }
        }
        states = if config.use_mean {
            next
        } else {
            noise.resize(next.len(), 0.0);
            fill_standard_normals(&mut streams.particles, &mut noise);
            next.iter().zip(&var).zip(&noise).map(|((&mu, &v), &z)| mu + v.max(0.0).sqrt() * z as f32).collect()
        };
    }
    Ok(scores)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plan::info_gain::DeltaNormalizer;

    /// A one-state, one-step model: the state never moves; the reward is a function of the
    /// action; member m predicts a next state of `spread(a)·m`, so members disagree where
    /// `spread` is large.
    struct Toy {
        members: usize,
        reward: fn(f64) -> f64,
        spread: fn(f64) -> f64,
    }

    impl Dynamics for Toy {
        fn members(&self) -> usize {
            self.members
        }
        fn state_dim(&self) -> usize {
            1
        }
        fn step(&self, states: &[f32], actions: &[f32], n: usize) -> Result<(Vec<f32>, Vec<f32>), PlanError> {
            let _ = states;
            let delta = (0..self.members * n).map(|i| (self.spread)(actions[i % n] as f64) as f32 * (i / n) as f32).collect();
            Ok((delta, vec![0.01; self.members * n]))
        }
        fn reward(&self, _states: &[f32], actions: &[f32], _next: &[f32], n: usize) -> Result<Vec<f32>, PlanError> {
            Ok((0..self.members * n).map(|i| (self.reward)(actions[i % n] as f64) as f32).collect())
        }
        fn delta_normalizer(&self) -> DeltaNormalizer {
            DeltaNormalizer::identity(1)
        }
    }

    /// One action dimension in [−1, 1].
    fn unit() -> ActionBounds {
        ActionBounds { low: vec![-1.0], high: vec![1.0] }
    }

    fn config(lambda: f64) -> CemConfig {
        CemConfig {
            horizon: 1,
            iterations: 8,
            candidates: 200,
            top_k: 20,
            lambda,
            estimator: Estimator::Kl,
            samples_per_member: 4,
            use_mean: true,
            action_clip: ActionClip::None,
        }
    }

    #[test]
    fn cem_finds_the_optimum_of_a_quadratic() {
        let toy = Toy { members: 3, reward: |a| -(a - 0.7) * (a - 0.7), spread: |_| 0.0 };
        let fit = fit(&config(0.0), &toy, &[0.0], &unit(), &mut DecisionStreams::new(&["cem-quadratic"])).unwrap();
        assert!((fit.gaussian.mean[0] - 0.7).abs() < 0.01, "mean {}", fit.gaussian.mean[0]);
        assert!(fit.gaussian.std[0] < 0.05, "the Gaussian narrows: std {}", fit.gaussian.std[0]);
        assert!(fit.predicted_return > -1e-3 && fit.nan_returns == 0);
        assert_eq!(fit.model_evals, 8 * 200 * 3);
    }

    #[test]
    fn with_lambda_cem_prefers_where_members_disagree() {
        // Two equal optima at ±0.5; the members disagree (by the same amount) only for
        // positive actions, so the information gain breaks the tie without moving the optimum.
        let toy = Toy { members: 4, reward: |a| -(a.abs() - 0.5).powi(2), spread: |a| if a > 0.0 { 0.5 } else { 0.0 } };
        let informed = fit(&config(1.0), &toy, &[0.0], &unit(), &mut DecisionStreams::new(&["cem-ig"])).unwrap();
        assert!((informed.gaussian.mean[0] - 0.5).abs() < 0.1, "λ = 1 goes where the information is: {}", informed.gaussian.mean[0]);
        assert!(informed.info_gain > 0.0);
        // Without λ, the side is the luck of the draw: across seeds both optima are found.
        let sides: Vec<bool> = (0..12)
            .map(|i| fit(&config(0.0), &toy, &[0.0], &unit(), &mut DecisionStreams::new(&["cem-no-ig", &i.to_string()])).unwrap().gaussian.mean[0] > 0.0)
            .collect();
        assert!(sides.contains(&true) && sides.contains(&false), "{sides:?}");
    }

    #[test]
    fn information_gain_sees_the_members_state_changes_not_their_states() {
        // Members predict state-independent deltas; sampled particles (use_mean = false) put
        // them at different states after the first step, and the start differs by 100. EV is
        // a function of the predicted changes alone, so every figure of the fit is bit-equal.
        // (Measured on next states, the particles' spread and the f32 rounding of 100 + Δ
        // would both reach it.)
        let toy = Toy { members: 5, reward: |a| -(a - 0.3).powi(2), spread: |a| 0.2 + a.abs() };
        let config = CemConfig { horizon: 3, use_mean: false, ..config(1.0) };
        let go = |obs: f64| fit(&config, &toy, &[obs], &unit(), &mut DecisionStreams::new(&["cem-shift"])).unwrap();
        let (at_zero, shifted) = (go(0.0), go(100.0));
        assert!(at_zero.info_gain.abs() > 0.0 && at_zero.predicted_ev != 0.0);
        assert_eq!(at_zero.info_gain.to_bits(), shifted.info_gain.to_bits());
        assert_eq!(at_zero, shifted);
    }

    #[test]
    fn the_predicted_return_is_its_reward_and_information_parts() {
        let toy = Toy { members: 4, reward: |a| -(a.abs() - 0.5).powi(2), spread: |a| if a > 0.0 { 0.5 } else { 0.0 } };
        let f = fit(&config(1.0), &toy, &[0.0], &unit(), &mut DecisionStreams::new(&["cem-parts"])).unwrap();
        assert!((f.predicted_reward + f.predicted_ev - f.predicted_return).abs() < 1e-9, "{f:?}");
        assert_eq!(f.predicted_ev, f.info_gain * config(1.0).horizon as f64, "λ = 1: λ·Σ_t EV = H · mean EV");
        assert!(f.gaussian.first_step_std() < 0.2, "σ₀ narrows: {}", f.gaussian.first_step_std());
    }

    #[test]
    fn with_action_clip_the_fit_ends_at_the_bound_an_optimum_beyond_it_pulls_toward() {
        // The optimum a = 3 lies outside [−1, 1]. Unclipped, CEM's mean follows it out of the
        // bounds; clipped, every candidate beyond the bound is scored at the bound (the best
        // any can do), so the elite is all exactly 1 and so is the mean, from the first refit.
        let toy = Toy { members: 3, reward: |a| -(a - 3.0).powi(2), spread: |_| 0.0 };
        let free = fit(&config(0.0), &toy, &[0.0], &unit(), &mut DecisionStreams::new(&["cem-clip"])).unwrap();
        assert!(free.gaussian.mean[0] > 2.0, "unclipped: {}", free.gaussian.mean[0]);
        let clipped = CemConfig { action_clip: ActionClip::Bounds, ..config(0.0) };
        let fit = fit(&clipped, &toy, &[0.0], &unit(), &mut DecisionStreams::new(&["cem-clip"])).unwrap();
        for it in &fit.iterations {
            assert_eq!((it.mean[0], it.std[0]), (1.0, 0.0), "every refit at the bound");
        }
        assert_eq!(fit.predicted_reward as f32, -4.0, "scored at the clipped action: −(1 − 3)²");
    }

    #[test]
    fn top_k_above_candidates_is_rejected() {
        let mut c = config(0.0);
        c.top_k = 500;
        assert_eq!(c.validate().unwrap_err().key, "top_k");
    }
}
