//! `report/ablations.svg`: every ablation finding of the report at once, as the front page lists
//! them (`index::ablation_findings`): per finding the paired difference against its reference,
//! every seed a dot, the mean and its 95% interval, on its own axis — what the findings rest on,
//! where a per-variant bar of unpaired intervals would hide it; beside each, its size in percent
//! of the reference's mean, since the rows' scales differ (±1 on −126 is not ±1 on 200).

use plotters::style::RGBColor;
use std::path::Path;

use super::ablation::{Group, VariantComparison};
use super::forest::{write_forest, ForestRow};
use super::index::ablation_findings;
use super::metrics::METRICS;
use super::stats::{direction, Difference};
use super::verdicts::Verdicts;

/// Higher blue, lower vermillion, no difference grey (Okabe–Ito); the words are written out too.
pub fn colour(what: &str) -> RGBColor {
    match what {
        "higher" => RGBColor(0, 114, 178),
        "lower" => RGBColor(213, 94, 0),
        _ => RGBColor(90, 90, 90),
    }
}

/// Draw the figure (nothing when no ablation is analysed). Returns whether it drew.
pub fn write_ablations_figure(path: &Path, analysed: &[(String, Verdicts)]) -> anyhow::Result<bool> {
    let mut rows = Vec::new();
    for (name, v, findings) in ablation_findings(analysed) {
        for f in findings {
            let scale = reference_scale(&f.label, &f.env, v, analysed)
                .map_or(String::new(), |mean| format!(" · {:+.1}% of the reference's mean {mean:.1}", 100.0 * f.difference.mean / mean.abs()));
            // "mcts-cem__lambda-1.0 − mcts-cem__lambda-0.0": the planner once, above the values.
            let (planner, label) = match f.label.split_once(" − ").map(|(a, b)| (a.split_once("__"), b.split_once("__"))) {
                Some((Some((pa, va)), Some((pb, vb)))) if pa == pb => (format!(" · {pa}"), format!("{va} − {vb}")),
                _ => (String::new(), f.label.clone()),
            };
            let name = name.strip_prefix("ablation_").unwrap_or(name);
            rows.push(ForestRow {
                top: format!("{name}{planner} · {}", f.env),
                label,
                right: f.what().to_string(),
                right_sub: format!("{} paired seeds{scale}", f.difference.n),
                colour: colour(f.what()),
                difference: Some(f.difference),
                per_seed: f.per_seed.clone(),
                margin: None,
                bound: None,
                delta: None,
                other_seeds: Vec::new(),
            });
        }
    }
    if rows.is_empty() {
        return Ok(false);
    }
    let key = "last-20% mean return, each row on its own axis in the return's units, its size in percent of the reference's mean \
               beside it · dots: seeds · bar: 95% t interval · diamond: mean · shaded: the differences the data rule out · line: 0";
    write_forest(path, "Ablations: each variant minus its reference, paired per seed", key, &rows)?;
    Ok(true)
}

/// The mean last-20% return of a finding's reference (B of its label "A − B", or "A − <run>'s B"
/// read from that run), over its seeds on `env`: the scale the finding is read against.
fn reference_scale(label: &str, env: &str, v: &Verdicts, analysed: &[(String, Verdicts)]) -> Option<f64> {
    let (_, reference) = label.split_once(" − ")?;
    let (dir, planner) = match reference.split_once("'s ") {
        Some((run, planner)) => (&analysed.iter().find(|(name, _)| name == run)?.1, planner),
        None => (v, reference),
    };
    let r: Vec<f64> = dir.seeds.iter().filter(|s| s.env == env && s.planner == planner).map(|s| s.last_20).collect();
    (!r.is_empty()).then(|| r.iter().sum::<f64>() / r.len() as f64)
}

/// One sweep's figure, `ablation-<env>-<planner>.svg`: each variant minus the reference (the
/// sweep's first value), paired per seed, a row each, in the manifest's order.
pub fn write_group_figure(path: &Path, group: &Group, comparisons: &[VariantComparison]) -> anyhow::Result<()> {
    let rows: Vec<ForestRow> = comparisons
        .iter()
        .filter(|c| c.env == group.env && c.metric == METRICS[1] && group.variants.contains(&c.variant))
        .map(|c| {
            let d: Difference = c.interval.into();
            ForestRow {
                top: format!("{} · {}", c.env, c.metric),
                label: format!("{} − {}", group.value_of(&c.variant), group.value_of(&c.reference)),
                right: direction(&d).to_string(),
                right_sub: format!("{} paired seeds", d.n),
                colour: colour(direction(&d)),
                difference: Some(d),
                per_seed: c.per_seed.clone(),
                margin: None,
                bound: None,
                delta: None,
                other_seeds: Vec::new(),
            }
        })
        .collect();
    let title = format!("{}: {} — each variant minus {} (the reference)", group.env, group.planner, group.value_of(group.reference()));
    let key = if group.from_manifest {
        "dots: seeds · bar: 95% t interval · diamond: mean · line: 0"
    } else {
        "the manifest was not readable here: variants in label order, the first as reference"
    };
    write_forest(path, &title, key, &rows)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::stats::t_interval;

    #[test]
    fn the_ablations_figure_has_a_row_per_finding_with_a_dot_per_seed_and_the_planner_named_once() {
        let comparison = |variant: &str, d: &[f64]| VariantComparison {
            env: "pendulum".into(),
            variant: variant.into(),
            reference: "mcts-cem__lambda-0.0".into(),
            metric: METRICS[1],
            interval: t_interval(d),
            per_seed: d.to_vec(),
        };
        let found = [comparison("mcts-cem__lambda-1.0", &[1.0, 1.2, 1.1]), comparison("mcts-cem__lambda-2.0", &[-1.0, -2.0, -1.5])];
        let mut ablation =
            Verdicts::new("ablation_pendulum_lambda", "experiments/ablations/pendulum_lambda.toml", None, Some(3), Vec::new(), &found, &[], None);
        // The reference's seeds: mean −50, the scale its findings are read against.
        ablation.seeds = [-40.0, -50.0, -60.0]
            .iter()
            .enumerate()
            .map(|(k, &r)| crate::analysis::verdicts::SeedValue { env: "pendulum".into(), planner: "mcts-cem__lambda-0.0".into(), seed: k as i64, last_20: r })
            .collect();
        let smoke = Verdicts::new("smoke", "experiments/smoke.toml", None, Some(2), Vec::new(), &found, &[], None);
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("ablations.svg");
        assert!(write_ablations_figure(&path, &[("ablation_pendulum_lambda".into(), ablation), ("smoke".into(), smoke.clone())]).unwrap());
        let svg = std::fs::read_to_string(&path).unwrap();
        assert_eq!(svg.matches("<circle").count(), 3 + 3, "a dot per paired seed, the smoke run's findings not among them");
        assert!(svg.contains("lambda-1.0 − lambda-0.0") && svg.contains("pendulum_lambda · mcts-cem · pendulum"), "{svg}");
        assert!(svg.contains("higher") && svg.contains("lower"));
        // +1.1 and −1.5 on a reference mean of −50: +2.2% and −3.0%.
        assert!(svg.contains("+2.2% of the") && svg.contains("-3.0% of the"), "{svg}");
        assert!(!write_ablations_figure(&path, &[("smoke".into(), smoke)]).unwrap(), "no ablation analysed: no figure");
    }
}
