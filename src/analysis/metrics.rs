//! Per-seed figures of merit and the comparisons between planners the report states: each
//! trial's final-episode return, mean return over its last 20% of episodes and best return;
//! per (env, planner) their mean with a 95% t interval over seeds; and the pairs the manifest
//! compares (its `compare`, or its default: `experiment::Manifest::comparisons`) as paired
//! differences per seed (planners share initial states, docs/design.md §5), pooled across
//! environments by a stratified bootstrap. No planner is named here: the pairs are data.

use polars::prelude::{DataFrame, PolarsResult, SortMultipleOptions};

use super::curves::{floats, ints, planned_only, strings};
use super::stats::{pooled_bootstrap, t_interval, Interval};
use crate::experiment::claim_spec::{Metric, Window};

/// One trial's figures of merit.
#[derive(Debug, Clone, PartialEq)]
pub struct SeedMetrics {
    pub env: String,
    pub planner: String,
    pub seed: i64,
    pub values: [f64; 3],
}

/// The figures of merit, in the order of [`SeedMetrics::values`].
pub const METRICS: [&str; 3] = ["final return", "last-20% mean return", "best return"];

/// Every trial's metrics over its *planned* episodes (seed episodes count for none), sorted by
/// env, planner, seed. The last 20% of a trial's planned episodes are its last
/// ⌈planned / 5⌉ (at least one).
pub fn seed_metrics(results: &DataFrame) -> PolarsResult<Vec<SeedMetrics>> {
    per_trial(results, |r| {
        let tail = &r[r.len() - r.len().div_ceil(5).max(1)..];
        [r[r.len() - 1], tail.iter().sum::<f64>() / tail.len() as f64, r.iter().copied().fold(f64::NEG_INFINITY, f64::max)]
    })
}

/// Every trial's mean of `column` over the planned episodes `window` picks (a registered claim's
/// per-seed figure, in `values[0]`; the window's number of episodes in `values[1]`), sorted as
/// [`seed_metrics`].
pub fn window_of(results: &DataFrame, column: &str, window: Window) -> PolarsResult<Vec<SeedMetrics>> {
    per_trial_of(results, column, |r| {
        let w = &r[window.range(r.len())];
        [w.iter().sum::<f64>() / w.len() as f64, w.len() as f64, f64::NAN]
    })
}

/// One seed's figures of a claim's two planners over its window, and their difference A − B.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PairedSeed {
    pub seed: i64,
    pub a: f64,
    pub b: f64,
    pub difference: f64,
}

/// The column of `seed-<k>.csv` a claim's metric reads.
pub fn metric_column(metric: Metric) -> &'static str {
    match metric {
        Metric::Return => "return",
        Metric::Success => "reached_goal",
        Metric::Steps => "steps",
    }
}

/// `a`'s and `b`'s figure of `metric` over `window` on every seed both ran in `env`, in `a`'s seed
/// order. A success rate's difference is taken from the two trials' counts of successes,
/// (kₐ − k_b) / w over the window's w episodes, so equal differences are equal numbers (1.0 − 0.8
/// and 0.4 − 0.2 are both 1/5, not two floats apart).
pub fn paired_window(results: &DataFrame, env: &str, a: &str, b: &str, metric: Metric, window: Window) -> PolarsResult<Vec<PairedSeed>> {
    let figures = window_of(results, metric_column(metric), window)?;
    let mut out = Vec::new();
    for fa in figures.iter().filter(|m| m.env == env && m.planner == a) {
        let Some(fb) = figures.iter().find(|m| m.env == env && m.planner == b && m.seed == fa.seed) else { continue };
        let (va, vb) = (fa.values[0], fb.values[0]);
        let difference = match metric {
            Metric::Success => {
                let w = fa.values[1];
                ((va * w).round() - (vb * w).round()) / w
            }
            _ => va - vb,
        };
        out.push(PairedSeed { seed: fa.seed, a: va, b: vb, difference });
    }
    Ok(out)
}

/// The compute beside the returns, a planner row of its own: member-forward model evaluations
/// per decision (`model_evals`), each trial's mean over its planned episodes.
pub const COMPUTE: &str = "model evals per decision";

/// Every trial's mean `model_evals` over its planned episodes (in `values[0]`), sorted as
/// [`seed_metrics`]; none where the results have no such column.
pub fn seed_compute(results: &DataFrame) -> PolarsResult<Vec<SeedMetrics>> {
    if results.column("model_evals").is_err() {
        return Ok(Vec::new());
    }
    per_trial_of(results, "model_evals", |r| [r.iter().sum::<f64>() / r.len() as f64, f64::NAN, f64::NAN])
}

