//! Ablations compared: in a manifest with `[[sweeps]]`, each planner's variants against its
//! reference variant (every sweep at its first value), paired per seed — the mean difference of
//! each figure of merit with its 95% t interval — and per variant the metric's mean with its
//! interval, for a figure of the metric against the swept value.
//!
//! The variants' order (and so the reference) comes from the manifest file the trials'
//! provenance names, read tolerantly; when it cannot be read from here, the labels' sorted
//! order stands in, and the report says so.

use super::metrics::{SeedMetrics, METRICS};
use super::stats::{t_interval, Interval};
use crate::settings::sweep_suffix;

/// One sweep of the manifest: its key's last part and its values' label suffixes, in order.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepSuffixes {
    pub key: String,
    pub suffixes: Vec<String>,
}

/// The sweeps of a manifest (its parsed table), or `None` when they do not read as sweeps.
pub fn manifest_sweeps(table: &toml::Table) -> Option<Vec<SweepSuffixes>> {
    let sweeps = match table.get("sweeps") {
        None => return Some(Vec::new()),
        Some(toml::Value::Array(list)) => list,
        Some(_) => return None,
    };
    sweeps
        .iter()
        .map(|s| {
            let key = s.get("key")?.as_str()?.rsplit('.').next()?.to_string();
            let suffixes = s.get("values")?.as_array()?.iter().map(|v| sweep_suffix(&key, v)).collect();
            Some(SweepSuffixes { key, suffixes })
        })
        .collect()
}

/// One planner's variants in one environment, the reference first.
#[derive(Debug, Clone, PartialEq)]
pub struct Group {
    pub env: String,
    /// The planner's label without the sweep suffixes.
    pub planner: String,
    /// Full labels, in the manifest's order (every sweep's first value first).
    pub variants: Vec<String>,
    /// Whether the order is the manifest's (else the labels sorted, the manifest unreadable).
    pub from_manifest: bool,
}

impl Group {
    pub fn reference(&self) -> &str {
        &self.variants[0]
    }

    /// A variant's label less the planner, as the figure's tick label (`c-0.1`, `c-1 simulations-25`).
    pub fn value_of(&self, variant: &str) -> String {
        variant.strip_prefix(self.planner.as_str()).unwrap_or(variant).trim_start_matches("__").replace("__", " ")
    }
}

/// The variant groups of a results set: every (env, planner) with at least two labels that
/// differ by sweep suffixes. `manifest`: the trials' manifest, when it is readable here.
pub fn groups(metrics: &[SeedMetrics], manifest: Option<&toml::Table>) -> Vec<Group> {
    let sweeps = manifest.and_then(manifest_sweeps);
    let mut keys: Vec<(&str, &str)> = metrics.iter().filter(|m| m.planner.contains("__")).map(|m| (m.env.as_str(), base(&m.planner))).collect();
    keys.sort();
    keys.dedup();
    let mut out = Vec::new();
    for (env, planner) in keys {
        let mut labels: Vec<&str> = metrics.iter().filter(|m| m.env == env && base(&m.planner) == planner).map(|m| m.planner.as_str()).collect();
        labels.sort();
        labels.dedup();
        if labels.len() < 2 {
            continue;
        }
        let (variants, from_manifest) = match &sweeps {
            Some(sweeps) => {
                let ordered: Vec<String> = ordered_labels(planner, sweeps).into_iter().filter(|l| labels.contains(&l.as_str())).collect();
                if ordered.len() == labels.len() {
                    (ordered, true)
                } else {
                    (labels.iter().map(|l| l.to_string()).collect(), false)
                }
            }
            None => (labels.iter().map(|l| l.to_string()).collect(), false),
        };
        out.push(Group { env: env.into(), planner: planner.into(), variants, from_manifest });
    }
    out
}

/// One environment's `curves` with each swept planner's variants in the manifest's order (its
/// reference first, so that it is drawn solid in the base's colour); other planners keep their
/// places.
pub fn in_manifest_order<'c>(curves: Vec<&'c super::Curve>, groups: &[Group], env: &str) -> Vec<&'c super::Curve> {
    let mut bases: Vec<&str> = Vec::new();
    for c in &curves {
        if !bases.contains(&base(&c.planner)) {
            bases.push(base(&c.planner));
        }
    }
    let place = |c: &super::Curve| {
        let within = groups.iter().find(|g| g.env == env && g.planner == base(&c.planner)).and_then(|g| g.variants.iter().position(|v| *v == c.planner));
        (bases.iter().position(|b| *b == base(&c.planner)), within)
    };
    let mut ordered = curves;
    ordered.sort_by_key(|c| place(c));
    ordered
}

/// The reference variant of every group in `env` whose order is the manifest's (what a legend
/// names "(reference)").
pub fn references(groups: &[Group], env: &str) -> Vec<String> {
    groups.iter().filter(|g| g.env == env && g.from_manifest).map(|g| g.reference().to_string()).collect()
}

fn base(label: &str) -> &str {
    label.split_once("__").map_or(label, |(b, _)| b)
}

