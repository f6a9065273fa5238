//! A cross-task summary, secondary to the per-task verdicts: the interquartile mean (IQM) of
//! per-task normalised scores with stratified-bootstrap intervals, and the probability of
//! improvement per planner pair over paired seeds — after Agarwal et al. 2021, "Deep
//! Reinforcement Learning at the Edge of the Statistical Precipice" (rliable), with two
//! differences: the bootstrap draws come from our own ChaCha stream (`analysis-bootstrap`), so the
//! report is rewritten byte for byte, and the probability of improvement pairs the seeds (every
//! planner of a task meets the same seeds' initial states and seed episodes; rliable compares all
//! runs with all).
//!
//! A task is one environment at one budget (the paper's, or reduced). A trial's score is
//! (its last-20% mean return − the task's mean seed-episode return) / (CEM's mean last-20% return
//! − that): 0 is what random actions gain, 1 what CEM gains on average.

use rand::RngExt;
use std::fmt::Write;

use super::index::{ManifestKind, Verdicts};

/// The planners the summary compares, in the report's order.
const PLANNERS: [&str; 3] = ["cem", "mcts-random", "mcts-cem"];
/// Bootstrap resamples per interval.
const RESAMPLES: usize = 2000;

/// One task's normalised scores: per planner, (seed, score).
struct Task {
    scores: Vec<(&'static str, Vec<(i64, f64)>)>,
}

impl Task {
    fn of(&self, planner: &str) -> &[(i64, f64)] {
        self.scores.iter().find(|(p, _)| *p == planner).map_or(&[], |(_, s)| s)
    }
}

/// The tasks of one budget kind (paper or reduced), from every analysed directory of that kind.
fn tasks(analysed: &[(String, Verdicts)], kind: ManifestKind) -> Vec<Task> {
    let mut out = Vec::new();
    for (_, v) in analysed.iter().filter(|(_, v)| v.kind == kind) {
        for baseline in &v.seed_episode_mean {
            let env = baseline.env.as_str();
            let last_20 = |planner: &str| v.seeds.iter().filter(|s| s.env == env && s.planner == planner).map(|s| (s.seed, s.last_20)).collect::<Vec<_>>();
            let cem = last_20("cem");
            if cem.is_empty() {
                continue;
            }
            let scale = cem.iter().map(|(_, r)| r).sum::<f64>() / cem.len() as f64 - baseline.mean;
            if scale.abs() < 1e-9 {
                continue;
            }
            let scores = PLANNERS.iter().map(|&p| (p, last_20(p).into_iter().map(|(s, r)| (s, (r - baseline.mean) / scale)).collect())).collect();
            out.push(Task { scores });
        }
    }
    out
}

/// The mean of the middle half: `trim_mean(x, 0.25)` (a quarter of the values cut from each end,
/// rounded down), rliable's IQM.
pub fn interquartile_mean(values: &[f64]) -> f64 {
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    let cut = v.len() / 4;
    let middle = &v[cut..v.len() - cut];
    middle.iter().sum::<f64>() / middle.len() as f64
}

/// P(a > b) over the paired seeds of each task, averaged over tasks: the mean of
/// 1[x > y] + ½·1[x = y]. `pairs` holds one task's (a, b) per seed.
pub fn probability_of_improvement(tasks: &[Vec<(f64, f64)>]) -> f64 {
    let per_task = |pairs: &Vec<(f64, f64)>| {
        pairs
            .iter()
            .map(|&(x, y)| {
                if x > y {
                    1.0
                } else if x == y {
                    0.5
                } else {
                    0.0
                }
            })
            .sum::<f64>()
            / pairs.len() as f64
    };
    tasks.iter().map(per_task).sum::<f64>() / tasks.len() as f64
}

/// A statistic with its 95% percentile interval over `RESAMPLES` stratified-bootstrap
/// resamples: within each task (stratum), its items drawn with replacement.
fn bootstrap<T: Clone>(strata: &[Vec<T>], statistic: impl Fn(&[Vec<T>]) -> f64, rng: &mut rand_chacha::ChaCha8Rng) -> (f64, f64, f64) {
    let point = statistic(strata);
    let mut draws: Vec<f64> = (0..RESAMPLES)
        .map(|_| {
            let resampled: Vec<Vec<T>> = strata.iter().map(|s| (0..s.len()).map(|_| s[rng.random_range(0..s.len())].clone()).collect()).collect();
            statistic(&resampled)
        })
        .collect();
    draws.sort_by(f64::total_cmp);
    let at = |q: f64| draws[((q * (RESAMPLES - 1) as f64).round() as usize).min(RESAMPLES - 1)];
    (point, at(0.025), at(0.975))
}

/// The summary's section of `report/README.md`, or nothing when no task has scores.
pub fn section(out: &mut String, analysed: &[(String, Verdicts)]) {
    let budgets = [(ManifestKind::Paper, "paper"), (ManifestKind::Reduced, "reduced")];
    let with_tasks: Vec<(&str, Vec<Task>)> = budgets.iter().map(|&(k, name)| (name, tasks(analysed, k))).filter(|(_, t)| !t.is_empty()).collect();
    if with_tasks.is_empty() {
        return;
    }
    out.push_str(
        "\n## Cross-task summary (secondary)\n\nThe verdicts above are the paired per-task tests; this pools the tasks (an environment at one \
         budget) as rliable does. A trial's score is (its last-20% mean return − the task's mean seed-episode return) / (CEM's mean \
         last-20% return − that): 0 is what random actions reach, 1 CEM's average. IQM: the mean of the middle half of all scores, \
         95% stratified-bootstrap interval (seeds resampled within each task, 2,000 resamples from the ChaCha stream \
         `analysis-bootstrap`). P(A > B): per task the share of paired seeds on which A's score beats B's (ties ½), averaged over tasks, \
         with the same bootstrap over paired seeds.\n\n",
    );
    out.push_str("| budget | tasks | planner | scores | IQM [95% CI] |\n|---|---:|---|---:|---:|\n");
    let mut pairs_table = String::from("\n| budget | A | B | paired seeds | P(A > B) [95% CI] |\n|---|---|---|---:|---:|\n");
    for (budget, tasks) in &with_tasks {
        let mut rng = crate::rng::stream(&["analysis-bootstrap", budget]);
        for planner in PLANNERS {
            let strata: Vec<Vec<f64>> = tasks.iter().map(|t| t.of(planner).iter().map(|&(_, s)| s).collect::<Vec<f64>>()).filter(|s| !s.is_empty()).collect();
            if strata.is_empty() {
                continue;
            }
            let (iqm, lo, hi) = bootstrap(&strata, |s| interquartile_mean(&s.concat()), &mut rng);
            let n: usize = strata.iter().map(Vec::len).sum();
            writeln!(out, "| {budget} | {} | {planner} | {n} | {iqm:.2} [{lo:.2}, {hi:.2}] |", strata.len()).unwrap();
        }
        for (a, b) in [("mcts-cem", "cem"), ("mcts-cem", "mcts-random"), ("cem", "mcts-random")] {
            let strata: Vec<Vec<(f64, f64)>> = tasks
                .iter()
                .map(|t| t.of(a).iter().filter_map(|&(seed, x)| t.of(b).iter().find(|(s, _)| *s == seed).map(|&(_, y)| (x, y))).collect::<Vec<_>>())
                .filter(|p| !p.is_empty())
                .collect();
            if strata.is_empty() {
                continue;
            }
            let (p, lo, hi) = bootstrap(&strata, probability_of_improvement, &mut rng);
            let n: usize = strata.iter().map(Vec::len).sum();
            writeln!(pairs_table, "| {budget} | {a} | {b} | {n} | {p:.2} [{lo:.2}, {hi:.2}] |").unwrap();
        }
    }
    out.push_str(&pairs_table);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_iqm_is_scipys_quarter_trimmed_mean() {
        // scipy.stats.trim_mean(x, 0.25) cuts int(0.25·n) values from each end.
        assert_eq!(interquartile_mean(&[1.0, 2.0, 3.0, 4.0]), 2.5);
        assert_eq!(interquartile_mean(&[10.0, 0.0, 1.0, 2.0, 3.0, 4.0, 5.0, -10.0]), 2.5, "cuts 2 from each end");
        assert_eq!(interquartile_mean(&[7.0, 1.0, 100.0]), 36.0, "n = 3: a quarter rounds down to none cut");
    }

    #[test]
    fn the_probability_of_improvement_counts_paired_wins_and_half_ties_per_task() {
        // Task 1: wins on 2 of 3 seeds → 2/3; task 2: one tie, one loss → 1/4. Mean 11/24.
        let p = probability_of_improvement(&[vec![(2.0, 1.0), (3.0, 1.0), (0.0, 1.0)], vec![(1.0, 1.0), (0.0, 2.0)]]);
        assert!((p - 11.0 / 24.0).abs() < 1e-12, "{p}");
    }

    #[test]
    fn a_stratified_bootstrap_interval_holds_the_statistic_and_repeats_exactly() {
        let strata = vec![vec![1.0, 2.0, 3.0, 4.0, 5.0], vec![10.0, 11.0, 12.0]];
        let mean = |s: &[Vec<f64>]| s.concat().iter().sum::<f64>() / s.concat().len() as f64;
        let once = bootstrap(&strata, mean, &mut crate::rng::stream(&["analysis-bootstrap", "test"]));
        let again = bootstrap(&strata, mean, &mut crate::rng::stream(&["analysis-bootstrap", "test"]));
        assert_eq!(once, again, "the same stream, the same interval");
        assert!(once.1 <= once.0 && once.0 <= once.2 && once.1 < once.2, "{once:?}");
        // Stratified: every resample keeps 5 items of the first task and 3 of the second, so the
        // pooled mean never leaves [1·5 + 10·3, 5·5 + 12·3] / 8.
        assert!(once.1 >= 35.0 / 8.0 && once.2 <= 61.0 / 8.0, "{once:?}");
    }
}
