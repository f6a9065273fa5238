//! Same manifest ⇒ byte-identical `seed-<k>.csv`, whatever the thread count (docs/design.md §5).

use crate::common::*;

#[test]
fn same_manifest_gives_byte_identical_results_with_one_and_two_threads() {
    let dir = tempfile::tempdir().unwrap();
    let manifest = write_manifest(dir.path(), "small.toml", SMALL);
    let mut runs = Vec::new();
    for (i, threads) in ["1", "2", "2"].iter().enumerate() {
        let results = dir.path().join(format!("results-{i}"));
        let out = run(&manifest, &results, &["--threads", threads], &[]);
        assert!(out.status.success(), "{}", stderr(&out));
        runs.push(result_csvs(&results));
    }
    assert_eq!(runs[0].len(), 4, "2 seeds × 2 variants: {:?}", runs[0].keys());
    assert_eq!(runs[0], runs[1], "1 thread vs 2 threads");
    assert_eq!(runs[1], runs[2], "two runs with 2 threads");
}

/// The smoke manifest runs HalfCheetah-Run too: MuJoCo builds only.
#[cfg(feature = "mujoco")]
#[test]
fn the_smoke_manifest_reproduces_the_committed_smoke_results_on_this_cpu_with_one_thread_or_two() {
    // `results/smoke` was committed from another machine (its provenance names the CPU): a fresh
    // run here must give the same deterministic files, byte for byte, whatever the thread count.
    // (Never the `.json` or `timing-<k>.csv`, which hold the commit, the CPU and wall time.)
    let dir = tempfile::tempdir().unwrap();
    let manifest = repo().join("experiments/smoke.toml");
    let deterministic = |root: &std::path::Path| -> std::collections::BTreeMap<String, Vec<u8>> {
        tree(root)
            .into_iter()
            .filter(|(path, _)| {
                let name = path.rsplit('/').next().unwrap();
                (name.starts_with("seed-") || name.starts_with("trajectory-")) && name.ends_with(".csv")
            })
            .collect()
    };
    let committed = deterministic(&repo().join("results"));
    let committed: std::collections::BTreeMap<String, Vec<u8>> = committed.into_iter().filter(|(p, _)| p.starts_with("smoke/")).collect();
    assert_eq!(committed.len(), 64, "2 envs × 4 planners × 2 action repeats × 2 seeds, results and trajectories");
    for threads in ["1", "2"] {
        let results = dir.path().join(format!("threads-{threads}"));
        let out = run(&manifest, &results, &["--threads", threads], &[]);
        assert!(out.status.success(), "{}", stderr(&out));
        let fresh = deterministic(&results);
        assert_eq!(fresh.keys().collect::<Vec<_>>(), committed.keys().collect::<Vec<_>>(), "{threads} thread(s)");
        for (path, bytes) in &committed {
            assert!(&fresh[path] == bytes, "{path}: differs from the committed results/{path} ({threads} thread(s))");
        }
        let provenance = std::fs::read_to_string(results.join("smoke/pendulum/random__action_repeat-1/seed-0.json")).unwrap();
        let cpu: serde_json::Value = serde_json::from_str(&provenance).unwrap();
        eprintln!("smoke reproduced with {threads} thread(s) on CPU features {}", cpu["cpu_features"]);
    }
}

#[test]
fn planners_of_one_seed_meet_the_same_initial_states_and_seed_data() {
    // Common random numbers: the seed episode (uniform actions from the (seed, env) stream)
    // is the same trajectory for every planner variant that shares the action repeat — here
    // two labels of the same planner must agree on every row.
    let dir = tempfile::tempdir().unwrap();
    let text = SMALL.replace("[[sweeps]]\nkey = \"env.action_repeat\"\nvalues = [1, 2]\n", "") + "\n[[planners]]\nkind = \"random\"\nlabel = \"other\"\n";
    let manifest = write_manifest(dir.path(), "crn.toml", &text);
    let results = dir.path().join("results");
    let out = run(&manifest, &results, &[], &[]);
    assert!(out.status.success(), "{}", stderr(&out));
    let read = |planner: &str| std::fs::read_to_string(results.join(format!("small/pendulum/{planner}/seed-3.csv"))).unwrap();
    let (a, b) = (read("random"), read("other"));
    let seed_row = |s: &str| s.lines().nth(1).unwrap().to_string();
    assert_eq!(seed_row(&a), seed_row(&b), "seed episodes share their stream");
    assert_ne!(a, b, "planned episodes use each planner's own stream");
}

