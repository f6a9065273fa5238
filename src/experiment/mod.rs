//! From a manifest to results files: expansion into trials, the deterministic runner, the
//! results store with its checkpoints and provenance.

mod atomic;
mod bench_report;
mod checkpoint;
pub mod claim_spec;
mod episode;
mod error;
pub mod estimate;
mod explain;
pub mod manifest;
mod manifest_kind;
mod merge;
mod peer_sitting;
mod provenance;
pub mod records;
mod registration;
mod runner;
pub mod store;
mod trajectory;
mod trial;
mod trial_run;
mod verify;

pub use bench_report::bench_report;
pub use checkpoint::{CodeChange, TrialState};
pub use episode::{run_episode, EpisodeOutcome};
pub use error::{CheckpointError, EpisodeError, TrajectoryError, TrialError};
pub use estimate::{epoch_flops, flops_per_eval, Rates};
pub use explain::{explain, EarlierMismatch, Explained};
pub use manifest::Manifest;
pub use manifest_kind::{ManifestKind, KIND_NAMES};
pub use merge::merge;
pub use provenance::{cpu_features, kernels, Machine, Provenance, TrialStatusTag};
pub use registration::{manifest_sha256, not_registered_before, Registration};
pub use runner::{plan_trials, run, PlannedTrial, RunOptions, RunSummary};
pub use store::{TrialPaths, TrialStatus};
pub use trajectory::{parse_trajectory, rebuild_buffer, trajectory_csv, EpisodeTrajectory, TrajectoryStep};
pub use trial::hex;
pub use trial::TrialConfig;
pub use trial_run::EpisodeStreams;
pub use verify::{verify, Verified};
