//! What the planners did, drawn from their `trajectory-<k>.csv`: for one seed that every planner
//! of an environment finished, its last planned episode — the state quantity that shows the task
//! (Sparse Mountain Car: the car's position, the goal line at 0.45; Pendulum: the pole's angle;
//! HalfCheetah-Run: forward velocity; -Flip: the pitch angle) and the first action dimension —
//! against the decision step, one line per planner.

use anyhow::{anyhow, Context};
use plotters::prelude::*;
use std::path::{Path, PathBuf};

use super::figure::{decimals, draw_line, label_styles, split_label};

/// The state column an environment's trajectory is drawn by, its axis label, and a reference
/// line (the goal) if it has one.
fn quantity(env: &str) -> (&'static str, &'static str, Option<(f64, &'static str)>) {
    match env {
        "sparse-mountain-car" => ("state_0", "position x", Some((0.45, "goal x = 0.45"))),
        "pendulum" => ("state_0", "angle θ (rad, 0 upright, wrapped to ±π)", Some((0.0, "upright"))),
        "halfcheetah-run" | "halfcheetah-v5" => ("state_9", "forward velocity qvel[0] (m/s)", None),
        "halfcheetah-flip" => ("state_2", "pitch angle qpos[2] (rad, unwrapped)", None),
        _ => ("state_0", "state_0", None),
    }
}

/// One row of an episode: (decision step, the quantity, the first action; none on the final row).
type Row = (f64, f64, Option<f64>);

/// One planner's episode.
struct Episode {
    planner: String,
    steps: Vec<Row>,
}

/// The last planned episode of `path` (a `trajectory-<k>.csv`): the rows of its highest `plan`
/// episode, `column` and `action_0` by step.
fn last_planned(path: &Path, column: &str, wrap: bool) -> anyhow::Result<Vec<Row>> {
    let text = std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap_or_default().split(',').collect();
    let at = |name: &str| header.iter().position(|h| *h == name).ok_or_else(|| anyhow!("{}: no column {name}", path.display()));
    let (episode, phase, step, value, action) = (at("episode")?, at("phase")?, at("step")?, at(column)?, at("action_0")?);
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).filter(|r: &Vec<&str>| r.len() == header.len() && r[phase] == "plan").collect();
    let last = rows.iter().filter_map(|r| r[episode].parse::<i64>().ok()).max().ok_or_else(|| anyhow!("{}: no planned episode", path.display()))?;
    let number = |s: &str| s.parse::<f64>().ok();
    let angle = |x: f64| if wrap { (x + std::f64::consts::PI).rem_euclid(2.0 * std::f64::consts::PI) - std::f64::consts::PI } else { x };
    Ok(rows
        .iter()
        .filter(|r| r[episode].parse::<i64>().ok() == Some(last))
        .filter_map(|r| Some((number(r[step])?, angle(number(r[value])?), number(r[action]))))
        .collect())
}

/// `<env>-trajectory.svg` for the lowest seed every planner of `env` finished; `None` when no
/// seed is common to them all or no trajectory file is there. `planners`: (label, trial
/// directory, complete seeds).
pub fn write_trajectory_figure(out: &Path, env: &str, planners: &[(String, PathBuf, Vec<u64>)], budget: &str) -> anyhow::Result<Option<PathBuf>> {
    let common = planners.first().map(|p| p.2.clone()).unwrap_or_default();
    let Some(&seed) = common.iter().filter(|s| planners.iter().all(|p| p.2.contains(s))).min() else { return Ok(None) };
    let (column, axis, reference) = quantity(env);
    let mut episodes = Vec::new();
    for (label, dir, _) in planners {
        let path = dir.join(format!("trajectory-{seed}.csv"));
        if !path.exists() {
            return Ok(None);
        }
        episodes.push(Episode { planner: label.clone(), steps: last_planned(&path, column, env == "pendulum")? });
    }
    let path = out.join(format!("{env}-trajectory.svg"));
    draw(&path, env, seed, axis, reference, &episodes, budget)?;
    Ok(Some(path))
}