/// `figures` of each trial's planned returns in episode order, sorted by env, planner, seed.
fn per_trial(results: &DataFrame, figures: impl Fn(&[f64]) -> [f64; 3]) -> PolarsResult<Vec<SeedMetrics>> {
    per_trial_of(results, "return", figures)
}

/// `figures` of each trial's planned values of `column` in episode order, sorted by env,
/// planner, seed.
fn per_trial_of(results: &DataFrame, column: &str, figures: impl Fn(&[f64]) -> [f64; 3]) -> PolarsResult<Vec<SeedMetrics>> {
    let by = ["env", "planner", "seed", "episode"].map(String::from).to_vec();
    let sorted = planned_only(results)?.sort(by, SortMultipleOptions::default())?;
    let (envs, planners) = (strings(&sorted, "env")?, strings(&sorted, "planner")?);
    let (seeds, returns) = (ints(&sorted, "seed")?, floats(&sorted, column)?);
    let mut out = Vec::new();
    let mut start = 0;
    while start < envs.len() {
        let same = |i: usize| envs[i] == envs[start] && planners[i] == planners[start] && seeds[i] == seeds[start];
        let end = (start..envs.len()).find(|&i| !same(i)).unwrap_or(envs.len());
        let values = figures(&returns[start..end]);
        out.push(SeedMetrics { env: envs[start].clone(), planner: planners[start].clone(), seed: seeds[start], values });
        start = end;
    }
    Ok(out)
}

/// Per (env, planner) and metric: the mean over seeds with its t interval.
#[derive(Debug, Clone, PartialEq)]
pub struct PlannerRow {
    pub env: String,
    pub planner: String,
    pub metric: &'static str,
    pub interval: Interval,
}

/// Per (env, planner): a row per figure of merit (final, last-20% mean and best return), then
/// (where `compute` has trials, [`seed_compute`]'s) one of [`COMPUTE`].
pub fn planner_rows(metrics: &[SeedMetrics], compute: &[SeedMetrics]) -> Vec<PlannerRow> {
    let mut keys: Vec<(&str, &str)> = metrics.iter().map(|m| (m.env.as_str(), m.planner.as_str())).collect();
    keys.dedup();
    let mut rows = Vec::new();
    for (env, planner) in keys {
        let of = |set: &[SeedMetrics], k: usize| -> Vec<f64> { set.iter().filter(|m| m.env == env && m.planner == planner).map(|m| m.values[k]).collect() };
        for (k, metric) in METRICS.iter().enumerate() {
            rows.push(PlannerRow { env: env.into(), planner: planner.into(), metric, interval: t_interval(&of(metrics, k)) });
        }
        if !compute.is_empty() {
            rows.push(PlannerRow { env: env.into(), planner: planner.into(), metric: COMPUTE, interval: t_interval(&of(compute, 0)) });
        }
    }
    rows
}

/// A − B for one metric: per environment the paired difference over the seeds both ran, or
/// pooled over environments (`env` = "pooled") in units of each environment's range.
#[derive(Debug, Clone, PartialEq)]
pub struct Comparison {
    pub env: String,
    pub a: String,
    pub b: String,
    pub metric: &'static str,
    pub interval: Interval,
    pub method: &'static str,
    /// Each paired seed's difference (seed, A − B); empty for the pooled comparison.
    pub per_seed: Vec<(i64, f64)>,
}

pub const PAIRED_T: &str = "paired difference per seed, 95% t interval";
pub const POOLED: &str =
    "range-normalised paired differences, environments pooled: 95% percentile bootstrap, 10,000 resamples stratified by environment, fixed seed";

/// Paired differences of `a` − `b` in `env`, metric `k`, over their common seeds, each with its seed.
pub(super) fn paired_seeds(metrics: &[SeedMetrics], env: &str, a: &str, b: &str, k: usize) -> Vec<(i64, f64)> {
    let in_env = |p: &str, m: &SeedMetrics| m.env == env && m.planner == p;
    metrics
        .iter()
        .filter(|ma| in_env(a, ma))
        .filter_map(|ma| metrics.iter().find(|mb| in_env(b, mb) && mb.seed == ma.seed).map(|mb| (ma.seed, ma.values[k] - mb.values[k])))
        .collect()
}