#[test]
fn a_sweep_variant_draws_what_its_unswept_planner_draws() {
    // Common random numbers across the variants of an ablation: the streams of model
    // initialisation, minibatches and planned decisions are keyed on the planner's label without
    // the sweep suffix. So the λ = 1 variant of a λ sweep is, row for row, the unswept planner
    // with λ = 1 (another manifest, another label on disk), and λ = 0 differs only through λ.
    let dir = tempfile::tempdir().unwrap();
    let swept = TINY_CEM.replace("name = \"tiny\"", "name = \"swept\"") + "\n[[sweeps]]\nkey = \"planner.lambda\"\nvalues = [1.0, 0.0]\n";
    let results = dir.path().join("results");
    for (file, text) in [("tiny.toml", TINY_CEM.to_string()), ("swept.toml", swept)] {
        let out = run(&write_manifest(dir.path(), file, &text), &results, &[], &[]);
        assert!(out.status.success(), "{}", stderr(&out));
    }
    let read = |path: &str| std::fs::read_to_string(results.join(path)).unwrap();
    for seed in [1, 2] {
        let unswept = read(&format!("tiny/pendulum/cem/seed-{seed}.csv"));
        assert_eq!(read(&format!("swept/pendulum/cem__lambda-1.0/seed-{seed}.csv")), unswept, "seed {seed}");
        assert_ne!(read(&format!("swept/pendulum/cem__lambda-0.0/seed-{seed}.csv")), unswept, "λ = 0 plans otherwise");
    }
}

#[test]
fn planned_episodes_record_the_model_they_planned_with() {
    let dir = tempfile::tempdir().unwrap();
    let manifest = write_manifest(dir.path(), "small.toml", SMALL);
    let results = dir.path().join("results");
    assert!(run(&manifest, &results, &[], &[]).status.success());
    let csv = std::fs::read_to_string(results.join("small/pendulum/random__action_repeat-2/seed-3.csv")).unwrap();
    let rows: Vec<Vec<&str>> = csv.lines().map(|l| l.split(',').collect()).collect();
    assert_eq!(rows[0][..9], ["episode", "phase", "return", "steps", "running_max", "reached_goal", "train_nll", "reward_mse", "model_error"]);
    assert_eq!(&rows[1][6..9], ["", "", ""], "the seed episode has no model");
    assert_eq!((rows[1][4], rows[1][5]), ("", ""), "no running max for a seed episode, no goal in Pendulum");
    for row in &rows[2..] {
        for cell in &row[6..9] {
            assert!(cell.parse::<f64>().unwrap().is_finite(), "{row:?}");
        }
    }
    let timing = std::fs::read_to_string(results.join("small/pendulum/random__action_repeat-2/timing-3.csv")).unwrap();
    let train_seconds: Vec<f64> = timing.lines().skip(1).map(|l| l.rsplit(',').next().unwrap().parse().unwrap()).collect();
    assert!(train_seconds[0] == 0.0 && train_seconds[1..].iter().all(|&s| s > 0.0), "{timing}");
}

