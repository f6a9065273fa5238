//! Projected wall time of a manifest, from the benchmark figures in `results/bench/` (what
//! `mcts-cem estimate` and `make replicate` print before a run starts).
//!
//! Each planned decision costs its FLOPs (the ensemble and reward-model matmuls of every member
//! evaluation) at the rate `make bench` sustained for that environment's configuration and that
//! kind of work (a CEM fit, or tree search); each training costs `epochs` passes over the
//! buffer at the rate of the benchmarked training epoch at that configuration. Tree search is
//! counted as if every rollout ran the whole horizon, and every episode its full length, so the
//! estimate leans high. Trials are packed onto the threads longest first, each trial slowed by
//! sharing the cores with the others.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use super::TrialConfig;
use crate::model::{Architecture, ModelConfig};

/// FLOPs of one member evaluation: the ensemble member's matmuls (in → H → H → H → 2·out) and,
/// with a learned reward, the reward model's (in → H → H → 1).
pub fn flops_per_eval(state: usize, action: usize, hidden: usize, learned_reward: bool) -> f64 {
    let ensemble = Architecture::ensemble_member(state + action, hidden, state).flops_per_row();
    let reward = if learned_reward { Architecture::reward_model(state + action, hidden).flops_per_row() } else { 0.0 };
    ensemble + reward
}

/// FLOPs of one training epoch on `n` transitions: every member sees every transition once,
/// and the reward model every (member, transition) pair; backward ≈ 2 × forward.
pub fn epoch_flops(n: usize, state: usize, action: usize, model: &ModelConfig) -> f64 {
    let learned = model.reward == crate::model::RewardSource::Learned;
    3.0 * (n * model.ensemble_size) as f64 * flops_per_eval(state, action, model.hidden, learned)
}

/// Why a projection cannot be made: the benchmark figures are missing or unreadable.
#[derive(Debug, thiserror::Error)]
pub enum EstimateError {
    #[error("{}: {source} (run `make bench` first)", path.display())]
    Missing { path: PathBuf, source: std::io::Error },
    #[error("{}: {why}", path.display())]
    Unreadable { path: PathBuf, why: String },
    #[error("no benchmark figure for {work} at the {config} configuration (rerun `make bench`)")]
    NoFigure { work: String, config: String },
}

/// Sustained GFLOP/s by (benchmark configuration, work): `"cem"` fits, `"tree"` search,
/// `"training"` epochs.
#[derive(Debug, Clone, Default)]
pub struct Rates(BTreeMap<(String, String), f64>);

impl Rates {
    /// From `dir`/plan.json (the `cem` rows for fits, the `mcts-random` rows for tree search)
    /// and `dir`/model.json (the `training epoch` kernels).
    pub fn load(dir: &Path) -> Result<Self, EstimateError> {
        let read = |name: &str| -> Result<Vec<serde_json::Value>, EstimateError> {
            let path = dir.join(name);
            let text = std::fs::read_to_string(&path).map_err(|source| EstimateError::Missing { path: path.clone(), source })?;
            let value: serde_json::Value = serde_json::from_str(&text).map_err(|e| EstimateError::Unreadable { path: path.clone(), why: e.to_string() })?;
            let why = "expected a JSON array of rows (rerun `make bench`)".to_string();
            value.as_array().cloned().ok_or(EstimateError::Unreadable { path, why })
        };
        let mut rates = BTreeMap::new();
        let field = |row: &serde_json::Value, key: &str| row.get(key).and_then(|v| v.as_str()).unwrap_or_default().to_string();
        for row in read("plan.json")? {
            let work = match field(&row, "planner").as_str() {
                "cem" => "cem",
                "mcts-random" => "tree",
                _ => continue,
            };
            if let Some(rate) = row.get("gflops_sustained").and_then(|v| v.as_f64()) {
                rates.insert((field(&row, "config"), work.to_string()), rate);
            }
        }
        for row in read("model.json")? {
            if field(&row, "kernel") == "training epoch" {
                if let Some(rate) = row.get("gflops_sustained").and_then(|v| v.as_f64()) {
                    rates.insert((field(&row, "config"), "training".to_string()), rate);
                }
            }
        }
        Ok(Self(rates))
    }

    fn seconds(&self, config: &str, work: &str, flops: f64) -> Result<f64, EstimateError> {
        if flops == 0.0 {
            return Ok(0.0);
        }
        let rate = self
            .0
            .get(&(config.to_string(), work.to_string()))
            .ok_or_else(|| EstimateError::NoFigure { work: work.to_string(), config: config.to_string() })?;
        Ok(flops / (rate * 1e9))
    }
}

