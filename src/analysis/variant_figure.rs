//! An ablation's figure: a figure of merit against the swept value, one point per variant (its
//! mean over seeds) with its 95% t interval as a bar, the reference variant marked.

use anyhow::anyhow;
use plotters::prelude::*;
use std::path::Path;

use super::ablation::{Group, VariantValue};
use super::figure::decimals;

pub fn write_variant_figure(path: &Path, group: &Group, values: &[VariantValue], notes: &[String]) -> anyhow::Result<()> {
    let plot_err = |e: &dyn std::fmt::Display| anyhow!("drawing {}: {e}", path.display());
    let metric = values.first().map_or("", |v| v.metric);
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values {
        for y in [v.interval.mean, v.interval.low, v.interval.high] {
            if y.is_finite() {
                lo = lo.min(y);
                hi = hi.max(y);
            }
        }
    }
    if !(lo.is_finite() && hi.is_finite()) {
        (lo, hi) = (0.0, 1.0);
    }
    let pad = ((hi - lo) * 0.08).max(1e-6);
    let (lo, hi) = (lo - pad, hi + pad);
    let digits = decimals((hi - lo) / 8.0);
    let n = values.len();
    let ticks: Vec<String> = values.iter().map(|v| group.value_of(&v.variant)).collect();

    let note_height = 22 * notes.len() as u32 + 10;
    let root = SVGBackend::new(path, (820, 520 + note_height)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| plot_err(&e))?;
    let (body, below) = root.split_vertically(520);
    let mut chart = ChartBuilder::on(&body)
        .caption(format!("{}: {} — {metric} by variant", group.env, group.planner), ("sans-serif", 22))
        .margin(16)
        .x_label_area_size(56)
        .y_label_area_size(80)
        .build_cartesian_2d(-0.5..n as f64 - 0.5, lo..hi)
        .map_err(|e| plot_err(&e))?;
    chart
        .configure_mesh()
        .light_line_style(TRANSPARENT)
        .bold_line_style(RGBColor(225, 225, 225))
        .x_labels(n.max(1))
        .x_label_formatter(&|x| {
            let i = x.round();
            if (x - i).abs() < 1e-6 && i >= 0.0 && (i as usize) < ticks.len() {
                ticks[i as usize].clone()
            } else {
                String::new()
            }
        })
        .x_desc("variant (the first is the reference)")
        .y_labels(8)
        .y_label_formatter(&|y| format!("{y:.digits$}"))
        .y_desc(format!("{metric} (mean over seeds, 95% t interval)"))
        .label_style(("sans-serif", 15))
        .axis_desc_style(("sans-serif", 17))
        .draw()
        .map_err(|e| plot_err(&e))?;
    let colour = RGBColor(0, 114, 178);
    for (i, v) in values.iter().enumerate() {
        let x = i as f64;
        let iv = v.interval;
        if iv.low.is_finite() {
            chart.draw_series(std::iter::once(PathElement::new(vec![(x, iv.low), (x, iv.high)], colour.stroke_width(2)))).map_err(|e| plot_err(&e))?;
            for y in [iv.low, iv.high] {
                chart.draw_series(std::iter::once(PathElement::new(vec![(x - 0.08, y), (x + 0.08, y)], colour.stroke_width(2)))).map_err(|e| plot_err(&e))?;
            }
        }
        if iv.mean.is_finite() {
            let style = if i == 0 { BLACK.filled() } else { colour.filled() };
            chart.draw_series(std::iter::once(Circle::new((x, iv.mean), 5, style))).map_err(|e| plot_err(&e))?;
            let label = format!("{:.digits$} (n = {})", iv.mean, iv.n);
            chart
                .draw_series(std::iter::once(Text::new(label, (x + 0.1, iv.mean), ("sans-serif", 13).into_font().color(&RGBColor(60, 60, 60)))))
                .map_err(|e| plot_err(&e))?;
        }
    }
    for (j, note) in notes.iter().enumerate() {
        below.draw(&Text::new(note.clone(), (20, 4 + 22 * j as i32), ("sans-serif", 15).into_font().color(&RGBColor(60, 60, 60)))).map_err(|e| plot_err(&e))?;
    }
    root.present().map_err(|e| plot_err(&e))?;
    Ok(())
}