#[test]
fn a_diverging_model_fails_its_trial_only_and_the_run_exits_1() {
    let dir = tempfile::tempdir().unwrap();
    let text = SMALL.replace("batch_size = 16\n", "batch_size = 16\nlearning_rate = 1e-3\ngrad_clip = 1e30\nepochs = 30\n").replace("epochs = 2\n", "")
        + "\n[[sweeps]]\nkey = \"model.learning_rate\"\nvalues = [1e-3, 1e7]\n";
    let manifest = write_manifest(dir.path(), "nan.toml", &text);
    let results = dir.path().join("results");
    let out = run(&manifest, &results, &[], &[]);
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    let msg = stderr(&out);
    assert!(msg.contains("learning_rate-10000000") && msg.contains("diverged at epoch"), "{msg}");
    let files = tree(&results);
    let failed: Vec<&String> =
        files.keys().filter(|k| k.ends_with(".json") && String::from_utf8_lossy(&files[*k]).contains("\"status\": \"failed\"")).collect();
    let complete = files.keys().filter(|k| k.ends_with(".json") && String::from_utf8_lossy(&files[*k]).contains("\"status\": \"complete\"")).count();
    assert_eq!((failed.len(), complete), (4, 4), "{:?}", files.keys());
    assert!(failed.iter().all(|k| k.contains("learning_rate-10000000")));
    let json = String::from_utf8_lossy(&files[failed[0]]).into_owned();
    assert!(json.contains("\"failure\": \"episode 1: model diverged at epoch"), "{json}");
}

#[test]
fn provenance_names_the_last_commit_that_touched_the_code_not_head() {
    let git = |args: &[&str]| {
        let out = std::process::Command::new("git").args(args).current_dir(crate::common::repo()).output().ok()?;
        out.status.success().then(|| String::from_utf8_lossy(&out.stdout).trim().to_string())
    };
    let Some(code_commit) = git(&["log", "-1", "--format=%H", "--", "src", "build.rs", "Cargo.toml", "Cargo.lock", "benches"]) else {
        eprintln!("no git history here: nothing to compare");
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let manifest = write_manifest(dir.path(), "small.toml", SMALL);
    let results = dir.path().join("results");
    assert!(run(&manifest, &results, &["--only", "random__action_repeat-1/seed-3"], &[]).status.success());
    let json = std::fs::read_to_string(results.join("small/pendulum/random__action_repeat-1/seed-3.json")).unwrap();
    let provenance: mcts_cem::experiment::Provenance = serde_json::from_str(&json).unwrap();
    // The binary was built from the working tree: its stamp is the last commit of the code (a
    // later commit of results only would not move it).
    assert_eq!(provenance.git.commit, code_commit);
}

#[test]
fn the_candle_executor_runs_a_manifest_deterministically_under_its_own_hash() {
    // The same tiny CEM trial through the fused executor and through candle's: both run, candle's
    // twice to the same bytes; the trials differ (float rounding) and so do their configuration
    // hashes, while the fused one's hash is today's (the default is not serialised).
    let dir = tempfile::tempdir().unwrap();
    let candle_text = TINY_CEM.replace("batch_size = 8", "batch_size = 8\nexecutor = \"candle\"");
    let mut runs = Vec::new();
    for (i, text) in [TINY_CEM, &candle_text, &candle_text].iter().enumerate() {
        let manifest = write_manifest(dir.path(), &format!("m{i}.toml"), text);
        let results = dir.path().join(format!("results-{i}"));
        let out = run(&manifest, &results, &["--threads", "2"], &[]);
        assert!(out.status.success(), "{}", stderr(&out));
        let json = std::fs::read_to_string(results.join("tiny/pendulum/cem/seed-1.json")).unwrap();
        let hash = serde_json::from_str::<serde_json::Value>(&json).unwrap()["config_hash"].clone();
        runs.push((result_csvs(&results), hash));
    }
    assert_eq!(runs[0].0.len(), 2);
    assert_eq!(runs[1], runs[2], "candle executor: run to run");
    assert_ne!(runs[0].1, runs[1].1, "the executor enters the configuration hash");
    assert_ne!(runs[0].0, runs[1].0, "two executors, two sets of rounding");
}
