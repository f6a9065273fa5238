//! Readings: a manifest that names a `base` inherits what it does not give, runs only the
//! planners it lists, and is paired per seed with the base's trials of the others. The pairing
//! is valid because a trial's streams never name its manifest: a reading whose one change is a
//! no-op reproduces its base's trial byte for byte.

use crate::common::*;
use mcts_cem::experiment::Manifest;
use mcts_cem::plan::MctsCemConfig;

const BASE: &str = r#"
name = "base"
seeds = [4, 9]
planned_episodes = 2
seed_episodes = 1

[[envs]]
name = "pendulum"
episode_steps = 30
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
candidates = 12
top_k = 3

[[planners]]
kind = "mcts-cem"
label = "mcts-cem"
[planners.cem]
horizon = 3
iterations = 2
candidates = 12
top_k = 3
[planners.tree]
simulations = 6
children = 2
max_depth = 2

[[claims]]
id = "nb"
claim = "MCTS-CEM is no better than CEM"
a = "mcts-cem"
b = "cem"
metric = "return"
window = "last-20%"
hypothesis = "no-better"
margin = 10.0
alpha = 0.025
registered = "before"
source = "stated here"
"#;

/// `experiments/paper/base.toml` and a reading in `experiments/readings/` naming it from the root.
fn layout(reading: &str) -> (tempfile::TempDir, std::path::PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    std::fs::create_dir_all(dir.path().join("experiments/readings")).unwrap();
    std::fs::create_dir_all(dir.path().join("experiments/paper")).unwrap();
    write_manifest(&dir.path().join("experiments/paper"), "base.toml", BASE);
    let path = write_manifest(&dir.path().join("experiments/readings"), "r.toml", reading);
    (dir, path)
}

const SIMS: &str = r#"
name = "r"
base = "experiments/paper/base.toml"
[[planners]]
kind = "mcts-cem"
label = "mcts-cem"
[planners.cem]
horizon = 3
iterations = 2
candidates = 12
top_k = 3
[planners.tree]
simulations = 9
children = 2
max_depth = 2
"#;

#[test]
fn a_reading_inherits_what_it_does_not_give_and_runs_only_its_planners() {
    let (_dir, path) = layout(SIMS);
    let reading = Manifest::load(&path).unwrap();
    let base = reading.base.as_deref().expect("the base is resolved");
    assert_eq!(base.name, "base");
    assert_eq!(base.path, std::path::Path::new("experiments/paper/base.toml"), "named as written, from the repository root");
    assert_eq!((reading.seeds.clone(), reading.planned_episodes, reading.seed_episodes), (vec![4, 9], 2, 1));
    assert_eq!(reading.envs.len(), 1);
    assert_eq!(reading.envs[0].config, base.envs[0].config);
    assert_eq!(reading.model.as_ref().unwrap().config, base.model.as_ref().unwrap().config);
    let trials = reading.trials().unwrap();
    let ids: Vec<String> = trials.iter().map(|t| t.id()).collect();
    assert_eq!(ids, ["pendulum/mcts-cem/seed-4", "pendulum/mcts-cem/seed-9"], "only the reading's planners run");
    assert!(trials.iter().all(|t| t.manifest == "r"), "its results go to results/r/");
    assert_eq!(trials[0].planner.get::<MctsCemConfig>().unwrap().tree.simulations, 9);
    assert_eq!(reading.paired_labels(), ["mcts-cem", "cem"], "its own planners, then the base's it does not replace");
}

#[test]
fn a_label_only_entry_is_the_base_planner_unchanged() {
    let text = "name = \"r\"\nbase = \"experiments/paper/base.toml\"\n[[envs]]\nname = \"pendulum\"\nepisode_steps = 30\naction_repeat = 2\n\
                [[planners]]\nlabel = \"cem\"\n[[planners]]\nlabel = \"mcts-cem\"\n";
    let (_dir, path) = layout(text);
    let reading = Manifest::load(&path).unwrap();
    let base = reading.base.as_deref().unwrap();
    for (mine, theirs) in reading.planners.iter().zip(&base.planners) {
        assert_eq!((&mine.label, &mine.config), (&theirs.label, &theirs.config));
    }
    assert_eq!(reading.envs[0].config.action_repeat(), 2, "the reading's own [[envs]] replaces the base's");
}

