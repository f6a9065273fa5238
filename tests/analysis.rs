//! Analysis reads the results files and writes a figure and a table whose numbers agree with
//! a calculation done here from the CSVs directly.

use crate::common::*;

/// Run `text` as `small.toml` and analyze it: (temp dir, results root, report root).
fn run_and_analyze(text: &str) -> (tempfile::TempDir, std::path::PathBuf, std::path::PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let manifest = write_manifest(dir.path(), "small.toml", text);
    let results = dir.path().join("results");
    assert!(run(&manifest, &results, &[], &[]).status.success());
    let report = dir.path().join("report");
    let out = bin().arg("analyze").arg(results.join("small")).arg("--report").arg(&report).output().unwrap();
    assert!(out.status.success(), "{}", stderr(&out));
    (dir, results, report)
}

/// [`run_and_analyze`], and its `summary.md`: (temp dir, report root, summary).
fn analyzed_summary(text: &str) -> (tempfile::TempDir, std::path::PathBuf, String) {
    let (dir, _results, report) = run_and_analyze(text);
    let summary = std::fs::read_to_string(report.join("small/summary.md")).unwrap();
    (dir, report, summary)
}

/// Asserts that `text` holds every one of `wants`, naming the first missing.
fn contains_all(text: &str, wants: &[&str]) {
    for want in wants {
        assert!(text.contains(want), "{want:?} missing from\n{text}");
    }
}

fn mean_std(xs: &[f64]) -> (f64, f64) {
    let n = xs.len() as f64;
    let mean = xs.iter().sum::<f64>() / n;
    let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, var.sqrt())
}

#[test]
fn analyze_writes_a_figure_and_a_summary_from_the_results_files() {
    let (_dir, results, report) = run_and_analyze(SMALL);
    let svg = std::fs::read_to_string(report.join("small/pendulum.svg")).unwrap();
    assert!(svg.starts_with("<svg"));
    // The legend: each variant's label, beneath it the seeds, the sweep's first value named the
    // reference.
    for label in ["\nrandom__action_repeat-1\n", "\n(reference, n = 2)\n", "\nrandom__action_repeat-2\n", "\n(n = 2)\n", "episode"] {
        assert!(svg.contains(label), "legend/axis `{label}` in the figure");
    }
    let index = std::fs::read_to_string(report.join("README.md")).unwrap();
    assert!(index.contains("## small") && index.contains("(small/pendulum.svg)"), "{index}");
    let best = std::fs::read_to_string(report.join("small/pendulum-running-max.svg")).unwrap();
    assert!(best.contains("best return so far") && best.contains("\nrandom__action_repeat-2\n"));

    // The final-return cell, recomputed from the two seeds' CSVs.
    let last_return = |seed: u64| -> f64 {
        let csv = std::fs::read_to_string(results.join(format!("small/pendulum/random__action_repeat-2/seed-{seed}.csv"))).unwrap();
        csv.lines().last().unwrap().split(',').nth(2).unwrap().parse().unwrap()
    };
    let (mean, std) = mean_std(&[last_return(3), last_return(7)]);
    let summary = std::fs::read_to_string(report.join("small/summary.md")).unwrap();
    assert!(summary.contains("Produced by 4 trial(s) of") && summary.contains("3 planned episodes per trial after 1 seed episode, seeds 3, 7"), "{summary}");
    // The cell of the `final return` column (by the table's header), not any cell of the row.
    let cells = |l: &str| l.split('|').map(|c| c.trim().to_string()).collect::<Vec<String>>();
    let header = summary.lines().find(|l| l.starts_with("| env | planner |")).expect("the planners table");
    let column = cells(header).iter().position(|c| *c == "final return").expect("a final-return column");
    let row = summary.lines().find(|l| l.contains("| random__action_repeat-2 |")).expect("a row per planner");
    assert_eq!(cells(row)[column], format!("{mean:.2} ± {std:.2}"), "{row}");
}

