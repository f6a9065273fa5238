//! A forest plot: one row per paired comparison, each on its own axis (the rows' figures differ
//! in scale), every seed's difference a dot, the mean a diamond with its 95% interval, 0 drawn,
//! ±M dashed where the row has a margin (a one-sided bound dotted, ±δ about it long-dashed grey),
//! what the data rule out (outside the 95% interval) shaded, other seeds shown beside the
//! row's own as crosses (a confirmation's pilot), and two lines of words on each side. The claims figure
//! (`claims_figure`) and the ablations figure (`ablations_figure`) are both drawn by it.

use anyhow::anyhow;
use plotters::prelude::*;
use std::path::Path;

use super::figure::decimals;
use super::stats::Difference;
use super::text::{draw_wrapped, wrap, Sizes};

/// One row: what is compared (`top`, `label` on the left), the verdict or finding (`right`, in
/// `colour`, and `right_sub` under it), and the numbers.
pub struct ForestRow {
    pub top: String,
    pub label: String,
    pub right: String,
    pub right_sub: String,
    pub colour: RGBColor,
    pub difference: Option<Difference>,
    pub per_seed: Vec<f64>,
    pub margin: Option<f64>,
    /// A one-sided hypothesis's bound other than 0, drawn dotted.
    pub bound: Option<f64>,
    /// A directional claim's smallest effect of interest δ, drawn as a grey tick at bound ± δ.
    pub delta: Option<f64>,
    /// Seeds shown beside the row's own but not in its interval (a confirmation's pilot), drawn
    /// as crosses.
    pub other_seeds: Vec<f64>,
}

const WIDTH: u32 = 1000;
const LEFT: u32 = 400;
const RIGHT: u32 = 200;