/// Projected seconds of one trial from episode `from_episode` (0: from scratch) to its end.
/// `state`, `action`: the environment's sizes.
pub fn trial_seconds(trial: &TrialConfig, from_episode: usize, state: usize, action: usize, rates: &Rates) -> Result<f64, EstimateError> {
    let Some(model) = &trial.model else { return Ok(0.0) };
    if !trial.planner.needs_model() {
        return Ok(0.0);
    }
    let config = trial.env.settings().bench_config();
    let e = model.ensemble_size;
    let per_eval = flops_per_eval(state, action, model.hidden, model.reward == crate::model::RewardSource::Learned);
    let mut decision = 0.0;
    for (work, flops) in trial.planner.settings().decision_flops(e, per_eval) {
        decision += rates.seconds(config, work, flops)?;
    }
    let decisions = trial.env.episode_steps().div_ceil(trial.env.action_repeat());
    let mut seconds = 0.0;
    for episode in trial.seed_episodes.max(from_episode).min(trial.episodes())..trial.episodes() {
        let buffer = episode * decisions;
        seconds += rates.seconds(config, "training", model.epochs as f64 * epoch_flops(buffer, state, action, model))?;
        seconds += decisions as f64 * decision;
    }
    Ok(seconds)
}

/// The projection of one manifest: the trials left to run, by (env, planner label).
#[derive(Debug, Clone, Default)]
pub struct Projection {
    /// `env / planner`, trials left, projected seconds of the longest of them.
    pub groups: Vec<(String, usize, f64)>,
    /// Projected seconds of every trial left, in manifest order.
    pub trials: Vec<f64>,
}

/// Project `manifest` from scratch (`results` = `None`), or against what `results` already
/// holds (finished episodes are not counted).
pub fn project(manifest: &super::Manifest, results: Option<&Path>, rates: &Rates) -> Result<Projection, crate::error::InputError> {
    use super::{plan_trials, RunOptions, TrialStatus};
    let trials: Vec<(TrialConfig, usize)> = match results {
        None => manifest.trials()?.into_iter().map(|t| (t, 0)).collect(),
        Some(results) => {
            let opts = RunOptions { results: results.to_path_buf(), threads: 1, only: Vec::new(), shard: None, replace_stale: false, allow_code_change: true };
            plan_trials(manifest, &opts)?
                .into_iter()
                .filter_map(|p| match p.status {
                    TrialStatus::Done => None,
                    TrialStatus::Partial { episodes_done, .. } => Some((p.config, episodes_done)),
                    _ => Some((p.config, 0)),
                })
                .collect()
        }
    };
    let mut projection = Projection::default();
    for (trial, from) in trials {
        let env = trial.env.build();
        let seconds =
            trial_seconds(&trial, from, env.observation_size(), env.action_bounds().dim(), rates).map_err(|e| crate::error::InputError::new(e.to_string()))?;
        projection.trials.push(seconds);
        let key = format!("{} / {}", trial.env.name(), trial.planner_label);
        match projection.groups.iter_mut().find(|g| g.0 == key) {
            Some(g) => {
                g.1 += 1;
                g.2 = g.2.max(seconds);
            }
            None => projection.groups.push((key, 1, seconds)),
        }
    }
    Ok(projection)
}

/// Wall time of trials that take `trial_seconds` each with the whole machine (`cores` cores,
/// as `make bench` measures them) when `threads` of them run at once: each then has
/// cores / threads of the cores, so takes `threads` times as long (when `threads` ≤ `cores`),
/// and they are packed longest first.
pub fn wall_seconds(trial_seconds: &[f64], threads: usize, cores: usize) -> f64 {
    let slowdown = threads.clamp(1, cores.max(1)) as f64;
    let stretched: Vec<f64> = trial_seconds.iter().map(|s| s * slowdown).collect();
    makespan(&stretched, threads)
}

/// Wall time of running trials of these durations on `threads` workers, longest first, each
/// to the least-loaded worker.
pub fn makespan(seconds: &[f64], threads: usize) -> f64 {
    let mut sorted = seconds.to_vec();
    sorted.sort_by(|a, b| b.total_cmp(a));
    let mut load = vec![0.0f64; threads.max(1)];
    for s in sorted {
        let least = load.iter_mut().min_by(|a, b| a.total_cmp(b)).expect("one worker");
        *least += s;
    }
    load.into_iter().fold(0.0, f64::max)
}

