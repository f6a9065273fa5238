//! A cross-task summary, secondary to the per-task verdicts and **descriptive**: the
//! interquartile mean (IQM) of per-task normalised scores with stratified-bootstrap intervals, and
//! the probability of improvement per planner pair over paired seeds — after Agarwal et al. 2021,
//! "Deep Reinforcement Learning at the Edge of the Statistical Precipice" (rliable), with three
//! differences: the bootstrap draws come from our own ChaCha stream (`analysis-bootstrap`), so the
//! report is rewritten byte for byte; the probability of improvement pairs the seeds (every
//! planner of a task meets the same seeds' initial states and seed episodes; rliable compares all
//! runs with all); and the normaliser is resampled with the scores.
//!
//! A task is one environment at one budget (the paper's, or reduced). A trial's score is
//! (its last-20% mean return − the task's mean seed-episode return) / (CEM's mean last-20% return
//! − that): 0 is what random actions gain, 1 what CEM gains on average. CEM's mean comes from the
//! same trials, so every bootstrap replicate resamples a task's seeds — all planners of a seed
//! together — and recomputes it. A task where CEM does not beat random actions has no scale (its
//! scores would change sign) and is left out, named. P(A > B) is read from the paired returns
//! themselves (the normalisation is increasing, so it cannot move it); where every pair agrees, the
//! bootstrap has nothing to resample and the exact Clopper–Pearson interval of k in n replaces it.

use std::fmt::Write;

use super::stats::{clopper_pearson, stratified_bootstrap};
use super::verdicts::Verdicts;
use crate::experiment::ManifestKind;

/// One seed of a task: its last-20% mean return per planner of the budget's [`Roster`] (NaN:
/// not run).
type SeedRow = Vec<f64>;

/// The planners one budget's summary compares, read from its runs' comparisons
/// (`Verdicts::comparisons`, the manifests' data): every B in order, then every A, each once.
/// The first, the first comparison's B, is the reference whose mean gain over random actions is
/// a task's scale (CEM in the paper's manifests).
struct Roster {
    planners: Vec<String>,
    pairs: Vec<(String, String)>,
}

impl Roster {
    /// The roster of the first run of `kind` that compares any pair.
    fn of(analysed: &[(String, Verdicts)], kind: ManifestKind) -> Option<Roster> {
        let pairs = analysed.iter().filter(|(_, v)| v.kind == kind).map(|(_, v)| &v.comparisons).find(|c| !c.is_empty())?.clone();
        let mut planners: Vec<String> = Vec::new();
        for p in pairs.iter().map(|(_, b)| b).chain(pairs.iter().map(|(a, _)| a)) {
            if !planners.contains(p) {
                planners.push(p.clone());
            }
        }
        Some(Roster { planners, pairs })
    }

    /// A planner's index in the roster.
    fn index(&self, planner: &str) -> usize {
        self.planners.iter().position(|p| p == planner).expect("a planner of the roster")
    }
}

/// One task: its seeds (every planner of a seed side by side) and its random-action baseline.
struct Task {
    name: String,
    baseline: f64,
    seeds: Vec<SeedRow>,
}

/// The scale of `seeds`: the reference's (the roster's first) mean gain over `baseline` (NaN
/// without the reference).
fn scale(seeds: &[SeedRow], baseline: f64) -> f64 {
    let r: Vec<f64> = seeds.iter().map(|s| s[0]).filter(|v| !v.is_nan()).collect();
    r.iter().sum::<f64>() / r.len() as f64 - baseline
}

/// The tasks of one budget kind (paper or reduced), from every analysed directory of that kind,
/// and the names of those left out because their reference does not beat random actions.
fn tasks(analysed: &[(String, Verdicts)], kind: ManifestKind, roster: &Roster) -> (Vec<Task>, Vec<String>) {
    let (mut out, mut left_out) = (Vec::new(), Vec::new());
    for (name, v) in analysed.iter().filter(|(_, v)| v.kind == kind) {
        for baseline in &v.seed_episode_mean {
            let env = baseline.env.as_str();
            let mut seeds: Vec<i64> = v.seeds.iter().filter(|s| s.env == env).map(|s| s.seed).collect();
            seeds.sort();
            seeds.dedup();
            let rows: Vec<SeedRow> = seeds
                .iter()
                .map(|&seed| -> SeedRow {
                    roster
                        .planners
                        .iter()
                        .map(|p| v.seeds.iter().find(|s| s.env == env && s.planner == *p && s.seed == seed).map_or(f64::NAN, |s| s.last_20))
                        .collect()
                })
                .filter(|row: &SeedRow| !row[0].is_nan())
                .collect();
            if rows.is_empty() {
                continue;
            }
            let task = Task { name: format!("{env} ({name})"), baseline: baseline.mean, seeds: rows };
            if scale(&task.seeds, task.baseline) > 1e-9 {
                out.push(task);
            } else {
                left_out.push(task.name);
            }
        }
    }
    (out, left_out)
}

