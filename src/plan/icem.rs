//! The `icem` planner: the improved Cross-Entropy Method of Pinneri et al. 2020 ("Sample-efficient
//! Cross-Entropy Method for Real-time Planning") as martius-lab/iCEM's `MpcICem` implements it
//! (docs/design.md §9): coloured noise along the horizon, a population that shrinks over the
//! iterations, the best elites carried into the next iteration with their returns, the mean as a
//! sample in the last iteration, momentum on mean and std, a warm start shifted from the previous
//! decision (the planner's [`Memory`]), and the best trajectory's first action executed. Scored as
//! CEM is, Σ_t r + λ·EV through the one information-gain estimator. A baseline beyond the paper:
//! no claim of the paper is judged on it.

use serde::{Deserialize, Serialize};

use super::cem::{rollout, CemConfig, CemFit, CemIteration, Scores, SequenceGaussian};
use super::colored_noise::ColoredNoise;
use super::dynamics::Dynamics;
use super::error::PlanError;
use super::normals::{CandidateStream, Normals};
use super::registry::{PlannerSettings, Planners};
use super::streams::DecisionStreams;
use super::warm_start::{WarmStartFit, WarmStarted};
use super::Planner;
use crate::env::{clip, ActionBounds};
use crate::model::ModelConfig;
use crate::registry::{Settings, Typed};
use crate::settings::SettingError;

/// The `icem` kind in the planner registry.
pub static KIND: Typed<Planners, IcemConfig> = Typed::new("icem");

/// What iCEM adds to CEM's settings (`[planners.icem]`; defaults from the reference's
/// `i-cem-blitz` settings).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IcemSettings {
    /// Exponent β of the noise's 1/f^β spectrum along the horizon; 0 is white noise (reference:
    /// 3; 0.25 for HalfCheetah running).
    #[serde(default = "IcemSettings::default_beta")]
    pub beta: f64,
    /// The population's decay: N_i = max(2·elites, ⌊N_{i−1} / decay⌋) (reference: 1.25).
    #[serde(default = "IcemSettings::default_decay")]
    pub decay: f64,
    /// The fraction of the elites kept: the best ⌊fraction · elites⌋ join the next iteration with
    /// their returns, and the next decision's first iteration shifted one step (reference: 0.3).
    #[serde(default = "IcemSettings::default_keep_fraction")]
    pub keep_fraction: f64,
    /// Momentum α: mean and std become (1 − α)·(the elite's fit) + α·(the previous) (reference: 0.1).
    #[serde(default = "IcemSettings::default_alpha")]
    pub alpha: f64,
    /// The std each decision starts from, as a fraction of the half-range (high − low)/2
    /// (reference: 0.5).
    #[serde(default = "IcemSettings::default_init_std")]
    pub init_std: f64,
    /// Whether the mean replaces sample 0 in the last iteration (the reference's
    /// `use_mean_actions`; the action executed is the best trajectory's first either way).
    #[serde(default = "IcemSettings::default_use_mean_actions")]
    pub use_mean_actions: bool,
}

impl IcemSettings {
    fn default_beta() -> f64 {
        3.0
    }
    fn default_decay() -> f64 {
        1.25
    }
    fn default_keep_fraction() -> f64 {
        0.3
    }
    fn default_alpha() -> f64 {
        0.1
    }
    fn default_init_std() -> f64 {
        0.5
    }
    fn default_use_mean_actions() -> bool {
        true
    }
}

impl Default for IcemSettings {
    fn default() -> Self {
        crate::settings::deserialize_table(toml::Table::new()).expect("every iCEM setting has a default")
    }
}

/// Manifest settings of `icem`: the sizes and the objective as CEM's (`[planners.cem]`:
/// `candidates` is the first iteration's population, `top_k` the elites; iCEM always clips its
/// samples to the bounds, so `action_clip` is not read) and iCEM's own (`[planners.icem]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IcemConfig {
    #[serde(default)]
    pub cem: CemConfig,
    #[serde(default)]
    pub icem: IcemSettings,
}

impl IcemConfig {
    /// Fresh samples per iteration: N₀ = `candidates`, N_i = max(2·elites, ⌊N_{i−1} / decay⌋).
    pub fn populations(&self) -> Vec<usize> {
        let mut n = self.cem.candidates;
        (0..self.cem.iterations)
            .map(|i| {
                if i > 0 {
                    n = (2 * self.cem.top_k).max((n as f64 / self.icem.decay) as usize);
                }
                n
            })
            .collect()
    }