/// Draw `rows` under `title` and a `key` line saying how to read them.
pub fn write_forest(path: &Path, title: &str, key: &str, rows: &[ForestRow]) -> anyhow::Result<()> {
    let plot_err = |e: &dyn std::fmt::Display| anyhow!("drawing {}: {e}", path.display());
    let sizes = Sizes::for_width(WIDTH);
    let line = sizes.line();
    // Every row as tall as the most lines a row's words wrap to (and the axis needs).
    let lines = |row: &ForestRow| {
        let left = wrap(&row.top, LEFT - 24, sizes.body).len() + wrap(&row.label, LEFT - 24, sizes.body).len();
        left.max(wrap(&row.right, RIGHT - 14, sizes.body).len() + wrap(&row.right_sub, RIGHT - 14, sizes.body).len())
    };
    let row_height = (rows.iter().map(lines).max().unwrap_or(2).max(3) as i32 * line + 16) as u32;
    let key_lines = wrap(key, WIDTH - 32, sizes.body);
    let head = (sizes.title as f64 * 1.1).ceil() as u32 + key_lines.len() as u32 * line as u32 + 24;
    let root = SVGBackend::new(path, (WIDTH, head + row_height * rows.len() as u32 + 20)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| plot_err(&e))?;
    let grey = RGBColor(60, 60, 60);
    let text = ("sans-serif", sizes.body).into_font().color(&grey);
    root.draw(&Text::new(title.to_string(), (16, 10), ("sans-serif", sizes.title))).map_err(|e| plot_err(&e))?;
    let (top, body) = root.split_vertically(head);
    draw_wrapped(&top, key, (16, (sizes.title as f64 * 1.1).ceil() as i32 + 16), WIDTH - 32, sizes.body, text.clone()).map_err(|e| plot_err(&e))?;
    let panels = body.split_evenly((rows.len().max(1), 1));
    for (row, panel) in rows.iter().zip(panels) {
        let (label, plot) = panel.split_horizontally(LEFT);
        let (plot, verdict) = plot.split_horizontally(WIDTH - LEFT - RIGHT);
        let below = draw_wrapped(&label, &row.top, (16, 6), LEFT - 24, sizes.body, text.clone()).map_err(|e| plot_err(&e))?;
        draw_wrapped(&label, &row.label, (16, below), LEFT - 24, sizes.body, ("sans-serif", sizes.body)).map_err(|e| plot_err(&e))?;
        let col = row.colour;
        let below = draw_wrapped(&verdict, &row.right, (10, 6), RIGHT - 14, sizes.body, ("sans-serif", sizes.body).into_font().color(&col))
            .map_err(|e| plot_err(&e))?;
        draw_wrapped(&verdict, &row.right_sub, (10, below), RIGHT - 14, sizes.body, text.clone()).map_err(|e| plot_err(&e))?;
        let Some(d) = row.difference else { continue };
        // This row's range: the dots, the interval, 0 and ±M.
        let margin = row.margin.filter(|m| m.is_finite());
        let values = row.per_seed.iter().chain(&row.other_seeds).copied().chain([d.mean, 0.0]).chain(d.ci_low).chain(d.ci_high).chain(row.bound);
        let values = values.chain(margin.into_iter().flat_map(|m| [m, -m]));
        let base = row.bound.unwrap_or(0.0);
        let delta = row.delta.filter(|d| d.is_finite() && *d > 0.0);
        let values = values.chain(delta.into_iter().flat_map(|d| [base - d, base + d]));
        let (lo, hi) = values.filter(|v| v.is_finite()).fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| (lo.min(v), hi.max(v)));
        // Every value equal (often all 0: success rates): a range around them, not a zero width.
        let pad = if hi > lo { (hi - lo) * 0.08 } else { 0.5 * hi.abs().max(1.0) };
        let (lo, hi) = (lo - pad, hi + pad);
        let digits = decimals((hi - lo) / 4.0);
        let mut chart = ChartBuilder::on(&plot)
            .margin_top(6)
            .margin_right(16)
            .x_label_area_size(sizes.body + 10)
            .build_cartesian_2d(lo..hi, -1.0..1.0)
            .map_err(|e| plot_err(&e))?;
        chart
            .configure_mesh()
            .disable_y_mesh()
            .disable_y_axis()
            .light_line_style(TRANSPARENT)
            .bold_line_style(RGBColor(232, 232, 232))
            .x_labels(4)
            .x_label_formatter(&|x| format!("{x:.digits$}"))
            .label_style(("sans-serif", sizes.body))
            .draw()
            .map_err(|e| plot_err(&e))?;
        // What the data rule out: every difference outside the 95% interval, shaded.
        if let (Some(low), Some(high)) = (d.ci_low, d.ci_high) {
            let ruled_out = RGBColor(120, 120, 120).mix(0.13).filled();
            for (from, to) in [(lo, low), (high, hi)].into_iter().filter(|(a, b)| b > a) {
                chart.draw_series(std::iter::once(Rectangle::new([(from, -1.0), (to, 1.0)], ruled_out))).map_err(|e| plot_err(&e))?;
            }
        }
        chart.draw_series(std::iter::once(PathElement::new(vec![(0.0, -1.0), (0.0, 1.0)], BLACK.stroke_width(1)))).map_err(|e| plot_err(&e))?;
        if let Some(dl) = delta {
            for x in [base - dl, base + dl] {
                chart
                    .draw_series(DashedLineSeries::new(vec![(x, -1.0), (x, 1.0)], 10, 3, RGBColor(150, 150, 150).stroke_width(2)))
                    .map_err(|e| plot_err(&e))?;
            }
        }
        if let Some(m) = margin {
            for x in [-m, m] {
                chart.draw_series(DashedLineSeries::new(vec![(x, -1.0), (x, 1.0)], 6, 4, BLACK.stroke_width(1))).map_err(|e| plot_err(&e))?;
            }
        }
        if let Some(b) = row.bound.filter(|b| b.is_finite()) {
            chart.draw_series(DashedLineSeries::new(vec![(b, -1.0), (b, 1.0)], 2, 3, BLACK.stroke_width(1))).map_err(|e| plot_err(&e))?;
        }
        if let (Some(low), Some(high)) = (d.ci_low, d.ci_high) {
            chart.draw_series(std::iter::once(PathElement::new(vec![(low, 0.0), (high, 0.0)], col.stroke_width(3)))).map_err(|e| plot_err(&e))?;
            for x in [low, high] {
                chart.draw_series(std::iter::once(PathElement::new(vec![(x, -0.35), (x, 0.35)], col.stroke_width(3)))).map_err(|e| plot_err(&e))?;
            }
        }
        // The seeds, staggered up and down so equal differences stay countable.
        let n = row.per_seed.len().max(1) as f64;
        let dots = row.per_seed.iter().enumerate().map(|(i, &x)| Circle::new((x, 0.55 - 1.1 * (i as f64 + 0.5) / n), 4, col.mix(0.75).stroke_width(2)));
        chart.draw_series(dots).map_err(|e| plot_err(&e))?;
        let m = row.other_seeds.len().max(1) as f64;
        let crosses = row.other_seeds.iter().enumerate().map(|(i, &x)| Cross::new((x, 0.55 - 1.1 * (i as f64 + 0.5) / m), 4, grey.stroke_width(1)));
        chart.draw_series(crosses).map_err(|e| plot_err(&e))?;
        let diamond = EmptyElement::at((d.mean, 0.0)) + Polygon::new(vec![(0, -8), (8, 0), (0, 8), (-8, 0)], col.filled());
        chart.draw_series(std::iter::once(diamond)).map_err(|e| plot_err(&e))?;
    }
    root.present().map_err(|e| plot_err(&e))?;
    Ok(())
}
