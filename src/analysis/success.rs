//! Sparse Mountain Car's success rate and steps to the goal, per planner and episode, from the
//! results rows' `reached_goal` column alone (analysis never needs an environment's settings).

use std::collections::BTreeMap;

use polars::prelude::{DataFrame, PolarsResult};

use super::curves::{floats, ints, strings};
use super::metrics::{paired_seeds, Comparison, SeedMetrics, PAIRED_T};
use super::stats::t_interval;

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

/// The success figures of merit, per trial, over its planned episodes split in halves: the
/// *early* half (the first ⌈P/2⌉) and the *late* one.
pub const SUCCESS_METRICS: [&str; 3] = ["early success rate", "late success rate", "late mean steps (500 when missed)"];

/// Per Sparse Mountain Car trial: [early success rate, late success rate, late mean raw steps].
pub fn seed_success(results: &DataFrame) -> PolarsResult<Vec<SeedMetrics>> {
    per_trial(results, |rows| {
        let (early, late) = rows.split_at(rows.len().div_ceil(2));
        [rate(early), rate(late), mean_steps(late)]
    })
}

/// A planned episode: (episode, reached the goal, raw steps).
type Row = (i64, f64, f64);

fn rate(rows: &[Row]) -> f64 {
    rows.iter().map(|r| r.1).sum::<f64>() / rows.len().max(1) as f64
}

/// Mean raw steps (a miss counts the episode's length).
fn mean_steps(rows: &[Row]) -> f64 {
    rows.iter().map(|r| r.2).sum::<f64>() / rows.len().max(1) as f64
}

/// `figures` of each Sparse Mountain Car trial's planned episodes in episode order.
fn per_trial(results: &DataFrame, figures: impl Fn(&[Row]) -> [f64; 3]) -> PolarsResult<Vec<SeedMetrics>> {
    if results.column("reached_goal").is_err() {
        return Ok(Vec::new());
    }
    let planned = super::curves::planned_only(results)?;
    let (envs, planners) = (strings(&planned, "env")?, strings(&planned, "planner")?);
    let (seeds, episodes) = (ints(&planned, "seed")?, ints(&planned, "episode")?);
    let (reached, steps) = (floats(&planned, "reached_goal")?, floats(&planned, "steps")?);
    let mut trials: BTreeMap<(String, i64), Vec<Row>> = BTreeMap::new();
    for i in (0..envs.len()).filter(|&i| envs[i] == ENV && !reached[i].is_nan()) {
        trials.entry((planners[i].clone(), seeds[i])).or_default().push((episodes[i], reached[i], steps[i]));
    }
    Ok(trials
        .into_iter()
        .map(|((planner, seed), mut rows)| {
            rows.sort_by_key(|r| r.0);
            SeedMetrics { env: ENV.into(), planner, seed, values: figures(&rows) }
        })
        .collect())
}

/// The paired comparisons of `pairs` (from [`super::metrics::pairs_in`]) on Sparse Mountain Car's
/// success figures ([`SUCCESS_METRICS`], one trial's per [`SeedMetrics`]).
pub fn success_comparisons(success: &[SeedMetrics], pairs: &[(String, String)]) -> Vec<Comparison> {
    let mut out = Vec::new();
    for (a, b) in pairs {
        for (k, metric) in SUCCESS_METRICS.iter().enumerate() {
            let per_seed = paired_seeds(success, ENV, a, b, k);
            if !per_seed.is_empty() {
                let d: Vec<f64> = per_seed.iter().map(|(_, d)| *d).collect();
                out.push(Comparison { env: ENV.into(), a: a.clone(), b: b.clone(), metric, interval: t_interval(&d), method: PAIRED_T, per_seed });
            }
        }
    }
    out
}

/// The claim's window among `episodes` (the planned ones, in order): the last ⌈P/5⌉ for a
/// return claim, the late half for Sparse Mountain Car's success claims.
pub fn window(env: &str, episodes: &[i64]) -> Option<(i64, i64, &'static str)> {
    let p = episodes.len();
    let (k, what) = if env == ENV { (p / 2, "claims' window: late half") } else { (p.div_ceil(5), "claims' window: last 20%") };
    (k > 0).then(|| (episodes[p - k], episodes[p - 1], what))
}

