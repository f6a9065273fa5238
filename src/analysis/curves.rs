//! Across-seed curves with polars: mean ± std of a column per (env, planner, episode).
#![allow(deprecated)] // polars' eager group-by aggregations; the lazy API would drag in far more.

use polars::prelude::*;
use serde::{Deserialize, Serialize};

/// Mean ± std (sample, ddof = 1) of the return across seeds, per episode.
#[derive(Debug, Clone, PartialEq)]
pub struct Curve {
    pub env: String,
    pub planner: String,
    pub episodes: Vec<i64>,
    pub mean: Vec<f64>,
    /// NaN where only one seed has the episode.
    pub std: Vec<f64>,
    /// The lowest and highest seed's value per episode: a ±1 std band is drawn inside them, so it
    /// never leaves what the seeds reached (a Pendulum return above 0, a success flag above 1).
    pub min: Vec<f64>,
    pub max: Vec<f64>,
    pub seeds: Vec<u32>,
    /// Whether each episode is a seed episode (uniform random actions).
    pub seed_phase: Vec<bool>,
}

pub(super) fn strings(df: &DataFrame, name: &str) -> PolarsResult<Vec<String>> {
    Ok(df.column(name)?.str()?.iter().map(|s| s.unwrap_or("").to_string()).collect())
}

pub(super) fn floats(df: &DataFrame, name: &str) -> PolarsResult<Vec<f64>> {
    let col = df.column(name)?.cast(&DataType::Float64)?;
    Ok(col.f64()?.iter().map(|v| v.unwrap_or(f64::NAN)).collect())
}

pub(super) fn ints(df: &DataFrame, name: &str) -> PolarsResult<Vec<i64>> {
    let col = df.column(name)?.cast(&DataType::Int64)?;
    Ok(col.i64()?.iter().map(|v| v.unwrap_or(0)).collect())
}

/// The planned episodes' rows (`phase` = plan): what best return, running max and every
/// last-20% figure count, so that a lucky random seed episode is no planner's best.
pub fn planned_only(df: &DataFrame) -> PolarsResult<DataFrame> {
    let mask = df.column("phase")?.str()?.equal("plan");
    df.filter(&mask)
}

fn sorted(df: DataFrame, by: &[&str]) -> PolarsResult<DataFrame> {
    df.sort(by.iter().map(|s| s.to_string()).collect::<Vec<_>>(), SortMultipleOptions::default())
}

/// One curve of `column` (`"return"`, `"running_max"`, …) per (env, planner), sorted by env,
/// then planner, then episode.
pub fn episode_curves(results: &DataFrame, column: &str) -> PolarsResult<Vec<Curve>> {
    let keys = ["env", "planner", "episode"];
    let grouped =
        |f: &dyn Fn(GroupBy) -> PolarsResult<DataFrame>| -> PolarsResult<DataFrame> { sorted(f(results.group_by_stable(keys)?.select([column]))?, &keys) };
    let mean = grouped(&|g| g.mean())?;
    let std = grouped(&|g| g.std(1))?;
    let count = grouped(&|g| g.count())?;
    let (min, max) = (grouped(&|g| g.min())?, grouped(&|g| g.max())?);
    let phase = sorted(results.group_by_stable(keys)?.select(["phase"]).first()?, &keys)?;

    let envs = strings(&mean, "env")?;
    let planners = strings(&mean, "planner")?;
    let episodes = ints(&mean, "episode")?;
    let means = floats(&mean, &format!("{column}_mean"))?;
    let stds = floats(&std, &format!("{column}_agg_std"))?;
    let counts = ints(&count, &format!("{column}_count"))?;
    let (mins, maxs) = (floats(&min, &format!("{column}_min"))?, floats(&max, &format!("{column}_max"))?);
    let phases = strings(&phase, "phase_first")?;

    let mut curves: Vec<Curve> = Vec::new();
    for i in 0..envs.len() {
        let same = curves.last().is_some_and(|c| c.env == envs[i] && c.planner == planners[i]);
        if !same {
            curves.push(Curve {
                env: envs[i].clone(),
                planner: planners[i].clone(),
                episodes: Vec::new(),
                mean: Vec::new(),
                std: Vec::new(),
                min: Vec::new(),
                max: Vec::new(),
                seeds: Vec::new(),
                seed_phase: Vec::new(),
            });
        }
        let c = curves.last_mut().expect("pushed above");
        c.episodes.push(episodes[i]);
        c.mean.push(means[i]);
        c.std.push(stds[i]);
        c.min.push(mins[i]);
        c.max.push(maxs[i]);
        c.seeds.push(counts[i] as u32);
        c.seed_phase.push(phases[i] == "seed");
    }
    Ok(curves)
}

/// One trial's line: its planner's label and (episode, value) per planned episode.
pub type SeedLine = (String, Vec<(f64, f64)>);

/// Every trial of `env`'s planned episodes, by planner then seed: the thin per-seed lines of a
/// figure.
pub fn seed_lines(results: &DataFrame, env: &str, column: &str) -> PolarsResult<Vec<SeedLine>> {
    let planned = sorted(planned_only(results)?, &["env", "planner", "seed", "episode"])?;
    let (envs, planners) = (strings(&planned, "env")?, strings(&planned, "planner")?);
    let (seeds, episodes, values) = (ints(&planned, "seed")?, ints(&planned, "episode")?, floats(&planned, column)?);
    // A new line wherever the trial (planner, seed) changes.
    let mut out: Vec<SeedLine> = Vec::new();
    let mut trial: Option<(&str, i64)> = None;
    for i in (0..envs.len()).filter(|&i| envs[i] == env && values[i].is_finite()) {
        if trial != Some((planners[i].as_str(), seeds[i])) {
            trial = Some((planners[i].as_str(), seeds[i]));
            out.push((planners[i].clone(), Vec::new()));
        }
        out.last_mut().expect("pushed above").1.push((episodes[i] as f64, values[i]));
    }
    Ok(out)
}

/// Per environment, the mean of its seed episodes' means (random actions on the same data for
/// every planner, so any one curve's seed episodes stand for all).
pub fn seed_episode_means(curves: &[Curve]) -> Vec<EnvMean> {
    let mut out: Vec<EnvMean> = Vec::new();
    for c in curves {
        let seed: Vec<f64> = c.mean.iter().zip(&c.seed_phase).filter(|(m, &s)| s && m.is_finite()).map(|(&m, _)| m).collect();
        if !seed.is_empty() && !out.iter().any(|e| e.env == c.env) {
            out.push(EnvMean { env: c.env.clone(), mean: seed.iter().sum::<f64>() / seed.len() as f64 });
        }
    }
    out
}

/// One environment's mean of a quantity.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EnvMean {
    pub env: String,
    pub mean: f64,
}
