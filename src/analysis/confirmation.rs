//! A confirmation's registered tests (`[[claims]]` of a `kind = "confirmation"` manifest), judged
//! on its fresh seeds alone; beside them, never judged, the same test on the pilot (its base's
//! committed seeds), all seeds pooled and the Stouffer combination of the two one-sided p-values
//! (weights √(nᵢ/N), chosen after the pilot: descriptive). Holm's adjustment across every
//! confirmation is the front page's (`confirmation_section.rs`): one directory does not see the
//! family.

use polars::prelude::DataFrame;
use serde::{Deserialize, Serialize};

use super::metrics::paired_window;
use super::stats::{one_sided_t, sign_flip_p, stouffer, stouffer_weights, t_interval, tost, Difference, Side};
use crate::experiment::claim_spec::{ClaimSpec, Hypothesis};

/// One set of seeds' paired differences A − B and the registered test on them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SeedsTest {
    /// The mean difference with its 95% t interval.
    pub difference: Difference,
    /// The one-sided p of the registered hypothesis (an equivalence: the larger of its two
    /// tests'); absent below two seeds.
    pub p: Option<f64>,
    /// The same hypothesis's p in the exact paired sign-flip permutation test (no t model).
    pub p_exact: Option<f64>,
    pub seeds: Vec<i64>,
    pub per_seed: Vec<f64>,
}

/// One registered test with what its directory can say of it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ConfirmationRow {
    pub id: String,
    pub claim: String,
    pub env: String,
    /// "mcts-cem − cem > 0", "… within ±12.6".
    pub hypothesis: String,
    pub a: String,
    pub b: String,
    /// A one-sided hypothesis's bound.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bound: Option<f64>,
    /// An equivalence's margin M.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub margin: Option<f64>,
    pub metric: String,
    pub window: String,
    pub alpha: f64,
    /// Where the bound, margin and δ came from (the manifest's `source`).
    pub source: String,
    /// The fresh seeds the manifest lists.
    pub expected_seeds: usize,
    /// Why the test does not count as registered before its run; absent when it does.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub not_registered: Option<String>,
    /// The manifest's SHA-256 when its directory was analysed (the front page checks it again).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub manifest_sha256: Option<String>,
    pub fresh: SeedsTest,
    pub pilot: SeedsTest,
    /// Pilot and fresh seeds together: mean and 95% t interval (descriptive).
    pub pooled: Difference,
    /// Stouffer's combination of the pilot's and the fresh one-sided p (descriptive).
    pub combined_p: Option<f64>,
}

impl ConfirmationRow {
    /// Whether every listed fresh seed is in (both planners of the test complete on it).
    pub fn complete(&self) -> bool {
        self.fresh.seeds.len() >= self.expected_seeds
    }
}

/// `claim`'s paired differences on the trials of `frame`, by seed, and the registered test.
fn seeds_test(claim: &ClaimSpec, frame: &DataFrame) -> anyhow::Result<SeedsTest> {
    let pairs = paired_window(frame, &claim.env, &claim.a, &claim.b, claim.metric, claim.window)?;
    let seeds: Vec<i64> = pairs.iter().map(|p| p.seed).collect();
    let per_seed: Vec<f64> = pairs.iter().map(|p| p.difference).collect();
    let p = test_p(claim.hypothesis, &per_seed);
    let p_exact = exact_p(claim.hypothesis, &per_seed, &claim.id);
    Ok(SeedsTest { difference: t_interval(&per_seed).into(), p, p_exact, seeds, per_seed })
}

/// The one-sided p of `hypothesis` on `differences` (TOST's larger p for an equivalence).
pub fn test_p(hypothesis: Hypothesis, differences: &[f64]) -> Option<f64> {
    let p = match hypothesis {
        Hypothesis::Greater { bound } => one_sided_t(differences, bound, Side::Greater).p,
        Hypothesis::Less { bound } => one_sided_t(differences, bound, Side::Less).p,
        Hypothesis::Equivalent { margin } | Hypothesis::NoBetter { margin } => tost(differences, margin).p,
    };
    p.is_finite().then_some(p)
}

