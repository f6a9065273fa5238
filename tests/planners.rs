//! One short end-to-end trial per planner on Pendulum, from a manifest.

use crate::common::*;

const CEM: &str = r#"
name = "cem-e2e"
seeds = [1]
episodes = 3
seed_episodes = 1

[[envs]]
name = "pendulum"
episode_steps = 60
action_repeat = 3

[[planners]]
kind = "cem"
horizon = 4
iterations = 2
candidates = 24
top_k = 6
lambda = 0.5
samples_per_member = 2

[model]
ensemble_size = 3
hidden = 16
epochs = 5
batch_size = 10
"#;

#[test]
fn cem_runs_end_to_end_and_records_its_decisions() {
    let dir = tempfile::tempdir().unwrap();
    let manifest = write_manifest(dir.path(), "cem.toml", CEM);
    let results = dir.path().join("results");
    let out = run(&manifest, &results, &[], &[]);
    assert!(out.status.success(), "{}", stderr(&out));
    let csv = std::fs::read_to_string(results.join("cem-e2e/pendulum/cem/seed-1.csv")).unwrap();
    let rows: Vec<Vec<&str>> = csv.lines().map(|l| l.split(',').collect()).collect();
    let col = |name: &str| rows[0].iter().position(|c| *c == name).unwrap();
    assert_eq!(rows.len(), 4);
    assert_eq!(rows[1][col("predicted_return")], "", "the seed episode does not plan");
    for row in &rows[2..] {
        assert_eq!(row[col("phase")], "plan");
        assert!(row[col("predicted_return")].parse::<f64>().unwrap().is_finite());
        assert!(row[col("info_gain")].parse::<f64>().unwrap().is_finite());
        // 2 iterations × 24 candidates × 4 steps × 3 members per decision.
        assert_eq!(row[col("model_evals")], "576");
        assert_eq!(row[col("nan_returns")], "0");
    }
}

#[test]
fn a_model_based_planner_without_a_model_or_seed_data_is_bad_input() {
    let dir = tempfile::tempdir().unwrap();
    let results = dir.path().join("results");
    let no_model = CEM.split("[model]").next().unwrap().to_string();
    let no_seed = CEM.replace("seed_episodes = 1", "seed_episodes = 0");
    let too_few = CEM.replace("samples_per_member = 2", "samples_per_member = 1");
    for (name, text, needle) in [("a.toml", no_model, "[model]"), ("b.toml", no_seed, "seed_episodes"), ("c.toml", too_few, "samples_per_member")] {
        let out = run(&write_manifest(dir.path(), name, &text), &results, &[], &[]);
        assert_eq!(out.status.code(), Some(2), "{name}: {}", stderr(&out));
        assert!(stderr(&out).contains(needle), "{name}: {}", stderr(&out));
    }
    assert!(!results.exists());
}
