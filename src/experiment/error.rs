//! Why a trial, an episode or a checkpoint failed: the messages a run's summary and a trial's
//! provenance (`failure`) carry.

use std::path::PathBuf;

use crate::model::TrainError;
use crate::plan::PlanError;

/// An episode that could not finish.
#[derive(Debug, thiserror::Error)]
pub enum EpisodeError {
    #[error("{}", crate::interrupt::INTERRUPTED)]
    Interrupted,
    #[error("decision {step}: {source}")]
    Decision { step: usize, source: PlanError },
}

/// A `trajectory-<k>.csv` that cannot be read back.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TrajectoryError {
    #[error("empty file: no header")]
    Empty,
    #[error("not a trajectory file (unexpected header)")]
    Header,
    /// `line` is 1-based, the header being line 1.
    #[error("line {line}: {why}")]
    Line { line: usize, why: String },
}

/// A checkpoint (`seed-<k>.ckpt`) that cannot be trusted.
#[derive(Debug, thiserror::Error)]
pub enum CheckpointError {
    #[error("{0}")]
    Read(#[from] std::io::Error),
    #[error("no header line")]
    NoHeader,
    #[error("not a checkpoint (bad header)")]
    BadHeader,
    #[error("checksum mismatch (truncated or garbled)")]
    Checksum,
    #[error("unreadable body: {0}")]
    Body(serde_json::Error),
}

/// A trial that stopped before its last episode (its finished episodes are kept).
#[derive(Debug, thiserror::Error)]
pub enum TrialError {
    #[error("cannot create {}: {source}", path.display())]
    CreateDir { path: PathBuf, source: std::io::Error },
    #[error("{}: {source}", path.display())]
    Io { path: PathBuf, source: std::io::Error },
    #[error("{0}")]
    Checkpoint(#[from] CheckpointError),
    #[error("{}: {why}: written by another version of mcts-cem; not redone", path.display())]
    Unreadable { path: PathBuf, why: String },
    #[error("episode {episode}: {source}")]
    Train { episode: usize, source: TrainError },
    #[error("episode {episode}: the {planner} planner needs a trained model")]
    NeedsModel { episode: usize, planner: &'static str },
    #[error("episode {episode}: {source}")]
    Episode { episode: usize, source: EpisodeError },
    #[error("episode {episode}: {what} is {value} (not finite)")]
    NotFinite { episode: usize, what: &'static str, value: f64 },
    #[error("episode {episode}: {source}")]
    Model { episode: usize, source: candle_core::Error },
    #[error(
        "episode {episode}: the planner saw {count} NaN candidate returns (counted and set to 0, as Tschantz does, but a \
         NaN is a bug: the trial stops here, its finished episodes kept)"
    )]
    NanReturns { episode: usize, count: u64 },
    #[error("{}", crate::interrupt::INTERRUPTED)]
    Interrupted,
    #[error("panicked: {0}")]
    Panicked(String),
}

impl TrialError {
    /// An I/O failure on `path`.
    pub fn io(path: impl Into<PathBuf>) -> impl FnOnce(std::io::Error) -> Self {
        let path = path.into();
        move |source| TrialError::Io { path, source }
    }
}