    /// The elites kept (into the next iteration, and shifted into the next decision).
    fn kept(&self, elites: usize) -> usize {
        (elites as f64 * self.icem.keep_fraction) as usize
    }

    /// Matmul FLOPs of one decision at most: every fresh sample's rollout, and the shifted elites
    /// (kept elites carried within a decision are not simulated again).
    pub fn flops(&self, members: usize, flops_per_eval: f64) -> f64 {
        let rollouts: usize = self.populations().iter().sum::<usize>() + self.kept(self.cem.top_k);
        (rollouts * self.cem.horizon * members) as f64 * flops_per_eval
    }
}

impl Settings for IcemConfig {
    fn validate(&self) -> Result<(), SettingError> {
        self.cem.validate().map_err(|e| SettingError::new(format!("cem.{}", e.key), e.message))?;
        let (c, i) = (&self.cem, &self.icem);
        let bad = |key: &str, why: String| Err(SettingError::new(format!("icem.{key}"), why));
        if 2 * c.top_k > c.candidates {
            return Err(SettingError::new("cem.top_k", format!("= {} must be at most half of `candidates` = {} (iCEM's elites)", c.top_k, c.candidates)));
        }
        if !(i.beta.is_finite() && i.beta >= 0.0) {
            return bad("beta", format!("= {} must be a finite number ≥ 0", i.beta));
        }
        if i.beta > 0.0 && c.horizon < 2 {
            return Err(SettingError::new("cem.horizon", format!("= {} must be at least 2 for coloured noise (icem.beta > 0)", c.horizon)));
        }
        if !(i.decay.is_finite() && i.decay >= 1.0) {
            return bad("decay", format!("= {} must be a finite number ≥ 1", i.decay));
        }
        if !(0.0..=1.0).contains(&i.keep_fraction) {
            return bad("keep_fraction", format!("= {} must lie in [0, 1]", i.keep_fraction));
        }
        if !(0.0..1.0).contains(&i.alpha) {
            return bad("alpha", format!("= {} must lie in [0, 1)", i.alpha));
        }
        if !(i.init_std.is_finite() && i.init_std > 0.0) {
            return bad("init_std", format!("= {} must be a finite number > 0", i.init_std));
        }
        Ok(())
    }
}

impl PlannerSettings for IcemConfig {
    fn validate_with_model(&self, model: &ModelConfig) -> Result<(), SettingError> {
        self.cem.validate_with_model(model).map_err(|e| SettingError::new(format!("cem.{}", e.key), e.message))
    }
    fn build(&self, bounds: &ActionBounds) -> Box<dyn Planner> {
        Box::new(WarmStarted { config: self.clone(), bounds: bounds.clone() })
    }
    fn decision_flops(&self, members: usize, flops_per_eval: f64) -> Vec<(&'static str, f64)> {
        vec![("cem", self.flops(members, flops_per_eval))]
    }
}

/// What iCEM carries to the episode's next decision: the mean, already shifted one step (its last
/// entry repeated), and the last iteration's elites (best first), not yet shifted (their shift
/// happens on use).
#[derive(Debug, Clone, PartialEq)]
pub struct IcemMemory {
    pub mean: Vec<f64>,
    pub elites: Vec<Vec<f64>>,
}

/// One scored action sequence [H × A].
#[derive(Debug, Clone)]
struct Scored {
    actions: Vec<f64>,
    ret: f64,
    reward: f64,
    gain: f64,
}

/// What one iCEM decision found: the fit (its final mean and std, as CEM's, with every
/// iteration), the action to execute (the best trajectory's first), the memory for the next.
pub struct IcemFit {
    pub fit: CemFit,
    pub action: Vec<f64>,
    pub memory: IcemMemory,
}

/// `count` action sequences [count × H × A] around `mean` ± `std`, coloured noise along the
/// horizon (one series per action dimension, from `normals`), clipped to the bounds.
fn draw(
    noise: &ColoredNoise,
    count: usize,
    (mean, std): (&[f64], &[f64]),
    bounds: &ActionBounds,
    streams: &mut DecisionStreams,
    normals: &mut dyn Normals,
) -> Vec<f64> {
    let (h, a) = (noise.len(), bounds.dim());
    let mut z = vec![0.0; count * a * noise.normals_per_series()];
    normals.fill(streams, &mut z);
    // The reference draws coloured series of shape [count, A, H] and transposes them to
    // [count, H, A]; white noise it draws as [count, H, A] directly.
    let series = noise.series(count * a, &z);
    let at = |p: usize, t: usize, k: usize| if noise.is_white() { (p * h + t) * a + k } else { (p * a + k) * h + t };
    let mut out = vec![0.0; count * h * a];
    for p in 0..count {
        for t in 0..h {
            for k in 0..a {
                let j = t * a + k;
                out[p * h * a + j] = clip(series[at(p, t, k)] * std[j] + mean[j], bounds.low[k], bounds.high[k]);
            }
        }
    }
    out
}