#[test]
fn analyze_leaves_out_unfinished_trials_and_says_so() {
    let dir = tempfile::tempdir().unwrap();
    let manifest = write_manifest(dir.path(), "small.toml", SMALL);
    let results = dir.path().join("results");
    let out = run(&manifest, &results, &["--threads", "1"], &[("MCTS_CEM_HALT_AFTER", "6")]);
    assert_eq!(out.status.code(), Some(99));
    let report = dir.path().join("report");
    let out = bin().arg("analyze").arg(results.join("small")).arg("--report").arg(&report).output().unwrap();
    assert!(out.status.success(), "{}", stderr(&out));
    let summary = std::fs::read_to_string(report.join("small/summary.md")).unwrap();
    assert!(summary.contains("Left out of every figure and table, not complete (1)"), "{summary}");
    assert!(summary.contains("| random__action_repeat-1 | 1 |"), "only the finished seed counts: {summary}");
}

#[test]
fn analyzing_results_skips_a_manifest_with_no_finished_trial_and_says_so() {
    let dir = tempfile::tempdir().unwrap();
    let results = dir.path().join("results");
    assert!(run(&write_manifest(dir.path(), "small.toml", SMALL), &results, &[], &[]).status.success());
    // Another manifest halted after its first episode: no trial of it is complete.
    let first = write_manifest(dir.path(), "first.toml", &SMALL.replace("name = \"small\"", "name = \"first\""));
    assert_eq!(run(&first, &results, &["--threads", "1"], &[("MCTS_CEM_HALT_AFTER", "1")]).status.code(), Some(99));
    let report = dir.path().join("report");
    let out = bin().arg("analyze").arg(&results).arg("--report").arg(&report).output().unwrap();
    assert!(out.status.success(), "{}", stderr(&out));
    let said = format!("skipped {}: no trial finished yet (1 under way or stopped, 0 failed)", results.join("first").display());
    assert!(stdout(&out).contains(&said), "{}", stdout(&out));
    assert!(report.join("small/summary.md").exists() && !report.join("first").exists());
    // Alone, the same directory is bad input.
    let out = bin().arg("analyze").arg(results.join("first")).arg("--report").arg(&report).output().unwrap();
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(stderr(&out).contains("no finished trials"), "{}", stderr(&out));
}

#[test]
fn analyzing_results_names_the_failed_trials_of_a_manifest_with_none_finished_and_fails() {
    let dir = tempfile::tempdir().unwrap();
    let results = dir.path().join("results");
    assert!(run(&write_manifest(dir.path(), "small.toml", SMALL), &results, &[], &[]).status.success());
    // Every trial of `tiny` (one planner, two seeds) fails on NaN returns.
    let out = run(&write_manifest(dir.path(), "tiny.toml", TINY_CEM), &results, &[], &[("MCTS_CEM_NAN_RETURNS", "1")]);
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    let report = dir.path().join("report");
    let out = bin().arg("analyze").arg(&results).arg("--report").arg(&report).output().unwrap();
    assert_eq!(out.status.code(), Some(1), "a failure is not skipped quietly: {}", stdout(&out));
    let err = stderr(&out);
    for seed in [1, 2] {
        let json = results.join(format!("tiny/pendulum/cem/seed-{seed}.json"));
        assert!(err.contains(&format!("{}: the trial failed", json.display())) && err.contains("NaN candidate returns"), "{err}");
    }
    assert!(stdout(&out).contains("no trial finished yet (0 under way or stopped, 2 failed)"), "{}", stdout(&out));
    assert!(report.join("small/summary.md").exists() && !report.join("tiny").exists(), "the others are analysed");
}

