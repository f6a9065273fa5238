//! Sparse Mountain Car's success rate and steps to the goal, per planner and episode.
//!
//! An episode succeeded when the car reached the goal. The environment gives +1 on the step
//! that reaches it and `step_reward` on every other step (and ends the episode there), so over
//! T raw steps a success returns (T − 1)·step_reward + 1 and a failure T·step_reward: success
//! is return − T·step_reward above half the gap, 1 − step_reward.

use std::collections::BTreeMap;

use polars::prelude::{DataFrame, PolarsResult};

use super::curves::{floats, ints, strings};
use crate::env::EnvConfig;
use crate::experiment::Provenance;

pub const ENV: &str = "sparse-mountain-car";

#[derive(Debug, Clone, PartialEq)]
pub struct SuccessRow {
    pub planner: String,
    pub episode: i64,
    pub seeds: usize,
    pub success_rate: f64,
    /// Mean raw steps to the goal over the seeds that reached it (NaN when none did).
    pub steps_to_goal: f64,
}

pub fn success_rows(results: &DataFrame, provenance: &[Provenance]) -> PolarsResult<Vec<SuccessRow>> {
    let step_reward: BTreeMap<(String, i64), f64> = provenance
        .iter()
        .filter_map(|p| match &p.config.env {
            EnvConfig::SparseMountainCar(c) => Some(((p.config.planner_label.clone(), p.config.seed as i64), c.step_reward)),
            _ => None,
        })
        .collect();
    let (envs, planners) = (strings(results, "env")?, strings(results, "planner")?);
    let (seeds, episodes) = (ints(results, "seed")?, ints(results, "episode")?);
    let (returns, steps) = (floats(results, "return")?, floats(results, "steps")?);
    // (planner, episode) → (seeds, successes, Σ steps of successes)
    let mut cells: BTreeMap<(String, i64), (usize, usize, f64)> = BTreeMap::new();
    for i in (0..envs.len()).filter(|&i| envs[i] == ENV) {
        let Some(&sr) = step_reward.get(&(planners[i].clone(), seeds[i])) else { continue };
        let success = returns[i] - steps[i] * sr > (1.0 - sr) / 2.0;
        let cell = cells.entry((planners[i].clone(), episodes[i])).or_default();
        cell.0 += 1;
        if success {
            cell.1 += 1;
            cell.2 += steps[i];
        }
    }
    Ok(cells
        .into_iter()
        .map(|((planner, episode), (n, ok, sum))| SuccessRow {
            planner,
            episode,
            seeds: n,
            success_rate: ok as f64 / n as f64,
            steps_to_goal: if ok > 0 { sum / ok as f64 } else { f64::NAN },
        })
        .collect())
}