/// Stouffer's combination of the pilot's and the fresh one-sided p, weights √(nᵢ/N); for an
/// equivalence, each of its two one-sided tests combined, then the larger taken (descriptive).
fn combined(hypothesis: Hypothesis, pilot: &[f64], fresh: &[f64]) -> Option<f64> {
    let w = stouffer_weights(&[pilot.len(), fresh.len()]);
    let side = |bound: f64, side: Side| -> Option<f64> {
        let (p0, p1) = (one_sided_t(pilot, bound, side).p, one_sided_t(fresh, bound, side).p);
        (p0.is_finite() && p1.is_finite()).then(|| stouffer(&[p0, p1], &w).1)
    };
    match hypothesis {
        Hypothesis::Greater { bound } => side(bound, Side::Greater),
        Hypothesis::Less { bound } => side(bound, Side::Less),
        Hypothesis::Equivalent { margin } | Hypothesis::NoBetter { margin } => Some(side(-margin, Side::Greater)?.max(side(margin, Side::Less)?)),
    }
}

/// The sign-flip permutation p of `hypothesis` on `differences` (an equivalence: the larger of
/// its two one-sided tests').
pub fn exact_p(hypothesis: Hypothesis, differences: &[f64], key: &str) -> Option<f64> {
    match hypothesis {
        Hypothesis::Greater { bound } => sign_flip_p(differences, bound, Side::Greater, key),
        Hypothesis::Less { bound } => sign_flip_p(differences, bound, Side::Less, key),
        Hypothesis::Equivalent { margin } | Hypothesis::NoBetter { margin } => {
            Some(sign_flip_p(differences, -margin, Side::Greater, key)?.max(sign_flip_p(differences, margin, Side::Less, key)?))
        }
    }
}

/// The power the test had with `n` seeds at level `level` against the pilot's estimate (its mean
/// difference in the tested direction, in its standard deviations): descriptive, the pilot being
/// what chose the test. `None` for an equivalence, or a pilot with no spread.
pub fn power_at_pilot(row: &ConfirmationRow, n: usize, level: f64) -> Option<f64> {
    let d = &row.pilot.per_seed;
    let (mean, sd) = (d.iter().sum::<f64>() / d.len() as f64, super::stats::t_interval(d).std);
    let toward = match (row.bound, row.hypothesis.contains(" > "), row.hypothesis.contains(" < ")) {
        (Some(b), true, _) => mean - b,
        (Some(b), _, true) => b - mean,
        _ => return None,
    };
    (sd.is_finite() && sd > 0.0 && n >= 2).then(|| super::stats::power(toward / sd, n, level))
}

/// The rows of a confirmation's `claims`: `fresh`, its own trials; `pilot`, its base's (paired as
/// the base's analysis pairs them); `not_registered`, what the registration check found.
pub fn confirmation_rows(
    claims: &[ClaimSpec],
    expected_seeds: usize,
    fresh: &DataFrame,
    pilot: &DataFrame,
    not_registered: Option<&str>,
) -> anyhow::Result<Vec<ConfirmationRow>> {
    let mut rows = Vec::new();
    for claim in claims {
        let (fresh, pilot) = (seeds_test(claim, fresh)?, seeds_test(claim, pilot)?);
        let all: Vec<f64> = pilot.per_seed.iter().chain(&fresh.per_seed).copied().collect();
        let combined_p = combined(claim.hypothesis, &pilot.per_seed, &fresh.per_seed);
        rows.push(ConfirmationRow {
            id: claim.id.clone(),
            claim: claim.text.clone(),
            env: claim.env.clone(),
            hypothesis: claim.hypothesis_words(),
            a: claim.a.clone(),
            b: claim.b.clone(),
            bound: match claim.hypothesis {
                Hypothesis::Greater { bound } | Hypothesis::Less { bound } => Some(bound),
                Hypothesis::Equivalent { .. } | Hypothesis::NoBetter { .. } => None,
            },
            margin: match claim.hypothesis {
                Hypothesis::Equivalent { margin } | Hypothesis::NoBetter { margin } => Some(margin),
                _ => None,
            },
            metric: serde_plain(claim.metric),
            window: serde_plain(claim.window),
            alpha: claim.alpha,
            source: claim.source.clone(),
            expected_seeds,
            not_registered: not_registered.map(str::to_string),
            manifest_sha256: None,
            pooled: t_interval(&all).into(),
            combined_p,
            fresh,
            pilot,
        });
    }
    Ok(rows)
}

