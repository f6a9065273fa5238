//! The CEM planner with Tschantz's rollout (seed paper §4.1.1, Eq. 3; DESIGN.md §2).
//!
//! Each decision fits one diagonal Gaussian over H-step action sequences, from mean 0 and std 1:
//! sample candidates (not clipped; the environment clips), roll each out through the ensemble
//! with per-member particles, score it by Σ_t [r_t + λ·EV_t], refit mean and (population) std
//! to the top k (Eq. 3 with a diagonal covariance, as Tschantz), repeat; act with the final
//! mean's first action.
//!
//! The sign: the paper writes G = Σ_t [−r + λ·EV] (Eq. 22) and minimises it, which as printed
//! would *avoid* information. Its text, active inference's expected free energy and Tschantz's
//! code all seek information, so we maximise Σ_t r + λ·EV (DESIGN.md §1).

use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::dynamics::Dynamics;
use super::info_gain::{Estimator, InfoGain};
use crate::rng::standard_normal;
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
    /// Mean information gain per step of the final elite (0 when λ = 0: not computed).
    pub info_gain: f64,
    /// Member-forward evaluations (one member, one candidate, one step).
    pub model_evals: u64,
    /// Candidates whose return was NaN (set to 0, as Tschantz does: a NaN is a bug to report).
    pub nan_returns: u64,
}

/// Fit the sequence Gaussian from `obs` (seed paper §4.1.1).
pub fn fit(config: &CemConfig, model: &dyn Dynamics, obs: &[f64], action_dim: usize, rng: &mut ChaCha8Rng) -> Result<CemFit, String> {
    let (h, a, n) = (config.horizon, action_dim, config.candidates);
    let mut gaussian = SequenceGaussian { horizon: h, action_dim: a, mean: vec![0.0; h * a], std: vec![1.0; h * a] };
    let (mut model_evals, mut nan_returns) = (0u64, 0u64);
    let (mut predicted_return, mut info_gain) = (0.0, 0.0);
    for _ in 0..config.iterations {
        // Candidates [N × H × A], candidate-major.
        let candidates: Vec<f64> = (0..n)
            .flat_map(|_| (0..h * a).map(|j| gaussian.mean[j] + gaussian.std[j] * standard_normal(rng)).collect::<Vec<_>>())
            .collect();
        let (mut returns, gains) = rollout(config, model, obs, &candidates, h, a, rng)?;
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
        predicted_return = elite.iter().map(|&c| returns[c]).sum::<f64>() / k;
        info_gain = elite.iter().map(|&c| gains[c]).sum::<f64>() / k / h as f64;
    }
    Ok(CemFit { gaussian, predicted_return, info_gain, model_evals, nan_returns })
}

/// Tschantz's rollout: returns Σ_t mean_m r(s_t, a_t) + λ·EV_t and Σ_t EV_t per candidate.
fn rollout(
    config: &CemConfig,
    model: &dyn Dynamics,
    obs: &[f64],
    candidates: &[f64],
    h: usize,
    a: usize,
    rng: &mut ChaCha8Rng,
) -> Result<(Vec<f64>, Vec<f64>), String> {
    let (e, s, n) = (model.members(), model.state_dim(), candidates.len() / (h * a));
    let scale = model.delta_scale();
    let mut states: Vec<f32> = (0..e * n).flat_map(|_| obs.iter().map(|&x| x as f32)).collect();
    let (mut returns, mut gains) = (vec![0.0; n], vec![0.0; n]);
    let mut actions = vec![0f32; n * a];
    let mut gain = InfoGain::new(config.estimator, config.samples_per_member);
    for t in 0..h {
        for c in 0..n {
            for k in 0..a {
                actions[c * a + k] = candidates[c * h * a + t * a + k] as f32;
            }
        }
        let (next, var) = model.step(&states, &actions, n)?;
        let rewards = model.reward(&states, &actions, &next, n)?;
        for c in 0..n {
            returns[c] += (0..e).map(|m| rewards[m * n + c] as f64).sum::<f64>() / e as f64;
        }
        if config.lambda > 0.0 {
            for c in 0..n {
                for m in 0..e {
                    let at = (m * n + c) * s;
                    gain.members.extend((0..s).map(|k| next[at + k] as f64 / scale[k]));
                    gain.members.extend((0..s).map(|k| var[at + k] as f64 / scale[k].powi(2)));
                }
                let ev = gain.value(s, rng);
                returns[c] += config.lambda * ev;
                gains[c] += ev;
            }
        }
        states = if config.use_mean {
            next
        } else {
            next.iter().zip(&var).map(|(&mu, &v)| mu + v.max(0.0).sqrt() * standard_normal(rng) as f32).collect()
        };
    }
    Ok((returns, gains))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::stream;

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
        fn step(&self, states: &[f32], actions: &[f32], n: usize) -> Result<(Vec<f32>, Vec<f32>), String> {
            let next = (0..self.members * n).map(|i| states[i] + (self.spread)(actions[i % n] as f64) as f32 * (i / n) as f32).collect();
            Ok((next, vec![0.01; self.members * n]))
        }
        fn reward(&self, _states: &[f32], actions: &[f32], _next: &[f32], n: usize) -> Result<Vec<f32>, String> {
            Ok((0..self.members * n).map(|i| (self.reward)(actions[i % n] as f64) as f32).collect())
        }
        fn delta_scale(&self) -> Vec<f64> {
            vec![1.0]
        }
    }

    fn config(lambda: f64) -> CemConfig {
        CemConfig { horizon: 1, iterations: 8, candidates: 200, top_k: 20, lambda, estimator: Estimator::Kl, samples_per_member: 4, use_mean: true }
    }

    #[test]
    fn cem_finds_the_optimum_of_a_quadratic() {
        let toy = Toy { members: 3, reward: |a| -(a - 0.7) * (a - 0.7), spread: |_| 0.0 };
        let fit = fit(&config(0.0), &toy, &[0.0], 1, &mut stream(&["cem-quadratic"])).unwrap();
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
        let informed = fit(&config(1.0), &toy, &[0.0], 1, &mut stream(&["cem-ig"])).unwrap();
        assert!((informed.gaussian.mean[0] - 0.5).abs() < 0.1, "λ = 1 goes where the information is: {}", informed.gaussian.mean[0]);
        assert!(informed.info_gain > 0.0);
        // Without λ, the side is the luck of the draw: across seeds both optima are found.
        let sides: Vec<bool> = (0..12)
            .map(|i| fit(&config(0.0), &toy, &[0.0], 1, &mut stream(&["cem-no-ig", &i.to_string()])).unwrap().gaussian.mean[0] > 0.0)
            .collect();
        assert!(sides.contains(&true) && sides.contains(&false), "{sides:?}");
    }

    #[test]
    fn top_k_above_candidates_is_rejected() {
        let mut c = config(0.0);
        c.top_k = 500;
        assert_eq!(c.validate().unwrap_err().key, "top_k");
    }
}
