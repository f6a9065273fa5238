//! Running one trial from wherever its files say it stands to its last episode.
//!
//! After every episode the checkpoint is written first, then the results files rendered
//! from it and the provenance's episode count, so a kill at any point loses at most the
//! episode in flight, and a resumed trial ends byte-identical to one that was never interrupted.

use std::path::Path;
use std::time::Instant;

use sha2::{Digest, Sha256};

use super::atomic::write_atomic;
use super::checkpoint::{CodeChange, TrialState};
use super::episode::run_episode;
use super::error::TrialError;
use super::provenance::{cpu_features, git_commit, git_dirty, kernels, Git, Machine, Provenance, TrialStatusTag};
use super::records::{episodes_csv, timing_csv, EpisodeRecord, Phase, TimingRecord};
use super::registration::Registration;
use super::store::{trial_status, TrialPaths, TrialStatus};
use super::trajectory::{trajectory_csv, EpisodeTrajectory};
use super::trial::TrialConfig;
use crate::env::TrueReward;
use crate::model::RewardInput;
use crate::model::RewardSource;
use crate::model::{train, LearnedModel};
use crate::plan::{DecisionStreams, Dynamics, Planner, RandomPlanner, RewardOnNextState, WithTrueReward};
use crate::rng::stream;

/// `f` on the model a planner plans through: the learned `model`, scored with the environment's
/// own reward (`[model] reward = "true"`) and on the predicted next state (`reward_input =
/// "next-state"`) where the trial's manifest asks.
pub fn planning_model<T>(trial: &TrialConfig, model: &LearnedModel, true_reward: &TrueReward, f: impl FnOnce(&dyn Dynamics) -> T) -> T {
    let config = trial.model.as_ref();
    let with_true_reward = WithTrueReward { model, reward: true_reward };
    let learned: &dyn Dynamics = match config {
        Some(c) if c.reward == RewardSource::True => &with_true_reward,
        _ => model,
    };
    match config {
        Some(c) if c.reward_input == RewardInput::NextState => f(&RewardOnNextState(learned)),
        _ => f(learned),
    }
}

/// What a trial needs from the run around it.
pub struct TrialContext<'a> {
    pub results: &'a Path,
    pub manifest_file: &'a Path,
    pub threads: usize,
    /// Called after each finished episode with (trial id, episode, return).
    pub on_episode: &'a (dyn Fn(&str, usize, f64) + Sync),
}

/// The streams of one episode and of its decisions (docs/design.md §5). Env resets and
/// seed-episode decisions are keyed on (seed, environment) only — common random numbers, so
/// every planner of a seed meets the same initial states and the same seed data; the model's
/// initialisation and minibatches and a planned decision's streams on (environment, planner
/// label without its sweep suffix, seed) and the episode (and step) — so the variants of one
/// swept planner share them too, and an ablation changes only the draws its value touches.
pub struct EpisodeStreams;

impl EpisodeStreams {
    pub fn reset(trial: &TrialConfig, episode: usize) -> rand_chacha::ChaCha8Rng {
        stream(&["env-reset", trial.env.name(), &trial.seed.to_string(), &episode.to_string()])
    }

    /// The streams of the decision at agent step `step` of `episode`.
    pub fn decision(trial: &TrialConfig, phase: Phase, episode: usize, step: usize) -> DecisionStreams {
        let (seed, episode, step) = (trial.seed.to_string(), episode.to_string(), step.to_string());
        match phase {
            Phase::Seed => DecisionStreams::new(&["seed-episode", trial.env.name(), &seed, &episode, &step]),
            Phase::Plan => DecisionStreams::new(&["planned", trial.env.name(), trial.stream_label(), &seed, &episode, &step]),
        }
    }

    /// The model's initial weights before `episode`.
    pub fn model_init(trial: &TrialConfig, episode: usize) -> rand_chacha::ChaCha8Rng {
        Self::keyed("model-init", trial, episode)
    }

    /// The training minibatch order before `episode`.
    pub fn minibatches(trial: &TrialConfig, episode: usize) -> rand_chacha::ChaCha8Rng {
        Self::keyed("minibatches", trial, episode)
    }

    fn keyed(purpose: &str, trial: &TrialConfig, episode: usize) -> rand_chacha::ChaCha8Rng {
        let seed = trial.seed.to_string();
        stream(&[purpose, trial.env.name(), trial.stream_label(), &seed, &episode.to_string()])
    }
}

/// How a trial's run ended, when it did not fail.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TrialEnd {
    Complete,
    /// Stopped by Ctrl-C or SIGTERM: the episode in flight abandoned, every finished one in the
    /// checkpoint, the provenance still `running`; rerunning resumes it.
    Interrupted,
}

