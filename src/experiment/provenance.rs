//! `seed-<k>.json`: what ran, with what, on what (docs/design.md §5).

use serde::{Deserialize, Serialize};

use super::checkpoint::CodeChange;
use super::registration::Registration;
use super::trial::TrialConfig;

/// Git commit of the source this binary was built from, and whether its code had
/// uncommitted changes (set by `build.rs`; `MCTS_CEM_GIT_COMMIT` overrides it, for tests).
pub fn git_commit() -> String {
    std::env::var("MCTS_CEM_GIT_COMMIT").unwrap_or_else(|_| env!("MCTS_CEM_BUILD_COMMIT").to_string())
}

pub fn git_dirty() -> bool {
    env!("MCTS_CEM_BUILD_DIRTY") == "true"
}

/// The instruction-set extensions the numerical kernels may use on this CPU.
pub fn cpu_features() -> Vec<String> {
    let mut features = Vec::new();
    #[cfg(target_arch = "x86_64")]
    {
        macro_rules! probe {
            ($($f:tt),*) => { $( if std::arch::is_x86_feature_detected!($f) { features.push($f.to_string()); } )* };
        }
        probe!("sse4.2", "avx", "avx2", "fma", "avx512f", "avx512bw", "avx512vl", "avx512vnni", "f16c");
    }
    features
}

/// The summation order of this binary's matmuls: `"default"`, the one order of `model::matmul`
/// (gemm's x86-v3 order, the same bits on every x86-64 CPU with AVX2 and FMA, whichever kernels
/// run: x86-v4 where `cpu_features` has `avx512f`). Earlier builds had an opt-in `avx512` feature
/// whose trials say `"avx512"` here: they summed in another order, so a trial never resumes under
/// other kernels than it started with, unless allowed as a code change is.
pub fn kernels() -> &'static str {
    "default"
}

/// Where a stretch of a trial ran: from which episode, on which CPU features and kernels.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Machine {
    pub from_episode: usize,
    pub cpu_features: Vec<String>,
    pub kernels: String,
}

impl Machine {
    pub fn this(from_episode: usize) -> Self {
        Self { from_episode, cpu_features: cpu_features(), kernels: kernels().to_string() }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum TrialStatusTag {
    /// Started and not finished: running now, or killed (SIGKILL, a crash, a power cut).
    Running,
    /// Stopped by Ctrl-C or SIGTERM: every finished episode is in its checkpoint.
    Interrupted,
    Complete,
    Failed,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Git {
    pub commit: String,
    pub dirty: bool,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Provenance {
    pub trial: String,
    pub status: TrialStatusTag,
    pub episodes_done: usize,
    pub config_hash: String,
    pub config: TrialConfig,
    pub manifest_file: String,
    pub git: Git,
    pub crate_version: String,
    pub cpu_features: Vec<String>,
    /// The matmul kernels of this binary ([`kernels`]).
    pub kernels: String,
    /// The CPU features and kernels of every run of the trial: its start and each resume.
    pub machines: Vec<Machine>,
    /// Trials run in parallel (`--threads`).
    pub threads: usize,
    /// Threads of the numerical kernels inside each trial (`RAYON_NUM_THREADS`).
    #[serde(default)]
    pub kernel_threads: usize,
    /// Episode counts at which the trial was resumed.
    pub resumed_at: Vec<usize>,
    pub code_changes: Vec<CodeChange>,
    /// Why the trial failed, when it did.
    pub failure: Option<String>,
    /// SHA-256 of the finished `seed-<k>.csv` (complete trials): a file that no longer matches
    /// is corrupt and the trial is redone. Absent in results written before it was recorded.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub results_sha256: Option<String>,
    /// SHA-256 of the finished `trajectory-<k>.csv` (complete trials), checked like the above.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub trajectory_sha256: Option<String>,
    /// The repository's HEAD and the manifest's SHA-256 when the trial started, kept across
    /// resumes: what shows a manifest's `[[claims]]` were fixed before it ran. Absent in trials
    /// started before it was recorded.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub registration: Option<Registration>,
}
