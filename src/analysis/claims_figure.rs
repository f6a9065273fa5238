//! `report/claims.svg`: every test of the paper's claims at once, drawn from the analysed
//! directories' `verdicts.json` rows only. One row per test (the runs' own first, then each
//! reading's, in the paper's order of environments): the paired mean A − B with its 95% interval,
//! every seed's difference as a dot, 0 drawn, ±M drawn where the claim is an equivalence, and the
//! row's verdict and budget beside it. The rows' figures differ in scale (returns, success rates,
//! steps), so each row has its own axis.

use anyhow::anyhow;
use plotters::prelude::*;
use std::path::Path;

use super::claims::{TestedClaim, Verdict, CLAIMS};
use super::figure::decimals;
use super::index::{ManifestKind, Verdicts};

/// Verdict colours (Okabe–Ito): supported bluish green, consistent blue, contradicted
/// vermillion, the rest grey; the verdict is also written out beside each row.
fn colour(v: Verdict) -> RGBColor {
    match v {
        Verdict::Supported => RGBColor(0, 158, 115),
        Verdict::Consistent => RGBColor(0, 114, 178),
        Verdict::Contradicted => RGBColor(213, 94, 0),
        Verdict::NotResolved => RGBColor(90, 90, 90),
        Verdict::NotTestable | Verdict::NotRun => RGBColor(170, 170, 170),
    }
}

/// One row of the figure: the test, and where it came from.
struct Row<'a> {
    test: &'a TestedClaim,
    /// "paper's budget", "reduced budget", "reading: halfcheetah_run-2core-sims100".
    budget: String,
}

/// The rows, in the paper's order of environments, each test's run first and its readings after.
fn rows(analysed: &[(String, Verdicts)]) -> Vec<Row<'_>> {
    let mut rows: Vec<(usize, usize, Row)> = Vec::new();
    for (name, v) in analysed.iter().filter(|(_, v)| v.kind.tests_claims()) {
        let (rank, budget) = match v.kind {
            // The reading's own part of its name ("sims100" of "halfcheetah_run-2core-sims100").
            ManifestKind::Reading => {
                let own = v.bases.last().and_then(|root| name.strip_prefix(&format!("{root}-"))).unwrap_or(name);
                (1, format!("reading: {own}"))
            }
            ManifestKind::Reduced => (0, "reduced budget".to_string()),
            _ => (0, "paper's budget".to_string()),
        };
        for t in &v.claims {
            let env = CLAIMS.iter().position(|c| c.env == t.env).unwrap_or(CLAIMS.len());
            rows.push((env, rank, Row { test: t, budget: budget.clone() }));
        }
    }
    // Stable: within an environment and rank, the directories' order and each one's tests' order.
    rows.sort_by_key(|(env, rank, _)| (*env, *rank));
    rows.into_iter().map(|(_, _, r)| r).collect()
}

const WIDTH: u32 = 1000;
const ROW: u32 = 74;
const HEAD: u32 = 70;
const LEFT: u32 = 390;
const RIGHT: u32 = 210;
/// 18 px: 8 pt and more when the figure is printed 6.5 in wide.
const FONT: u32 = 18;

