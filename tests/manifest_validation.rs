//! Bad manifests: exit code 2, a message naming the file and the offending key, and nothing
//! written under the results directory.

use crate::common::*;

/// (what is wrong, manifest text, text the message must contain).
fn cases() -> Vec<(&'static str, String, &'static str)> {
    let ok = SMALL.to_string();
    // A CEM planner with one more setting, to append to the manifest.
    let cem = |setting: &str| format!("\n[[planners]]\nkind = \"cem\"\nlabel = \"cem\"\n{setting}\n");
    let replace = |from: &str, to: &str| {
        assert!(ok.contains(from), "case setup: {from}");
        ok.replace(from, to)
    };
    vec![
        ("unknown top-level key", format!("episdoes = 3\n{ok}"), "episdoes"),
        ("compare of the wrong type", format!("compare = \"random\"\n{ok}{}", cem("lambda = 0.0")), "compare"),
        ("compare with no pair", format!("compare = []\n{ok}{}", cem("lambda = 0.0")), "`compare`: is empty"),
        ("compare entry not a pair", format!("compare = [[\"random\"]]\n{ok}{}", cem("lambda = 0.0")), "is not a pair"),
        ("compare of an unknown label", format!("compare = [[\"random\", \"cme\"]]\n{ok}{}", cem("lambda = 0.0")), "names \"cme\", which is no planner here"),
        ("compare of a planner with itself", format!("compare = [[\"cem\", \"cem\"]]\n{ok}{}", cem("lambda = 0.0")), "with itself"),
        ("compare of one pair twice", format!("compare = [[\"random\", \"cem\"], [\"cem\", \"random\"]]\n{ok}{}", cem("lambda = 0.0")), "twice"),
        ("unknown env key", replace("action_repeat = 3", "action_repeat = 3\nepisode_length = 9"), "episode_length"),
        ("unknown planner key", replace("label = \"random\"", "label = \"random\"\nlambda = 1.0"), "lambda"),
        ("unknown sweep key", replace("values = [1, 2]", "values = [1, 2]\nplanner = \"random\""), "planner"),
        ("wrong type at top level", replace("planned_episodes = 3", "planned_episodes = \"three\""), "planned_episodes"),
        ("wrong type in env", replace("episode_steps = 60", "episode_steps = \"sixty\""), "episode_steps"),
        ("float where an integer belongs", replace("action_repeat = 3", "action_repeat = 2.5"), "action_repeat"),
        ("zero planned episodes", replace("planned_episodes = 3", "planned_episodes = 0"), "planned_episodes"),
        ("the old `episodes` key", replace("planned_episodes = 3", "episodes = 4"), "was renamed `planned_episodes`"),
        ("negative planned episodes", replace("planned_episodes = 3", "planned_episodes = -3"), "planned_episodes"),
        ("zero action repeat", replace("action_repeat = 3", "action_repeat = 0"), "action_repeat"),
        ("negative episode steps", replace("episode_steps = 60", "episode_steps = -60"), "episode_steps"),
        ("empty seed list", replace("seeds = [3, 7]", "seeds = []"), "seeds"),
        ("zero seed count", replace("seeds = [3, 7]", "seeds = 0"), "seeds"),
        ("negative seed", replace("seeds = [3, 7]", "seeds = [3, -7]"), "seeds"),
        ("duplicate seed", replace("seeds = [3, 7]", "seeds = [3, 3]"), "seeds"),
        ("unknown environment", replace("name = \"pendulum\"", "name = \"pendulum-v9\""), "pendulum-v9"),
        ("unknown planner", replace("kind = \"random\"", "kind = \"mcts-magic\""), "mcts-magic"),
        ("missing planner kind", replace("kind = \"random\"\n", ""), "kind"),
        ("missing planned episodes", replace("planned_episodes = 3\n", ""), "planned_episodes"),
        ("no planners", format!("planners = []\n{}", replace("[[planners]]\nkind = \"random\"\nlabel = \"random\"\n", "")), "planners"),
        ("duplicate planner labels", format!("{ok}\n[[planners]]\nkind = \"random\"\nlabel = \"random\"\n"), "label"),
        ("duplicate environments", format!("{ok}\n[[envs]]\nname = \"pendulum\"\n"), "name"),
        ("label that is not a directory name", replace("label = \"random\"", "label = \"a/b\""), "label"),
        ("manifest name with a space", replace("name = \"small\"", "name = \"my run\""), "name"),
        ("sweep over an unknown key", replace("key = \"env.action_repeat\"", "key = \"env.action_repaet\""), "action_repaet"),
        ("sweep value of the wrong type", replace("values = [1, 2]", "values = [1, \"two\"]"), "action_repeat"),
        ("sweep value out of range", replace("values = [1, 2]", "values = [1, 0]"), "action_repeat"),
        ("sweep of a table that is neither env, planner nor model", replace("key = \"env.action_repeat\"", "key = \"optimizer.lr\""), "key"),
        ("unknown model key", replace("hidden = 8", "hidden = 8\nlayers = 3"), "layers"),
        ("zero ensemble size", replace("ensemble_size = 2", "ensemble_size = 0"), "ensemble_size"),
        ("negative learning rate", replace("batch_size = 16", "batch_size = 16\nlearning_rate = -0.1"), "learning_rate"),
        ("log-variance bounds reversed", replace("batch_size = 16", "batch_size = 16\nmin_logvar = 0.0"), "min_logvar"),
        ("unknown reward source", replace("batch_size = 16", "batch_size = 16\nreward = \"oracle\""), "reward"),
        ("sweep naming an undeclared planner", replace("values = [1, 2]", "values = [1, 2]\nplanners = [\"cem\"]"), "cem"),
        ("sweep with no values", replace("values = [1, 2]", "values = []"), "values"),
        (
            "a planner's key without its prefix gets the prefix suggested",
            replace("key = \"env.action_repeat\"", "key = \"tree.simulations\""),
            "(a planner's setting is `planner.tree.simulations`)",
        ),
        ("invalid TOML", replace("planned_episodes = 3", "planned_episodes = = 3"), "invalid TOML: "),
        ("NaN where a size belongs", replace("planned_episodes = 3", "planned_episodes = nan"), "planned_episodes"),
        ("NaN learning rate", replace("batch_size = 16", "batch_size = 16\nlearning_rate = nan"), "learning_rate"),
        ("NaN lambda", format!("{ok}{}", cem("lambda = nan")), "lambda"),
        ("top_k above candidates", format!("{ok}{}", cem("candidates = 20\ntop_k = 30")), "top_k"),
        ("unknown estimator", format!("{ok}{}", cem("estimator = \"knn\"")), "knn"),
        (
            "a sweep of a key only some planners have, with no planners list",
            format!("{ok}{}\n[[sweeps]]\nkey = \"planner.horizon\"\nvalues = [2, 3]\n", cem("horizon = 2")),
            "\"random\" has no `horizon`: name the planners that have it, `planners = [\"cem\"]`",
        ),
        ("a misspelt key gets the nearest one", format!("{ok}{}", cem("horizn = 3")), "unknown field `horizn`, expected one of"),
        ("a misspelt key gets the nearest one", format!("{ok}{}", cem("horizn = 3")), "; did you mean `horizon`?"),
        ("a misspelt top-level key too", replace("planned_episodes = 3", "planned_episods = 3"), "did you mean `planned_episodes`?"),
        ("a type in the user's words, not Rust's", format!("{ok}{}", cem("horizon = \"long\"")), "expected a whole number ≥ 0"),
        ("a number where a number is expected", format!("{ok}{}", cem("lambda = \"big\"")), "expected a number"),
    ]
}

