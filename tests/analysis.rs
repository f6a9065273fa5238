//! Analysis reads the results files and writes a figure and a table whose numbers agree with
//! a calculation done here from the CSVs directly.

use crate::common::*;

fn mean_std(xs: &[f64]) -> (f64, f64) {
    let n = xs.len() as f64;
    let mean = xs.iter().sum::<f64>() / n;
    let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, var.sqrt())
}

#[test]
fn analyze_writes_a_figure_and_a_summary_from_the_results_files() {
    let dir = tempfile::tempdir().unwrap();
    let manifest = write_manifest(dir.path(), "small.toml", SMALL);
    let results = dir.path().join("results");
    assert!(run(&manifest, &results, &[], &[]).status.success());
    let report = dir.path().join("report");
    let out = bin().arg("analyze").arg(results.join("small")).arg("--report").arg(&report).output().unwrap();
    assert!(out.status.success(), "{}", stderr(&out));

    let svg = std::fs::read_to_string(report.join("small/pendulum.svg")).unwrap();
    assert!(svg.starts_with("<svg"));
    for label in ["random__action_repeat-1 (n = 2)", "random__action_repeat-2 (n = 2)", "episode"] {
        assert!(svg.contains(label), "legend/axis `{label}` in the figure");
    }
    let index = std::fs::read_to_string(report.join("README.md")).unwrap();
    assert!(index.contains("## small") && index.contains("(small/pendulum.svg)"), "{index}");
    let best = std::fs::read_to_string(report.join("small/pendulum-running-max.svg")).unwrap();
    assert!(best.contains("best return so far") && best.contains("random__action_repeat-2 (n = 2)"));

    // The final-return cell, recomputed from the two seeds' CSVs.
    let last_return = |seed: u64| -> f64 {
        let csv = std::fs::read_to_string(results.join(format!("small/pendulum/random__action_repeat-2/seed-{seed}.csv"))).unwrap();
        csv.lines().last().unwrap().split(',').nth(2).unwrap().parse().unwrap()
    };
    let (mean, std) = mean_std(&[last_return(3), last_return(7)]);
    let summary = std::fs::read_to_string(report.join("small/summary.md")).unwrap();
    assert!(summary.contains("Produced by 4 trial(s) of") && summary.contains("4 episodes per trial (1 seed episodes), seeds 3, 7"), "{summary}");
    let row = summary.lines().find(|l| l.contains("| random__action_repeat-2 |")).expect("a row per planner");
    assert!(row.contains(&format!("{mean:.2} ± {std:.2}")), "{row} vs {mean:.2} ± {std:.2}");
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
    assert!(summary.contains("Left out, not complete (1)"), "{summary}");
    assert!(summary.contains("| random__action_repeat-1 | 1 |"), "only the finished seed counts: {summary}");
}

#[test]
fn analyze_of_a_missing_directory_is_bad_input() {
    let out = bin().args(["analyze", "/nonexistent/results/x"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn analyze_reads_planners_whose_columns_differ_in_type() {
    // random's model_evals is 0 (an integer), cem's a mean like 576.5, and random's info_gain is
    // empty throughout: the loader must not let polars infer a different type per file.
    let dir = tempfile::tempdir().unwrap();
    let text = SMALL.replace("[model]", "[[planners]]\nkind = \"cem\"\nhorizon = 2\niterations = 1\ncandidates = 8\ntop_k = 2\nlambda = 0.5\nsamples_per_member = 2\n\n[model]");
    let manifest = write_manifest(dir.path(), "mixed.toml", &text);
    let results = dir.path().join("results");
    assert!(run(&manifest, &results, &[], &[]).status.success());
    let report = dir.path().join("report");
    let out = bin().arg("analyze").arg(results.join("small")).arg("--report").arg(&report).output().unwrap();
    assert!(out.status.success(), "{}", stderr(&out));
    let summary = std::fs::read_to_string(report.join("small/summary.md")).unwrap();
    assert!(summary.contains("| cem__action_repeat-1 |") && summary.contains("| random__action_repeat-1 |"), "{summary}");
}