/// A unit enum's manifest spelling ("return", "last-20%").
fn serde_plain(value: impl Serialize) -> String {
    serde_json::to_value(value).ok().and_then(|v| v.as_str().map(str::to_string)).unwrap_or_default()
}

/// The rows of the confirmation whose trials are `fresh` (read from `results_dir`), its manifest
/// at `manifest_file`: the pilot read from its base's results directory beside `results_dir`, and
/// the registration checked against the manifest as it is now. Also the configuration in words
/// (the base's name and budget).
pub fn analyse(manifest_file: &str, results_dir: &std::path::Path, fresh: &super::Results) -> anyhow::Result<(Vec<ConfirmationRow>, String)> {
    use crate::error::InputError;
    use crate::experiment::{manifest_sha256, not_registered_before, Manifest};
    let path = std::path::Path::new(manifest_file);
    let manifest = Manifest::load(path).map_err(|e| {
        InputError::new(format!(
            "{}: a confirmation is judged against its pilot, the base it names, so its manifest must load: {}",
            results_dir.display(),
            e.message
        ))
    })?;
    let base = manifest.base.as_deref().expect("a confirmation names its base (the parser requires it)");
    let pilot = super::load::load_paired(&results_dir.parent().unwrap_or(std::path::Path::new(".")).join(&base.name), base)?;
    let records: Vec<_> = fresh.provenance.iter().map(|p| p.registration.as_ref()).collect();
    let sha256 = manifest_sha256(path);
    let why = if records.is_empty() { None } else { not_registered_before(&sha256, &records) };
    let mut rows = confirmation_rows(&manifest.claims, manifest.seeds.len(), &fresh.frame, &pilot.frame, why.as_deref())?;
    for row in &mut rows {
        row.manifest_sha256 = Some(sha256.clone());
    }
    // The configuration: what the readings along its base chain set (`# THE READING`), then the
    // budget of the run at the chain's root.
    let mut set: Vec<String> = Vec::new();
    for m in manifest.bases() {
        for v in super::reading_of::marked_values(&std::fs::read_to_string(&m.path).unwrap_or_default(), "THE READING") {
            if !set.iter().any(|s| s.split(' ').next() == v.split(' ').next()) {
                set.push(v);
            }
        }
    }
    let root = super::reading_of::ReadingOf::new(&manifest, "").budget;
    let budget = if set.is_empty() { format!("`{}`, {root}", base.name) } else { format!("`{}`: {}; {root}", base.name, set.join(", ")) };
    Ok((rows, budget))
}

/// A complete row of `n` fresh seeds with fresh p `p` (tests of the analysis' pages and figures).
#[cfg(test)]
pub fn example_row(id: &str, p: f64, fresh: &[f64], pilot: &[f64]) -> ConfirmationRow {
    let seeds = |d: &[f64], from: i64| SeedsTest {
        difference: t_interval(d).into(),
        p: Some(p),
        p_exact: Some(p),
        seeds: (from..from + d.len() as i64).collect(),
        per_seed: d.to_vec(),
    };
    ConfirmationRow {
        id: id.into(),
        claim: "A beats B".into(),
        env: "pendulum".into(),
        hypothesis: "a − b > 0".into(),
        a: "a".into(),
        b: "b".into(),
        bound: Some(0.0),
        margin: None,
        metric: "return".into(),
        window: "last-20%".into(),
        alpha: 0.025,
        source: "here".into(),
        expected_seeds: fresh.len(),
        not_registered: None,
        manifest_sha256: None,
        fresh: seeds(fresh, 5),
        pilot: seeds(pilot, 0),
        pooled: t_interval(&[fresh, pilot].concat()).into(),
        combined_p: Some(p),
    }
}
