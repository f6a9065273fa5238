//! Expanding a manifest into its fixed, ordered list of trials.
//!
//! A trial is one (environment, planner variant, seed). Its identity names its files and
//! keys its random streams; its resolved configuration is what it actually runs with, and
//! the hash of that configuration decides whether old results belong to it.

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use super::manifest::{Manifest, Sweep, SweepTarget};
use crate::env::EnvConfig;
use crate::error::InputError;
use crate::model::ModelConfig;
use crate::plan::PlannerConfig;
use crate::settings::SettingError;

/// Everything a trial runs with. Serialized (JSON, fields in this order) for its hash.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrialConfig {
    pub manifest: String,
    pub env: EnvConfig,
    /// The planner's label plus its sweep suffix (`mcts-cem__lambda-0.1`).
    pub planner_label: String,
    /// For a sweep variant, the planner's label without the suffix (`mcts-cem`): the label its
    /// random streams are keyed on, so every variant of a planner draws the same model
    /// initialisation, minibatches and decision streams (common random numbers, docs/design.md §5).
    /// Absent for an unswept planner, whose label is its own, and then left out of the hash.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub variant_of: Option<String>,
    pub planner: PlannerConfig,
    /// The learned model, when the manifest has a `[model]` table (absent from the hash otherwise).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub model: Option<ModelConfig>,
    pub seed: u64,
    /// Planned episodes, after the seed episodes.
    pub planned_episodes: usize,
    pub seed_episodes: usize,
}

impl TrialConfig {
    /// SHA-256 of the canonical JSON of the resolved configuration, hex.
    pub fn hash(&self) -> String {
        let json = serde_json::to_string(self).expect("a trial configuration serializes");
        hex(&Sha256::digest(json.as_bytes()))
    }

    /// Every episode of the trial: seed episodes, then planned ones.
    pub fn episodes(&self) -> usize {
        self.seed_episodes + self.planned_episodes
    }

    /// The label the trial's planned streams are keyed on: the planner's own, whatever sweep
    /// value it runs with.
    pub fn stream_label(&self) -> &str {
        self.variant_of.as_deref().unwrap_or(&self.planner_label)
    }

    /// `env/planner/seed-k`, the trial's name in messages and in `--only` patterns.
    pub fn id(&self) -> String {
        format!("{}/{}/seed-{}", self.env.name(), self.planner_label, self.seed)
    }
}

pub fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

impl Manifest {
    /// The trials, ordered by environment, planner, sweep value, seed (manifest order each).
    pub fn trials(&self) -> Result<Vec<TrialConfig>, InputError> {
        let mut trials = Vec::new();
        let mut labels = std::collections::BTreeSet::new();
        for env in &self.envs {
            for planner in &self.planners {
                let sweeps: Vec<&Sweep> = self.sweeps.iter().filter(|s| s.planners.contains(&planner.label)).collect();
                for variant in variants(&sweeps) {
                    let mut env_table = env.table.clone();
                    let mut planner_table = planner.table.clone();
                    let mut model_table = self.model.as_ref().map(|m| m.table.clone()).unwrap_or_default();
                    let mut label = planner.label.clone();
                    for (sweep, value) in sweeps.iter().zip(&variant) {
                        let (target, path) = sweep.target();
                        let table = match target {
                            SweepTarget::Env => &mut env_table,
                            SweepTarget::Planner => &mut planner_table,
                            SweepTarget::Model => &mut model_table,
                        };
                        set_path(table, &path, (*value).clone())
                            .map_err(|e| self.error_at_line(sweep.line, &format!("sweep over \"{}\" on planner \"{}\"", sweep.key, planner.label), e))?;
                        label.push_str(&crate::settings::sweep_suffix(path.last().expect("a sweep key has a path"), value));
                    }
                    // The entries were valid on their own, so an error now comes from the sweeps.
                    let (line, what) = match sweeps.first() {
                        None => (planner.line, format!("planner \"{label}\"")),
                        Some(first) => {
                            let keys: Vec<&str> = sweeps.iter().map(|s| s.key.as_str()).collect();
                            (first.line, format!("sweep over {} (trial \"{label}\")", crate::settings::quoted_list(&keys)))
                        }
                    };
                    let bad = |e: SettingError| self.error_at_line(line, &what, e);
                    let env_config = EnvConfig::from_table(env.config.name(), env_table).map_err(bad)?;
                    let planner_config = PlannerConfig::from_table(planner.config.kind(), planner_table).map_err(bad)?;
                    let model_config = match &self.model {
                        Some(_) => Some(ModelConfig::from_table(model_table).map_err(bad)?),
                        None => None,
                    };
                    if planner_config.needs_model() {
                        let pl = planner.line;
                        let what = format!("planner \"{label}\"");
                        let needs = |why: &str| self.error_at_line(pl, &what, SettingError::new("kind", why));
                        match &model_config {
                            None => return Err(needs("plans through the learned model: add a [model] table")),
                            Some(model) => planner_config.validate_with_model(model).map_err(bad)?,
                        }
                        if self.seed_episodes == 0 {
                            return Err(needs("plans through the learned model, which needs data first: set seed_episodes ≥ 1"));
                        }
                    }
                    if !labels.insert((env.config.name(), label.clone())) {
                        let err = SettingError::new("label", "is produced twice (a planner label collides with a sweep suffix)");
                        return Err(bad(err));
                    }
                    for &seed in &self.seeds {
                        trials.push(TrialConfig {
                            manifest: self.name.clone(),
                            env: env_config.clone(),
                            planner_label: label.clone(),
                            variant_of: (!sweeps.is_empty()).then(|| planner.label.clone()),
                            planner: planner_config.clone(),
                            model: model_config.clone(),
                            seed,
                            planned_episodes: self.planned_episodes,
                            seed_episodes: self.seed_episodes,
                        });
                    }
                }
            }
        }
        Ok(trials)
    }
}