#[test]
fn bad_readings_name_the_file_and_the_key() {
    let cases = [
        ("a base that does not exist", SIMS.replace("experiments/paper/base.toml", "experiments/nope.toml"), "`base`"),
        (
            "a label the base does not have",
            SIMS.replace("kind = \"mcts-cem\"\nlabel = \"mcts-cem\"\n[planners.cem]", "label = \"mcts-x\"\n[planners.cem]"),
            "`kind`",
        ),
        (
            "a label-only entry the base does not have",
            "name = \"r\"\nbase = \"experiments/paper/base.toml\"\n[[planners]]\nlabel = \"mcts-random\"\n".to_string(),
            "names no planner of the base",
        ),
        (
            "an environment change without every planner",
            SIMS.replace("[[planners]]", "[[envs]]\nname = \"pendulum\"\nepisode_steps = 30\naction_repeat = 2\n[[planners]]"),
            "missing: \"cem\"",
        ),
        ("a seed change without every planner", SIMS.replace("[[planners]]", "seeds = 1\n[[planners]]"), "key `base`"),
        ("no base and no seeds", SIMS.replace("base = \"experiments/paper/base.toml\"\n", ""), "`seeds`"),
    ];
    for (what, text, expected) in cases {
        let (_dir, path) = layout(&text);
        let err = Manifest::load(&path).expect_err(what).message;
        assert!(err.starts_with(&path.display().to_string()), "{what}: the message names the file: {err}");
        assert!(err.contains(expected), "{what}: {err}");
    }
}

#[test]
fn bases_cannot_form_a_cycle() {
    let dir = tempfile::tempdir().unwrap();
    let a = "name = \"a\"\nbase = \"b.toml\"\n[[planners]]\nkind = \"random\"\n";
    let b = "name = \"b\"\nbase = \"a.toml\"\n[[planners]]\nkind = \"random\"\n";
    write_manifest(dir.path(), "b.toml", b);
    let path = write_manifest(dir.path(), "a.toml", a);
    let err = Manifest::load(&path).unwrap_err().message;
    assert!(err.contains("cycle"), "{err}");
}

#[test]
fn a_reading_whose_one_change_is_a_no_op_reproduces_its_base_trial_byte_for_byte() {
    let noop = SIMS.replace("simulations = 9", "simulations = 6");
    let (dir, path) = layout(&noop);
    let results = dir.path().join("results");
    let base_out = run(&dir.path().join("experiments/paper/base.toml"), &results, &["--only", "seed-4"], &[]);
    assert!(base_out.status.success(), "{}", stderr(&base_out));
    let out = run(&path, &results, &["--only", "seed-4"], &[]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(!results.join("r/pendulum/cem").exists(), "the reading runs only its own planners");
    for file in ["seed-4.csv", "trajectory-4.csv"] {
        let mine = std::fs::read(results.join("r/pendulum/mcts-cem").join(file)).unwrap();
        let theirs = std::fs::read(results.join("base/pendulum/mcts-cem").join(file)).unwrap();
        assert!(mine == theirs, "{file}: the reading's trial differs from its base's");
    }
}

#[test]
fn a_reading_is_analysed_with_its_bases_trials_and_shown_beside_the_run() {
    let (dir, path) = layout(SIMS);
    let (results, report) = (dir.path().join("results"), dir.path().join("report"));
    for manifest in [dir.path().join("experiments/paper/base.toml"), path] {
        let out = run(&manifest, &results, &[], &[]);
        assert!(out.status.success(), "{}", stderr(&out));
    }
    for name in ["base", "r"] {
        let out = bin().arg("analyze").arg(results.join(name)).arg("--report").arg(&report).output().unwrap();
        assert!(out.status.success(), "{}", stderr(&out));
    }
    let verdicts: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(report.join("r/verdicts.json")).unwrap()).unwrap();
    let base: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(report.join("base/verdicts.json")).unwrap()).unwrap();
    assert_eq!(verdicts["kind"], "reading");
    assert_eq!(verdicts["bases"], serde_json::json!(["base"]));
    assert_eq!(verdicts["budget"], "the paper's", "a reading takes its budget words from its base");
    // The reading's CEM seeds are the base's, read from results/base/.
    let cem = |v: &serde_json::Value| -> Vec<serde_json::Value> { v["seeds"].as_array().unwrap().iter().filter(|s| s["planner"] == "cem").cloned().collect() };
    assert_eq!(cem(&verdicts).len(), 2);
    assert_eq!(cem(&verdicts), cem(&base));
    // The reading states no claim: it is judged on its base's, by id.
    let no_better = |v: &serde_json::Value| v["claims"].as_array().unwrap().iter().find(|c| c["id"] == "nb").cloned().unwrap();
    let (mine, theirs) = (no_better(&verdicts), no_better(&base));
    assert_eq!(mine["difference"]["n"], 2, "paired over both seeds: {mine}");
    assert_ne!(mine["difference"], theirs["difference"], "9 simulations are not 6");
    let windows: Vec<&str> = mine["windows"].as_array().unwrap().iter().map(|w| w["window"].as_str().unwrap()).collect();
    assert_eq!(windows, ["last half", "all planned"]);
    let front = std::fs::read_to_string(report.join("README.md")).unwrap();
    let table = front.split("### base and its readings").nth(1).expect("a readings table for the run");
    let row = table.lines().find(|l| l.contains("mcts-cem no better than cem (±10)")).expect("the claim's row");
    // The reading's cell carries its change against the base: its gap minus the base's, per seed.
    let by_seed = |c: &serde_json::Value| -> Vec<(i64, f64)> {
        c["per_seed"].as_array().unwrap().iter().map(|s| (s["seed"].as_i64().unwrap(), s["difference"].as_f64().unwrap())).collect()
    };
    let (m, t) = (by_seed(&mine), by_seed(&theirs));
    let changes: Vec<f64> = m.iter().map(|(seed, d)| d - t.iter().find(|(s, _)| s == seed).unwrap().1).collect();
    let mean = changes.iter().sum::<f64>() / changes.len() as f64;
    assert!(row.contains(&format!("change vs `base`: {}{mean:.2} [", if mean > 0.0 { "+" } else { "" })), "{mean} in {row}");
    assert_eq!(row.matches("n = 2").count(), 3, "the run's cell, the reading's and its change: {row}");
    let claims = front.split("## Readings").next().unwrap();
    assert!(!claims.contains("[r/pendulum.svg]"), "the claims table stays the run's own");
}

