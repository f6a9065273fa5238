//! The results tree: `results/<manifest>/<env>/<planner>/seed-<k>.{csv,json,ckpt}`,
//! `timing-<k>.csv` and `trajectory-<k>.csv` (docs/design.md §6), and what the files on disk say about a trial.

use std::path::{Path, PathBuf};

use sha2::{Digest, Sha256};

use super::atomic::remove_leftover_temps;
use super::checkpoint::TrialState;
use super::error::CheckpointError;
use super::provenance::{Provenance, TrialStatusTag};
use super::trial::TrialConfig;

/// The files of one trial.
#[derive(Debug, Clone)]
pub struct TrialPaths {
    pub dir: PathBuf,
    pub episodes: PathBuf,
    pub timing: PathBuf,
    pub trajectory: PathBuf,
    pub provenance: PathBuf,
    pub checkpoint: PathBuf,
}

impl TrialPaths {
    pub fn new(results: &Path, trial: &TrialConfig) -> Self {
        let dir = results.join(&trial.manifest).join(trial.env.name()).join(&trial.planner_label);
        let k = trial.seed;
        Self {
            episodes: dir.join(format!("seed-{k}.csv")),
            timing: dir.join(format!("timing-{k}.csv")),
            trajectory: dir.join(format!("trajectory-{k}.csv")),
            provenance: dir.join(format!("seed-{k}.json")),
            checkpoint: dir.join(format!("seed-{k}.ckpt")),
            dir,
        }
    }

    pub fn all(&self) -> [&PathBuf; 5] {
        [&self.episodes, &self.timing, &self.trajectory, &self.provenance, &self.checkpoint]
    }

    /// Remove what a process killed while finishing the trial may have left: temporary
    /// files, and a checkpoint whose trial is already complete.
    pub fn remove_leftovers(&self, complete: bool) -> std::io::Result<()> {
        for path in self.all() {
            remove_leftover_temps(path);
        }
        if complete && self.checkpoint.exists() {
            std::fs::remove_file(&self.checkpoint)?;
        }
        Ok(())
    }
}

/// What the files on disk say about a trial.
#[derive(Debug, Clone, PartialEq)]
pub enum TrialStatus {
    /// No files: the trial starts from episode 0.
    New,
    /// A valid checkpoint of the same configuration: resume after `episodes_done`.
    /// `interrupted`: its provenance says a signal stopped it (otherwise it was killed, or is
    /// running now); resumed alike.
    Partial { episodes_done: usize, interrupted: bool },
    /// Finished under the same configuration: skipped.
    Done,
    /// Files from another configuration (`found` is its hash, when known): never reused.
    Stale { found: String },
    /// A checkpoint that fails its checksum, or a results file its provenance's checksum does not
    /// match: the trial is redone.
    Corrupt { path: PathBuf, why: String },
    /// A checkpoint intact by its checksum that this binary cannot read (another version wrote
    /// it): the run refuses to start rather than redo the trial's finished episodes.
    Unreadable { path: PathBuf, why: String },
}

impl TrialStatus {
    pub fn label(&self) -> &'static str {
        match self {
            TrialStatus::New => "new",
            TrialStatus::Partial { interrupted: true, .. } => "interrupted",
            TrialStatus::Partial { .. } => "partial",
            TrialStatus::Done => "done",
            TrialStatus::Stale { .. } => "stale",
            TrialStatus::Corrupt { .. } => "corrupt",
            TrialStatus::Unreadable { .. } => "unreadable",
        }
    }
}

/// Read a trial's status from its files, trusting nothing that fails to parse.
pub fn trial_status(paths: &TrialPaths, config_hash: &str) -> TrialStatus {
    let provenance: Option<Result<Provenance, String>> = paths
        .provenance
        .exists()
        .then(|| std::fs::read_to_string(&paths.provenance).map_err(|e| e.to_string()).and_then(|t| serde_json::from_str(&t).map_err(|e| e.to_string())));
    if let Some(Ok(p)) = &provenance {
        if p.config_hash != config_hash {
            return TrialStatus::Stale { found: p.config_hash.clone() };
        }
        if p.status == TrialStatusTag::Complete && paths.episodes.exists() {
            let matches = |path: &Path, expected: &String| std::fs::read(path).is_ok_and(|bytes| &super::trial::hex(&Sha256::digest(&bytes)) == expected);
            let checked = [(&paths.episodes, &p.results_sha256), (&paths.trajectory, &p.trajectory_sha256)];
            for (path, expected) in checked {
                if let Some(expected) = expected {
                    if !matches(path, expected) {
                        let why = "does not match the checksum its provenance recorded (missing, truncated or edited)".into();
                        return TrialStatus::Corrupt { path: path.clone(), why };
                    }
                }
            }
            return TrialStatus::Done;
        }
    }
    if paths.checkpoint.exists() {
        return match TrialState::load(&paths.checkpoint) {
            Ok(state) if state.config_hash != config_hash => TrialStatus::Stale { found: state.config_hash },
            Ok(state) => TrialStatus::Partial {
                episodes_done: state.episodes_done(),
                interrupted: matches!(&provenance, Some(Ok(p)) if p.status == TrialStatusTag::Interrupted),
            },
            Err(why @ CheckpointError::Body(_)) => TrialStatus::Unreadable { path: paths.checkpoint.clone(), why: why.to_string() },
            Err(why) => TrialStatus::Corrupt { path: paths.checkpoint.clone(), why: why.to_string() },
        };
    }
    match provenance {
        // Provenance says running but no checkpoint: killed before its first episode finished.
        Some(Ok(_)) => TrialStatus::New,
        Some(Err(why)) => TrialStatus::Corrupt { path: paths.provenance.clone(), why: format!("does not parse: {why}") },
        None if paths.episodes.exists() => TrialStatus::Stale { found: "unknown".into() },
        _ => TrialStatus::New,
    }
}

/// Move a stale trial's files aside to `<planner>/stale-<hash12>/`, never deleting them.
pub fn archive_stale(paths: &TrialPaths, found: &str) -> std::io::Result<PathBuf> {
    let short: String = found.chars().take(12).collect();
    let dest = paths.dir.join(format!("stale-{short}"));
    std::fs::create_dir_all(&dest)?;
    for path in paths.all() {
        if path.exists() {
            std::fs::rename(path, dest.join(path.file_name().expect("a file name")))?;
        }
    }
    Ok(dest)
}