/// Every label the sweeps can give `planner`, in the runner's order (the cartesian product,
/// earlier sweeps varying slowest), for every subset of the sweeps (a sweep may name only some
/// planners).
fn ordered_labels(planner: &str, sweeps: &[SweepSuffixes]) -> Vec<String> {
    let mut out = Vec::new();
    for mask in 1..(1usize << sweeps.len()) {
        let chosen: Vec<&SweepSuffixes> = sweeps.iter().enumerate().filter(|(i, _)| mask & (1 << i) != 0).map(|(_, s)| s).collect();
        let mut labels = vec![planner.to_string()];
        for sweep in chosen {
            labels = labels.iter().flat_map(|l| sweep.suffixes.iter().map(move |s| format!("{l}{s}"))).collect();
        }
        out.extend(labels);
    }
    out
}

/// A variant against its group's reference, one metric: the paired differences' interval.
#[derive(Debug, Clone, PartialEq)]
pub struct VariantComparison {
    pub env: String,
    pub variant: String,
    pub reference: String,
    pub metric: &'static str,
    pub interval: Interval,
    /// Each paired seed's difference, variant − reference.
    pub per_seed: Vec<f64>,
}

fn values<'a>(metrics: &'a [SeedMetrics], env: &'a str, label: &'a str) -> impl Iterator<Item = &'a SeedMetrics> {
    metrics.iter().filter(move |m| m.env == env && m.planner == label)
}

impl Group {
    /// Every non-reference variant − the reference, per metric, over their common seeds.
    pub fn comparisons(&self, metrics: &[SeedMetrics]) -> Vec<VariantComparison> {
        let mut out = Vec::new();
        for variant in &self.variants[1..] {
            for (k, metric) in METRICS.iter().enumerate() {
                let d: Vec<f64> = values(metrics, &self.env, variant)
                    .filter_map(|a| values(metrics, &self.env, self.reference()).find(|b| b.seed == a.seed).map(|b| a.values[k] - b.values[k]))
                    .collect();
                if !d.is_empty() {
                    let interval = t_interval(&d);
                    out.push(VariantComparison {
                        env: self.env.clone(),
                        variant: variant.clone(),
                        reference: self.reference().into(),
                        metric,
                        interval,
                        per_seed: d,
                    });
                }
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn m(planner: &str, seed: i64, v: f64) -> SeedMetrics {
        SeedMetrics { env: "pendulum".into(), planner: planner.into(), seed, values: [v, v, v] }
    }

    #[test]
    fn variants_are_paired_per_seed_against_the_sweeps_first_value() {
        let sweeps = vec![SweepSuffixes { key: "c".into(), suffixes: vec!["__c-1.0".into(), "__c-0.1".into(), "__c-10.0".into()] }];
        let order = ordered_labels("mcts-cem", &sweeps);
        assert_eq!(order, ["mcts-cem__c-1.0", "mcts-cem__c-0.1", "mcts-cem__c-10.0"]);
        let group = Group { env: "pendulum".into(), planner: "mcts-cem".into(), variants: order, from_manifest: true };
        let metrics = vec![m("mcts-cem__c-1.0", 0, 10.0), m("mcts-cem__c-1.0", 1, 20.0), m("mcts-cem__c-0.1", 0, 13.0), m("mcts-cem__c-0.1", 1, 21.0)];
        let c = group.comparisons(&metrics);
        assert_eq!(c.len(), 3, "one variant with trials × 3 metrics: {c:?}");
        assert_eq!((c[0].variant.as_str(), c[0].reference.as_str(), c[0].interval.n, c[0].interval.mean), ("mcts-cem__c-0.1", "mcts-cem__c-1.0", 2, 2.0));
        assert_eq!(group.value_of("mcts-cem__c-0.1"), "c-0.1");
        assert_eq!(c[0].per_seed, [3.0, 1.0], "each paired seed's difference, variant − reference");
    }

    #[test]
    fn a_figure_draws_each_sweep_in_the_manifests_order_with_its_reference_first() {
        let curve = |planner: &str| crate::analysis::Curve {
            env: "pendulum".into(),
            planner: planner.into(),
            episodes: vec![],
            mean: vec![],
            std: vec![],
            min: vec![],
            max: vec![],
            seeds: vec![],
            seed_phase: vec![],
        };
        let curves = ["cem", "mcts-cem__c-0.1", "mcts-cem__c-1", "mcts-cem__c-10"].map(curve);
        let group = Group {
            env: "pendulum".into(),
            planner: "mcts-cem".into(),
            variants: ["mcts-cem__c-1", "mcts-cem__c-0.1", "mcts-cem__c-10"].map(String::from).to_vec(),
            from_manifest: true,
        };
        let ordered = in_manifest_order(curves.iter().collect(), std::slice::from_ref(&group), "pendulum");
        let labels: Vec<&str> = ordered.iter().map(|c| c.planner.as_str()).collect();
        assert_eq!(labels, ["cem", "mcts-cem__c-1", "mcts-cem__c-0.1", "mcts-cem__c-10"]);
        assert_eq!(references(std::slice::from_ref(&group), "pendulum"), ["mcts-cem__c-1"]);
        assert!(references(&[Group { from_manifest: false, ..group }], "pendulum").is_empty(), "no reference named from sorted labels");
    }
}