/// Draw `report/claims.svg` (nothing when no directory tested a claim). Returns whether it drew.
pub fn write_claims_figure(path: &Path, analysed: &[(String, Verdicts)]) -> anyhow::Result<bool> {
    let rows = rows(analysed);
    if rows.is_empty() {
        return Ok(false);
    }
    let plot_err = |e: &dyn std::fmt::Display| anyhow!("drawing {}: {e}", path.display());
    let root = SVGBackend::new(path, (WIDTH, HEAD + ROW * rows.len() as u32 + 20)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| plot_err(&e))?;
    let grey = RGBColor(60, 60, 60);
    let text = |size: u32| ("sans-serif", size).into_font().color(&grey);
    root.draw(&Text::new("The paper's claims: paired difference A − B per test", (16, 10), ("sans-serif", 24))).map_err(|e| plot_err(&e))?;
    root.draw(&Text::new("dots: seeds · bar: 95% t interval · diamond: mean · line: 0 · dashed: ±M (equivalence)", (16, 40), text(FONT - 2)))
        .map_err(|e| plot_err(&e))?;
    let (_, body) = root.split_vertically(HEAD);
    let panels = body.split_evenly((rows.len(), 1));
    for (row, panel) in rows.iter().zip(panels) {
        let t = row.test;
        let (label, plot) = panel.split_horizontally(LEFT);
        let (plot, verdict) = plot.split_horizontally(WIDTH - LEFT - RIGHT);
        label.draw(&Text::new(format!("{} · {}", t.env, t.metric), (16, 10), text(FONT - 1))).map_err(|e| plot_err(&e))?;
        // "mcts-cem ≈ cem (within ±M, M = …)": the margin is drawn, its words stay in the table.
        let claim = t.claim.split_once(" (within").map_or(t.claim.clone(), |(head, _)| format!("{head} (±M)"));
        label.draw(&Text::new(claim, (16, 34), ("sans-serif", FONT).into_font())).map_err(|e| plot_err(&e))?;
        let col = colour(t.verdict);
        verdict.draw(&Text::new(t.verdict.words().to_string(), (10, 10), ("sans-serif", FONT).into_font().color(&col))).map_err(|e| plot_err(&e))?;
        verdict.draw(&Text::new(row.budget.clone(), (10, 34), text(FONT - 3))).map_err(|e| plot_err(&e))?;
        let Some(d) = t.difference else { continue };
        // This row's range: the dots, the interval, 0 and ±M.
        let margin = t.margin.filter(|m| m.is_finite());
        let values =
            t.per_seed.iter().map(|s| s.difference).chain([d.mean, 0.0]).chain(d.ci_low).chain(d.ci_high).chain(margin.into_iter().flat_map(|m| [m, -m]));
        let (lo, hi) = values.filter(|v| v.is_finite()).fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| (lo.min(v), hi.max(v)));
        // Every value equal (often all 0: success rates): a range around them, not a zero width.
        let pad = if hi > lo { (hi - lo) * 0.08 } else { 0.5 * hi.abs().max(1.0) };
        let (lo, hi) = (lo - pad, hi + pad);
        let digits = decimals((hi - lo) / 4.0);
        let mut chart =
            ChartBuilder::on(&plot).margin_top(6).margin_right(12).x_label_area_size(26).build_cartesian_2d(lo..hi, -1.0..1.0).map_err(|e| plot_err(&e))?;
        chart
            .configure_mesh()
            .disable_y_mesh()
            .disable_y_axis()
            .light_line_style(TRANSPARENT)
            .bold_line_style(RGBColor(232, 232, 232))
            .x_labels(5)
            .x_label_formatter(&|x| format!("{x:.digits$}"))
            .label_style(("sans-serif", FONT - 3))
            .draw()
            .map_err(|e| plot_err(&e))?;
        chart.draw_series(std::iter::once(PathElement::new(vec![(0.0, -1.0), (0.0, 1.0)], BLACK.stroke_width(1)))).map_err(|e| plot_err(&e))?;
        if let Some(m) = margin {
            for x in [-m, m] {
                chart.draw_series(DashedLineSeries::new(vec![(x, -1.0), (x, 1.0)], 6, 4, BLACK.stroke_width(1))).map_err(|e| plot_err(&e))?;
            }
        }
        if let (Some(low), Some(high)) = (d.ci_low, d.ci_high) {
            chart.draw_series(std::iter::once(PathElement::new(vec![(low, 0.0), (high, 0.0)], col.stroke_width(3)))).map_err(|e| plot_err(&e))?;
            for x in [low, high] {
                chart.draw_series(std::iter::once(PathElement::new(vec![(x, -0.35), (x, 0.35)], col.stroke_width(3)))).map_err(|e| plot_err(&e))?;
            }
        }
        // The seeds, staggered up and down so equal differences stay countable.
        let n = t.per_seed.len().max(1) as f64;
        let dots = t.per_seed.iter().enumerate().map(|(i, s)| Circle::new((s.difference, 0.55 - 1.1 * (i as f64 + 0.5) / n), 4, col.mix(0.75).stroke_width(2)));
        chart.draw_series(dots).map_err(|e| plot_err(&e))?;
        let diamond = EmptyElement::at((d.mean, 0.0)) + Polygon::new(vec![(0, -8), (8, 0), (0, 8), (-8, 0)], col.filled());
        chart.draw_series(std::iter::once(diamond)).map_err(|e| plot_err(&e))?;
    }
    root.present().map_err(|e| plot_err(&e))?;
    Ok(true)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::claims::SeedDifference;
    use crate::analysis::stats::t_interval;

    fn verdicts(kind_file: &str, claims: Vec<TestedClaim>) -> Verdicts {
        Verdicts::new("m", kind_file, None, Some(5), claims, &[], &[], None)
    }

    fn claim(env: &str, text: &str, verdict: Verdict, d: &[f64], margin: Option<f64>) -> TestedClaim {
        TestedClaim {
            env: env.into(),
            claim: text.into(),
            metric: "last-20% mean return".into(),
            verdict,
            reason: String::new(),
            difference: Some(t_interval(d).into()),
            margin,
            windows: Vec::new(),
            per_seed: d.iter().enumerate().map(|(seed, &difference)| SeedDifference { seed: seed as i64, difference }).collect(),
        }
    }

    #[test]
    fn the_claims_figure_has_a_row_per_test_and_a_dot_per_seed_from_the_verdicts_alone() {
        let dir = tempfile::tempdir().unwrap();
        let analysed = vec![
            (
                "flip".to_string(),
                verdicts("experiments/paper-2core/f.toml", vec![claim("halfcheetah-flip", "B ≈ A", Verdict::Contradicted, &[-30.0, -20.0, -41.0], Some(4.2))]),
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
        assert_eq!(svg.matches("<circle").count(), 3 + 5, "one dot per paired seed");
        assert!(svg.contains("contradicted") && svg.contains("reduced budget"), "verdicts and budgets are written out");
        assert!(svg.contains("paper&apos;s budget") || svg.contains("paper's budget") || svg.contains("paper&#39;s budget"), "{svg}");
        // No directory tested a claim: no figure.
        assert!(!write_claims_figure(&dir.path().join("none.svg"), &analysed[2..]).unwrap());
    }
}
