//! `mcts-cem envs` lists every environment; `check-env` passes on each.

use crate::common::*;
use mcts_cem::env::EnvConfig;

#[test]
fn every_environment_is_listed_and_passes_its_sanity_checks() {
    let out = bin().arg("envs").output().unwrap();
    assert!(out.status.success());
    let listing = String::from_utf8(out.stdout).unwrap();
    for name in EnvConfig::names() {
        assert!(listing.lines().any(|l| l.starts_with(&format!("{name} "))), "{name} in {listing}");
        let out = bin().args(["check-env", name, "--steps", "300"]).output().unwrap();
        let text = stdout(&out);
        assert!(out.status.success() && text.contains("5 passed, 0 failed"), "{name}: {text}");
    }
    assert!(listing.contains("sparse-mountain-car       2       1  [-1, 1]^1                        500       3"), "{listing}");
}

#[test]
fn check_env_of_an_unknown_environment_is_bad_input() {
    let out = bin().args(["check-env", "cartpole"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("\"pendulum\""), "lists the known names: {}", stderr(&out));
}

#[test]
fn replay_accepts_negative_states_with_and_without_an_equals_sign() {
    let dir = tempfile::tempdir().unwrap();
    let actions = dir.path().join("a.csv");
    std::fs::write(&actions, "0.1\n-0.3\n").unwrap();
    let run = |args: &[&str]| {
        let out = bin().args(["replay", "--env", "sparse-mountain-car"]).args(args).arg("--actions").arg(&actions).output().unwrap();
        assert!(out.status.success(), "{}", stderr(&out));
        String::from_utf8(out.stdout).unwrap()
    };
    let spaced = run(&["--state", "-0.5,-0.01"]);
    assert_eq!(spaced, run(&["--state=-0.5,-0.01"]));
    assert_eq!(spaced.lines().count(), 3, "a header and one row per action: {spaced}");
}

#[test]
fn replay_stops_after_a_terminating_step() {
    let dir = tempfile::tempdir().unwrap();
    let actions = dir.path().join("a.csv");
    std::fs::write(&actions, "1\n1\n1\n1\n").unwrap();
    // From x = 0.44 at full speed the car passes the goal on the first step.
    let out = bin().args(["replay", "--env", "sparse-mountain-car", "--state", "0.44,0.07", "--actions"]).arg(&actions).output().unwrap();
    let text = String::from_utf8(out.stdout).unwrap();
    assert_eq!(text.lines().collect::<Vec<_>>()[1..], ["1,0.51,0.07,1.0,true"], "{text}");
}
