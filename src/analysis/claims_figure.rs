//! `report/claims.svg`: every test of the paper's claims at once, drawn from the analysed
//! directories' `verdicts.json` rows only. One row per test (the runs' own first, then the
//! readings', each in the paper's order of environments): the paired mean A − B with its 95%
//! interval, every seed's difference as a dot, 0 drawn, ±M drawn where the claim is an equivalence
//! and ±δ where it is directional, what the data rule out (outside the interval) shaded, and the
//! row's verdict and budget beside it. The rows' figures differ in scale (returns, success rates,
//! steps), so each row has its own axis.

use plotters::style::RGBColor;
use std::path::Path;

use super::claims::{TestedClaim, Verdict};
use super::forest::{write_forest, ForestRow};
use super::verdicts::Verdicts;
use crate::experiment::ManifestKind;

/// Verdict colours (Okabe–Ito): supported bluish green, consistent blue, contradicted
/// vermillion, the rest grey; the verdict is also written out beside each row.
fn colour(v: Verdict) -> RGBColor {
    match v {
        Verdict::Supported | Verdict::Equivalent => RGBColor(0, 158, 115),
        Verdict::Consistent => RGBColor(0, 114, 178),
        Verdict::Contradicted => RGBColor(213, 94, 0),
        Verdict::Inconclusive => RGBColor(90, 90, 90),
        Verdict::NotTestable | Verdict::NotRun => RGBColor(170, 170, 170),
    }
}

/// One row of the figure: the test, and where it came from.
struct Row<'a> {
    test: &'a TestedClaim,
    /// Its verdict's words and colour ("no verdict yet" and grey while its run is under way).
    verdict: (&'static str, RGBColor),
    /// "paper's budget", "reduced budget", "reading: sims100" (the reading's own part of its
    /// name), with "· k of n seeds so far" while its run is under way.
    budget: String,
}

/// The rows: the runs' own tests in the paper's order of environments, then the readings' in
/// the same order.
fn rows(analysed: &[(String, Verdicts)]) -> Vec<Row<'_>> {
    let mut rows: Vec<(usize, usize, Row)> = Vec::new();
    for (name, v) in analysed.iter().filter(|(_, v)| v.kind.tests_claims()) {
        let (rank, budget) = match v.kind {
            // The reading's own part of its name ("sims100" of "halfcheetah_run-2core-sims100").
            // A reading of a reading after its base, as in the readings tables.
            ManifestKind::Reading => (v.bases.len().max(1), format!("reading: {}", v.own_name(name))),
            ManifestKind::Reduced => (0, "reduced budget".to_string()),
            _ => (0, "paper's budget".to_string()),
        };
        for t in &v.claims {
            let env = super::index::env_rank(&t.env);
            let so_far = v.so_far(t);
            let verdict = (v.verdict_words(t), colour(if so_far.is_some() { Verdict::NotRun } else { t.verdict }));
            let budget = so_far.map_or(budget.clone(), |so_far| format!("{budget} · {so_far}"));
            rows.push((env, rank, Row { test: t, verdict, budget }));
        }
    }
    // The runs' own tests first, every reading's after them; stable: within an environment and
    // rank, the directories' order and each one's tests' order.
    rows.sort_by_key(|(env, rank, _)| (*rank > 0, *env, *rank));
    rows.into_iter().map(|(_, _, r)| r).collect()
}

/// A row per registered test of the analysed confirmations, after every run's and reading's:
/// the fresh seeds' interval and dots, the pilot's seeds as crosses.
fn confirmation_rows(analysed: &[(String, Verdicts)]) -> Vec<ForestRow> {
    super::confirmation_section::family(analysed)
        .into_iter()
        .map(|j| {
            let r = j.row;
            let verdict = j.verdict();
            let colour = match verdict.split([':', '(']).next().unwrap_or_default().trim() {
                "confirmed" => colour(Verdict::Supported),
                "not confirmed" => colour(Verdict::Inconclusive),
                _ => colour(Verdict::NotRun),
            };
            ForestRow {
                top: format!("{} · {} ({}) · confirmation", r.env, r.metric, r.window),
                label: r.hypothesis.clone(),
                right: verdict.split([':', '(']).next().unwrap_or_default().trim().to_string(),
                right_sub: format!("{} fresh seeds (dots) · pilot {} (crosses)", r.fresh.seeds.len(), r.pilot.seeds.len()),
                colour,
                difference: Some(r.fresh.difference),
                per_seed: r.fresh.per_seed.clone(),
                margin: r.margin,
                bound: r.bound.filter(|b| *b != 0.0),
                delta: None,
                other_seeds: r.pilot.per_seed.clone(),
            }
        })
        .collect()
}

