//! The rows of the results files: what one episode produced.

use serde::{Deserialize, Serialize};
use std::fmt::Write;

/// Whether an episode's actions were uniform random (the model's first data) or planned.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Phase {
    Seed,
    Plan,
}

impl Phase {
    pub fn as_str(self) -> &'static str {
        match self {
            Phase::Seed => "seed",
            Phase::Plan => "plan",
        }
    }
}

/// One row of `seed-<k>.csv`: deterministic figures only, so files compare byte for byte.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EpisodeRecord {
    pub episode: usize,
    pub phase: Phase,
    /// Sum of the raw environment rewards over the episode (action repeat included).
    #[serde(rename = "return")]
    pub ret: f64,
    /// Raw environment steps.
    pub steps: usize,
    /// Best return of any episode so far, this one included (what PETS-style papers plot).
    pub running_max: f64,
}

/// One row of `timing-<k>.csv`: wall seconds, the only non-deterministic figures.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TimingRecord {
    pub episode: usize,
    pub episode_seconds: f64,
    /// Seconds inside the planner over the episode (0 for seed episodes).
    pub plan_seconds: f64,
}

/// Header of `seed-<k>.csv`. Other tools read these names: keep them.
pub const EPISODE_HEADER: &str = "episode,phase,return,steps,running_max";
/// Header of `timing-<k>.csv`.
pub const TIMING_HEADER: &str = "episode,episode_seconds,plan_seconds";

/// `seed-<k>.csv`. Floats print as the shortest decimal that reads back to the same f64.
pub fn episodes_csv(records: &[EpisodeRecord]) -> String {
    let mut out = format!("{EPISODE_HEADER}\n");
    for r in records {
        writeln!(out, "{},{},{},{},{}", r.episode, r.phase.as_str(), r.ret, r.steps, r.running_max).unwrap();
    }
    out
}

/// `timing-<k>.csv`.
pub fn timing_csv(records: &[TimingRecord]) -> String {
    let mut out = format!("{TIMING_HEADER}\n");
    for r in records {
        writeln!(out, "{},{},{}", r.episode, r.episode_seconds, r.plan_seconds).unwrap();
    }
    out
}
