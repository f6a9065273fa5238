//! `mcts-cem estimate`: projections from the bench figures, the 12-hour guard of `make
//! replicate`, and clear errors without figures.

use crate::common::{bin, stderr, write_manifest, TINY_CEM as MANIFEST};

/// A scratch directory with the manifest and, in `bench/`, figures: CEM at 1e-6 GFLOP/s (so
/// minutes a decision), training at 1 GFLOP/s.
fn setup() -> (tempfile::TempDir, std::path::PathBuf, std::path::PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let manifest = write_manifest(dir.path(), "tiny.toml", MANIFEST);
    let bench = dir.path().join("bench");
    std::fs::create_dir(&bench).unwrap();
    let plan = r#"[{"planner": "cem", "config": "pendulum", "gflops_sustained": 1e-6},
                   {"planner": "mcts-random", "config": "pendulum", "gflops_sustained": 1e-6}]"#;
    std::fs::write(bench.join("plan.json"), plan).unwrap();
    std::fs::write(bench.join("model.json"), r#"[{"kernel": "training epoch", "config": "pendulum", "gflops_sustained": 1.0}]"#).unwrap();
    (dir, manifest, bench)
}

fn estimate(args: &[&str]) -> std::process::Output {
    bin().arg("estimate").args(args).output().unwrap()
}

#[test]
fn estimate_prints_trials_and_projection_and_guards_long_runs() {
    let (dir, manifest, bench) = setup();
    let (m, b, r) = (manifest.to_str().unwrap(), bench.to_str().unwrap(), dir.path().join("results"));
    let r = r.to_str().unwrap();
    let out = estimate(&[m, "--bench", b, "--results", r]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(0), "{text}{}", stderr(&out));
    assert!(text.contains("pendulum / cem") && text.contains("2 trial(s) to run"), "{text}");
    // Each decision: 2 × 12 × 2 × 4 member evaluations of ~600 FLOPs at 1e-6 GFLOP/s ≈ 2 min,
    // 20 decisions a trial: over a limit of 0.5 h.
    let over = estimate(&[m, "--bench", b, "--results", r, "--limit-hours", "0.5"]);
    assert_eq!(over.status.code(), Some(3), "{}", stderr(&over));
    assert!(stderr(&over).contains("CONFIRM=1"), "{}", stderr(&over));
    let confirmed = estimate(&[m, "--bench", b, "--results", r, "--limit-hours", "0.5", "--confirmed"]);
    assert_eq!(confirmed.status.code(), Some(0));
}

#[test]
fn estimate_without_bench_figures_is_bad_input_naming_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let manifest = write_manifest(dir.path(), "tiny.toml", MANIFEST);
    let missing = dir.path().join("no-bench");
    let out = estimate(&[manifest.to_str().unwrap(), "--bench", missing.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    let err = stderr(&out);
    assert!(err.contains("plan.json") && err.contains("make bench"), "{err}");
}

#[test]
fn bench_report_tabulates_the_figures_and_projects_the_manifests() {
    let (dir, manifest, bench) = setup();
    let out_md = dir.path().join("report/bench.md");
    let out = bin()
        .args(["bench-report", "--bench", bench.to_str().unwrap(), "--results", dir.path().join("results").to_str().unwrap()])
        .args(["--manifests", manifest.to_str().unwrap(), "--out", out_md.to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let md = std::fs::read_to_string(&out_md).unwrap();
    assert!(md.contains("| pendulum | cem |") && md.contains("| pendulum | mcts-random |"), "{md}");
    assert!(md.contains(&format!("| `{}` | 2 |", manifest.display())), "{md}");
}

#[test]
fn estimate_finds_the_repository_bench_figures_from_anywhere_and_totals_each_manifest() {
    let repo = crate::common::repo();
    let elsewhere = tempfile::tempdir().unwrap();
    let manifests = [repo.join("experiments/ablations/pendulum_lambda.toml"), repo.join("experiments/ablations/pendulum_compute_matched_cem.toml")];
    // An empty results tree, so the count does not depend on which of these trials the
    // repository has finished; the bench figures are still found from the repository.
    let empty = elsewhere.path().join("results");
    let out = bin().current_dir(elsewhere.path()).arg("estimate").args(&manifests).args(["--results", empty.to_str().unwrap()]).output().unwrap();
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(out.status.success(), "{text}{}", stderr(&out));
    assert!(text.contains("ablation_pendulum_lambda ") && text.contains("10 trial(s) to run, projected"), "{text}");
    assert!(text.contains("ablation_pendulum_compute_matched_cem") && text.contains("5 trial(s) to run, projected"), "{text}");
    assert!(text.contains(&format!("from {}", repo.join("results/bench").display())), "{text}");
}
