//! Across-seed statistics with polars: the return curve per (env, planner) and the table of
//! final and best returns.
#![allow(deprecated)] // polars' eager group-by aggregations; the lazy API would drag in far more.

use polars::prelude::*;

/// Mean ± std (sample, ddof = 1) of the return across seeds, per episode.
#[derive(Debug, Clone, PartialEq)]
pub struct Curve {
    pub env: String,
    pub planner: String,
    pub episodes: Vec<i64>,
    pub mean: Vec<f64>,
    /// NaN where only one seed has the episode.
    pub std: Vec<f64>,
    pub seeds: Vec<u32>,
    /// Whether each episode is a seed episode (uniform random actions).
    pub seed_phase: Vec<bool>,
}

/// Per (env, planner): the last episode's return and each seed's best return, across seeds.
#[derive(Debug, Clone, PartialEq)]
pub struct FinalReturn {
    pub env: String,
    pub planner: String,
    pub seeds: u32,
    pub final_mean: f64,
    pub final_std: f64,
    pub best_mean: f64,
    pub best_std: f64,
}

fn strings(df: &DataFrame, name: &str) -> PolarsResult<Vec<String>> {
    Ok(df.column(name)?.str()?.iter().map(|s| s.unwrap_or("").to_string()).collect())
}

fn floats(df: &DataFrame, name: &str) -> PolarsResult<Vec<f64>> {
    let col = df.column(name)?.cast(&DataType::Float64)?;
    Ok(col.f64()?.iter().map(|v| v.unwrap_or(f64::NAN)).collect())
}

fn ints(df: &DataFrame, name: &str) -> PolarsResult<Vec<i64>> {
    let col = df.column(name)?.cast(&DataType::Int64)?;
    Ok(col.i64()?.iter().map(|v| v.unwrap_or(0)).collect())
}

fn sorted(df: DataFrame, by: &[&str]) -> PolarsResult<DataFrame> {
    df.sort(by.iter().map(|s| s.to_string()).collect::<Vec<_>>(), SortMultipleOptions::default())
}

/// One curve of `column` (`"return"`, `"running_max"`, …) per (env, planner), sorted by env,
/// then planner, then episode.
pub fn episode_curves(results: &DataFrame, column: &str) -> PolarsResult<Vec<Curve>> {
    let keys = ["env", "planner", "episode"];
    let grouped = |f: &dyn Fn(GroupBy) -> PolarsResult<DataFrame>| -> PolarsResult<DataFrame> {
        sorted(f(results.group_by_stable(keys)?.select([column]))?, &keys)
    };
    let mean = grouped(&|g| g.mean())?;
    let std = grouped(&|g| g.std(1))?;
    let count = grouped(&|g| g.count())?;
    let phase = sorted(results.group_by_stable(keys)?.select(["phase"]).first()?, &keys)?;

    let envs = strings(&mean, "env")?;
    let planners = strings(&mean, "planner")?;
    let episodes = ints(&mean, "episode")?;
    let means = floats(&mean, &format!("{column}_mean"))?;
    let stds = floats(&std, &format!("{column}_agg_std"))?;
    let counts = ints(&count, &format!("{column}_count"))?;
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
                seeds: Vec::new(),
                seed_phase: Vec::new(),
            });
        }
        let c = curves.last_mut().expect("pushed above");
        c.episodes.push(episodes[i]);
        c.mean.push(means[i]);
        c.std.push(stds[i]);
        c.seeds.push(counts[i] as u32);
        c.seed_phase.push(phases[i] == "seed");
    }
    Ok(curves)
}

/// The final-episode and best-episode returns per (env, planner), mean ± std across seeds.
pub fn final_returns(results: &DataFrame) -> PolarsResult<Vec<FinalReturn>> {
    let per_seed_keys = ["env", "planner", "seed"];
    let ordered = sorted(results.clone(), &["env", "planner", "seed", "episode"])?;
    let per_seed = |f: &dyn Fn(GroupBy) -> PolarsResult<DataFrame>| -> PolarsResult<DataFrame> {
        sorted(f(ordered.group_by_stable(per_seed_keys)?.select(["return"]))?, &per_seed_keys)
    };
    let mut per_seed_frame = per_seed(&|g| g.last())?;
    let best = per_seed(&|g| g.max())?;
    per_seed_frame.with_column(best.column("return_max")?.clone())?;

    let keys = ["env", "planner"];
    let across = |f: &dyn Fn(GroupBy) -> PolarsResult<DataFrame>| -> PolarsResult<DataFrame> {
        sorted(f(per_seed_frame.group_by_stable(keys)?.select(["return_last", "return_max"]))?, &keys)
    };
    let mean = across(&|g| g.mean())?;
    let std = across(&|g| g.std(1))?;
    let count = across(&|g| g.count())?;

    let envs = strings(&mean, "env")?;
    let planners = strings(&mean, "planner")?;
    let final_mean = floats(&mean, "return_last_mean")?;
    let best_mean = floats(&mean, "return_max_mean")?;
    let final_std = floats(&std, "return_last_agg_std")?;
    let best_std = floats(&std, "return_max_agg_std")?;
    let seeds = ints(&count, "return_last_count")?;
    Ok((0..envs.len())
        .map(|i| FinalReturn {
            env: envs[i].clone(),
            planner: planners[i].clone(),
            seeds: seeds[i] as u32,
            final_mean: final_mean[i],
            final_std: final_std[i],
            best_mean: best_mean[i],
            best_std: best_std[i],
        })
        .collect())
}
