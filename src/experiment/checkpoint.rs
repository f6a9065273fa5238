//! A trial's checkpoint: everything it needs to continue after its last finished episode.
//!
//! Written after every episode, beside the trial's results (`seed-<k>.ckpt`), removed when
//! the trial completes. The random streams need no saving: each episode's streams are keyed
//! on the episode index (`crate::rng`), so the index *is* the RNG state. A SHA-256 of the body
//! guards against truncated or garbled files.

use super::error::CheckpointError;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use std::path::Path;

use super::atomic::write_atomic;
use super::provenance::Machine;
use super::records::{EpisodeRecord, TimingRecord};
use super::registration::Registration;
use super::trajectory::EpisodeTrajectory;
use super::trial::hex;
use crate::model::ReplayBuffer;

const MAGIC: &str = "mcts-cem-checkpoint v2 sha256=";

/// A resume under a different git commit, allowed with `--allow-code-change`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CodeChange {
    /// Episodes finished before the change.
    pub at_episode: usize,
    pub from_commit: String,
    pub to_commit: String,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrialState {
    pub config_hash: String,
    /// Commit of the code that ran the last episode.
    pub git_commit: String,
    /// Finished episodes, in order; the next episode is `records.len()`.
    pub records: Vec<EpisodeRecord>,
    pub timings: Vec<TimingRecord>,
    pub buffer: ReplayBuffer,
    /// Every finished episode's steps (`trajectory-<k>.csv`).
    pub trajectories: Vec<EpisodeTrajectory>,
    /// Episode counts at which the trial was resumed.
    pub resumed_at: Vec<usize>,
    /// The CPU features and kernels of its start and of every resume.
    pub machines: Vec<Machine>,
    pub code_changes: Vec<CodeChange>,
    /// The repository's HEAD and the manifest's hash when the trial started (absent in
    /// checkpoints of trials started before they were recorded).
    #[serde(default)]
    pub registration: Option<Registration>,
}

impl TrialState {
    pub fn new(config_hash: String, git_commit: String) -> Self {
        Self {
            config_hash,
            git_commit,
            records: Vec::new(),
            timings: Vec::new(),
            buffer: ReplayBuffer::default(),
            trajectories: Vec::new(),
            resumed_at: Vec::new(),
            machines: vec![Machine::this(0)],
            code_changes: Vec::new(),
            registration: None,
        }
    }

    pub fn episodes_done(&self) -> usize {
        self.records.len()
    }

    pub fn save(&self, path: &Path) -> std::io::Result<()> {
        let body = serde_json::to_string(self).expect("a checkpoint serializes");
        let digest = hex(&Sha256::digest(body.as_bytes()));
        write_atomic(path, format!("{MAGIC}{digest}\n{body}").as_bytes())
    }

    /// Load and verify a checkpoint; the error says what is wrong with the file.
    pub fn load(path: &Path) -> Result<Self, CheckpointError> {
        let text = std::fs::read_to_string(path)?;
        let (header, body) = text.split_once('\n').ok_or(CheckpointError::NoHeader)?;
        let digest = header.strip_prefix(MAGIC).ok_or(CheckpointError::BadHeader)?;
        if hex(&Sha256::digest(body.as_bytes())) != digest {
            return Err(CheckpointError::Checksum);
        }
        serde_json::from_str(body).map_err(CheckpointError::Body)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_checkpoint_round_trips_and_any_damage_is_detected() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("seed-0.ckpt");
        let mut state = TrialState::new("abc".into(), "commit".into());
        state.buffer.push(crate::model::Transition {
            state: vec![0.1, -1.0 / 3.0],
            action: vec![f64::MIN_POSITIVE],
            reward: -1e-300,
            next_state: vec![std::f64::consts::PI, 2.0],
        });
        state.save(&path).unwrap();
        assert_eq!(TrialState::load(&path).unwrap(), state, "floats round-trip exactly");

        let text = std::fs::read_to_string(&path).unwrap();
        std::fs::write(&path, &text[..text.len() - 7]).unwrap();
        assert!(TrialState::load(&path).unwrap_err().to_string().contains("checksum"));
        std::fs::write(&path, text.replace("0.1", "0.2")).unwrap();
        assert!(TrialState::load(&path).unwrap_err().to_string().contains("checksum"));
        std::fs::write(&path, "garbage").unwrap();
        assert!(TrialState::load(&path).is_err());
    }
}
