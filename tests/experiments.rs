//! Every manifest shipped in experiments/ is valid, and the paper's compare the three planners
//! on equal terms (paper §5: the same horizon and simulation budget within an environment).

use mcts_cem::experiment::Manifest;
use mcts_cem::plan::{CemConfig, MctsCemConfig, MctsRandomConfig};

fn manifests(dir: &std::path::Path) -> Vec<std::path::PathBuf> {
    let mut out = Vec::new();
    for entry in std::fs::read_dir(dir).unwrap().flatten() {
        let path = entry.path();
        if path.is_dir() {
            out.extend(manifests(&path));
        } else if path.extension().is_some_and(|e| e == "toml") {
            out.push(path);
        }
    }
    out.sort();
    out
}

#[test]
fn every_shipped_manifest_parses_and_expands() {
    let all = manifests(&crate::common::repo().join("experiments"));
    assert!(all.len() >= 5, "{all:?}");
    for path in all {
        let manifest = Manifest::load(&path).unwrap_or_else(|e| panic!("{e}"));
        assert!(!manifest.trials().unwrap().is_empty(), "{}", path.display());
    }
}

#[test]
fn the_paper_manifests_compare_three_planners_with_one_horizon_and_budget() {
    for name in ["pendulum", "sparse_mountain_car", "halfcheetah_run", "halfcheetah_flip"] {
        let manifest = Manifest::load(&crate::common::repo().join(format!("experiments/paper/{name}.toml"))).unwrap();
        assert_eq!(manifest.seeds.len(), 5, "{name}: five seeds");
        let kinds: Vec<&str> = manifest.planners.iter().map(|p| p.config.kind()).collect();
        assert_eq!(kinds, ["cem", "mcts-random", "mcts-cem"], "{name}");
        let (mut horizons, mut simulations) = (Vec::new(), Vec::new());
        for p in &manifest.planners {
            if let Some(c) = p.config.get::<CemConfig>() {
                horizons.push(c.horizon);
            } else if let Some(c) = p.config.get::<MctsRandomConfig>() {
                horizons.push(c.horizon);
                simulations.push(c.tree.simulations);
            } else if let Some(c) = p.config.get::<MctsCemConfig>() {
                horizons.push(c.cem.horizon);
                simulations.push(c.tree.simulations);
            } else {
                unreachable!("{name}: planner {}", p.config.kind());
            }
        }
        assert!(horizons.windows(2).all(|w| w[0] == w[1]), "{name}: horizons {horizons:?}");
        assert!(simulations.windows(2).all(|w| w[0] == w[1]), "{name}: simulations {simulations:?}");
        let cem = manifest.planners.iter().find_map(|p| p.config.get::<CemConfig>().cloned()).unwrap();
        let root = manifest.planners.iter().find_map(|p| p.config.get::<MctsCemConfig>().map(|c| c.cem.clone())).unwrap();
        assert_eq!(cem, root, "{name}: MCTS-CEM's root fit is the CEM baseline");
    }
}

#[test]
fn every_ablation_has_a_pendulum_version() {
    let dir = crate::common::repo().join("experiments/ablations");
    for name in [
        "lambda",
        "estimator",
        "simulations_mcts_random",
        "simulations_mcts_cem",
        "reward_cem",
        "reward_mcts_cem",
        "compute_matched_cem",
        "tree_info_gain",
        "ucb_c",
        "q_normalization",
        "reward_input_cem",
        "reward_input_mcts_cem",
    ] {
        let manifest = Manifest::load(&dir.join(format!("pendulum_{name}.toml"))).unwrap();
        assert!(manifest.envs.iter().all(|e| e.config.name() == "pendulum"), "{name}");
        assert!(manifest.trials().unwrap().len() >= 5, "{name}: five seeds at least");
    }
    let negative = Manifest::load(&dir.join("sparse_mountain_car_negative_step_reward.toml")).unwrap();
    let car = negative.envs[0].config.get::<mcts_cem::env::MountainCarConfig>().expect("a Sparse Mountain Car manifest");
    assert!(car.step_reward < 0.0);
}
