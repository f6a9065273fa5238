//! What one analysed directory contributes to the front page, as typed rows: `verdicts.json`
//! beside its `summary.md` (its tested claims, ablation findings, per-seed last-20% returns,
//! confirmations and the pairs it compares), and the reading of every analysed directory's back.
//! The pages (`index`) and the summary figures read these rows and compute nothing of their own.

use serde::{Deserialize, Serialize};
use std::path::Path;

use super::ablation::VariantComparison;
use super::claims::TestedClaim;
use super::curves::EnvMean;
use super::metrics::{SeedMetrics, METRICS};
use super::reading_of::{reduced_values, ReadingOf};
use super::stats::{t_interval, Difference};
use crate::experiment::ManifestKind;

/// The file beside each analysed directory's `summary.md` that the front page is built from.
pub const VERDICTS: &str = "verdicts.json";

/// One trial's last-20% mean return, for pairing seeds across directories.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SeedValue {
    pub env: String,
    pub planner: String,
    pub seed: i64,
    pub last_20: f64,
}

/// A difference of last-20% mean returns over paired seeds, with its finding in words.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Finding {
    pub env: String,
    /// "mcts-cem__lambda-1.0 − mcts-cem__lambda-0.0"
    pub label: String,
    pub difference: Difference,
    /// Each paired seed's difference (what the ablations figure draws as dots).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub per_seed: Vec<f64>,
}

impl Finding {
    pub(super) fn new(env: &str, label: String, per_seed: Vec<f64>) -> Finding {
        Finding { env: env.into(), label, difference: t_interval(&per_seed).into(), per_seed }
    }

    /// "higher", "lower", "no difference detected", from where the interval lies.
    pub fn what(&self) -> &'static str {
        super::stats::direction(&self.difference)
    }

    pub(super) fn words(&self) -> String {
        format!("{}: {}: **{}**", self.label, self.difference.words(1, true), self.what())
    }
}

/// What one analysed directory contributes to the front page.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Verdicts {
    pub manifest: String,
    pub manifest_file: String,
    pub kind: ManifestKind,
    /// "the paper's" or "reduced: planned_episodes 30, …".
    pub budget: String,
    pub claims: Vec<TestedClaim>,
    /// Each sweep variant against its reference (ablation manifests).
    pub ablations: Vec<Finding>,
    pub seeds: Vec<SeedValue>,
    /// The seeds the manifest asks for, when it is readable here.
    pub expected_seeds: Option<usize>,
    /// A reading's chain of bases, nearest first, by manifest name; the last is the run whose
    /// claims table rows the reading is shown beside.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub bases: Vec<String>,
    /// Per environment, the mean return of the seed episodes (random actions, the same for every
    /// planner): the zero of the cross-task summary's normalised scores.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub seed_episode_mean: Vec<EnvMean>,
    /// Trials of its results (and, for a reading, of the base trials it pairs with) that are not
    /// complete — unfinished or failed — and so left out of every figure and table.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub left_out: usize,
    /// A confirmation's registered tests (`confirmation.rs`).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub confirmations: Vec<super::confirmation::ConfirmationRow>,
    /// The pairs (A, B) its report compares, as its trials label them (the manifest's `compare`
    /// or its default, over sweep variants: `metrics::pairs_in`); the first A is the method under
    /// study, the first B the reference.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub comparisons: Vec<(String, String)>,
}

fn is_zero(n: &usize) -> bool {
    *n == 0
}

