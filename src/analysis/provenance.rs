//! What analysis reads of a trial's `seed-<k>.json`: a narrow, tolerant view (unknown fields
//! ignored), not the runner's `Provenance`, whose configuration is strict (`deny_unknown_fields`):
//! a key renamed in the runner must never make a committed trial unreadable to the report.

use serde::Deserialize;

#[derive(Debug, Clone, PartialEq, Deserialize)]
pub struct TrialRecord {
    /// `running`, `interrupted`, `complete` or `failed`.
    pub status: String,
    /// Why the trial failed, when it did.
    #[serde(default)]
    pub failure: Option<String>,
    pub manifest_file: String,
    pub git: GitRecord,
    pub config: ConfigRecord,
    /// HEAD, the manifest's commit and hash when the trial started (absent in older trials).
    #[serde(default)]
    pub registration: Option<crate::experiment::Registration>,
    /// The SHA-256 of `seed-<k>.csv` as the finished trial wrote it (absent while it runs).
    #[serde(default)]
    pub results_sha256: Option<String>,
}

#[derive(Debug, Clone, PartialEq, Deserialize)]
pub struct GitRecord {
    pub commit: String,
    #[serde(default)]
    pub dirty: bool,
}

/// The budget a trial ran with.
#[derive(Debug, Clone, PartialEq, Deserialize)]
pub struct ConfigRecord {
    pub seed: u64,
    #[serde(default)]
    pub seed_episodes: usize,
    #[serde(default)]
    pub planned_episodes: usize,
}

impl TrialRecord {
    /// The record in `text`, if it parses as one.
    pub fn parse(text: &str) -> Option<Self> {
        Self::parse_checked(text).ok()
    }

    /// The record in `text`, or why it is not one (serde's words, with line and column).
    pub fn parse_checked(text: &str) -> Result<Self, String> {
        serde_json::from_str(text).map_err(|e| e.to_string())
    }

    pub fn is_complete(&self) -> bool {
        self.status == "complete"
    }

    pub fn is_failed(&self) -> bool {
        self.status == "failed"
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_record_with_keys_this_code_does_not_know_still_reads() {
        let text = r#"{"status": "complete", "manifest_file": "m.toml", "git": {"commit": "abc", "dirty": false},
            "config": {"seed": 3, "seed_episodes": 1, "planned_episodes": 10, "planner": {"kind": "cem", "a_renamed_key": 1}},
            "a_new_field": [1, 2]}"#;
        let record = TrialRecord::parse(text).expect("unknown fields are ignored");
        assert!(record.is_complete());
        assert_eq!((record.config.seed, record.config.planned_episodes), (3, 10));
    }
}
