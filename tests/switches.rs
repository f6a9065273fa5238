//! The readings' switches, end to end: `action_clip = "bounds"` keeps every executed action in
//! the bounds (CEM and MCTS-CEM); `rollout_info_gain` at λ = 0 changes no action, trajectory or
//! return; and at their defaults neither reaches a configuration hash.

use crate::common::*;
use mcts_cem::experiment::Manifest;

/// Sparse Mountain Car (bounds ±1: CEM's N(0, 1) draws leave them often), sweeps sharing streams.
const CLIP: &str = r#"
name = "clip"
seeds = [2]
planned_episodes = 2
seed_episodes = 1

[[envs]]
name = "sparse-mountain-car"
episode_steps = 45
action_repeat = 3

[model]
ensemble_size = 4
hidden = 8
epochs = 2
batch_size = 8

[[planners]]
kind = "cem"
label = "cem"
horizon = 3
iterations = 2
candidates = 16
top_k = 4

[[planners]]
kind = "mcts-cem"
label = "mcts-cem"
[planners.cem]
horizon = 3
iterations = 2
candidates = 16
top_k = 4
[planners.tree]
simulations = 8
children = 2
max_depth = 2

[[sweeps]]
key = "planner.action_clip"
values = ["none", "bounds"]
planners = ["cem"]

[[sweeps]]
key = "planner.cem.action_clip"
values = ["none", "bounds"]
planners = ["mcts-cem"]
"#;

/// Every planned action of a trajectory file.
fn planned_actions(path: &std::path::Path) -> Vec<f64> {
    let csv = Csv::read(path);
    let (phase, action) = (csv.col("phase"), csv.col("action_0"));
    csv.rows.iter().filter(|r| r[phase] == "plan").filter_map(|r| r[action].parse().ok()).collect()
}

#[test]
fn with_action_clip_every_executed_action_is_in_bounds() {
    let dir = tempfile::tempdir().unwrap();
    let results = dir.path().join("results");
    let out = run(&write_manifest(dir.path(), "clip.toml", CLIP), &results, &[], &[]);
    assert!(out.status.success(), "{}", stderr(&out));
    let env = results.join("clip/sparse-mountain-car");
    for planner in ["cem", "mcts-cem"] {
        // A sweep's suffix names the last component of its key: `__action_clip-<value>` for both.
        let free = planned_actions(&env.join(format!("{planner}__action_clip-none/trajectory-2.csv")));
        let clipped = planned_actions(&env.join(format!("{planner}__action_clip-bounds/trajectory-2.csv")));
        assert!(!free.is_empty() && free.len() == clipped.len(), "{planner}: planned steps {} vs {}", free.len(), clipped.len());
        assert!(free.iter().any(|a| a.abs() > 1.0), "{planner}: the case needs unclipped actions beyond ±1: {free:?}");
        assert!(clipped.iter().all(|a| a.abs() <= 1.0), "{planner}: every executed action in bounds: {clipped:?}");
    }
}

#[test]
fn switches_at_their_defaults_leave_every_configuration_hash_as_it_was() {
    let path = std::path::Path::new("clip.toml");
    let base = CLIP.split("[[sweeps]]").next().unwrap().to_string();
    let hashes = |text: &str| -> Vec<String> { Manifest::parse(path, text).unwrap().trials().unwrap().iter().map(|t| t.hash()).collect() };
    let explicit = base
        .replace("top_k = 4\n\n[[planners]]", "top_k = 4\naction_clip = \"none\"\n\n[[planners]]")
        .replace("[planners.tree]\n", "action_clip = \"none\"\n[planners.tree]\nrollout_info_gain = false\n");
    assert_ne!(explicit, base, "the case writes the defaults out");
    assert_eq!(hashes(&base), hashes(&explicit));
    let json = serde_json::to_string(&Manifest::parse(path, &explicit).unwrap().trials().unwrap()[1]).unwrap();
    assert!(!json.contains("action_clip") && !json.contains("rollout_info_gain"), "{json}");
}

#[test]
fn rollout_information_gain_at_lambda_zero_changes_no_action_trajectory_or_return() {
    let manifest = CLIP.split("[[sweeps]]").next().unwrap().replace("top_k = 4\n[planners.tree]", "top_k = 4\nlambda = 0.0\n[planners.tree]")
        + "[[sweeps]]\nkey = \"planner.tree.rollout_info_gain\"\nvalues = [false, true]\nplanners = [\"mcts-cem\"]\n";
    let dir = tempfile::tempdir().unwrap();
    let results = dir.path().join("results");
    let out = run(&write_manifest(dir.path(), "ev.toml", &manifest), &results, &["--only", "mcts-cem"], &[]);
    assert!(out.status.success(), "{}", stderr(&out));
    let env = results.join("clip/sparse-mountain-car");
    let (off, on) = (env.join("mcts-cem__rollout_info_gain-false"), env.join("mcts-cem__rollout_info_gain-true"));
    assert_eq!(std::fs::read(off.join("trajectory-2.csv")).unwrap(), std::fs::read(on.join("trajectory-2.csv")).unwrap());
    let column = |dir: &std::path::Path, name: &str| {
        let csv = Csv::read(&dir.join("seed-2.csv"));
        let k = csv.col(name);
        csv.rows.iter().map(|r| r[k].clone()).collect::<Vec<_>>()
    };
    assert_eq!(column(&off, "return"), column(&on, "return"));
    assert_eq!(column(&off, "predicted_return"), column(&on, "predicted_return"), "λ·EV = 0 adds nothing to Q");
    assert!(column(&off, "predicted_ev").iter().all(String::is_empty) && column(&on, "predicted_ev").iter().skip(1).all(|v| v == "0"));
}