impl Verdicts {
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        manifest: &str,
        manifest_file: &str,
        manifest_text: Option<&str>,
        expected_seeds: Option<usize>,
        claims: Vec<TestedClaim>,
        ablations: &[VariantComparison],
        metrics: &[SeedMetrics],
        reading: Option<ReadingOf>,
    ) -> Verdicts {
        let kind = ManifestKind::of(manifest_file);
        let last_20 = METRICS[1];
        let ablations = if kind == ManifestKind::Ablation {
            ablations
                .iter()
                .filter(|c| c.metric == last_20)
                .map(|c| Finding::new(&c.env, format!("{} − {}", c.variant, c.reference), c.per_seed.clone()))
                .collect()
        } else {
            Vec::new()
        };
        let seeds = metrics.iter().map(|m| SeedValue { env: m.env.clone(), planner: m.planner.clone(), seed: m.seed, last_20: m.values[1] }).collect();
        let (budget, bases) = match (kind, reading) {
            (_, Some(r)) => (r.budget, r.bases),
            (ManifestKind::Reduced, None) => {
                (manifest_text.map(reduced_values).map_or("reduced (see the manifest)".into(), |v| format!("reduced: {v}")), Vec::new())
            }
            _ => ("the paper's".into(), Vec::new()),
        };
        Verdicts {
            manifest: manifest.into(),
            manifest_file: manifest_file.into(),
            kind,
            budget,
            claims,
            ablations,
            seeds,
            expected_seeds,
            bases,
            seed_episode_mean: Vec::new(),
            left_out: 0,
            confirmations: Vec::new(),
            comparisons: Vec::new(),
        }
    }
}

impl Verdicts {
    /// A reading's own part of its directory `name` ("sims100" of "halfcheetah_run-2core-sims100",
    /// its root base being "halfcheetah_run-2core"); the whole name otherwise.
    pub fn own_name<'a>(&self, name: &'a str) -> &'a str {
        self.bases.last().and_then(|root| name.strip_prefix(&format!("{root}-"))).unwrap_or(name)
    }

    /// Whether its run is complete: no trial left out, and on every environment each planner has
    /// finished as many seeds as the manifest asks for (a manifest not readable here: unknown, so
    /// not complete). The one notion the headline and the *Incomplete* marker share.
    pub fn complete(&self) -> bool {
        self.left_out == 0 && self.expected_seeds.is_some_and(|n| self.short_of(n).is_empty())
    }

    /// The (environment, planner) pairs with fewer than `n` finished seeds.
    pub(super) fn short_of(&self, n: usize) -> Vec<(&str, &str)> {
        let mut groups: Vec<(&str, &str)> = self.seeds.iter().map(|s| (s.env.as_str(), s.planner.as_str())).collect();
        groups.sort();
        groups.dedup();
        groups.retain(|&(env, planner)| self.seeds.iter().filter(|s| s.env == env && s.planner == planner).count() < n);
        groups
    }

    /// "k of n seeds so far" where a test of this directory pairs fewer seeds than its manifest
    /// asks for (a run still under way).
    pub fn so_far(&self, test: &TestedClaim) -> Option<String> {
        test.so_far(self.expected_seeds)
    }

    /// The verdict's words for `test`: "no verdict yet" while this directory's run is under way.
    pub fn verdict_words(&self, test: &TestedClaim) -> &'static str {
        test.verdict_words(self.expected_seeds)
    }
}

fn read_verdicts(dir: &Path) -> Option<Verdicts> {
    serde_json::from_str(&std::fs::read_to_string(dir.join(VERDICTS)).ok()?).ok()
}

/// Every analysed directory under `report` (those with a `summary.md`), by name, with its verdicts.
pub fn analysed_dirs(report: &Path) -> anyhow::Result<Vec<(String, Verdicts)>> {
    Ok(summary_dirs(report)?.iter().filter_map(|d| Some((d.file_name()?.to_string_lossy().into_owned(), read_verdicts(d)?))).collect())
}

/// The directories under `report` with a `summary.md`, sorted (`explain/` holds single
/// decisions, not an analysed manifest).
pub(super) fn summary_dirs(report: &Path) -> anyhow::Result<Vec<std::path::PathBuf>> {
    let mut dirs: Vec<std::path::PathBuf> = std::fs::read_dir(report)?.flatten().map(|e| e.path()).filter(|p| p.join("summary.md").is_file()).collect();
    dirs.sort();
    Ok(dirs)
}