/// One iCEM decision from `obs` (docs/design.md §9), from `memory` (the episode's previous
/// decision; `None` at its start). Fresh samples and the shifted elites' new last actions come
/// from `streams.candidates`, in the reference's order.
pub fn fit(
    config: &IcemConfig,
    model: &dyn Dynamics,
    obs: &[f64],
    bounds: &ActionBounds,
    streams: &mut DecisionStreams,
    memory: Option<&IcemMemory>,
) -> Result<IcemFit, PlanError> {
    fit_with_normals(config, model, obs, bounds, streams, memory, &mut CandidateStream)
}

/// [`fit`] with its standard normals from `normals` (tests/icem_oracle.rs injects the reference's).
pub fn fit_with_normals(
    config: &IcemConfig,
    model: &dyn Dynamics,
    obs: &[f64],
    bounds: &ActionBounds,
    streams: &mut DecisionStreams,
    memory: Option<&IcemMemory>,
    normals: &mut dyn Normals,
) -> Result<IcemFit, PlanError> {
    let (cem, settings) = (&config.cem, &config.icem);
    let (h, a) = (cem.horizon, bounds.dim());
    let ha = h * a;
    let noise = ColoredNoise::new(settings.beta, h);
    let initial_std: Vec<f64> = (0..ha).map(|j| (bounds.high[j % a] - bounds.low[j % a]) / 2.0 * settings.init_std).collect();
    let mut mean: Vec<f64> = match memory {
        Some(m) => m.mean.clone(),
        None => (0..ha).map(|j| (bounds.high[j % a] + bounds.low[j % a]) / 2.0).collect(),
    };
    let mut std = initial_std;
    let (mut model_evals, mut nan_returns) = (0u64, 0u64);
    let mut kept: Vec<Scored> = Vec::new();
    let mut elites: Vec<Scored> = Vec::new();
    let mut best: Option<Scored> = None;
    let mut iterations = Vec::with_capacity(cem.iterations);
    for (i, n) in config.populations().into_iter().enumerate() {
        let mut sequences = draw(&noise, n, (&mean, &std), bounds, streams, normals);
        if settings.use_mean_actions && i + 1 == cem.iterations {
            sequences[..ha].copy_from_slice(&mean);
        }
        if let (0, Some(previous)) = (i, memory) {
            // The previous decision's best elites, shifted one step, each with a fresh last action.
            let reused = &previous.elites[..config.kept(previous.elites.len())];
            if !reused.is_empty() {
                let last = draw(&noise, reused.len(), (&mean, &std), bounds, streams, normals);
                for (e, elite) in reused.iter().enumerate() {
                    sequences.extend_from_slice(&elite[a..]);
                    sequences.extend_from_slice(&last[e * ha + (h - 1) * a..(e + 1) * ha]);
                }
            }
        }
        let count = sequences.len() / ha;
        let Scores { mut returns, rewards, gains } = rollout(cem, model, obs, &sequences, h, a, streams)?;
        model_evals += (count * h * model.members()) as u64;
        if crate::faults::nan_returns() {
            returns[0] = f64::NAN;
        }
        for r in returns.iter_mut().filter(|r| r.is_nan()) {
            *r = 0.0;
            nan_returns += 1;
        }
        let mut pool: Vec<Scored> =
            (0..count).map(|c| Scored { actions: sequences[c * ha..(c + 1) * ha].to_vec(), ret: returns[c], reward: rewards[c], gain: gains[c] }).collect();
        // The previous iteration's kept elites join with their stored returns, not simulated again.
        pool.append(&mut kept);
        let mut order: Vec<usize> = (0..pool.len()).collect();
        order.sort_by(|&x, &y| pool[y].ret.total_cmp(&pool[x].ret).then(x.cmp(&y)));
        elites = order[..cem.top_k.min(pool.len())].iter().map(|&c| pool[c].clone()).collect();
        let k = elites.len() as f64;
        for j in 0..ha {
            let fit_mean = elites.iter().map(|e| e.actions[j]).sum::<f64>() / k;
            let fit_std = (elites.iter().map(|e| (e.actions[j] - fit_mean).powi(2)).sum::<f64>() / k).sqrt();
            mean[j] = (1.0 - settings.alpha) * fit_mean + settings.alpha * mean[j];
            std[j] = (1.0 - settings.alpha) * fit_std + settings.alpha * std[j];
        }
        kept = elites[..config.kept(elites.len())].to_vec();
        best = Some(pool[order[0]].clone());
        iterations.push(CemIteration {
            mean: mean.clone(),
            std: std.clone(),
            elite_returns: elites.iter().map(|e| e.ret).collect(),
            elite_rewards: elites.iter().map(|e| e.reward).collect(),
            elite_ev: elites.iter().map(|e| cem.lambda * e.gain).collect(),
        });
    }
    let best = best.expect("at least one iteration");
    let gaussian = SequenceGaussian { horizon: h, action_dim: a, mean: mean.clone(), std };
    // The warm start: the mean shifted one step, its last entry repeated.
    mean.copy_within(a.., 0);
    let fit = CemFit {
        gaussian,
        predicted_return: best.ret,
        predicted_reward: best.reward,
        predicted_ev: cem.lambda * best.gain,
        info_gain: best.gain / h as f64,
        model_evals,
        nan_returns,
        iterations,
    };
    let action = best.actions[..a].to_vec();
    Ok(IcemFit { fit, action, memory: IcemMemory { mean, elites: elites.into_iter().map(|e| e.actions).collect() } })
}

