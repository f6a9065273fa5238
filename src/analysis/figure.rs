//! One SVG per environment: return per episode, mean line and ±1 std band per planner
//! (the paper's Figs. 5, 7, 9, 11).

use anyhow::anyhow;
use plotters::prelude::*;
use std::path::Path;

use super::Curve;

/// Okabe–Ito's colour-blind-safe palette, then black and two darker hues; the paper's three
/// planners keep fixed colours.
const PALETTE: [RGBColor; 10] = [
    RGBColor(0, 114, 178),
    RGBColor(230, 159, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(86, 180, 233),
    RGBColor(213, 94, 0),
    RGBColor(240, 228, 66),
    RGBColor(0, 0, 0),
    RGBColor(110, 40, 140),
    RGBColor(140, 90, 40),
];

/// One distinct colour per curve: the paper's planners keep theirs (cem blue, mcts-random
/// orange, mcts-cem green) when they appear under exactly those labels; every other label takes
/// the next palette colour not yet used.
fn colours(curves: &[&Curve]) -> Vec<RGBColor> {
    let fixed = |label: &str| match label {
        "cem" => Some(0),
        "mcts-random" => Some(1),
        "mcts-cem" => Some(2),
        _ => None,
    };
    let mut used: Vec<usize> = curves.iter().filter_map(|c| fixed(&c.planner)).collect();
    let mut next = 0;
    curves
        .iter()
        .map(|c| {
            let i = fixed(&c.planner).unwrap_or_else(|| {
                while used.contains(&(next % PALETTE.len())) && used.len() < PALETTE.len() {
                    next += 1;
                }
                let i = next % PALETTE.len();
                used.push(i);
                next += 1;
                i
            });
            PALETTE[i]
        })
        .collect()
}

/// What a figure plots: its title's quantity and its y-axis label.
pub struct Quantity {
    pub title: &'static str,
    pub axis: &'static str,
}

pub const RETURN: Quantity = Quantity { title: "return per episode", axis: "return (mean ± std across seeds)" };
pub const RUNNING_MAX: Quantity = Quantity { title: "best return so far", axis: "running max of the return (mean ± std across seeds)" };

pub fn write_figure(path: &Path, manifest: &str, env: &str, quantity: &Quantity, curves: &[&Curve]) -> anyhow::Result<()> {
    let plot_err = |e: &dyn std::fmt::Display| anyhow!("drawing {}: {e}", path.display());
    let finite = |v: f64| v.is_finite();
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    let (mut x_lo, mut x_hi) = (i64::MAX, i64::MIN);
    for c in curves {
        for i in 0..c.episodes.len() {
            let s = if finite(c.std[i]) { c.std[i] } else { 0.0 };
            lo = lo.min(c.mean[i] - s);
            hi = hi.max(c.mean[i] + s);
            x_lo = x_lo.min(c.episodes[i]);
            x_hi = x_hi.max(c.episodes[i]);
        }
    }
    let pad = ((hi - lo) * 0.05).max(1e-6);
    let (lo, hi) = (lo - pad, hi + pad);

    let root = SVGBackend::new(path, (900, 560)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| plot_err(&e))?;
    let mut chart = ChartBuilder::on(&root)
        .caption(format!("{env} — {} ({manifest})", quantity.title), ("sans-serif", 24))
        .margin(16)
        .x_label_area_size(48)
        .y_label_area_size(72)
        .build_cartesian_2d(x_lo as f64 - 0.5..x_hi as f64 + 0.5, lo..hi)
        .map_err(|e| plot_err(&e))?;
    chart
        .configure_mesh()
        .x_desc("episode")
        .x_labels(((x_hi - x_lo + 1) as usize).min(12))
        .x_label_formatter(&|x| if x.fract() == 0.0 { format!("{x:.0}") } else { String::new() })
        .y_label_formatter(&|y| format!("{y:.0}"))
        .y_desc(quantity.axis)
        .label_style(("sans-serif", 16))
        .axis_desc_style(("sans-serif", 18))
        .draw()
        .map_err(|e| plot_err(&e))?;

    // Seed episodes (uniform random actions) on a grey ground: the planners start after them.
    if let Some(last_seed) = curves.first().and_then(|c| c.episodes.iter().zip(&c.seed_phase).filter(|(_, &s)| s).map(|(&e, _)| e).max()) {
        let grey = RGBColor(120, 120, 120);
        chart
            .draw_series(std::iter::once(Rectangle::new([(x_lo as f64 - 0.5, lo), (last_seed as f64 + 0.5, hi)], grey.mix(0.12).filled())))
            .map_err(|e| plot_err(&e))?
            .label("seed episodes (random actions)")
            .legend(move |(x, y)| Rectangle::new([(x, y - 6), (x + 20, y + 6)], grey.mix(0.3).filled()));
    }
    let palette = colours(curves);
    for (c, &col) in curves.iter().zip(&palette) {
        let band: Vec<(f64, f64)> = c
            .episodes
            .iter()
            .zip(c.mean.iter().zip(&c.std))
            .map(|(&e, (&m, &s))| (e as f64, m + if finite(s) { s } else { 0.0 }))
            .chain(c.episodes.iter().zip(c.mean.iter().zip(&c.std)).rev().map(|(&e, (&m, &s))| (e as f64, m - if finite(s) { s } else { 0.0 })))
            .collect();
        chart.draw_series(std::iter::once(Polygon::new(band, col.mix(0.15).filled()))).map_err(|e| plot_err(&e))?;
        let seeds = c.seeds.iter().max().copied().unwrap_or(0);
        let points: Vec<(f64, f64)> = c.episodes.iter().zip(&c.mean).map(|(&e, &m)| (e as f64, m)).collect();
        chart
            .draw_series(LineSeries::new(points.clone(), col.stroke_width(2)))
            .map_err(|e| plot_err(&e))?
            .label(format!("{} (n = {seeds})", c.planner))
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], col.stroke_width(3)));
        chart.draw_series(points.iter().map(|&p| Circle::new(p, 3, col.filled()))).map_err(|e| plot_err(&e))?;
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 16))
        .draw()
        .map_err(|e| plot_err(&e))?;
    root.present().map_err(|e| plot_err(&e))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn curve(planner: &str) -> Curve {
        Curve { env: "e".into(), planner: planner.into(), episodes: vec![], mean: vec![], std: vec![], seeds: vec![], seed_phase: vec![] }
    }

    #[test]
    fn every_curve_gets_its_own_colour_and_the_papers_planners_keep_theirs() {
        let labels = ["cem", "cem__x-1", "mcts-cem", "mcts-random__x-1", "mcts-random", "random", "a", "b", "c", "d"];
        let curves: Vec<Curve> = labels.iter().map(|l| curve(l)).collect();
        let refs: Vec<&Curve> = curves.iter().collect();
        let cols = colours(&refs);
        for i in 0..cols.len() {
            for j in 0..i {
                assert_ne!(cols[i], cols[j], "{} and {}", labels[i], labels[j]);
            }
        }
        assert_eq!((cols[0], cols[4], cols[2]), (PALETTE[0], PALETTE[1], PALETTE[2]));
    }
}