/// The pooled IQM of `planner`'s normalised scores over `tasks` (each task's scale from the same
/// seeds); NaN when a task's reference does not beat random actions on them.
fn pooled_iqm(tasks: &[(f64, Vec<SeedRow>)], planner: usize) -> f64 {
    let mut scores = Vec::new();
    for (baseline, seeds) in tasks {
        let s = scale(seeds, *baseline);
        if s.is_nan() || s <= 0.0 {
            return f64::NAN;
        }
        scores.extend(seeds.iter().map(|row| row[planner]).filter(|v| !v.is_nan()).map(|r| (r - baseline) / s));
    }
    interquartile_mean(&scores)
}

/// The pooled IQM of `planner`'s scores over `tasks` with its 95% stratified-bootstrap interval,
/// every replicate resampling each task's seeds (all planners of a seed together) and recomputing
/// the task's scale from them: (IQM, low, high).
fn iqm_interval(tasks: &[Task], planner: usize, rng: &mut rand_chacha::ChaCha8Rng) -> (f64, f64, f64) {
    let strata: Vec<Vec<SeedRow>> = tasks.iter().map(|t| t.seeds.clone()).collect();
    let with = |s: &[Vec<SeedRow>]| -> Vec<(f64, Vec<SeedRow>)> { tasks.iter().map(|t| t.baseline).zip(s.iter().cloned()).collect() };
    stratified_bootstrap(&strata, |s| pooled_iqm(&with(s), planner), rng)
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

/// The summary's section of `report/README.md`, or nothing when no task has scores.
pub fn section(out: &mut String, analysed: &[(String, Verdicts)]) {
    let budgets = [(ManifestKind::Paper, "paper"), (ManifestKind::Reduced, "reduced")];
    let with_tasks: Vec<(&str, Roster, Vec<Task>, Vec<String>)> = budgets
        .iter()
        .filter_map(|&(k, name)| Roster::of(analysed, k).map(|r| (k, name, r)))
        .map(|(k, name, roster)| {
            let (t, l) = tasks(analysed, k, &roster);
            (name, roster, t, l)
        })
        .filter(|(_, _, t, l)| !t.is_empty() || !l.is_empty())
        .collect();
    let Some(reference) = with_tasks.first().map(|(_, r, _, _)| r.planners[0].clone()) else { return };
    // The tasks and seeds it pools, as the data have them.
    let most_tasks = with_tasks.iter().map(|(_, _, t, _)| t.len()).max().unwrap_or(0);
    let most_seeds = with_tasks.iter().flat_map(|(_, _, t, _)| t.iter().map(|t| t.seeds.len())).max().unwrap_or(0);
    write!(
        out,
        "\n## Cross-task summary (secondary, descriptive)\n\nThe verdicts above are the paired per-task tests; this pools the tasks (an \
         environment at one budget) as rliable does, and decides nothing: with at most {most_tasks} task{} of at most {most_seeds} seeds a \
         budget it is a description. A \
         trial's score is (its last-20% mean return − the task's mean seed-episode return) / ({reference}'s mean last-20% return − that): \
         0 is what random actions reach, 1 {reference}'s average; a task where {reference} does not beat random actions is left out, named. \
         Sparse Mountain Car's returns are 0 or 1 a step past the goal, so its scores take few values (a seed of all successes \
         scores 1/({reference}'s success rate)). IQM: the mean of the middle half of all scores, 95% stratified-bootstrap interval \
         (10,000 replicates from the ChaCha stream `analysis-bootstrap`, each resampling every task's seeds — all planners of a \
         seed together — and recomputing {reference}'s mean, the scale, from them). P(A > B), for the pairs the runs compare and \
         {reference} against each other planner: per task the share of paired seeds on \
         which A's return beats B's (ties ½), averaged over tasks, with the same bootstrap over paired seeds; where every pair \
         agrees, the exact Clopper–Pearson interval of k in n instead (a bootstrap of identical pairs has no width).\n\n",
        if most_tasks == 1 { "" } else { "s" }
    )
    .unwrap();
    out.push_str("| budget | tasks | planner | scores | IQM [95% CI] |\n|---|---:|---|---:|---:|\n");
    let mut pairs_table = String::from("\n| budget | A | B | paired seeds | P(A > B) [95% CI] |\n|---|---|---|---:|---:|\n");
    let mut left = Vec::new();
    for (budget, roster, tasks, left_out) in &with_tasks {
        left.extend(left_out.iter().map(|t| format!("{t}, {budget} budget")));
        if tasks.is_empty() {
            continue;
        }
        let mut rng = crate::rng::stream(&["analysis-bootstrap", budget]);
        for (k, planner) in roster.planners.iter().enumerate() {
            let n: usize = tasks.iter().map(|t| t.seeds.iter().filter(|r| !r[k].is_nan()).count()).sum();
            if n == 0 {
                continue;
            }
            let (iqm, lo, hi) = iqm_interval(tasks, k, &mut rng);
            let interval = if lo.is_nan() || hi.is_nan() { "(a replicate with no scale)".to_string() } else { format!("[{lo:.2}, {hi:.2}]") };
            writeln!(out, "| {budget} | {} | {planner} | {n} | {iqm:.2} {interval} |", tasks.len()).unwrap();
        }
        // The runs' pairs, then the reference against each planner it is not yet paired with.
        let mut pairs = roster.pairs.clone();
        for p in &roster.planners[1..] {
            if !pairs.iter().any(|(a, b)| (a == p && *b == roster.planners[0]) || (b == p && *a == roster.planners[0])) {
                pairs.push((roster.planners[0].clone(), p.clone()));
            }
        }
        for (a, b) in &pairs {
            let (ka, kb) = (roster.index(a), roster.index(b));
            let strata: Vec<Vec<(f64, f64)>> = tasks
                .iter()
                .map(|t| t.seeds.iter().filter(|r| !r[ka].is_nan() && !r[kb].is_nan()).map(|r| (r[ka], r[kb])).collect::<Vec<_>>())
                .filter(|p| !p.is_empty())
                .collect();
            if strata.is_empty() {
                continue;
            }
            let n: usize = strata.iter().map(Vec::len).sum();
            let wins = strata.iter().flatten().filter(|(x, y)| x > y).count();
            let losses = strata.iter().flatten().filter(|(x, y)| x < y).count();
            let (p, lo, hi) = stratified_bootstrap(&strata, probability_of_improvement, &mut rng);
            let interval = if wins == n || losses == n {
                let (l, h) = clopper_pearson(wins as u64, n as u64, 0.05);
                format!("[{l:.2}, {h:.2}] (exact: {wins} of {n})")
            } else {
                format!("[{lo:.2}, {hi:.2}]")
            };
            writeln!(pairs_table, "| {budget} | {a} | {b} | {n} | {p:.2} {interval} |").unwrap();
        }
    }
    out.push_str(&pairs_table);
    if !left.is_empty() {
        writeln!(out, "\nLeft out, {reference} not beating random actions there (no scale): {}.", left.join("; ")).unwrap();
    }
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
    fn the_iqm_interval_matches_scipys_stratified_bootstrap() {
        // tests/fixtures/cross_task/cases.json: scipy.stats.bootstrap (percentile, one sample per
        // task, the scale recomputed per replicate), 100,000 replicates; the tolerance is five
        // Monte Carlo SDs of each end, measured by the script that made it.
        let fixture: serde_json::Value = serde_json::from_str(include_str!("../../tests/fixtures/cross_task/cases.json")).unwrap();
        let tasks: Vec<Task> = fixture["tasks"]
            .as_array()
            .unwrap()
            .iter()
            .enumerate()
            .map(|(k, t)| Task {
                name: format!("task {k}"),
                baseline: t["baseline"].as_f64().unwrap(),
                seeds: t["rows"].as_array().unwrap().iter().map(|r| (0..3).map(|i| r[i].as_f64().unwrap()).collect()).collect(),
            })
            .collect();
        for case in fixture["cases"].as_array().unwrap() {
            // The fixture's rows are cem, mcts-random, mcts-cem: the reference first.
            let planner = ["cem", "mcts-random", "mcts-cem"].iter().position(|p| *p == case["planner"].as_str().unwrap()).unwrap();
            let (iqm, low, high) = iqm_interval(&tasks, planner, &mut crate::rng::stream(&["analysis-bootstrap", "fixture"]));
            let want = |key: &str| case[key].as_f64().unwrap();
            assert!((iqm - want("iqm")).abs() < 1e-12, "{case}: IQM {iqm}");
            assert!((low - want("low")).abs() <= want("tolerance_low"), "{case}: low {low}");
            assert!((high - want("high")).abs() <= want("tolerance_high"), "{case}: high {high}");
        }
    }

    #[test]
    fn a_stratified_bootstrap_interval_holds_the_statistic_and_repeats_exactly() {
        let strata = vec![vec![1.0, 2.0, 3.0, 4.0, 5.0], vec![10.0, 11.0, 12.0]];
        let mean = |s: &[Vec<f64>]| s.concat().iter().sum::<f64>() / s.concat().len() as f64;
        let once = stratified_bootstrap(&strata, mean, &mut crate::rng::stream(&["analysis-bootstrap", "test"]));
        let again = stratified_bootstrap(&strata, mean, &mut crate::rng::stream(&["analysis-bootstrap", "test"]));
        assert_eq!(once, again, "the same stream, the same interval");
        assert!(once.1 <= once.0 && once.0 <= once.2 && once.1 < once.2, "{once:?}");
        // Stratified: every resample keeps 5 items of the first task and 3 of the second, so the
        // pooled mean never leaves [1·5 + 10·3, 5·5 + 12·3] / 8.
        assert!(once.1 >= 35.0 / 8.0 && once.2 <= 61.0 / 8.0, "{once:?}");
    }
}