#[test]
fn a_reading_that_sweeps_a_shared_setting_is_refused_unless_it_runs_every_planner() {
    // A sweep of an environment or model key gives each variant settings no base trial ran.
    for key in ["env.action_repeat", "model.epochs"] {
        let sweep = format!("\n[[sweeps]]\nkey = \"{key}\"\nvalues = [1, 2]\n");
        let (_dir, path) = layout(&format!("{SIMS}{sweep}"));
        let err = Manifest::load(&path).expect_err("paired with base trials of another setting");
        assert!(err.message.contains(&format!("sweeps `{key}`")) && err.message.contains("missing: \"cem\""), "{}", err.message);
        assert!(err.message.contains("r.toml:"), "names the file and line: {}", err.message);
        // Running every planner itself, it is paired with nothing of the base's: accepted.
        let all = format!("{SIMS}\n[[planners]]\nlabel = \"cem\"\n{sweep}");
        let (_dir, path) = layout(&all);
        let reading = Manifest::load(&path).unwrap_or_else(|e| panic!("{key}: {e}"));
        assert_eq!(reading.trials().unwrap().len(), 2 * 2 * 2, "{key}: two planners × two values × two seeds");
    }
    // A planner key changes only the swept planner: still paired with the base's CEM.
    let (_dir, path) = layout(&format!("{SIMS}\n[[sweeps]]\nkey = \"planner.tree.simulations\"\nvalues = [4, 8]\n"));
    assert!(Manifest::load(&path).is_ok());
}

#[test]
fn a_reading_that_sweeps_its_own_planner_is_paired_variant_by_variant_with_the_bases_trials() {
    // The swept planner's every value meets the base's CEM on the same seeds (CEM ran one
    // setting, the base's, shared by every variant); nothing pairs two values with each other.
    let (dir, path) = layout(&format!("{SIMS}\n[[sweeps]]\nkey = \"planner.tree.simulations\"\nvalues = [4, 8]\n"));
    let (results, report) = (dir.path().join("results"), dir.path().join("report"));
    for manifest in [dir.path().join("experiments/paper/base.toml"), path] {
        let out = run(&manifest, &results, &[], &[]);
        assert!(out.status.success(), "{}", stderr(&out));
    }
    let out = bin().arg("analyze").arg(results.join("r")).arg("--report").arg(&report).output().unwrap();
    assert!(out.status.success(), "{}", stderr(&out));
    let summary = std::fs::read_to_string(report.join("r/summary.md")).unwrap();
    let last_20 = |dir: &str, planner: &str, seed: u64| -> f64 {
        let csv = Csv::read(&results.join(format!("{dir}/pendulum/{planner}/seed-{seed}.csv")));
        let returns: Vec<f64> = csv.rows.iter().skip(1).map(|r| r[csv.col("return")].parse().unwrap()).collect();
        returns[returns.len() - 1]
    };
    for value in [4, 8] {
        let variant = format!("mcts-cem__simulations-{value}");
        let mean = [4, 9].iter().map(|&s| last_20("r", &variant, s) - last_20("base", "cem", s)).sum::<f64>() / 2.0;
        let row = format!("| pendulum | {variant} − cem | last-20% mean return | 2 | {mean:.3} |");
        assert!(summary.contains(&row), "{row} missing from\n{summary}");
    }
    assert!(!summary.contains("simulations-4 − mcts-cem__simulations-8"), "{summary}");
}