/// Every combination of one value per sweep (the Cartesian product, first sweep slowest).
fn variants<'a>(sweeps: &[&'a Sweep]) -> Vec<Vec<&'a toml::Value>> {
    let mut out: Vec<Vec<&toml::Value>> = vec![Vec::new()];
    for sweep in sweeps {
        out = out
            .into_iter()
            .flat_map(|prefix| {
                sweep.values.iter().map(move |v| {
                    let mut next = prefix.clone();
                    next.push(v);
                    next
                })
            })
            .collect();
    }
    out
}

/// Set a key (dotted path) to `value`, creating intermediate tables. A key the settings do not
/// have is caught when the table is deserialized (`deny_unknown_fields`), so a typo in a sweep
/// is an error, never the same trial run under several names.
pub(super) fn set_path(table: &mut toml::Table, path: &[&str], value: toml::Value) -> Result<(), SettingError> {
    let (last, parents) = path.split_last().expect("non-empty path");
    let mut current = table;
    for part in parents {
        let entry = current.entry(part.to_string()).or_insert_with(|| toml::Value::Table(toml::Table::new()));
        current = match entry {
            toml::Value::Table(inner) => inner,
            _ => return Err(SettingError::new(path.join("."), format!("`{part}` is not a table in this entry"))),
        };
    }
    current.insert(last.to_string(), value);
    Ok(())
}

/// `__<key>-<value>`, filesystem-safe.
#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    const TEXT: &str = r#"
name = "t"
seeds = [5, 1]
planned_episodes = 2
[[envs]]
name = "pendulum"
action_repeat = 3
[[planners]]
kind = "random"
label = "a"
[[planners]]
kind = "random"
label = "b"
[[sweeps]]
key = "env.action_repeat"
values = [1, 2]
planners = ["b"]
[[sweeps]]
key = "env.episode_steps"
values = [10, 20]
planners = ["b"]
"#;

    #[test]
    fn trials_come_in_manifest_order_with_grid_sweeps() {
        let manifest = Manifest::parse(Path::new("t.toml"), TEXT).unwrap();
        let ids: Vec<String> = manifest.trials().unwrap().iter().map(|t| t.id()).collect();
        assert_eq!(
            ids,
            [
                "pendulum/a/seed-5",
                "pendulum/a/seed-1",
                "pendulum/b__action_repeat-1__episode_steps-10/seed-5",
                "pendulum/b__action_repeat-1__episode_steps-10/seed-1",
                "pendulum/b__action_repeat-1__episode_steps-20/seed-5",
                "pendulum/b__action_repeat-1__episode_steps-20/seed-1",
                "pendulum/b__action_repeat-2__episode_steps-10/seed-5",
                "pendulum/b__action_repeat-2__episode_steps-10/seed-1",
                "pendulum/b__action_repeat-2__episode_steps-20/seed-5",
                "pendulum/b__action_repeat-2__episode_steps-20/seed-1",
            ]
        );
        let swept = &manifest.trials().unwrap()[8];
        assert_eq!((swept.env.action_repeat(), swept.env.episode_steps()), (2, 20));
    }

    #[test]
    fn the_hash_follows_values_not_text() {
        let hashes = |text: &str| -> Vec<String> { Manifest::parse(Path::new("t.toml"), text).unwrap().trials().unwrap().iter().map(|t| t.hash()).collect() };
        let base = hashes(TEXT);
        let commented = hashes(&TEXT.replace("planned_episodes = 2", "planned_episodes = 2 # a comment"));
        assert_eq!(base, commented);
        // Writing a default explicitly resolves to the same configuration.
        let explicit = hashes(&TEXT.replace("action_repeat = 3", "action_repeat = 3\nepisode_steps = 200"));
        assert_eq!(base, explicit);
        // Changing a value touches exactly the trials that use it: planner "a" only.
        let changed = hashes(&TEXT.replace("action_repeat = 3", "action_repeat = 4"));
        assert_ne!(base[..2], changed[..2]);
        assert_eq!(base[2..], changed[2..]);
    }

    #[test]
    fn sweep_variants_key_their_streams_on_the_planner_label_and_unswept_hashes_carry_no_such_key() {
        let trials = Manifest::parse(Path::new("t.toml"), TEXT).unwrap().trials().unwrap();
        let (a, b) = (&trials[0], &trials[2]);
        assert_eq!((a.stream_label(), a.variant_of.as_deref()), ("a", None));
        assert!(trials[2..].iter().all(|t| t.stream_label() == "b" && t.variant_of.as_deref() == Some("b")));
        let json = |t: &TrialConfig| serde_json::to_string(t).unwrap();
        assert!(!json(a).contains("variant_of"), "an unswept planner hashes as before the key existed: {}", json(a));
        assert!(json(b).contains(r#""planner_label":"b__action_repeat-1__episode_steps-10","variant_of":"b""#), "{}", json(b));
        let back: TrialConfig = serde_json::from_str(&json(b)).unwrap();
        assert_eq!(&back, b, "provenance reads the key back");
    }
}