impl WarmStartFit for IcemConfig {
    type Memory = IcemMemory;
    const KIND: &'static str = "icem";
    fn lambda(&self) -> f64 {
        self.cem.lambda
    }
    fn fit(
        &self,
        model: &dyn Dynamics,
        obs: &[f64],
        bounds: &ActionBounds,
        streams: &mut DecisionStreams,
        memory: Option<&IcemMemory>,
    ) -> Result<(CemFit, Vec<f64>, IcemMemory), PlanError> {
        fit(self, model, obs, bounds, streams, memory).map(|out| (out.fit, out.action, out.memory))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plan::info_gain::DeltaNormalizer;

    /// A model whose state never moves and whose reward is −(a₀ − target)² per step, the same
    /// for every member.
    struct Quadratic {
        members: usize,
        target: f64,
    }

    impl Dynamics for Quadratic {
        fn members(&self) -> usize {
            self.members
        }
        fn state_dim(&self) -> usize {
            1
        }
        fn step(&self, _states: &[f32], _actions: &[f32], n: usize) -> Result<(Vec<f32>, Vec<f32>), PlanError> {
            Ok((vec![0.0; self.members * n], vec![0.01; self.members * n]))
        }
        fn reward(&self, _states: &[f32], actions: &[f32], _next: &[f32], n: usize) -> Result<Vec<f32>, PlanError> {
            let a = actions.len() / n;
            Ok((0..self.members * n).map(|i| -((actions[(i % n) * a] as f64 - self.target).powi(2)) as f32).collect())
        }
        fn delta_normalizer(&self) -> DeltaNormalizer {
            DeltaNormalizer::identity(1)
        }
    }

    fn config(beta: f64) -> IcemConfig {
        let cem = CemConfig { horizon: 4, iterations: 4, candidates: 60, top_k: 10, lambda: 0.0, use_mean: true, ..CemConfig::default() };
        IcemConfig { cem, icem: IcemSettings { beta, ..IcemSettings::default() } }
    }

    fn unit(dims: usize) -> ActionBounds {
        ActionBounds { low: vec![-1.0; dims], high: vec![1.0; dims] }
    }

    #[test]
    fn the_population_decays_as_the_reference_floors_it_and_never_below_twice_the_elites() {
        let mut c = config(3.0);
        (c.cem.candidates, c.cem.top_k, c.cem.iterations) = (40, 10, 3);
        assert_eq!(c.populations(), vec![40, 32, 25], "i-cem-blitz: 40, ⌊40/1.25⌋, ⌊32/1.25⌋");
        c.cem.iterations = 6;
        assert_eq!(c.populations(), vec![40, 32, 25, 20, 20, 20], "floored at 2 · 10 elites");
        assert_eq!(c.kept(10), 3);
    }

    #[test]
    fn icem_finds_the_optimum_and_counts_only_what_it_simulates() {
        for beta in [0.0, 0.25, 3.0] {
            let c = config(beta);
            let model = Quadratic { members: 3, target: 0.4 };
            let out = fit(&c, &model, &[0.0], &unit(1), &mut DecisionStreams::new(&["icem-quadratic", &beta.to_string()]), None).unwrap();
            assert!((out.action[0] - 0.4).abs() < 0.1, "β = {beta}: {:?}", out.action);
            // The first decision of an episode: fresh samples only (kept elites are not simulated again).
            let fresh: usize = c.populations().iter().sum();
            assert_eq!(out.fit.model_evals, (fresh * 4 * 3) as u64, "β = {beta}");
            assert_eq!(out.fit.iterations.len(), 4);
            // The best return never falls across iterations: the kept elites carry it.
            let bests: Vec<f64> = out.fit.iterations.iter().map(|it| it.elite_returns[0]).collect();
            assert!(bests.windows(2).all(|w| w[1] >= w[0]), "β = {beta}: {bests:?}");
        }
    }

    #[test]
    fn the_memory_is_the_mean_shifted_with_its_last_entry_repeated_and_the_next_decision_starts_from_it() {
        let c = config(0.25);
        let model = Quadratic { members: 2, target: -0.3 };
        let bounds = unit(2);
        let first = fit(&c, &model, &[0.0], &bounds, &mut DecisionStreams::new(&["icem-memory", "0"]), None).unwrap();
        let (mean, a) = (&first.fit.gaussian.mean, 2);
        assert_eq!(&first.memory.mean[..3 * a], &mean[a..]);
        assert_eq!(&first.memory.mean[3 * a..], &mean[3 * a..], "the last step repeated");
        assert_eq!(first.memory.elites.len(), 10);
        let second = fit(&c, &model, &[0.0], &bounds, &mut DecisionStreams::new(&["icem-memory", "1"]), Some(&first.memory)).unwrap();
        let fresh: usize = c.populations().iter().sum();
        assert_eq!(second.fit.model_evals, ((fresh + 3) * 4 * 2) as u64, "the three shifted elites are simulated");
        let again = fit(&c, &model, &[0.0], &bounds, &mut DecisionStreams::new(&["icem-memory", "1"]), Some(&first.memory)).unwrap();
        assert_eq!((second.action.clone(), second.memory.clone()), (again.action, again.memory), "a decision is a function of its memory and streams");
        let cold = fit(&c, &model, &[0.0], &bounds, &mut DecisionStreams::new(&["icem-memory", "1"]), None).unwrap();
        assert_ne!(second.fit.iterations[0].mean, cold.fit.iterations[0].mean, "the warm start moves the first refit");
    }

    #[test]
    fn every_sample_is_clipped_so_an_optimum_beyond_the_bound_is_met_at_it() {
        let model = Quadratic { members: 2, target: 3.0 };
        let out = fit(&config(3.0), &model, &[0.0], &unit(1), &mut DecisionStreams::new(&["icem-clip"]), None).unwrap();
        assert_eq!(out.action, vec![1.0]);
        assert!(out.fit.iterations.iter().all(|it| it.mean.iter().all(|m| (-1.0..=1.0).contains(m))));
    }

    #[test]
    fn settings_out_of_range_are_refused_by_name() {
        let key = |c: IcemConfig| Settings::validate(&c).unwrap_err().key;
        let mut c = config(3.0);
        c.cem.top_k = 31;
        assert_eq!(key(c), "cem.top_k");
        let mut c = config(3.0);
        c.cem.horizon = 1;
        assert_eq!(key(c), "cem.horizon");
        assert!(Settings::validate(&IcemConfig { cem: CemConfig { horizon: 1, ..config(0.0).cem }, ..config(0.0) }).is_ok(), "white noise needs no spectrum");
        for (field, c) in [
            ("icem.decay", IcemSettings { decay: 0.9, ..IcemSettings::default() }),
            ("icem.keep_fraction", IcemSettings { keep_fraction: 1.5, ..IcemSettings::default() }),
            ("icem.alpha", IcemSettings { alpha: 1.0, ..IcemSettings::default() }),
            ("icem.init_std", IcemSettings { init_std: 0.0, ..IcemSettings::default() }),
            ("icem.beta", IcemSettings { beta: -1.0, ..IcemSettings::default() }),
        ] {
            assert_eq!(key(IcemConfig { icem: c, ..config(3.0) }), field);
        }
    }
}