/// Draw `report/claims.svg` (nothing when no directory tested a claim). Returns whether it drew.
pub fn write_claims_figure(path: &Path, analysed: &[(String, Verdicts)]) -> anyhow::Result<bool> {
    let rows: Vec<ForestRow> = rows(analysed)
        .into_iter()
        .map(|row| {
            let t = row.test;
            ForestRow {
                top: format!("{} · {}", t.env, t.metric),
                // "mcts-cem ≈ cem (within ±M, M = …)": the margin is drawn, its words stay in the table.
                label: t.claim.split_once(" (within").map_or(t.claim.clone(), |(head, _)| format!("{head} (±M)")),
                right: row.verdict.0.to_string(),
                right_sub: row.budget,
                colour: row.verdict.1,
                difference: t.difference,
                per_seed: t.per_seed.iter().map(|s| s.difference).collect(),
                margin: t.margin,
                bound: None,
                // δ where the claim is directional (an equivalence's δ is its M, drawn already).
                delta: t.delta.filter(|_| t.margin.is_none()),
                other_seeds: Vec::new(),
            }
        })
        .collect();
    let mut rows = rows;
    rows.extend(confirmation_rows(analysed));
    if rows.is_empty() {
        return Ok(false);
    }
    let key = "dots: seeds · bar: 95% t interval · diamond: mean · shaded: the differences the data rule out · line: 0 · \
               dashed: ±M (equivalence) · long-dashed grey: ±δ, the smallest effect of interest (directional claims) · \
               the runs' own tests first, the readings' after · \
               confirmations (last): their fresh seeds as dots and interval, the pilot's seeds as crosses, a bound dotted";
    write_forest(path, "The paper's claims: paired difference A − B per test", key, &rows)?;
    Ok(true)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn verdicts(kind_file: &str, claims: Vec<TestedClaim>) -> Verdicts {
        Verdicts::new("m", kind_file, None, Some(5), claims, &[], &[], None)
    }

    fn claim(env: &str, text: &str, verdict: Verdict, d: &[f64], margin: Option<f64>) -> TestedClaim {
        crate::analysis::claims::example(env, text, verdict, d, margin)
    }

    #[test]
    fn the_claims_figure_has_a_row_per_test_and_a_dot_per_seed_from_the_verdicts_alone() {
        let dir = tempfile::tempdir().unwrap();
        let analysed = vec![
            (
                "flip".to_string(),
                verdicts(
                    "experiments/paper-2core/f.toml",
                    vec![claim("halfcheetah-flip", "B ≈ A", Verdict::Contradicted, &[-30.0, -20.0, -41.0, -25.0, -35.0], Some(4.2))],
                ),
            ),
            // A reading of a reading, under way: 2 of its 5 seeds in, so no verdict is drawn for
            // it yet. It sorts before its base by name, and is drawn after it.
            (
                "flip-clip".to_string(),
                Verdicts {
                    bases: vec!["flip-sims".into(), "flip".into()],
                    ..verdicts("experiments/readings/flip-clip.toml", vec![claim("halfcheetah-flip", "B ≈ A", Verdict::Supported, &[1.0, -1.0], Some(4.2))])
                },
            ),
            (
                "flip-sims".to_string(),
                Verdicts {
                    bases: vec!["flip".into()],
                    ..verdicts(
                        "experiments/readings/flip-sims.toml",
                        vec![claim("halfcheetah-flip", "B ≈ A", Verdict::Inconclusive, &[1.0, -9.0, 3.0, 2.0, 0.0], Some(4.2))],
                    )
                },
            ),
            (
                "pendulum".to_string(),
                verdicts("experiments/paper/p.toml", vec![claim("pendulum", "A > B", Verdict::Supported, &[1.0, 2.0, 3.0, 4.0, 5.0], None)]),
            ),
            ("smoke".to_string(), verdicts("experiments/smoke.toml", vec![claim("pendulum", "not a claim test", Verdict::Supported, &[1.0, 2.0], None)])),
        ];
        let path = dir.path().join("claims.svg");
        assert!(write_claims_figure(&path, &analysed).unwrap());
        let svg = std::fs::read_to_string(&path).unwrap();
        // Rows in the paper's order (Pendulum before Flip), the smoke run left out.
        let (p, f) = (svg.find("A &gt; B").or(svg.find("A > B")).expect("pendulum row"), svg.find("B ≈ A").expect("flip row"));
        assert!(p < f, "pendulum's row first");
        assert!(!svg.contains("not a claim test"));
        assert_eq!(svg.matches("<circle").count(), 5 + 2 + 5 + 5, "one dot per paired seed");
        let at = |text: &str| svg.find(text).unwrap_or_else(|| panic!("{text}: {svg}"));
        assert!(at("reduced budget") < at("reading: sims") && at("reading: sims") < at("reading: clip"), "a run, its reading, the reading's reading");
        assert!(svg.contains("contradicted") && svg.contains("reduced budget"), "verdicts and budgets are written out");
        // The figure's text, its wrapped lines joined again by spaces.
        let texts = svg.split("</text>").filter_map(|t| t.rsplit('>').next()).map(str::trim).collect::<Vec<_>>().join(" ");
        assert!(
            svg.contains("no verdict yet") && texts.contains("reading: clip · 2 of 5 seeds so far") && svg.matches("supported").count() == 1,
            "the run under way (pendulum's the one supported): {svg}"
        );
        // Drawn in grey: without the pending row, the supported colour is drawn as often and the
        // pending grey less.
        let hex = |v: Verdict| {
            let RGBColor(r, g, b) = colour(v);
            format!("#{r:02X}{g:02X}{b:02X}")
        };
        let (green, grey) = (svg.matches(&hex(Verdict::Supported)).count(), svg.matches(&hex(Verdict::NotRun)).count());
        let without_clip: Vec<(String, Verdicts)> = analysed.iter().filter(|(n, _)| n != "flip-clip").cloned().collect();
        assert!(write_claims_figure(&path, &without_clip).unwrap());
        let svg = std::fs::read_to_string(&path).unwrap();
        assert_eq!(svg.matches(&hex(Verdict::Supported)).count(), green, "the pending row drew nothing in the supported colour");
        assert!(svg.matches(&hex(Verdict::NotRun)).count() < grey, "the pending row is the grey one");
        assert!(svg.contains("paper&apos;s budget") || svg.contains("paper's budget") || svg.contains("paper&#39;s budget"), "{svg}");
        // No directory tested a claim: no figure.
        assert!(!write_claims_figure(&dir.path().join("none.svg"), &analysed[4..]).unwrap());
    }

    #[test]
    fn a_confirmation_draws_its_fresh_seeds_as_dots_and_its_pilot_as_crosses_after_every_run() {
        let dir = tempfile::tempdir().unwrap();
        let row = crate::analysis::confirmation::example_row("c", 0.01, &[1.0, 2.0, 3.0], &[2.0, 4.0]);
        // In a folder of its own: the family is its one test (the repository's experiments/confirm/ registers others).
        let file = dir.path().join("confirm/c.toml").display().to_string();
        let confirm = Verdicts { confirmations: vec![row], ..verdicts(&file, Vec::new()) };
        assert_eq!(confirm.kind, ManifestKind::Confirmation);
        let run = verdicts("experiments/paper/p.toml", vec![claim("pendulum", "A > B", Verdict::Supported, &[1.0, 2.0, 3.0, 4.0, 5.0], None)]);
        let path = dir.path().join("claims.svg");
        let lines = |analysed: &[(String, Verdicts)]| {
            assert!(write_claims_figure(&path, analysed).unwrap());
            std::fs::read_to_string(&path).unwrap()
        };
        let without = lines(&[("p".into(), run.clone())]);
        let svg = lines(&[("c".into(), confirm), ("p".into(), run)]);
        assert_eq!(svg.matches("<circle").count(), 5 + 3, "the run's seeds and the fresh ones as dots");
        assert!(svg.matches("<line").count() >= without.matches("<line").count() + 2 * 2, "two strokes per pilot cross");
        let (run_at, confirm_at) = (svg.find("A &gt; B").or(svg.find("A > B")).unwrap(), svg.find("return (last-20%)").unwrap_or_else(|| panic!("{svg}")));
        assert!(run_at < confirm_at, "the run's row first, the confirmation's after");
        assert!(svg.lines().any(|l| l.trim() == "confirmed"), "its verdict written out: {svg}");
        assert!(!svg.contains("not confirmed"));
    }
}
