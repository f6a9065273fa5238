//! One short end-to-end trial per planner on Pendulum, from a manifest.

use crate::common::*;

const CEM: &str = r#"
name = "cem-e2e"
seeds = [1]
planned_episodes = 2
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
    let csv = Csv::read(&results.join("cem-e2e/pendulum/cem/seed-1.csv"));
    let (rows, col) = (&csv.rows, |name: &str| csv.col(name));
    assert_eq!(rows.len(), 3);
    assert_eq!(rows[0][col("predicted_return")], "", "the seed episode does not plan");
    for row in &rows[1..] {
        assert_eq!(row[col("phase")], "plan");
        assert!(row[col("predicted_return")].parse::<f64>().unwrap().is_finite());
        assert!(row[col("info_gain")].parse::<f64>().unwrap().is_finite());
        // 2 iterations × 24 candidates × 4 steps × 3 members per decision.
        assert_eq!(row[col("model_evals")], "576");
        assert_eq!(row[col("nan_returns")], "0");
    }
}

/// The same trial with an MCTS planner in place of CEM.
fn mcts_manifest(kind: &str) -> String {
    let planner = match kind {
        "mcts-random" => "[[planners]]\nkind = \"mcts-random\"\nhorizon = 4\n[planners.tree]\nsimulations = 12\nchildren = 3\nmax_depth = 2\n",
        _ => "[[planners]]\nkind = \"mcts-cem\"\n[planners.cem]\nhorizon = 4\niterations = 2\ncandidates = 24\ntop_k = 6\nlambda = 0.5\nsamples_per_member = 2\n[planners.tree]\nsimulations = 12\nchildren = 3\nmax_depth = 2\n",
    };
    let start = CEM.find("[[planners]]").unwrap();
    let end = CEM.find("[model]").unwrap();
    format!("{}{planner}\n{}", &CEM[..start], &CEM[end..])
}

#[test]
fn mcts_planners_run_end_to_end_and_record_their_trees() {
    let dir = tempfile::tempdir().unwrap();
    for (kind, evals) in [("mcts-random", None), ("mcts-cem", Some(576.0))] {
        let manifest = write_manifest(dir.path(), &format!("{kind}.toml"), &mcts_manifest(kind));
        let results = dir.path().join("results");
        let out = run(&manifest, &results, &[], &[]);
        assert!(out.status.success(), "{kind}: {}", stderr(&out));
        let csv = Csv::read(&results.join(format!("cem-e2e/pendulum/{kind}/seed-1.csv")));
        let (rows, col) = (&csv.rows, |name: &str| csv.col(name));
        for row in &rows[1..] {
            let nodes: f64 = row[col("tree_nodes")].parse().unwrap();
            let depth: f64 = row[col("tree_depth")].parse().unwrap();
            // 12 simulations add at most 12 nodes to the root; a depth-2 tree has at most 1 + 3 + 9.
            assert!((4.0..=13.0).contains(&nodes) && (1.0..=2.0).contains(&depth), "{kind}: {row:?}");
            let model_evals: f64 = row[col("model_evals")].parse().unwrap();
            // The tree: 12 simulations, each an expansion (or none at max depth) and a rollout
            // of at most 4 steps, 3 members each; MCTS-CEM adds its whole CEM fit.
            let tree_max = 12.0 * 5.0 * 3.0;
            assert!(model_evals > evals.unwrap_or(0.0) && model_evals <= evals.unwrap_or(0.0) + tree_max, "{kind}: {model_evals}");
            assert_eq!(row[col("info_gain")].is_empty(), kind == "mcts-random");
        }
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

#[test]
fn the_trees_information_gain_needs_enough_samples_at_any_lambda() {
    let dir = tempfile::tempdir().unwrap();
    let results = dir.path().join("results");
    // 3 members × 1 sample: too few for the k-NN estimator, which the tree's settings call at λ = 0 too.
    let few = mcts_manifest("mcts-cem").replace("lambda = 0.5\nsamples_per_member = 2", "lambda = 0.0\nsamples_per_member = 1");
    for setting in ["tree_info_gain", "rollout_info_gain"] {
        let text = few.replace("max_depth = 2\n", &format!("max_depth = 2\n{setting} = true\n"));
        let out = run(&write_manifest(dir.path(), &format!("{setting}.toml"), &text), &results, &[], &[]);
        assert_eq!(out.status.code(), Some(2), "{setting}: {}", stderr(&out));
        assert!(stderr(&out).contains("samples_per_member") && stderr(&out).contains(setting), "{setting}: {}", stderr(&out));
    }
    assert!(!results.exists());
    let off = run(&write_manifest(dir.path(), "off.toml", &few), &results, &[], &[]);
    assert!(off.status.success(), "at λ = 0 without them nothing measures it: {}", stderr(&off));
}

#[test]
fn with_the_true_reward_no_reward_model_is_trained_and_cem_plans_with_the_environments() {
    let dir = tempfile::tempdir().unwrap();
    let text = CEM.replace("batch_size = 10", "batch_size = 10\nreward = \"true\"").replace("action_repeat = 3", "action_repeat = 1");
    let manifest = write_manifest(dir.path(), "true.toml", &text);
    let results = dir.path().join("results");
    let out = run(&manifest, &results, &[], &[]);
    assert!(out.status.success(), "{}", stderr(&out));
    let csv = Csv::read(&results.join("cem-e2e/pendulum/cem/seed-1.csv"));
    let (rows, col) = (&csv.rows, |name: &str| csv.col(name));
    for row in &rows[1..] {
        assert_eq!(row[col("reward_mse")], "", "no reward model");
        // Pendulum's rewards are costs: a predicted return from the true reward is negative.
        assert!(row[col("predicted_return")].parse::<f64>().unwrap() < 0.0, "{row:?}");
    }
}