fn draw(path: &Path, env: &str, seed: u64, axis: &str, reference: Option<(f64, &str)>, episodes: &[Episode], budget: &str) -> anyhow::Result<()> {
    let plot_err = |e: &dyn std::fmt::Display| anyhow!("drawing {}: {e}", path.display());
    // The figure module's styles: the same colour and marker per planner as the return figures.
    let styles = label_styles(&episodes.iter().map(|e| e.planner.as_str()).collect::<Vec<_>>());
    let x_hi = episodes.iter().flat_map(|e| e.steps.iter().map(|s| s.0)).fold(1.0, f64::max);
    let range = |f: &dyn Fn(&Row) -> Option<f64>, extra: Option<f64>| {
        let values = episodes.iter().flat_map(|e| e.steps.iter().filter_map(f)).chain(extra);
        let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| (lo.min(v), hi.max(v)));
        let (lo, hi) = if lo.is_finite() { (lo, hi) } else { (0.0, 1.0) };
        let pad = ((hi - lo) * 0.06).max(1e-6);
        (lo - pad, hi + pad)
    };
    let (q_lo, q_hi) = range(&|s| Some(s.1), reference.map(|r| r.0));
    let (a_lo, a_hi) = range(&|s| s.2, None);

    let root = SVGBackend::new(path, (1000, 720)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| plot_err(&e))?;
    let (body, notes) = root.split_vertically(690);
    let (plots, legend) = body.split_horizontally(700);
    let panels = plots.split_evenly((2, 1));
    for (p, panel) in panels.iter().enumerate() {
        let (lo, hi, desc) = if p == 0 { (q_lo, q_hi, axis) } else { (a_lo, a_hi, "action_0 (the planner's, unclipped)") };
        let digits = decimals((hi - lo) / 6.0);
        let mut builder = ChartBuilder::on(panel);
        builder.margin(12).x_label_area_size(40).y_label_area_size(80);
        if p == 0 {
            builder.caption(format!("{env}: the last planned episode of seed {seed}"), ("sans-serif", 22));
        }
        let mut chart = builder.build_cartesian_2d(0.0..x_hi + 1.0, lo..hi).map_err(|e| plot_err(&e))?;
        chart
            .configure_mesh()
            .light_line_style(TRANSPARENT)
            .bold_line_style(RGBColor(225, 225, 225))
            .x_desc("decision step")
            .x_label_formatter(&|x| format!("{x:.0}"))
            .y_desc(desc)
            .y_labels(6)
            .y_label_formatter(&|y| format!("{y:.digits$}"))
            .label_style(("sans-serif", 14))
            .axis_desc_style(("sans-serif", 15))
            .draw()
            .map_err(|e| plot_err(&e))?;
        if let (0, Some((y, _))) = (p, reference) {
            chart.draw_series(DashedLineSeries::new(vec![(0.0, y), (x_hi + 1.0, y)], 8, 6, BLACK.stroke_width(1))).map_err(|e| plot_err(&e))?;
        }
        for (e, style) in episodes.iter().zip(&styles) {
            let points: Vec<(f64, f64)> = e.steps.iter().filter_map(|s| if p == 0 { Some((s.0, s.1)) } else { s.2.map(|a| (s.0, a)) }).collect();
            draw_line(&mut chart, points, style).map_err(|e| plot_err(&e))?;
        }
    }
    let mut y = 60;
    for (e, style) in episodes.iter().zip(&styles) {
        let sample = if style.dash == 0 { vec![vec![(10, y), (40, y)]] } else { vec![vec![(10, y), (20, y)], vec![(28, y), (40, y)]] };
        for segment in sample {
            legend.draw(&PathElement::new(segment, style.colour.stroke_width(3))).map_err(|e| plot_err(&e))?;
        }
        let (base, variant) = split_label(&e.planner);
        let label = if variant.is_empty() { base.to_string() } else { e.planner.clone() };
        let decisions = e.steps.iter().filter(|s| s.2.is_some()).count();
        legend.draw(&Text::new(format!("{label} ({decisions} decisions)"), (48, y - 8), ("sans-serif", 13))).map_err(|e| plot_err(&e))?;
        y += 26;
    }
    if let Some((_, name)) = reference {
        legend.draw(&PathElement::new(vec![(10, y), (18, y)], BLACK.stroke_width(1))).map_err(|e| plot_err(&e))?;
        legend.draw(&PathElement::new(vec![(26, y), (34, y)], BLACK.stroke_width(1))).map_err(|e| plot_err(&e))?;
        legend.draw(&Text::new(name, (48, y - 8), ("sans-serif", 15))).map_err(|e| plot_err(&e))?;
    }
    notes.draw(&Text::new(budget.to_string(), (20, 4), ("sans-serif", 15).into_font().color(&RGBColor(60, 60, 60)))).map_err(|e| plot_err(&e))?;
    root.present().map_err(|e| plot_err(&e))?;
    Ok(())
}
