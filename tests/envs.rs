//! `mcts-cem envs` lists every environment; `check-env` passes on each.

use crate::common::*;
use mcts_cem::env::EnvConfig;

#[test]
fn every_environment_is_listed_and_passes_its_sanity_checks() {
    let out = bin().arg("envs").output().unwrap();
    assert!(out.status.success());
    let listing = String::from_utf8(out.stdout).unwrap();
    for name in EnvConfig::NAMES {
        assert!(listing.lines().any(|l| l.starts_with(&format!("{name} "))), "{name} in {listing}");
        let out = bin().args(["check-env", name, "--steps", "300"]).output().unwrap();
        let text = String::from_utf8_lossy(&out.stdout);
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