/// Run (or resume) `trial` to completion. The error is a message for the run's summary.
pub fn run_trial(trial: &TrialConfig, ctx: &TrialContext) -> Result<TrialEnd, TrialError> {
    let paths = TrialPaths::new(ctx.results, trial);
    let hash = trial.hash();
    let commit = git_commit();
    std::fs::create_dir_all(&paths.dir).map_err(|source| TrialError::CreateDir { path: paths.dir.clone(), source })?;
    paths.remove_leftovers(false).map_err(TrialError::io(&paths.dir))?;

    let mut state = match trial_status(&paths, &hash) {
        TrialStatus::Done => return Ok(TrialEnd::Complete),
        TrialStatus::Partial { .. } => {
            let mut state = TrialState::load(&paths.checkpoint)?;
            state.resumed_at.push(state.episodes_done());
            state.machines.push(Machine::this(state.episodes_done()));
            let kernels_before = state.machines.iter().rev().nth(1).map(|m| m.kernels.clone());
            if state.git_commit != commit || kernels_before.as_deref() != Some(kernels()) {
                // The runner refused this already unless the user allowed it.
                state.code_changes.push(CodeChange { at_episode: state.episodes_done(), from_commit: state.git_commit.clone(), to_commit: commit.clone() });
                state.git_commit = commit.clone();
            }
            state
        }
        TrialStatus::Corrupt { path, why } => {
            eprintln!("warning: {}: {why}; redoing trial {} from its first episode", path.display(), trial.id());
            TrialState::new(hash.clone(), commit.clone())
        }
        // The runner refuses to start with such a trial (`runner::preflight`); never redone.
        TrialStatus::Unreadable { path, why } => return Err(TrialError::Unreadable { path, why }),
        TrialStatus::New | TrialStatus::Stale { .. } => TrialState::new(hash.clone(), commit.clone()),
    };
    if state.records.is_empty() {
        state.registration = Some(Registration::now(ctx.manifest_file));
    }

    let provenance = |status: TrialStatusTag, state: &TrialState, failure: Option<String>| Provenance {
        results_sha256: (status == TrialStatusTag::Complete).then(|| super::trial::hex(&Sha256::digest(episodes_csv(&state.records).as_bytes()))),
        trajectory_sha256: (status == TrialStatusTag::Complete).then(|| super::trial::hex(&Sha256::digest(trajectory_csv(&state.trajectories).as_bytes()))),
        trial: trial.id(),
        status,
        episodes_done: state.episodes_done(),
        config_hash: hash.clone(),
        config: trial.clone(),
        manifest_file: ctx.manifest_file.display().to_string(),
        git: Git { commit: commit.clone(), dirty: git_dirty() },
        crate_version: env!("CARGO_PKG_VERSION").to_string(),
        cpu_features: cpu_features(),
        kernels: kernels().to_string(),
        machines: state.machines.clone(),
        threads: ctx.threads,
        kernel_threads: candle_core::utils::get_num_threads(),
        resumed_at: state.resumed_at.clone(),
        code_changes: state.code_changes.clone(),
        failure,
        registration: state.registration.clone(),
    };
    let write_provenance = |p: &Provenance| {
        let json = serde_json::to_string_pretty(p).expect("provenance serializes") + "\n";
        write_atomic(&paths.provenance, json.as_bytes()).map_err(TrialError::io(&paths.provenance))
    };
    write_provenance(&provenance(TrialStatusTag::Running, &state, None))?;

    // Each finished episode brings the provenance's `episodes_done` up to date as well.
    let result = run_episodes(trial, &paths, &mut state, ctx, &|state| write_provenance(&provenance(TrialStatusTag::Running, state, None)));
    match result {
        Ok(()) => {
            write_provenance(&provenance(TrialStatusTag::Complete, &state, None))?;
            std::fs::remove_file(&paths.checkpoint).map_err(TrialError::io(&paths.checkpoint))?;
            Ok(TrialEnd::Complete)
        }
        Err(_) if crate::interrupt::requested() => {
            // Best effort, like a failure's: the finished episodes are checkpointed either way.
            let _ = write_provenance(&provenance(TrialStatusTag::Interrupted, &state, None));
            Ok(TrialEnd::Interrupted)
        }
        Err(why) => {
            // Best effort: the failure itself may be that nothing can be written.
            let _ = write_provenance(&provenance(TrialStatusTag::Failed, &state, Some(why.to_string())));
            Err(why)
        }
    }
}