#[cfg(test)]
mod tests {
    use super::*;
    use polars::prelude::*;

    /// A trial: planner, seed, each planned episode's (reached the goal, raw steps).
    type Trial<'a> = (&'a str, i64, &'a [(f64, f64)]);

    /// Sparse Mountain Car trials: a seed episode (a success that must count for nothing), then
    /// the planned episodes.
    fn trials(rows: &[Trial]) -> DataFrame {
        let (mut env, mut planner, mut seed, mut episode, mut phase, mut reached, mut steps) = (vec![], vec![], vec![], vec![], vec![], vec![], vec![]);
        for (p, s, planned) in rows {
            for (e, (r, st)) in std::iter::once(&(1.0, 10.0)).chain(planned.iter()).enumerate() {
                env.push(ENV);
                planner.push(p.to_string());
                seed.push(*s as f64);
                episode.push(e as f64);
                phase.push(if e == 0 { "seed" } else { "plan" });
                reached.push(*r);
                steps.push(*st);
            }
        }
        df!("env" => env, "planner" => planner, "seed" => seed, "episode" => episode, "phase" => phase, "reached_goal" => reached, "steps" => steps).unwrap()
    }

    #[test]
    fn early_and_late_halves_and_steps_with_misses_at_the_limit() {
        // P = 5 planned: the early half is the first ⌈5/2⌉ = 3, the late the last 2; a miss
        // counts the episode's 500 raw steps.
        let cem: &[(f64, f64)] = &[(1.0, 100.0), (0.0, 500.0), (1.0, 200.0), (0.0, 500.0), (1.0, 300.0)];
        let mcts: &[(f64, f64)] = &[(0.0, 500.0), (0.0, 500.0), (0.0, 500.0), (1.0, 50.0), (1.0, 70.0)];
        let frame = trials(&[("cem", 0, cem), ("mcts-cem", 0, mcts), ("cem", 1, mcts), ("mcts-cem", 1, cem)]);
        let seeds = seed_success(&frame).unwrap();
        let of = |p: &str, s: i64| seeds.iter().find(|m| m.planner == p && m.seed == s).unwrap().values;
        assert_eq!(SUCCESS_METRICS, ["early success rate", "late success rate", "late mean steps (500 when missed)"]);
        assert_eq!(of("cem", 0), [2.0 / 3.0, 0.5, 400.0]);
        assert_eq!(of("mcts-cem", 0), [0.0, 1.0, 60.0]);
        let all = |column: &str| {
            let w = super::super::metrics::window_of(&frame, column, crate::experiment::claim_spec::Window::AllPlanned).unwrap();
            w.iter().find(|m| m.planner == "cem" && m.seed == 0).unwrap().values[0]
        };
        assert_eq!((all("reached_goal"), all("steps")), (3.0 / 5.0, 1600.0 / 5.0), "over all planned episodes");
        // The pairs given (the manifest's), on every figure; none without the partner's trials.
        let pairs = [("mcts-cem", "cem"), ("mcts-cem", "mcts-random")].map(|(a, b)| (a.to_string(), b.to_string()));
        let c = success_comparisons(&seeds, &pairs);
        let find = |a: &str, b: &str, metric: &str| c.iter().find(|x| x.a == a && x.b == b && x.metric == metric).map(|x| x.interval);
        let late_steps = find("mcts-cem", "cem", SUCCESS_METRICS[2]).unwrap();
        assert_eq!((late_steps.n, late_steps.mean), (2, 0.0), "seed 0: 60 − 400; seed 1: 400 − 60");
        let early = find("mcts-cem", "cem", SUCCESS_METRICS[0]).unwrap();
        assert_eq!(early.mean, 0.0);
        assert!(find("cem", "mcts-cem", SUCCESS_METRICS[0]).is_none(), "one sign convention: the pair as given");
        assert!(find("mcts-cem", "mcts-random", SUCCESS_METRICS[1]).is_none(), "no MCTS-Random trials, no pair");
        let late = find("mcts-cem", "cem", SUCCESS_METRICS[1]).unwrap();
        assert_eq!((late.n, late.mean), (2, 0.0), "seed 0: 1 − 0.5; seed 1: 0.5 − 1");
    }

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
