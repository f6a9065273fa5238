//! `mcts-cem explain`: one decision of a finished trial, re-run and laid open. The replay buffer
//! before the episode is rebuilt from the trial's trajectory file, the model retrained from it
//! with the episode's own streams (deterministic), and the planner run on the recorded
//! observation with the decision's own streams — so the action must come out equal, bit for bit,
//! to the recorded one (a reproducibility check). A planner with memory (iCEM's warm start) has
//! the episode's earlier decisions replayed first, each action checked, their memory carried. What the planner computed on the way (the CEM
//! iterations, the search tree) comes back as JSON, which `analysis::explain_figure` draws.

use std::path::{Path, PathBuf};

use serde_json::{json, Value};

use super::records::Phase;
use super::trajectory::{parse_trajectory, rebuild_buffer};
use super::trial_run::{planning_model, EpisodeStreams};
use super::Provenance;
use crate::error::InputError;
use crate::model::train;
use crate::plan::{Decision, Tree, ROOT};

/// A re-run decision, its recorded action, and everything the planner saw and computed.
pub struct Explained {
    pub json: Value,
    pub matches: bool,
    pub recorded: Vec<f64>,
    pub action: Vec<f64>,
    /// For a planner with memory: the first of the episode's earlier decisions whose replay
    /// did not give its recorded action (then `matches` is false).
    pub earlier_mismatch: Option<EarlierMismatch>,
}

/// An earlier decision of the episode, replayed, that chose another action than recorded.
pub struct EarlierMismatch {
    pub step: usize,
    pub action: Vec<f64>,
    pub recorded: Vec<f64>,
}

/// Re-run decision `step` of planned episode `episode` of the trial whose provenance is
/// `seed_json` (its `trajectory-<k>.csv` beside it).
pub fn explain(seed_json: &Path, episode: usize, step: usize) -> Result<Explained, InputError> {
    let file = |p: &Path| p.display().to_string();
    let bad = |p: &Path, why: String| InputError::new(format!("{}: {why}", file(p)));
    let text = std::fs::read_to_string(seed_json).map_err(|e| bad(seed_json, e.to_string()))?;
    let provenance: Provenance = serde_json::from_str(&text).map_err(|e| bad(seed_json, format!("not a trial's seed-<k>.json: {e}")))?;
    let trial = provenance.config;
    let trajectory = trajectory_path(seed_json).ok_or_else(|| bad(seed_json, "expected a trial's seed-<k>.json".into()))?;
    let text = std::fs::read_to_string(&trajectory).map_err(|e| bad(&trajectory, e.to_string()))?;
    let episodes = parse_trajectory(&text).map_err(|e| bad(&trajectory, e.to_string()))?;
    let recorded = episodes.iter().find(|e| e.episode == episode).ok_or_else(|| bad(&trajectory, format!("no episode {episode}")))?;
    if recorded.phase != Phase::Plan {
        return Err(bad(&trajectory, format!("episode {episode} is a seed episode (random actions): choose a planned one")));
    }
    let row = recorded.steps.get(step).filter(|r| r.action.is_some()).ok_or_else(|| {
        let decisions = recorded.steps.iter().filter(|r| r.action.is_some()).count();
        let range = if decisions == 0 { "none".to_string() } else { format!("steps 0 to {}", decisions - 1) };
        bad(&trajectory, format!("episode {episode} has {decisions} decisions ({range}); there is no step {step}"))
    })?;
    let model_config = trial.model.as_ref().ok_or_else(|| bad(seed_json, "the trial has no [model]: nothing to explain".into()))?;

    let buffer = rebuild_buffer(&episodes, episode);
    let (mut init, mut batches) = (EpisodeStreams::model_init(&trial, episode), EpisodeStreams::minibatches(&trial, episode));
    let (model, _) = train(&buffer, model_config, &mut init, &mut batches).map_err(|e| bad(seed_json, format!("retraining before episode {episode}: {e}")))?;
    let env = trial.env.build_agent_env();
    let bounds = env.action_bounds().clone();
    let planner = trial.planner.build(&bounds);
    let true_reward = trial.env.true_reward();
    // A planner with memory: decisions 0 … step − 1 replayed first from the recorded
    // observations, each action checked bit for bit, their memory carried to the decision.
    let same = |a: &[f64], b: &[f64]| a.iter().map(|x| x.to_bits()).eq(b.iter().map(|x| x.to_bits()));
    let (decision, earlier_mismatch) = planning_model(&trial, &model, &true_reward, |m| {
        let (mut memory, mut mismatch) = (None, None);
        let first = if planner.remembers() { 0 } else { step };
        for (i, earlier) in recorded.steps.iter().enumerate().take(step + 1).skip(first) {
            let mut streams = EpisodeStreams::decision(&trial, Phase::Plan, episode, i);
            let (decision, next) = planner.plan_with_memory(&earlier.obs, Some(m), &mut streams, memory.take()).map_err(|e| format!("decision {i}: {e}"))?;
            if i == step {
                return Ok((decision, mismatch));
            }
            let recorded = earlier.action.clone().unwrap_or_default();
            if mismatch.is_none() && !same(&decision.action, &recorded) {
                mismatch = Some(EarlierMismatch { step: i, action: decision.action.clone(), recorded });
            }
            memory = next;
        }
        unreachable!("the loop returns at decision {step}")
    })
    .map_err(|e: String| bad(seed_json, format!("episode {episode}, decision {step}: {e}")))?;
    let recorded_action = row.action.clone().expect("filtered above");
    let matches = earlier_mismatch.is_none() && same(&decision.action, &recorded_action);
    let mut json = describe(&decision, &trial.id(), trial.planner.kind(), episode, step, &row.obs, &recorded_action, matches, &bounds.low, &bounds.high);
    // Which manifest's trial: two manifests can run the same env, planner and seed.
    if let Some(results) = results_name(seed_json) {
        json["results"] = results.into();
    }
    // A tree whose root is fitted by another planner (MCTS-iCEM) says which, for the figures.
    if let Some(fit) = serde_json::to_value(&trial.planner).ok().and_then(|v| v.get("root_fit").cloned()) {
        json["root_fit"] = fit;
    }
    Ok(Explained { json, matches, recorded: recorded_action, action: decision.action, earlier_mismatch })
}