#[test]
fn analyze_of_a_missing_directory_is_bad_input() {
    let out = bin().args(["analyze", "/nonexistent/results/x"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn analyze_of_a_manifest_reads_the_results_directory_of_its_name_not_of_its_file() {
    // `make replicate-2core` analyses each manifest it ran: experiments/paper-2core/pendulum.toml
    // is named `pendulum-2core`, so its results are in results/pendulum-2core, not results/pendulum.
    let dir = tempfile::tempdir().unwrap();
    let manifest = write_manifest(dir.path(), "file-stem.toml", SMALL);
    let analyze = || bin().current_dir(dir.path()).arg("analyze").arg("file-stem.toml").output().unwrap();
    let out = analyze();
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    let err = stderr(&out);
    assert!(err.contains("file-stem.toml") && err.contains("results/small") && err.contains("does not exist yet"), "{err}");
    assert!(!dir.path().join("report").exists());
    let results = dir.path().join("results");
    assert!(run(&manifest, &results, &[], &[]).status.success());
    let out = analyze();
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(dir.path().join("report/small/summary.md").is_file() && !dir.path().join("report/file-stem").exists());
}

#[test]
fn analyze_reads_planners_whose_columns_differ_in_type() {
    // random's model_evals is 0 (an integer), cem's a mean like 576.5, and random's info_gain is
    // empty throughout: the loader must not let polars infer a different type per file.
    let dir = tempfile::tempdir().unwrap();
    let text = SMALL.replace(
        "[model]",
        "[[planners]]\nkind = \"cem\"\nhorizon = 2\niterations = 1\ncandidates = 8\ntop_k = 2\nlambda = 0.5\nsamples_per_member = 2\n\n[model]",
    );
    let manifest = write_manifest(dir.path(), "mixed.toml", &text);
    let results = dir.path().join("results");
    assert!(run(&manifest, &results, &[], &[]).status.success());
    let report = dir.path().join("report");
    let out = bin().arg("analyze").arg(results.join("small")).arg("--report").arg(&report).output().unwrap();
    assert!(out.status.success(), "{}", stderr(&out));
    let summary = std::fs::read_to_string(report.join("small/summary.md")).unwrap();
    assert!(summary.contains("| cem__action_repeat-1 |") && summary.contains("| random__action_repeat-1 |"), "{summary}");
}

#[test]
fn metrics_intervals_and_paired_differences_of_a_hand_made_results_set() {
    use mcts_cem::analysis::{comparisons, planner_rows, seed_compute, seed_metrics, COMPUTE};
    use polars::prelude::*;
    // Two planners × three seeds × (one seed episode + five planned); a planned episode's
    // return = base(planner, seed) + its index among the planned, the seed episode's a lucky
    // 1000 that must count for nothing. cem: base 0, 10, 20; mcts-cem: base 1, 13, 20 → paired
    // differences 1, 3, 0 (every metric).
    // Model evaluations per decision: 0 in seed episodes (which count for nothing), then cem's
    // 157,500 and mcts-cem's 160,000 + its seed + 2 × its planned index.
    let (mut env, mut planner, mut seed, mut episode, mut phase, mut ret, mut evals) = (vec![], vec![], vec![], vec![], vec![], vec![], vec![]);
    for (p, bases) in [("cem", [0.0, 10.0, 20.0]), ("mcts-cem", [1.0, 13.0, 20.0])] {
        for (s, base) in bases.iter().enumerate() {
            for e in 0..6 {
                env.push("pendulum");
                planner.push(p);
                seed.push(s as f64);
                episode.push(e as f64);
                phase.push(if e == 0 { "seed" } else { "plan" });
                ret.push(if e == 0 { 1000.0 } else { base + (e - 1) as f64 });
                evals.push(match (e, p) {
                    (0, _) => 0.0,
                    (_, "cem") => 157_500.0,
                    _ => 160_000.0 + s as f64 + 2.0 * (e - 1) as f64,
                });
            }
        }
    }
    let frame =
        df!("env" => env, "planner" => planner, "seed" => seed, "episode" => episode, "phase" => phase, "return" => ret, "model_evals" => evals).unwrap();
    let metrics = seed_metrics(&frame).unwrap();
    assert_eq!(metrics.len(), 6);
    // Final = base + 4; last 20% of 5 planned episodes = the last one; best = base + 4, not the
    // seed episode's 1000.
    assert_eq!(metrics[1].values, [14.0, 14.0, 14.0]);
    let rows = planner_rows(&metrics, &seed_compute(&frame).unwrap());
    let compute = |p: &str| rows.iter().find(|r| r.planner == p && r.metric == COMPUTE).unwrap().interval;
    assert_eq!((compute("cem").n, compute("cem").mean), (3, 157_500.0));
    // mcts-cem's trials: 160,000 + seed + the mean of 0, 2, 4, 6, 8 = 160,004 + seed; mean over seeds 160,005.
    assert_eq!(compute("mcts-cem").mean, 160_005.0);
    let cem_final = &rows.iter().find(|r| r.planner == "cem" && r.metric == "final return").unwrap().interval;
    // Mean 14, s = 10, t(0.975, 2) = 4.302653 → half-width 24.8414.
    assert!((cem_final.mean - 14.0).abs() < 1e-12 && (cem_final.std - 10.0).abs() < 1e-12);
    assert!((cem_final.high - 14.0 - 4.302653 * 10.0 / 3f64.sqrt()).abs() < 1e-4, "{cem_final:?}");
    let diff = comparisons(&metrics, &[("mcts-cem".to_string(), "cem".to_string())])
        .into_iter()
        .find(|c| c.a == "mcts-cem" && c.b == "cem" && c.metric == "best return")
        .unwrap();
    // Differences 1, 3, 0: mean 4/3, s = √(7/3).
    let (m, s) = mean_std(&[1.0, 3.0, 0.0]);
    assert_eq!(diff.interval.n, 3);
    assert!((diff.interval.mean - m).abs() < 1e-12 && (diff.interval.std - s).abs() < 1e-12, "{diff:?}");
    assert!(diff.interval.low < 0.0 && diff.interval.high > 0.0, "three seeds cannot resolve this difference: {diff:?}");
}

#[test]
fn a_sweep_is_compared_variant_by_variant_against_its_first_value_and_claims_stay_with_the_paper() {
    // The sweep's values in the order [2, 1]: the reference is action_repeat = 2, as the
    // manifest lists it first (not the labels' sorted order).
    let (_dir, results, report) = run_and_analyze(&SMALL.replace("values = [1, 2]", "values = [2, 1]"));
    let summary = std::fs::read_to_string(report.join("small/summary.md")).unwrap();
    assert!(summary.contains("## Ablation: each variant against the reference"), "{summary}");
    let final_return = |label: &str, seed: u64| -> f64 {
        let csv = std::fs::read_to_string(results.join(format!("small/pendulum/{label}/seed-{seed}.csv"))).unwrap();
        csv.lines().last().unwrap().split(',').nth(2).unwrap().parse().unwrap()
    };
    let diff = |seed| final_return("random__action_repeat-1", seed) - final_return("random__action_repeat-2", seed);
    let mean = (diff(3) + diff(7)) / 2.0;
    let row = summary
        .lines()
        .find(|l| l.starts_with("| pendulum | random__action_repeat-1 | random__action_repeat-2 | final return | 2 |"))
        .unwrap_or_else(|| panic!("the variant against the first value, paired over both seeds: {summary}"));
    assert!(row.contains(&format!("| {mean:.3} |")), "{row} vs mean {mean:.3}");
    let figure = std::fs::read_to_string(report.join("small/ablation-pendulum-random.svg")).unwrap();
    assert!(figure.contains("action_repeat-2") && figure.contains("action_repeat-1") && figure.contains("last-20% mean return"));
    // Not a manifest of experiments/paper/: no claims section, and no "(yet)".
    assert!(!summary.contains("The paper's claims") && !summary.contains("yet"), "{summary}");
    let csv = std::fs::read_to_string(report.join("small/summary.csv")).unwrap();
    assert!(csv.lines().any(|l| l.starts_with("variant,pendulum,random__action_repeat-1 − random__action_repeat-2,final return,2,")), "{csv}");
}

#[test]
fn any_per_episode_column_is_drawn_on_request_and_an_unknown_one_is_bad_input() {
    let dir = tempfile::tempdir().unwrap();
    let manifest = write_manifest(dir.path(), "tiny.toml", TINY_CEM);
    let results = dir.path().join("results");
    assert!(run(&manifest, &results, &[], &[]).status.success());
    let report = dir.path().join("report");
    let analyze = |extra: &[&str]| bin().arg("analyze").arg(results.join("tiny")).arg("--report").arg(&report).args(extra).output().unwrap();
    let out = analyze(&["--metric", "model_error", "--metric", "sigma0"]);
    assert!(out.status.success(), "{}", stderr(&out));
    for column in ["model_error", "sigma0"] {
        let svg = std::fs::read_to_string(report.join(format!("tiny/pendulum-{column}.svg"))).unwrap();
        assert!(svg.contains(&format!("{column} per episode")) && svg.contains("\ncem\n") && svg.contains("\n(n = 2)\n"), "{column}");
    }
    // The trajectory figure: the last planned episode of the lowest seed every planner finished.
    let trajectory = std::fs::read_to_string(report.join("tiny/pendulum-trajectory.svg")).unwrap();
    assert!(
        trajectory.contains("the last planned episode of seed 1") && trajectory.contains("\ncem\n") && trajectory.contains("(10 decisions)"),
        "{trajectory}"
    );
    let bad = analyze(&["--metric", "not_a_column"]);
    assert_eq!(bad.status.code(), Some(2));
    assert!(stderr(&bad).contains("not_a_column") && stderr(&bad).contains("\"model_error\""), "{}", stderr(&bad));
}

/// The last-20% mean return of one trial, from its CSV (the last ⌈planned / 5⌉ planned rows).
fn last_20(results: &std::path::Path, planner: &str, seed: u64, planned: usize) -> f64 {
    let csv = std::fs::read_to_string(results.join(format!("{planner}/seed-{seed}.csv"))).unwrap();
    let returns: Vec<f64> = csv.lines().skip(1).map(|l| l.split(',').nth(2).unwrap().parse().unwrap()).collect();
    let tail = &returns[returns.len() - planned.div_ceil(5)..];
    tail.iter().sum::<f64>() / tail.len() as f64
}

#[test]
fn the_front_page_opens_with_the_claims_then_the_ablations_then_the_hand_written_explanations() {
    let dir = tempfile::tempdir().unwrap();
    let (paper_dir, ablations_dir) = (dir.path().join("experiments/paper"), dir.path().join("experiments/ablations"));
    std::fs::create_dir_all(&paper_dir).unwrap();
    std::fs::create_dir_all(&ablations_dir).unwrap();
    // A "paper" manifest whose planners carry the paper's labels (random actions, so it is quick).
    let planners = ["mcts-cem", "cem", "mcts-random"].map(|l| format!("[[planners]]\nkind = \"random\"\nlabel = \"{l}\"\n")).join("\n");
    let paper = SMALL.replace("name = \"small\"", "name = \"tiny-paper\"").replace("[[planners]]\nkind = \"random\"\nlabel = \"random\"\n", &planners);
    // Its claim is data: the front page's rows come from the manifests' `[[claims]]` alone.
    let claim = "[[claims]]\nid = \"pm\"\nclaim = \"MCTS-CEM beats MCTS-Random\"\na = \"mcts-cem\"\nb = \"mcts-random\"\nmetric = \"return\"\n\
                 window = \"last-20%\"\nhypothesis = \"greater\"\nalpha = 0.025\nregistered = \"before\"\nsource = \"stated here\"\n";
    let paper = paper.split("[[sweeps]]").next().unwrap().to_string() + "\n" + claim;
    let manifests = [write_manifest(&paper_dir, "tiny.toml", &paper), write_manifest(&ablations_dir, "small.toml", SMALL)];
    std::fs::write(dir.path().join("experiments/explanations.md"), "# Explanations\n\nWhy-marker: written by a person.\n").unwrap();
    let (results, report) = (dir.path().join("results"), dir.path().join("report"));
    for (manifest, name) in manifests.iter().zip(["tiny-paper", "small"]) {
        assert!(run(manifest, &results, &[], &[]).status.success());
        let out = bin().arg("analyze").arg(results.join(name)).arg("--report").arg(&report).output().unwrap();
        assert!(out.status.success(), "{}", stderr(&out));
    }
    let index = std::fs::read_to_string(report.join("README.md")).unwrap();
    let at = |s: &str| index.find(s).unwrap_or_else(|| panic!("`{s}` in {index}"));
    assert!(at("## The paper's claims") < at("## Ablations") && at("## Ablations") < at("## Explanations") && at("## Explanations") < at("## small"));
    assert!(index.contains("Why-marker: written by a person.") && !index.contains("\n# Explanations"), "{index}");
    // The Pendulum row: the paired difference recomputed here from the CSVs.
    let pendulum = results.join("tiny-paper/pendulum");
    let d: Vec<f64> = [3, 7].iter().map(|&s| last_20(&pendulum, "mcts-cem", s, 3) - last_20(&pendulum, "mcts-random", s, 3)).collect();
    let row = index.lines().find(|l| l.starts_with("| pendulum | `pm`: mcts-cem > mcts-random |")).unwrap_or_else(|| panic!("{index}"));
    assert!(row.contains(&format!("{:.2} [", (d[0] + d[1]) / 2.0)), "{row} vs {d:?}");
    assert!(row.contains("reduced") || row.contains("the paper's"), "{row}");
    // No other claim is invented: an environment no manifest states a claim about has no row.
    assert!(!index.lines().any(|l| l.starts_with("| sparse-mountain-car |") || l.starts_with("| halfcheetah-")), "{index}");
    // The ablation's line: action repeat 2 − 1 (the sweep's first value), paired per seed.
    let small = results.join("small/pendulum");
    let d: Vec<f64> = [3, 7].iter().map(|&s| last_20(&small, "random__action_repeat-2", s, 3) - last_20(&small, "random__action_repeat-1", s, 3)).collect();
    let line = index.lines().find(|l| l.starts_with("- **small**")).unwrap_or_else(|| panic!("{index}"));
    assert!(line.contains(&format!("random__action_repeat-2 − random__action_repeat-1: {:+.1}", (d[0] + d[1]) / 2.0)), "{line} vs {d:?}");
    // The claims live in the paper's directory only.
    let verdicts = std::fs::read_to_string(report.join("small/verdicts.json")).unwrap();
    assert!(verdicts.contains("\"kind\": \"ablation\"") && verdicts.contains("\"claims\": []"), "{verdicts}");
}

#[test]
fn analyze_of_a_tree_outside_results_without_report_is_refused_and_the_committed_report_untouched() {
    // A scratch run of a committed manifest, named like the committed tree (`$T/pendulum`, as
    // `run experiments/paper/pendulum.toml --results $T` would leave it), analysed from the
    // repository root with no --report.
    let scratch = tempfile::tempdir().unwrap();
    let tree_of = |from: &std::path::Path, to: &std::path::Path| {
        for (name, bytes) in tree(from) {
            let path = to.join(name);
            std::fs::create_dir_all(path.parent().unwrap()).unwrap();
            std::fs::write(path, bytes).unwrap();
        }
    };
    tree_of(&repo().join("results/pendulum"), &scratch.path().join("pendulum"));
    let before = tree(&repo().join("report"));
    let out = bin().current_dir(repo()).arg("analyze").arg(scratch.path().join("pendulum")).output().unwrap();
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(stderr(&out).contains("--report") && stderr(&out).contains("not inside ./results/"), "{}", stderr(&out));
    assert!(tree(&repo().join("report")) == before, "report/ changed");
    // With --report it goes where it is told.
    let elsewhere = scratch.path().join("report");
    let out = bin().current_dir(repo()).arg("analyze").arg(scratch.path().join("pendulum")).arg("--report").arg(&elsewhere).output().unwrap();
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(elsewhere.join("pendulum/summary.md").is_file());
    assert!(tree(&repo().join("report")) == before, "report/ changed");
}

#[test]
fn baselines_beyond_the_paper_are_compared_with_their_compute_beside_the_returns() {
    let top = "name = \"small\"\nkind = \"baselines\"\ncompare = [[\"icem\", \"cem\"], [\"mppi\", \"cem\"]]";
    let text = TINY_CEM.replace("name = \"tiny\"", top)
        + r#"
[[planners]]
kind = "icem"
label = "icem"
[planners.cem]
horizon = 2
iterations = 2
candidates = 12
top_k = 3

[[planners]]
kind = "mppi"
label = "mppi"
horizon = 2
iterations = 2
population = 10
"#;
    let (_dir, report, summary) = analyzed_summary(&text);
    contains_all(
        &summary,
        &[
            "| icem − cem |",
            "| mppi − cem |",
            "Planners beyond the paper (docs/design.md §9): no claim of the paper is judged on these comparisons.",
            "| model evals per decision | 95% CI |",
        ],
    );
    // The compute: CEM 2 iterations × 12 candidates × 2 steps × 4 members; MPPI 2 × 10 × 2 × 4; iCEM
    // fewer than CEM (its population decays to max(2·3, ⌊12 / 1.25⌋) = 9 in iteration 2).
    let row = |p: &str| summary.lines().find(|l| l.starts_with(&format!("| pendulum | {p} |"))).unwrap_or_else(|| panic!("no {p} row")).to_string();
    assert!(row("cem").contains("| 192 ± 0 |"), "{}", row("cem"));
    assert!(row("mppi").contains("| 160 ± 0 |"), "{}", row("mppi"));
    assert!(row("icem").contains("| 168 ± 0 |"), "(12 + 9) × 2 × 4: {}", row("icem"));
    let csv = std::fs::read_to_string(report.join("small/summary.csv")).unwrap();
    assert!(csv.contains("planner,pendulum,icem,model evals per decision,2,168,"), "{csv}");
}

/// Three planners as the paper's manifests list them, the method under study last, labelled
/// `method` (not `mcts-cem`).
fn three_planners(method: &str) -> String {
    TINY_CEM.replace("name = \"tiny\"", "name = \"small\"")
        + &format!(
            r#"
[[planners]]
kind = "mcts-random"
label = "mcts-random"
horizon = 2
[planners.tree]
simulations = 4
children = 2
max_depth = 2

[[planners]]
kind = "mcts-cem"
label = "{method}"
[planners.cem]
horizon = 2
iterations = 2
candidates = 12
top_k = 3
[planners.tree]
simulations = 4
children = 2
max_depth = 2
"#
        )
}

#[test]
fn a_relabelled_or_swept_method_keeps_its_comparisons_and_its_paired_figure() {
    // The default pairs: the last planner listed against each before it, whatever its label.
    let (_dir, report, summary) = analyzed_summary(&three_planners("mcts-cem-big"));
    contains_all(&summary, &["| pendulum | mcts-cem-big − cem | final return | 2 |", "| pendulum | mcts-cem-big − mcts-random | final return | 2 |"]);
    let paired = std::fs::read_to_string(report.join("small/pendulum-paired.svg")).expect("the paired figure");
    assert!(paired.contains("mcts-cem-big minus each planner"), "its title names the method");
    let verdicts = std::fs::read_to_string(report.join("small/verdicts.json")).unwrap();
    assert!(verdicts.contains("\"mcts-cem-big\",\n      \"cem\""), "{verdicts}");

    // Swept over its tree's simulations (mcts-random too): each value against cem (not swept) and
    // against mcts-random at the same value.
    let swept = three_planners("mcts-cem") + "\n[[sweeps]]\nkey = \"planner.tree.simulations\"\nvalues = [4, 8]\nplanners = [\"mcts-random\", \"mcts-cem\"]\n";
    let (_dir, report, summary) = analyzed_summary(&swept);
    contains_all(
        &summary,
        &[
            "| pendulum | mcts-cem__simulations-4 − cem | final return | 2 |",
            "| pendulum | mcts-cem__simulations-8 − cem | final return | 2 |",
            "| pendulum | mcts-cem__simulations-4 − mcts-random__simulations-4 | final return | 2 |",
            "| pendulum | mcts-cem__simulations-8 − mcts-random__simulations-8 | final return | 2 |",
        ],
    );
    assert!(!summary.contains("mcts-cem__simulations-4 − mcts-random__simulations-8"), "no cross-value pair");
    let paired = std::fs::read_to_string(report.join("small/pendulum-paired.svg")).expect("the paired figure");
    assert!(paired.contains("each compared pair, A minus B"), "two variants of A: each curve named A − B");

    // A pair the manifest names, checked like every key: an unknown label is bad input.
    let dir = tempfile::tempdir().unwrap();
    let text = three_planners("mcts-cem").replace("name = \"small\"", "name = \"small\"\ncompare = [[\"mcts-cem\", \"cme\"]]");
    let manifest = write_manifest(dir.path(), "small.toml", &text);
    let out = run(&manifest, &dir.path().join("results"), &[], &[]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(stderr(&out).contains("small.toml:3: key `compare`: names \"cme\", which is no planner here"), "{}", stderr(&out));
}

#[test]
fn damaged_results_are_bad_input_naming_the_file_never_an_unfinished_trial() {
    let (dir, results) = ran_tiny();
    let trial = results.join("tiny/pendulum/cem");
    let (json, csv) = (trial.join("seed-1.json"), trial.join("seed-1.csv"));
    let (json_bytes, csv_bytes) = (std::fs::read(&json).unwrap(), std::fs::read(&csv).unwrap());
    let analyze = |what: &str, needle: &str, file: &std::path::Path| {
        let before = tree(&results);
        let out = bin().arg("analyze").arg(results.join("tiny")).arg("--report").arg(dir.path().join("report")).output().unwrap();
        assert_eq!(out.status.code(), Some(2), "{what}: {}", stderr(&out));
        assert!(stderr(&out).contains(&file.display().to_string()) && stderr(&out).contains(needle), "{what}: {}", stderr(&out));
        assert_eq!(tree(&results), before, "{what}: results untouched");
    };
    // A provenance cut short (it is written whole, so this is damage, not a trial under way).
    std::fs::write(&json, &json_bytes[..300]).unwrap();
    analyze("a truncated seed-1.json", "damaged provenance", &json);
    std::fs::write(&json, &json_bytes).unwrap();
    // A return that is no number: its bytes are not the ones the trial recorded.
    let text = String::from_utf8(csv_bytes.clone()).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let column = header.iter().position(|c| *c == "return").unwrap();
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    let mut cells: Vec<String> = lines[2].split(',').map(String::from).collect();
    cells[column] = "abc".into();
    lines[2] = cells.join(",");
    std::fs::write(&csv, lines.join("\n") + "\n").unwrap();
    analyze("a non-number in a return cell", "SHA-256", &csv);
    // Without a recorded checksum (older trials) the strict parse still refuses it.
    let record: serde_json::Value = serde_json::from_slice(&json_bytes).unwrap();
    let mut unsummed = record.clone();
    unsummed.as_object_mut().unwrap().remove("results_sha256");
    std::fs::write(&json, serde_json::to_string_pretty(&unsummed).unwrap()).unwrap();
    analyze("a non-number in a return cell, no checksum recorded", "column `return` is not numeric", &csv);
}
