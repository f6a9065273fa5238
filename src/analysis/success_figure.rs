//! `sparse-mountain-car-success.svg`: what Sparse Mountain Car's claims are tested on, per planned
//! episode. Above, each planner's success rate, k of n seeds, with its 95% Wilson score interval
//! (never outside [0, 1], unlike a mean ± std of a 0/1 flag); below, every seed's raw steps to the
//! goal, a miss drawn as a cross at the episode's step limit. The early and late halves of the
//! planned episodes, which the claims compare, are split by a dashed line.

use anyhow::anyhow;
use plotters::prelude::*;
use polars::prelude::*;
use std::path::Path;

use super::curves::{floats, ints, planned_only, strings};
use super::figure::{draw_marker, episode_chart, label_styles, legend_entry, Style};
use super::success::ENV;
use super::text::{draw_notes, notes_height, Sizes};

/// One planned episode of one seed of one planner.
struct Outcome {
    planner: String,
    episode: i64,
    reached: bool,
    steps: f64,
}

/// The 95% Wilson score interval of `k` successes in `n` trials.
pub fn wilson(k: usize, n: usize) -> (f64, f64) {
    if n == 0 {
        return (0.0, 1.0);
    }
    let (z, n, p) = (1.959_963_984_540_054_f64, n as f64, k as f64 / n as f64);
    let centre = (p + z * z / (2.0 * n)) / (1.0 + z * z / n);
    let half = z * (p * (1.0 - p) / n + z * z / (4.0 * n * n)).sqrt() / (1.0 + z * z / n);
    ((centre - half).max(0.0), (centre + half).min(1.0))
}

