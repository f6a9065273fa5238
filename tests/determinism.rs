//! Same manifest ⇒ byte-identical `seed-<k>.csv`, whatever the thread count (DESIGN.md §5).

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

#[test]
fn the_smoke_manifest_is_deterministic() {
    let dir = tempfile::tempdir().unwrap();
    let manifest = repo().join("experiments/smoke.toml");
    let a = dir.path().join("a");
    let b = dir.path().join("b");
    for (results, threads) in [(&a, "1"), (&b, "2")] {
        let out = run(&manifest, results, &["--threads", threads], &[]);
        assert!(out.status.success(), "{}", stderr(&out));
    }
    let (a, b) = (result_csvs(&a), result_csvs(&b));
    assert_eq!(a.len(), 12, "2 envs × 3 seeds × 2 action repeats");
    assert_eq!(a, b);
}

#[test]
fn planners_of_one_seed_meet_the_same_initial_states_and_seed_data() {
    // Common random numbers: the seed episode (uniform actions from the (seed, env) stream)
    // is the same trajectory for every planner variant that shares the action repeat — here
    // two labels of the same planner must agree on every row.
    let dir = tempfile::tempdir().unwrap();
    let text = SMALL.replace("[[sweeps]]\nkey = \"env.action_repeat\"\nvalues = [1, 2]\n", "")
        + "\n[[planners]]\nkind = \"random\"\nlabel = \"other\"\n";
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