fn run_episodes(
    trial: &TrialConfig,
    paths: &TrialPaths,
    state: &mut TrialState,
    ctx: &TrialContext,
    after_episode: &dyn Fn(&TrialState) -> Result<(), TrialError>,
) -> Result<(), TrialError> {
    let mut env = trial.env.build_agent_env();
    let seed_policy = RandomPlanner::new(env.action_bounds().clone());
    let planner = trial.planner.build(env.action_bounds());
    let true_reward = trial.env.true_reward();
    let write = |path: &Path, text: String| write_atomic(path, text.as_bytes()).map_err(TrialError::io(path));

    for episode in state.episodes_done()..trial.episodes() {
        if crate::interrupt::requested() {
            return Err(TrialError::Interrupted);
        }
        let started = Instant::now();
        let phase = if episode < trial.seed_episodes { Phase::Seed } else { Phase::Plan };
        // Tschantz's protocol: a fresh model, trained on everything so far, before every
        // planned episode (none before the first data).
        let trained = match (&trial.model, phase) {
            (Some(config), Phase::Plan) if !state.buffer.is_empty() => {
                let t = Instant::now();
                let (mut init, mut batches) = (EpisodeStreams::model_init(trial, episode), EpisodeStreams::minibatches(trial, episode));
                let (model, report) = train(&state.buffer, config, &mut init, &mut batches).map_err(|source| TrialError::Train { episode, source })?;
                Some((model, report, t.elapsed().as_secs_f64()))
            }
            _ => None,
        };
        let mut reset_rng = EpisodeStreams::reset(trial, episode);
        let policy: &dyn Planner = match phase {
            Phase::Seed => &seed_policy,
            Phase::Plan => planner.as_ref(),
        };
        let streams = |step: usize| EpisodeStreams::decision(trial, phase, episode, step);
        let first_new = state.buffer.len();
        if phase == Phase::Plan && trial.planner.needs_model() && trained.is_none() {
            return Err(TrialError::NeedsModel { episode, planner: trial.planner.kind() });
        }
        let buffer = &mut state.buffer;
        let outcome = match &trained {
            Some((m, _, _)) => planning_model(trial, m, &true_reward, |model| run_episode(&mut env, policy, Some(model), &mut reset_rng, &streams, buffer)),
            None => run_episode(&mut env, policy, None, &mut reset_rng, &streams, buffer),
        }
        .map_err(|source| TrialError::Episode { episode, source })?;
        if !outcome.ret.is_finite() {
            return Err(TrialError::NotFinite { episode, what: "return", value: outcome.ret });
        }
        let model_error = match &trained {
            Some((model, _, _)) => {
                let error = model.one_step_error(&state.buffer.transitions()[first_new..]).map_err(|source| TrialError::Model { episode, source })?;
                if !error.is_finite() {
                    return Err(TrialError::NotFinite { episode, what: "the model's one-step error", value: error });
                }
                Some(error)
            }
            None => None,
        };
        // Planned episodes only: a lucky random seed episode is no planner's best.
        let best_before = state.records.last().and_then(|r| r.running_max);
        let running_max = (phase == Phase::Plan).then(|| best_before.map_or(outcome.ret, |b| b.max(outcome.ret)));
        state.records.push(EpisodeRecord {
            episode,
            phase,
            ret: outcome.ret,
            steps: outcome.raw_steps,
            running_max,
            reached_goal: outcome.reached_goal,
            train_nll: trained.as_ref().map(|(_, r, _)| r.final_nll),
            reward_mse: trained.as_ref().and_then(|(_, r, _)| r.final_reward_mse),
            model_error,
            planner: outcome.planner.clone(),
        });
        state.trajectories.push(EpisodeTrajectory { episode, phase, steps: outcome.trajectory.clone() });
        state.timings.push(TimingRecord {
            episode,
            episode_seconds: started.elapsed().as_secs_f64(),
            plan_seconds: if phase == Phase::Seed { 0.0 } else { outcome.plan_seconds },
            train_seconds: trained.as_ref().map_or(0.0, |(_, _, seconds)| *seconds),
        });

        state.save(&paths.checkpoint).map_err(TrialError::io(&paths.checkpoint))?;
        crate::faults::after_checkpoint();
        write(&paths.episodes, episodes_csv(&state.records))?;
        write(&paths.timing, timing_csv(&state.timings))?;
        write(&paths.trajectory, trajectory_csv(&state.trajectories))?;
        after_episode(state)?;
        (ctx.on_episode)(&trial.id(), episode, outcome.ret);
        if outcome.planner.nan_returns > 0 {
            return Err(TrialError::NanReturns { episode, count: outcome.planner.nan_returns });
        }
    }
    // A run killed after its last checkpoint but before the CSVs: render them again.
    write(&paths.episodes, episodes_csv(&state.records))?;
    write(&paths.trajectory, trajectory_csv(&state.trajectories))?;
    write(&paths.timing, timing_csv(&state.timings))
}