/// "3.2 h", "14 min", "2.1 days".
pub fn human(seconds: f64) -> String {
    match seconds {
        s if s < 1.0 => "under a second".to_string(),
        s if s < 120.0 => format!("{s:.0} s"),
        s if s < 2.0 * 3600.0 => format!("{:.0} min", s / 60.0),
        s if s < 3.0 * 86400.0 => format!("{:.1} h", s / 3600.0),
        s => format!("{:.1} days", s / 86400.0),
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_cost_model_counts_the_networks_own_layers_and_names_a_configuration_without_rates() {
        // Mountain Car's sizes: in = 3, H = 200, out = 2: 2·(3·200 + 200² + 200² + 200·4) and
        // the reward model's 2·(3·200 + 200² + 200).
        assert_eq!(flops_per_eval(2, 1, 200, true), 2.0 * (600.0 + 40_000.0 * 2.0 + 800.0) + 2.0 * (600.0 + 40_000.0 + 200.0));
        // Each environment names the benchmark configuration that stands for it; rates missing
        // for one are an error naming it, never a silent stand-in.
        #[cfg(feature = "mujoco")]
        {
            let flip = crate::env::EnvConfig::from_table("halfcheetah-flip", toml::Table::new()).unwrap();
            assert_eq!(flip.settings().bench_config(), "halfcheetah");
        }
        assert!(Rates::default().seconds("halfcheetah", "cem", 1.0).unwrap_err().to_string().contains("halfcheetah"));
    }

    use super::*;

    #[test]
    fn trials_are_packed_longest_first_onto_the_least_loaded_thread() {
        assert_eq!(makespan(&[3.0, 3.0, 2.0, 2.0, 2.0], 2), 7.0);
        assert_eq!(makespan(&[5.0, 1.0, 1.0], 2), 5.0);
        assert_eq!(makespan(&[], 2), 0.0);
        assert_eq!(makespan(&[1.0, 2.0], 1), 3.0);
        // Two trials at once on two cores: each has one core, so takes twice its bench time.
        assert_eq!(wall_seconds(&[1.0, 1.0], 2, 2), 2.0);
        assert_eq!(wall_seconds(&[1.0, 1.0], 1, 2), 2.0);
        assert_eq!(wall_seconds(&[3.0, 1.0], 2, 2), 6.0);
    }

    #[test]
    fn a_trial_costs_its_trainings_and_decisions_at_the_benchmarked_rates() {
        let manifest = crate::experiment::Manifest::parse(
            std::path::Path::new("t.toml"),
            "name = \"t\"\nseeds = 1\nplanned_episodes = 2\nseed_episodes = 1\n[[envs]]\nname = \"pendulum\"\nepisode_steps = 10\naction_repeat = 2\n\
             [model]\nensemble_size = 2\nhidden = 4\nepochs = 3\n[[planners]]\nkind = \"cem\"\nhorizon = 2\niterations = 1\ncandidates = 5\ntop_k = 1\nlambda = 0.0\n",
        )
        .unwrap();
        let trial = &manifest.trials().unwrap()[0];
        let mut rates = BTreeMap::new();
        rates.insert(("pendulum".to_string(), "cem".to_string()), 1.0);
        rates.insert(("pendulum".to_string(), "training".to_string()), 2.0);
        let rates = Rates(rates);
        let per_eval = flops_per_eval(3, 1, 4, true);
        // 5 decisions an episode; episodes 1 and 2 are planned, after training on 5 and 10
        // transitions; a decision is 1 × 5 × 2 × 2 member evaluations.
        let decision = 20.0 * per_eval / 1e9;
        let model = trial.model.as_ref().unwrap();
        let training = 3.0 * (epoch_flops(5, 3, 1, model) + epoch_flops(10, 3, 1, model)) / 2e9;
        let expected = 10.0 * decision + training;
        let got = trial_seconds(trial, 0, 3, 1, &rates).unwrap();
        assert!((got - expected).abs() < 1e-15, "{got} vs {expected}");
        // Resuming after episode 2: only the last episode is left.
        let rest = trial_seconds(trial, 2, 3, 1, &rates).unwrap();
        assert!((rest - (5.0 * decision + 3.0 * epoch_flops(10, 3, 1, model) / 2e9)).abs() < 1e-15);
        assert!(trial_seconds(trial, 0, 3, 1, &Rates::default()).unwrap_err().to_string().contains("make bench"));
    }
}
