//! `mcts-cem verify`: the first episodes of finished trials, rerun, match the results tree byte
//! for byte; a tampered row is found and named.

use crate::common::{bin, run, stderr, stdout, write_manifest, TINY_CEM as MANIFEST};

#[test]
fn verify_reruns_the_first_episodes_and_finds_a_tampered_row() {
    let dir = tempfile::tempdir().unwrap();
    let manifest = write_manifest(dir.path(), "tiny.toml", MANIFEST);
    let results = dir.path().join("results");
    assert!(run(&manifest, &results, &[], &[]).status.success());
    // `--only cem`: every seed of the planner (one per planner without it).
    let verify =
        || bin().args(["verify", manifest.to_str().unwrap(), "--results", results.to_str().unwrap(), "--episodes", "2", "--only", "cem"]).output().unwrap();
    let out = verify();
    let text = stdout(&out);
    assert_eq!(out.status.code(), Some(0), "{text}{}", stderr(&out));
    assert!(
        text.contains("identical  pendulum/cem/seed-1 (the first 2 episodes: 1 seed episode, 1 planned episode)") && text.contains("2 trial(s) checked"),
        "{text}"
    );

    // Change the planned episode's return in seed 2's committed rows.
    let csv = results.join("tiny/pendulum/cem/seed-2.csv");
    let original = std::fs::read_to_string(&csv).unwrap();
    let mut lines: Vec<String> = original.lines().map(String::from).collect();
    let mut cells: Vec<String> = lines[2].split(',').map(String::from).collect();
    cells[2] = "-1.5".into();
    lines[2] = cells.join(",");
    std::fs::write(&csv, lines.join("\n") + "\n").unwrap();
    let out = verify();
    let text = stdout(&out);
    assert_eq!(out.status.code(), Some(1), "{text}");
    assert!(text.contains("DIFFERENT  pendulum/cem/seed-2") && text.contains("line 3") && text.contains("1 different"), "{text}");

    // Change one action of seed 1's trajectory: found too, in that file.
    let trajectory = results.join("tiny/pendulum/cem/trajectory-1.csv");
    let original = std::fs::read_to_string(&trajectory).unwrap();
    let mut lines: Vec<String> = original.lines().map(String::from).collect();
    let mut cells: Vec<String> = lines[3].split(',').map(String::from).collect();
    cells[6] = "0.125".into(); // action_0 (after episode, phase, step and three observations)
    lines[3] = cells.join(",");
    std::fs::write(&trajectory, lines.join("\n") + "\n").unwrap();
    let text = String::from_utf8_lossy(&verify().stdout).into_owned();
    assert!(text.contains("DIFFERENT  pendulum/cem/seed-1") && text.contains("trajectory-1.csv line 4"), "{text}");
}

#[test]
fn verify_without_finished_trials_is_bad_input() {
    let dir = tempfile::tempdir().unwrap();
    let manifest = write_manifest(dir.path(), "tiny.toml", MANIFEST);
    let out = bin().args(["verify", manifest.to_str().unwrap(), "--results", dir.path().join("none").to_str().unwrap()]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("no finished trial"), "{}", stderr(&out));
}

#[test]
fn verify_by_default_checks_the_first_planned_episode_of_one_seed_per_planner_whatever_the_seed_episodes() {
    let dir = tempfile::tempdir().unwrap();
    // Three seed episodes: a fixed `--episodes 2` would compare random actions only.
    let manifest = write_manifest(dir.path(), "tiny.toml", &MANIFEST.replace("seed_episodes = 1", "seed_episodes = 3"));
    let results = dir.path().join("results");
    assert!(run(&manifest, &results, &[], &[]).status.success());
    let verify = || bin().args(["verify", manifest.to_str().unwrap(), "--results", results.to_str().unwrap()]).output().unwrap();
    let out = verify();
    let text = stdout(&out);
    assert_eq!(out.status.code(), Some(0), "{text}{}", stderr(&out));
    assert!(text.contains("identical  pendulum/cem/seed-1 (the first 4 episodes: 3 seed episodes, 1 planned episode)"), "{text}");
    assert!(text.contains("1 trial(s) checked") && !text.contains("seed-2"), "one seed per planner: {text}");

    // The planned row is compared: a changed return of the first planned episode is found.
    let csv = results.join("tiny/pendulum/cem/seed-1.csv");
    let original = std::fs::read_to_string(&csv).unwrap();
    let mut lines: Vec<String> = original.lines().map(String::from).collect();
    assert!(lines[4].contains(",plan,"), "row 4 is the first planned episode: {}", lines[4]);
    let mut cells: Vec<String> = lines[4].split(',').map(String::from).collect();
    cells[2] = "-1.5".into();
    lines[4] = cells.join(",");
    std::fs::write(&csv, lines.join("\n") + "\n").unwrap();
    let text = String::from_utf8_lossy(&verify().stdout).into_owned();
    assert!(text.contains("DIFFERENT  pendulum/cem/seed-1") && text.contains("line 5"), "{text}");
}
