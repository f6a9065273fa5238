//! Return against compute, per environment: each planner's last-20% mean return (the claims'
//! metric) against its model evaluations per decision (`model_evals`, log scale), every seed a
//! small dot, the mean over seeds a marker with its 95% t interval on both axes — so that a
//! difference in return is read beside what it cost (MCTS-Random spends ≈ 2% of CEM's model
//! evaluations on HalfCheetah; iCEM's population decays; MCTS-CEM adds its tree to CEM's fit).

use std::path::Path;

use anyhow::anyhow;
use plotters::prelude::*;

use super::figure::{decimals, draw_marker, label_styles, legend_entry};
use super::metrics::{SeedMetrics, METRICS};
use super::stats::{t_interval, Interval};
use super::text::{draw_notes, notes_height, wrap, Sizes};

/// One planner of one environment: its seeds' (model evaluations, return), and the intervals.
#[derive(Debug, Clone, PartialEq)]
pub struct ComputePoint {
    pub planner: String,
    pub seeds: Vec<(f64, f64)>,
    pub evals: Interval,
    pub ret: Interval,
}

/// Every planner of `env` with both a return (`metrics`, [`super::metrics::seed_metrics`]) and a
/// compute figure (`compute`, [`super::metrics::seed_compute`]) for some seed, in `metrics`'
/// order; a seed counts where it has both.
pub fn compute_points(metrics: &[SeedMetrics], compute: &[SeedMetrics], env: &str) -> Vec<ComputePoint> {
    let last20 = METRICS.iter().position(|m| *m == "last-20% mean return").expect("a metric of METRICS");
    let mut planners: Vec<&str> = metrics.iter().filter(|m| m.env == env).map(|m| m.planner.as_str()).collect();
    planners.dedup();
    planners
        .into_iter()
        .filter_map(|planner| {
            let seeds: Vec<(f64, f64)> = metrics
                .iter()
                .filter(|m| m.env == env && m.planner == planner)
                .filter_map(|m| compute.iter().find(|c| c.env == env && c.planner == planner && c.seed == m.seed).map(|c| (c.values[0], m.values[last20])))
                .filter(|(x, y)| x.is_finite() && *x > 0.0 && y.is_finite())
                .collect();
            if seeds.is_empty() {
                return None;
            }
            let (xs, ys): (Vec<f64>, Vec<f64>) = seeds.iter().copied().unzip();
            Some(ComputePoint { planner: planner.to_string(), evals: t_interval(&xs), ret: t_interval(&ys), seeds })
        })
        .collect()
}

const WIDTH: u32 = 1000;
const LEGEND: u32 = 300;