#[test]
fn malformed_manifests_exit_2_name_the_key_and_touch_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let cases = cases();
    assert!(cases.len() >= 30);
    assert_each_refused(dir.path(), &cases);
}

#[test]
fn errors_give_the_line_of_the_offending_entry() {
    let dir = tempfile::tempdir().unwrap();
    let text = SMALL.replace("action_repeat = 3", "action_repeat = 0");
    let line = text.lines().position(|l| l == "[[envs]]").unwrap() + 1;
    let path = write_manifest(dir.path(), "bad.toml", &text);
    let out = run(&path, &dir.path().join("results"), &[], &[]);
    assert!(stderr(&out).contains(&format!("bad.toml:{line}:")), "{}", stderr(&out));

    let text = SMALL.replace("planned_episodes = 3", "planned_episodes = -1");
    let line = text.lines().position(|l| l == "planned_episodes = -1").unwrap() + 1;
    let path = write_manifest(dir.path(), "bad2.toml", &text);
    let out = run(&path, &dir.path().join("results"), &[], &[]);
    assert!(stderr(&out).contains(&format!("bad2.toml:{line}:")), "{}", stderr(&out));
}

#[test]
fn unreadable_manifests_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let results = dir.path().join("results");
    let missing = dir.path().join("missing.toml");
    let not_utf8 = dir.path().join("latin1.toml");
    std::fs::write(&not_utf8, b"name = \"caf\xe9\"\n").unwrap();
    for (what, path, needle) in
        [("missing file", missing.clone(), "missing.toml"), ("a directory", dir.path().to_path_buf(), "directory"), ("not UTF-8", not_utf8.clone(), "UTF-8")]
    {
        let out = run(&path, &results, &[], &[]);
        assert_eq!(out.status.code(), Some(2), "{what}: {}", stderr(&out));
        assert!(stderr(&out).contains(needle), "{what}: {}", stderr(&out));
    }
    assert!(!results.exists());
}

#[test]
fn bad_command_lines_exit_2() {
    let out = bin().args(["run", "experiments/smoke.toml", "--threads", "0"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    let out = bin().args(["frobnicate"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn a_results_or_report_path_that_is_a_file_is_one_bad_input_error_before_anything_runs() {
    let dir = tempfile::tempdir().unwrap();
    let manifest = write_manifest(dir.path(), "small.toml", SMALL);
    let file = dir.path().join("a-file");
    std::fs::write(&file, "not a directory").unwrap();
    let out = run(&manifest, &file.join("results"), &[], &[]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(stderr(&out).contains("--results") && stderr(&out).contains("is a file"), "{}", stderr(&out));
    assert_eq!(stderr(&out).matches("error").count(), 1, "one error, not one per trial: {}", stderr(&out));

    let results = dir.path().join("results");
    assert!(run(&manifest, &results, &["--only", "random__action_repeat-1"], &[]).status.success());
    let out = bin().arg("analyze").arg(results.join("small")).arg("--report").arg(&file).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("--report"), "{}", stderr(&out));
    // The results root: every manifest's tree under it.
    let report = dir.path().join("report");
    let out = bin().arg("analyze").arg(&results).arg("--report").arg(&report).output().unwrap();
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(report.join("small/summary.md").exists());
}