/// Draw the figure when the results hold Sparse Mountain Car's planned episodes; whether it drew.
pub fn write_success_figure(path: &Path, results: &DataFrame, title_note: &str, notes: &[String]) -> anyhow::Result<bool> {
    if results.column("reached_goal").is_err() {
        return Ok(false);
    }
    let planned = planned_only(results)?;
    let (envs, planners, episodes) = (strings(&planned, "env")?, strings(&planned, "planner")?, ints(&planned, "episode")?);
    let (reached, steps) = (floats(&planned, "reached_goal")?, floats(&planned, "steps")?);
    let outcomes: Vec<Outcome> = (0..envs.len())
        .filter(|&i| envs[i] == ENV && !reached[i].is_nan())
        .map(|i| Outcome { planner: planners[i].clone(), episode: episodes[i], reached: reached[i] == 1.0, steps: steps[i] })
        .collect();
    if outcomes.is_empty() {
        return Ok(false);
    }
    let plot_err = |e: &dyn std::fmt::Display| anyhow!("drawing {}: {e}", path.display());
    let mut names: Vec<&str> = outcomes.iter().map(|o| o.planner.as_str()).collect();
    names.sort();
    names.dedup();
    let mut eps: Vec<i64> = outcomes.iter().map(|o| o.episode).collect();
    eps.sort();
    eps.dedup();
    let (x_lo, x_hi) = (eps[0] as f64 - 0.5, eps[eps.len() - 1] as f64 + 0.5);
    // The early half is the first ⌈P/2⌉ planned episodes (`success::seed_success`).
    let split = eps.get(eps.len().div_ceil(2)).map(|&e| e as f64 - 0.5);
    let limit = outcomes.iter().map(|o| o.steps).fold(1.0, f64::max);
    let styles: Vec<Style> = label_styles(&names);

    const WIDTH: u32 = 1000;
    const LEGEND: u32 = 260;
    let sizes = Sizes::for_width(WIDTH);
    let root = SVGBackend::new(path, (WIDTH, 860 + notes_height(notes, WIDTH, sizes))).into_drawing_area();
    root.fill(&WHITE).map_err(|e| plot_err(&e))?;
    let (body, below) = root.split_vertically(860);
    let (plots, legend) = body.split_horizontally(WIDTH - LEGEND);
    let (top, bottom) = plots.split_vertically(440);
    let dodge = |k: usize| if names.len() > 1 { 0.3 * (k as f64 / (names.len() - 1) as f64 - 0.5) } else { 0.0 };
    let halves = |chart: &mut super::figure::Chart<'_, SVGBackend>, lo: f64, hi: f64| -> Result<(), String> {
        if let Some(x) = split {
            chart.draw_series(DashedLineSeries::new(vec![(x, lo), (x, hi)], 8, 5, BLACK.stroke_width(1))).map_err(|e| e.to_string())?;
            let font = ("sans-serif", sizes.body).into_font().color(&RGBColor(90, 90, 90));
            chart
                .draw_series([Text::new("early half", (x_lo + 0.1, hi), font.clone()), Text::new("late half", (x + 0.1, hi), font)])
                .map_err(|e| e.to_string())?;
        }
        Ok(())
    };

    let (first, last) = (eps[0], eps[eps.len() - 1]);
    let caption = format!("{ENV}: success per planned episode{title_note}");
    let mut chart =
        episode_chart(&top, &caption, (first, last), (-0.05, 1.12), ("", "success rate (k of n seeds, 95% Wilson)"), sizes).map_err(|e| plot_err(&e))?;
    halves(&mut chart, -0.05, 1.08).map_err(|e| plot_err(&e))?;
    for (k, (name, style)) in names.iter().zip(&styles).enumerate() {
        let mut points = Vec::new();
        for &e in &eps {
            let these: Vec<&Outcome> = outcomes.iter().filter(|o| o.planner == *name && o.episode == e).collect();
            if these.is_empty() {
                continue;
            }
            let ok = these.iter().filter(|o| o.reached).count();
            let (low, high) = wilson(ok, these.len());
            let x = e as f64 + dodge(k);
            chart.draw_series(std::iter::once(PathElement::new(vec![(x, low), (x, high)], style.colour.stroke_width(2)))).map_err(|e| plot_err(&e))?;
            points.push((x, ok as f64 / these.len() as f64));
        }
        super::figure::draw_line(&mut chart, points.clone(), style).map_err(|e| plot_err(&e))?;
        for &p in &points {
            draw_marker(chart.plotting_area(), style.marker, p, style.colour).map_err(|e| plot_err(&e))?;
        }
    }

    let desc = ("planned episode", "raw steps to the goal (× = missed)");
    let mut chart = episode_chart(&bottom, "", (first, last), (0.0, limit * 1.1), desc, sizes).map_err(|e| plot_err(&e))?;
    halves(&mut chart, 0.0, limit * 1.1).map_err(|e| plot_err(&e))?;
    chart
        .draw_series(std::iter::once(PathElement::new(vec![(x_lo, limit), (x_hi, limit)], RGBColor(150, 150, 150).stroke_width(1))))
        .map_err(|e| plot_err(&e))?;
    for (k, (name, style)) in names.iter().zip(&styles).enumerate() {
        for o in outcomes.iter().filter(|o| o.planner == *name) {
            let at = (o.episode as f64 + dodge(k), if o.reached { o.steps } else { limit });
            if o.reached {
                draw_marker(chart.plotting_area(), style.marker, at, style.colour).map_err(|e| plot_err(&e))?;
            } else {
                chart.draw_series(std::iter::once(Cross::new(at, 5, style.colour.stroke_width(2)))).map_err(|e| plot_err(&e))?;
            }
        }
    }

    let mut y = 70;
    for (name, style) in names.iter().zip(&styles) {
        let n = outcomes.iter().filter(|o| o.planner == *name && o.episode == eps[0]).count();
        y = legend_entry(&legend, style, y, (name, Some(&format!("(n = {n})"))), LEGEND, sizes).map_err(|e| plot_err(&e))?;
    }
    draw_notes(&below, notes, WIDTH, sizes).map_err(|e| plot_err(&e))?;
    root.present().map_err(|e| plot_err(&e))?;
    Ok(true)
}

#[cfg(test)]
mod tests {
    use super::wilson;

    #[test]
    fn the_wilson_interval_matches_its_closed_form_and_stays_in_the_unit_interval() {
        // 3 of 5, worked by hand from the closed form: centre (0.6 + z²/10)/(1 + z²/5) = 0.55655,
        // half-width z·√(0.24/5 + z²/100)/(1 + z²/5) = 0.32583: [0.23072, 0.88238].
        let (low, high) = wilson(3, 5);
        assert!((low - 0.230_724).abs() < 1e-6 && (high - 0.882_379).abs() < 1e-6, "{low} {high}");
        let (low, high) = wilson(5, 5);
        assert!((high - 1.0).abs() < 1e-12 && high <= 1.0 && (low - 0.565_518).abs() < 1e-6, "{low} {high}");
        assert_eq!(wilson(0, 5).0, 0.0);
    }
}