/// Draw `points` (one environment's) to `path`; `title_note` follows the title (a reduced
/// budget), `notes` go under the plot.
pub fn write_compute_figure(path: &Path, env: &str, points: &[ComputePoint], title_note: &str, notes: &[String]) -> anyhow::Result<()> {
    let plot_err = |e: &dyn std::fmt::Display| anyhow!("drawing {}: {e}", path.display());
    let sizes = Sizes::for_width(WIDTH);
    let root = SVGBackend::new(path, (WIDTH, 560 + notes_height(notes, WIDTH, sizes))).into_drawing_area();
    root.fill(&WHITE).map_err(|e| plot_err(&e))?;
    let (body, below) = root.split_vertically(560);
    let (plot, legend) = body.split_horizontally(WIDTH - LEGEND);

    // Both ranges over the seeds and the intervals, padded; x in decades around the data.
    let finite = |v: f64| v.is_finite().then_some(v);
    let xs: Vec<f64> = points
        .iter()
        .flat_map(|p| p.seeds.iter().map(|s| s.0).chain([p.evals.low, p.evals.high].into_iter().filter_map(finite)))
        .filter(|x| *x > 0.0)
        .collect();
    let ys: Vec<f64> = points.iter().flat_map(|p| p.seeds.iter().map(|s| s.1).chain([p.ret.low, p.ret.high].into_iter().filter_map(finite))).collect();
    let (x_lo, x_hi) = (xs.iter().copied().fold(f64::INFINITY, f64::min), xs.iter().copied().fold(f64::NEG_INFINITY, f64::max));
    let (x_lo, x_hi) = (10f64.powf((x_lo.log10() - 0.15).floor()), 10f64.powf((x_hi.log10() + 0.15).ceil()));
    let (y_lo, y_hi) = (ys.iter().copied().fold(f64::INFINITY, f64::min), ys.iter().copied().fold(f64::NEG_INFINITY, f64::max));
    let pad = ((y_hi - y_lo) * 0.08).max(1e-6);
    let (y_lo, y_hi) = (y_lo - pad, y_hi + pad);

    let caption = format!("{env}: last-20% mean return against model evaluations per decision{title_note}");
    let lines = wrap(&caption, WIDTH - LEGEND - 32, sizes.title);
    let line = (sizes.title as f64 * 1.1).ceil() as i32;
    for (j, l) in lines.iter().enumerate() {
        plot.draw(&Text::new(l.clone(), (16, 8 + line * j as i32), ("sans-serif", sizes.title))).map_err(|e| plot_err(&e))?;
    }
    let digits = decimals((y_hi - y_lo) / 8.0);
    let mut chart = ChartBuilder::on(&plot)
        .margin(16)
        .margin_top(16 + line * lines.len() as i32)
        .x_label_area_size(2 * sizes.body + 12)
        .y_label_area_size(4 * sizes.body)
        .build_cartesian_2d((x_lo..x_hi).log_scale(), y_lo..y_hi)
        .map_err(|e| plot_err(&e))?;
    chart
        .configure_mesh()
        .light_line_style(TRANSPARENT)
        .bold_line_style(RGBColor(225, 225, 225))
        .x_desc("model evaluations per decision (log scale; mean over planned episodes)")
        .x_label_formatter(&|x| format!("{x:.0}"))
        .y_labels(8)
        .y_label_formatter(&|y| format!("{y:.digits$}"))
        .y_desc("last-20% mean return")
        .label_style(("sans-serif", sizes.body))
        .axis_desc_style(("sans-serif", sizes.body))
        .draw()
        .map_err(|e| plot_err(&e))?;

    let styles = label_styles(&points.iter().map(|p| p.planner.as_str()).collect::<Vec<_>>());
    let area = chart.plotting_area();
    for (p, style) in points.iter().zip(&styles) {
        for &(x, y) in &p.seeds {
            area.draw(&Circle::new((x, y), 3, style.colour.mix(0.45).filled())).map_err(|e| plot_err(&e))?;
        }
        let (x, y) = (p.evals.mean, p.ret.mean);
        let whisker = style.colour.stroke_width(2);
        if p.ret.low.is_finite() {
            area.draw(&PathElement::new(vec![(x, p.ret.low.max(y_lo)), (x, p.ret.high.min(y_hi))], whisker)).map_err(|e| plot_err(&e))?;
        }
        if p.evals.low.is_finite() && p.evals.low > 0.0 {
            area.draw(&PathElement::new(vec![(p.evals.low.max(x_lo), y), (p.evals.high.min(x_hi), y)], whisker)).map_err(|e| plot_err(&e))?;
        }
        draw_marker(area, style.marker, (x, y), style.colour).map_err(|e| plot_err(&e))?;
    }

    let mut y = 40;
    for (p, style) in points.iter().zip(&styles) {
        let sub = format!("{:.0} evals, return {:.1} (n = {})", p.evals.mean, p.ret.mean, p.seeds.len());
        y = legend_entry(&legend, style, y, (&p.planner, Some(&sub)), LEGEND - 8, sizes).map_err(|e| plot_err(&e))?;
    }
    draw_notes(&below, notes, WIDTH, sizes).map_err(|e| plot_err(&e))?;
    root.present().map_err(|e| plot_err(&e))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_point_pairs_each_seeds_return_with_its_compute_and_skips_seeds_without_both() {
        let m = |planner: &str, seed: i64, v: f64| SeedMetrics { env: "pendulum".into(), planner: planner.into(), seed, values: [0.0, v, 0.0] };
        let c = |planner: &str, seed: i64, v: f64| SeedMetrics { env: "pendulum".into(), planner: planner.into(), seed, values: [v, f64::NAN, f64::NAN] };
        let metrics = vec![m("cem", 0, -10.0), m("cem", 1, -20.0), m("mcts-random", 0, -50.0)];
        let compute = vec![c("cem", 0, 100.0), c("cem", 1, 300.0), c("cem", 2, 900.0)];
        let points = compute_points(&metrics, &compute, "pendulum");
        assert_eq!(points.len(), 1, "mcts-random has no compute figure: {points:?}");
        assert_eq!(points[0].seeds, vec![(100.0, -10.0), (300.0, -20.0)], "seed 2 has no return");
        assert_eq!((points[0].evals.mean, points[0].ret.mean), (200.0, -15.0));
    }
}