/// The manifest's pairs (by planner label, [`crate::experiment::Manifest::comparisons`]) as the
/// trials of `labels` name them: each pair itself where both ran, and at every sweep value A ran
/// (`mcts-cem__simulations-25`) its partner at the same value (`mcts-random__simulations-25`), or,
/// where B was not swept at all, B itself — so a relabelled or swept planner keeps its comparisons.
pub fn pairs_in(pairs: &[(String, String)], labels: &[&str]) -> Vec<(String, String)> {
    let mut out: Vec<(String, String)> = Vec::new();
    for (a, b) in pairs {
        let b_swept = labels.iter().any(|l| l.strip_prefix(b.as_str()).is_some_and(|s| s.starts_with("__")));
        for label in labels {
            let Some(suffix) = label.strip_prefix(a.as_str()).filter(|s| s.is_empty() || s.starts_with("__")) else { continue };
            let partner = if suffix.is_empty() || b_swept { format!("{b}{suffix}") } else { b.clone() };
            let pair = (label.to_string(), partner);
            if labels.contains(&pair.1.as_str()) && !out.contains(&pair) {
                out.push(pair);
            }
        }
    }
    out
}

/// The paired comparisons of `pairs` (from `pairs_in`) on every metric of `METRICS`, per
/// environment and pooled.
pub fn comparisons(metrics: &[SeedMetrics], pairs: &[(String, String)]) -> Vec<Comparison> {
    let mut envs: Vec<&str> = metrics.iter().map(|m| m.env.as_str()).collect();
    envs.dedup();
    let mut out = Vec::new();
    for (a, b) in pairs {
        let (a, b) = (a.as_str(), b.as_str());
        for (k, metric) in METRICS.iter().enumerate() {
            let mut pooled = Vec::new();
            for &env in &envs {
                let per_seed = paired_seeds(metrics, env, a, b, k);
                if per_seed.is_empty() {
                    continue;
                }
                let d: Vec<f64> = per_seed.iter().map(|(_, d)| *d).collect();
                out.push(Comparison { env: env.into(), a: a.into(), b: b.into(), metric, interval: t_interval(&d), method: PAIRED_T, per_seed });
                let values = metrics.iter().filter(|m| m.env == env).map(|m| m.values[k]);
                let range = values.clone().fold(f64::NEG_INFINITY, f64::max) - values.fold(f64::INFINITY, f64::min);
                if range > 0.0 {
                    pooled.push(d.iter().map(|x| x / range).collect::<Vec<f64>>());
                }
            }
            if pooled.len() >= 2 {
                let interval = pooled_bootstrap(&pooled, &format!("{a}-{b}-{metric}"));
                out.push(Comparison { env: "pooled".into(), a: a.into(), b: b.into(), metric, interval, method: POOLED, per_seed: Vec::new() });
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use polars::prelude::*;

    /// One planner's trials: a seed episode returning a lucky 1000 (it must count for nothing),
    /// then the planned returns given.
    fn trials(planner: &str, seeds: &[(i64, &[f64])]) -> DataFrame {
        let (mut env, mut pl, mut seed, mut episode, mut phase, mut ret) = (vec![], vec![], vec![], vec![], vec![], vec![]);
        for (s, returns) in seeds {
            for (e, r) in std::iter::once(&1000.0).chain(returns.iter()).enumerate() {
                env.push("pendulum");
                pl.push(planner.to_string());
                seed.push(*s as f64);
                episode.push(e as f64);
                phase.push(if e == 0 { "seed" } else { "plan" });
                ret.push(*r);
            }
        }
        df!("env" => env, "planner" => pl, "seed" => seed, "episode" => episode, "phase" => phase, "return" => ret).unwrap()
    }

    #[test]
    fn ten_planned_non_monotone_returns_give_three_different_figures_and_two_windows() {
        // P = 10: the last 20% is the last 2 episodes, the last half the last 5.
        let returns = [3.0, 9.0, 1.0, 4.0, 7.0, 2.0, 8.0, 5.0, 6.0, 0.0];
        let m = &seed_metrics(&trials("cem", &[(0, &returns)])).unwrap()[0];
        let [final_return, last_20, best] = m.values;
        assert_eq!(METRICS, ["final return", "last-20% mean return", "best return"]);
        assert_eq!(final_return, 0.0, "the last planned episode");
        assert_eq!(last_20, 3.0, "(6 + 0) / 2");
        assert_eq!(best, 9.0, "the best planned episode, not the seed episode's 1000");
        let window = |w: Window| window_of(&trials("cem", &[(0, &returns)]), "return", w).unwrap()[0].values;
        assert_eq!(window(Window::LastHalf)[..2], [(2.0 + 8.0 + 5.0 + 6.0 + 0.0) / 5.0, 5.0], "last half, over its 5 episodes");
        assert_eq!(window(Window::AllPlanned)[..2], [45.0 / 10.0, 10.0]);
    }

    /// Pairs by label, owned.
    fn owned(pairs: &[(&str, &str)]) -> Vec<(String, String)> {
        pairs.iter().map(|(a, b)| (a.to_string(), b.to_string())).collect()
    }

    /// Every label `metrics` holds, sorted, once.
    fn labels(metrics: &[SeedMetrics]) -> Vec<&str> {
        let mut l: Vec<&str> = metrics.iter().map(|m| m.planner.as_str()).collect();
        l.sort();
        l.dedup();
        l
    }

    #[test]
    fn pairing_is_by_seed_id_whatever_the_order_and_skips_a_seed_one_planner_lacks() {
        let m = |planner: &str, seed: i64, v: f64| SeedMetrics { env: "pendulum".into(), planner: planner.into(), seed, values: [v, v, v] };
        // a has seeds 2, 0, 1 (in that order); b has 0, 1, 3: seeds 0 and 1 pair.
        let metrics = vec![m("a", 2, 100.0), m("a", 0, 5.0), m("a", 1, 7.0), m("b", 0, 1.0), m("b", 1, 2.0), m("b", 3, -50.0)];
        assert_eq!(paired_seeds(&metrics, "pendulum", "a", "b", 1), [(0, 4.0), (1, 5.0)]);
        let pairs = pairs_in(&owned(&[("a", "b"), ("a", "c")]), &labels(&metrics));
        assert_eq!(pairs, owned(&[("a", "b")]), "no pair without c's trials");
        let c = comparisons(&metrics, &pairs).into_iter().find(|c| c.a == "a" && c.b == "b" && c.metric == METRICS[1]).unwrap();
        assert_eq!((c.interval.n, c.interval.mean), (2, 4.5));
    }

    #[test]
    fn the_manifests_pairs_are_compared_in_its_order_whatever_the_labels() {
        let m = |planner: &str, seed: i64, v: f64| SeedMetrics { env: "pendulum".into(), planner: planner.into(), seed, values: [v; 3] };
        let metrics: Vec<SeedMetrics> =
            [("cem", 1.0), ("mcts-cem-big", 4.0), ("icem", 2.0), ("mppi", -1.0)].into_iter().flat_map(|(p, v)| [m(p, 0, v), m(p, 1, v + 1.0)]).collect();
        let pairs = pairs_in(&owned(&[("mcts-cem-big", "cem"), ("mcts-cem-big", "icem"), ("mppi", "cem")]), &labels(&metrics));
        let found: Vec<(String, String, f64)> =
            comparisons(&metrics, &pairs).into_iter().filter(|c| c.metric == METRICS[1]).map(|c| (c.a, c.b, c.interval.mean)).collect();
        let want = [("mcts-cem-big", "cem", 3.0), ("mcts-cem-big", "icem", 2.0), ("mppi", "cem", -2.0)];
        assert_eq!(found, want.map(|(a, b, d)| (a.to_string(), b.to_string(), d)));
    }

    #[test]
    fn a_swept_planner_keeps_its_comparisons_at_each_sweep_value() {
        let m = |planner: &str, seed: i64, v: f64| SeedMetrics { env: "pendulum".into(), planner: planner.into(), seed, values: [v; 3] };
        let metrics = vec![
            m("mcts-cem__simulations-25", 0, 5.0),
            m("mcts-cem__simulations-25", 1, 7.0),
            m("mcts-random__simulations-25", 0, 1.0),
            m("mcts-random__simulations-25", 1, 2.0),
            m("mcts-cem__simulations-100", 0, 9.0),
            m("cem", 0, 0.0),
            m("cem", 1, 1.0),
        ];
        let pairs = pairs_in(&owned(&[("mcts-cem", "cem"), ("mcts-cem", "mcts-random")]), &labels(&metrics));
        // cem was not swept: every variant of mcts-cem meets it; mcts-random was: value meets value.
        let want = [("mcts-cem__simulations-100", "cem"), ("mcts-cem__simulations-25", "cem"), ("mcts-cem__simulations-25", "mcts-random__simulations-25")];
        assert_eq!(pairs, owned(&want), "no partner for 100 among mcts-random's values");
        let all = comparisons(&metrics, &pairs);
        let found: Vec<(&str, &str, f64)> = all.iter().filter(|c| c.metric == METRICS[1]).map(|c| (c.a.as_str(), c.b.as_str(), c.interval.mean)).collect();
        assert_eq!(
            found,
            [
                ("mcts-cem__simulations-100", "cem", 9.0),
                ("mcts-cem__simulations-25", "cem", 5.5),
                ("mcts-cem__simulations-25", "mcts-random__simulations-25", 4.5)
            ]
        );
    }
}
