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
    for path in crate::common::runnable(all, "every shipped manifest") {
        let manifest = Manifest::load(&path).unwrap_or_else(|e| panic!("{e}"));
        assert!(!manifest.trials().unwrap().is_empty(), "{}", path.display());
    }
}

#[test]
fn the_paper_manifests_and_their_reduced_budgets_compare_three_planners_with_one_horizon_and_budget() {
    let names = ["pendulum", "sparse_mountain_car", "halfcheetah_run", "halfcheetah_flip"];
    let paper: Vec<std::path::PathBuf> =
        ["paper", "paper-2core"].iter().flat_map(|dir| names.map(|n| crate::common::repo().join(format!("experiments/{dir}/{n}.toml")))).collect();
    for path in crate::common::runnable(paper, "the paper's manifests (and their reduced budgets)") {
        let name = path.file_stem().unwrap().to_string_lossy().into_owned();
        let manifest = Manifest::load(&path).unwrap();
        assert_eq!(manifest.seeds.len(), 5, "{name}: five seeds");
        let kinds: Vec<&str> = manifest.planners.iter().map(|p| p.config.kind()).collect();
        assert_eq!(kinds, ["cem", "mcts-random", "mcts-cem"], "{name}");
        // The claims (analysis::claims) find their planners by these labels.
        let labels: Vec<&str> = manifest.planners.iter().map(|p| p.label.as_str()).collect();
        assert_eq!(labels, ["cem", "mcts-random", "mcts-cem"], "{}: the labels the claims match on", path.display());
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
fn every_run_reading_and_confirmation_compares_the_method_with_each_baseline_by_default() {
    // The default pairs (the last planner of the base chain's order against each before it)
    // are the paper's, for every manifest whose claims are judged, whatever order a reading
    // or a confirmation lists its own planners in.
    let own = |pairs: &[(&str, &str)]| pairs.iter().map(|(a, b)| (a.to_string(), b.to_string())).collect::<Vec<_>>();
    let paper = own(&[("mcts-cem", "cem"), ("mcts-cem", "mcts-random")]);
    let dirs = ["paper", "paper-2core", "readings", "confirm"];
    let paths: Vec<std::path::PathBuf> = dirs.iter().flat_map(|d| manifests(&crate::common::repo().join("experiments").join(d))).collect();
    for path in crate::common::runnable(paths, "the manifests whose claims are judged") {
        let manifest = Manifest::load(&path).unwrap();
        assert!(manifest.compare.is_empty(), "{}: names no pairs, so the default holds", path.display());
        assert_eq!(manifest.comparisons(), paper, "{}: order {:?}", path.display(), manifest.planner_order());
    }
    // The baselines manifests name theirs: the planners beyond the paper against what they build on.
    let baselines = crate::common::runnable(vec![crate::common::repo().join("experiments/baselines/pendulum.toml")], "baselines");
    for path in baselines {
        let pairs = Manifest::load(&path).unwrap().comparisons();
        assert_eq!(pairs, own(&[("mcts-cem", "icem"), ("mcts-icem", "icem"), ("icem", "cem"), ("mppi", "cem")]));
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
}

/// Every reading names its base, says in its header what it changes and why, and (where it
/// changes what the planners share) runs every planner of the base.
#[test]
fn every_reading_names_its_base_and_says_why() {
    let all = manifests(&crate::common::repo().join("experiments/readings"));
    assert!(all.len() >= 3, "{all:?}");
    for path in crate::common::runnable(all, "the readings") {
        let text = std::fs::read_to_string(&path).unwrap();
        assert!(text.starts_with("# READING"), "{}: the header opens with what the reading is", path.display());
        assert!(text.contains("Why"), "{}: the header says why", path.display());
        assert!(text.contains("Prediction, stated before the run"), "{}: the header states its prediction", path.display());
        let manifest = Manifest::load(&path).unwrap();
        let base = manifest.base.as_deref().unwrap_or_else(|| panic!("{}: a reading names its base", path.display()));
        assert_eq!(path.file_stem().unwrap().to_str(), Some(manifest.name.as_str()), "{}: results/<name> matches the file", path.display());
        assert!(base.trials().unwrap().len() >= manifest.trials().unwrap().len() / 2, "{}", path.display());
    }
    let dir = crate::common::repo().join("experiments/readings");
    let step_cost = Manifest::load(&dir.join("sparse_mountain_car-step-cost.toml")).unwrap();
    let car = step_cost.envs[0].config.get::<mcts_cem::env::MountainCarConfig>().expect("a Sparse Mountain Car manifest");
    assert_eq!(car.step_reward, -1.0, "the paper's step cost");
    let labels: Vec<&str> = step_cost.planners.iter().map(|p| p.label.as_str()).collect();
    assert_eq!(labels, ["cem", "mcts-random", "mcts-cem"], "it changes the environment, so every planner runs");
    let base = step_cost.base.as_deref().unwrap();
    assert_eq!(base.path, std::path::Path::new("experiments/paper/sparse_mountain_car.toml"));
    for (mine, theirs) in step_cost.planners.iter().zip(&base.planners) {
        assert_eq!(mine.config, theirs.config, "{}: the paper's planner, unchanged", mine.label);
    }
    for task in ["run", "flip"].into_iter().filter(|_| cfg!(feature = "mujoco")) {
        let sims = Manifest::load(&dir.join(format!("halfcheetah_{task}-2core-sims100.toml"))).unwrap();
        let base = sims.base.as_deref().unwrap();
        assert_eq!(base.path, std::path::Path::new(&format!("experiments/paper-2core/halfcheetah_{task}.toml")));
        let labels: Vec<&str> = sims.planners.iter().map(|p| p.label.as_str()).collect();
        assert_eq!(labels, ["mcts-random", "mcts-cem"], "{task}: the tree planners only; CEM is the base's");
        let tree = |c: &mcts_cem::plan::PlannerConfig| {
            c.get::<MctsRandomConfig>().map(|r| r.tree.clone()).or_else(|| c.get::<MctsCemConfig>().map(|m| m.tree.clone())).expect("a tree planner")
        };
        for p in &sims.planners {
            let theirs = &base.planners.iter().find(|b| b.label == p.label).unwrap().config;
            let (mine, mut theirs) = (tree(&p.config), tree(theirs));
            assert_eq!(mine.simulations, 100, "{task} {}", p.label);
            theirs.simulations = 100;
            assert_eq!(mine, theirs, "{task} {}: only the simulations change", p.label);
        }
        let root = sims.planners[1].config.get::<MctsCemConfig>().unwrap();
        let cem = base.planners.iter().find_map(|b| b.config.get::<CemConfig>()).unwrap();
        assert_eq!(&root.cem, cem, "{task}: the root fit is the base's CEM");
    }
}

/// A test-only cut of a manifest's sizes (never its own budget): one seed, one planned episode
/// after at most one seed episode, short episodes, a tiny model, a tiny CEM and tree. Sweeps
/// still apply on top, so every variant's code path runs.
fn shrunk(mut m: Manifest) -> Manifest {
    m.seeds.truncate(1);
    m.planned_episodes = 1;
    m.seed_episodes = m.seed_episodes.min(1);
    for env in &mut m.envs {
        let steps = if env.config.name() == "sparse-mountain-car" { 30 } else { 12 };
        env.table.insert("episode_steps".into(), toml::Value::Integer(steps));
    }
    if let Some(model) = &mut m.model {
        for (key, value) in [("ensemble_size", 4), ("hidden", 8), ("epochs", 1), ("batch_size", 8)] {
            model.table.insert(key.into(), toml::Value::Integer(value));
        }
    }
    let cem = |t: &mut toml::Table| {
        for (key, value) in [("horizon", 2), ("iterations", 1), ("candidates", 8), ("top_k", 2)] {
            t.insert(key.into(), toml::Value::Integer(value));
        }
    };
    let tree = |t: &mut toml::Table| {
        let tree = t.entry("tree").or_insert_with(|| toml::Value::Table(toml::Table::new())).as_table_mut().unwrap();
        tree.insert("simulations".into(), toml::Value::Integer(4));
    };
    for p in &mut m.planners {
        match p.config.kind() {
            "cem" => cem(&mut p.table),
            "mcts-cem" => {
                cem(p.table.entry("cem").or_insert_with(|| toml::Value::Table(toml::Table::new())).as_table_mut().unwrap());
                tree(&mut p.table);
            }
            "mcts-random" => {
                p.table.insert("horizon".into(), toml::Value::Integer(2));
                tree(&mut p.table);
            }
            _ => {}
        }
    }
    m
}

#[test]
fn every_manifest_outside_the_paper_runs_one_seed_end_to_end_at_a_cut_size() {
    // The smoke run, the ablations and the readings (and whatever lands beside them): a manifest
    // whose settings parse but fail at run time (a planner the model cannot serve, a sweep value
    // a code path chokes on) fails here, not hours into a background run.
    let root = crate::common::repo().join("experiments");
    let all: Vec<std::path::PathBuf> =
        manifests(&root).into_iter().filter(|p| !p.starts_with(root.join("paper")) && !p.starts_with(root.join("paper-2core"))).collect();
    assert!(all.len() >= 20, "{all:?}");
    let scratch = tempfile::tempdir().unwrap();
    for path in crate::common::runnable(all, "one seed of every manifest") {
        let manifest = shrunk(Manifest::load(&path).unwrap());
        let opts = mcts_cem::experiment::RunOptions {
            results: scratch.path().to_path_buf(),
            threads: 1,
            only: Vec::new(),
            shard: None,
            replace_stale: false,
            allow_code_change: false,
        };
        let summary = mcts_cem::experiment::run(&manifest, &opts).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        assert!(summary.failed.is_empty(), "{}: {:?}", path.display(), summary.failed);
        assert_eq!(summary.completed.len(), manifest.trials().unwrap().len(), "{}: every trial of the cut run completes", path.display());
    }
}
