//! The committed results still belong to this code: every `seed-<k>.json` under `results/` names
//! its manifest, and that manifest, expanded by this code, resolves the trial to a configuration
//! with exactly the hash the trial was run under (a renamed key or a changed default would
//! silently make every committed trial stale); every committed checkpoint of a run in progress
//! loads under this code, for the same configuration.

use mcts_cem::experiment::{Manifest, Provenance, TrialState};
use std::path::{Path, PathBuf};

fn files(dir: &Path, suffix: &str, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).into_iter().flatten().flatten() {
        let path = entry.path();
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        if path.is_dir() && !name.starts_with("stale-") && name != "bench" {
            files(&path, suffix, out);
        } else if name.starts_with("seed-") && name.ends_with(suffix) {
            out.push(path);
        }
    }
}

#[test]
fn every_committed_trial_resolves_to_the_hash_it_ran_under_and_every_checkpoint_loads() {
    let repo = crate::common::repo();
    let mut provenances = Vec::new();
    files(&repo.join("results"), ".json", &mut provenances);
    assert!(provenances.len() >= 15, "the committed Pendulum trials at least: {}", provenances.len());
    for path in &provenances {
        let p: Provenance = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let manifest = Manifest::load(&repo.join(&p.manifest_file)).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let trials = manifest.trials().unwrap();
        let trial = trials.iter().find(|t| t.id() == p.trial).unwrap_or_else(|| panic!("{}: {} is no trial of {}", path.display(), p.trial, p.manifest_file));
        assert_eq!(trial.hash(), p.config_hash, "{}: the manifest resolves {} to another configuration", path.display(), p.trial);
        let checkpoint = path.with_extension("ckpt");
        if checkpoint.exists() {
            let state = TrialState::load(&checkpoint).unwrap_or_else(|e| panic!("{}: {e}", checkpoint.display()));
            assert_eq!(state.config_hash, p.config_hash, "{}", checkpoint.display());
        }
    }
}
