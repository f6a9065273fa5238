//! Sparse Mountain Car's success rate and steps to the goal, per planner and episode, from the
//! results rows' `reached_goal` column alone (analysis never needs an environment's settings).

use std::collections::BTreeMap;

use polars::prelude::{DataFrame, PolarsResult};

use super::curves::{floats, ints, strings};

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

pub fn success_rows(results: &DataFrame) -> PolarsResult<Vec<SuccessRow>> {
    if results.column("reached_goal").is_err() {
        return Ok(Vec::new());
    }
    let (envs, planners) = (strings(results, "env")?, strings(results, "planner")?);
    let episodes = ints(results, "episode")?;
    let (reached, steps) = (floats(results, "reached_goal")?, floats(results, "steps")?);
    // (planner, episode) → (seeds, successes, Σ steps of successes)
    let mut cells: BTreeMap<(String, i64), (usize, usize, f64)> = BTreeMap::new();
    for i in (0..envs.len()).filter(|&i| envs[i] == ENV && !reached[i].is_nan()) {
        let cell = cells.entry((planners[i].clone(), episodes[i])).or_default();
        cell.0 += 1;
        if reached[i] == 1.0 {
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

#[cfg(test)]
mod tests {
    use super::*;
    use polars::prelude::*;

    #[test]
    fn success_comes_from_the_reached_goal_column_alone() {
        // Two seeds of one planner, two episodes; Pendulum rows (no goal) are ignored.
        let frame = df!(
            "env" => [ENV, ENV, ENV, ENV, "pendulum"],
            "planner" => ["cem", "cem", "cem", "cem", "cem"],
            "episode" => [0.0, 0.0, 1.0, 1.0, 1.0],
            "reached_goal" => [Some(0.0), Some(1.0), Some(1.0), Some(1.0), None],
            "steps" => [500.0, 120.0, 90.0, 110.0, 200.0]
        )
        .unwrap();
        let rows = success_rows(&frame).unwrap();
        assert_eq!(rows.len(), 2);
        assert_eq!((rows[0].episode, rows[0].seeds, rows[0].success_rate, rows[0].steps_to_goal), (0, 2, 0.5, 120.0));
        assert_eq!((rows[1].success_rate, rows[1].steps_to_goal), (1.0, 100.0));
    }
}