/// The name of the results directory a trial's `seed-<k>.json` lies in,
/// `<results>/<env>/<planner>/seed-<k>.json` (the manifest's name, as `report/` names it).
fn results_name(seed_json: &Path) -> Option<String> {
    let dir = std::fs::canonicalize(seed_json).ok()?.parent()?.parent()?.parent()?.to_path_buf();
    dir.file_name()?.to_str().map(str::to_string)
}

/// `seed-<k>.json` → `trajectory-<k>.csv` beside it.
fn trajectory_path(seed_json: &Path) -> Option<PathBuf> {
    let k = seed_json.file_name()?.to_str()?.strip_prefix("seed-")?.strip_suffix(".json")?;
    Some(seed_json.with_file_name(format!("trajectory-{k}.csv")))
}

/// The JSON of a re-run decision (what `explain --json` writes and the figures draw).
#[allow(clippy::too_many_arguments)]
fn describe(
    decision: &Decision,
    trial: &str,
    kind: &str,
    episode: usize,
    step: usize,
    obs: &[f64],
    recorded: &[f64],
    matches: bool,
    low: &[f64],
    high: &[f64],
) -> Value {
    let s = &decision.stats;
    let mut out = json!({
        "trial": trial,
        "planner": kind,
        "episode": episode,
        "step": step,
        "observation": obs,
        "recorded_action": recorded,
        "action": decision.action,
        "matches": matches,
        "action_bounds": {"low": low, "high": high},
        "predicted": {"return": s.predicted_return, "reward": s.predicted_reward, "lambda_ev": s.predicted_ev, "info_gain_per_step": s.info_gain},
    });
    if let Some(fit) = &decision.explanation.cem {
        let iterations: Vec<Value> = fit
            .iterations
            .iter()
            .map(|it| json!({"mean": it.mean, "std": it.std, "elite_returns": it.elite_returns, "elite_rewards": it.elite_rewards, "elite_lambda_ev": it.elite_ev}))
            .collect();
        out["cem"] = json!({
            "horizon": fit.gaussian.horizon,
            "action_dim": fit.gaussian.action_dim,
            "iterations": iterations,
            "predicted_return": fit.predicted_return,
            "predicted_reward": fit.predicted_reward,
            "predicted_lambda_ev": fit.predicted_ev,
        });
    }
    if let Some(search) = &decision.explanation.search {
        out["tree"] = tree_json(&search.tree, search.best.0 as usize);
    }
    out
}

/// Every node (parent, depth, visits, Q, the action on its incoming edge), the root's children,
/// and the chosen path (the most-visited child at each level from the root).
fn tree_json(tree: &Tree, best: usize) -> Value {
    let nodes: Vec<Value> = (0..tree.len())
        .map(|i| {
            let id = crate::plan::NodeId(i as u32);
            json!({
                "id": i,
                "parent": tree.parent[i].map(|p| p.0),
                "depth": tree.depth[i],
                "visits": tree.visits[i],
                "q": if tree.visits[i] > 0 { Some(tree.q(id)) } else { None },
                "action": if i == 0 { Vec::new() } else { tree.action(id).to_vec() },
            })
        })
        .collect();
    let mut path = vec![ROOT.0 as usize, best];
    let mut at = crate::plan::NodeId(best as u32);
    while let Some(next) = tree.children(at).max_by_key(|c| (tree.visits[c.0 as usize], std::cmp::Reverse(c.0))) {
        if tree.visits[next.0 as usize] == 0 {
            break;
        }
        path.push(next.0 as usize);
        at = next;
    }
    let root_children: Vec<usize> = tree.children(ROOT).map(|c| c.0 as usize).collect();
    json!({"nodes": nodes, "best": best, "chosen_path": path, "root_children": root_children})
}
