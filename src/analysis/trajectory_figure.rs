//! What the planners did, drawn from their `trajectory-<k>.csv`: for the median seed that every
//! planner of an environment finished (by its planners' mean last-20% return; Sparse Mountain
//! Car's by late mean steps), its last planned episode — the state quantity that shows the task
//! (Sparse Mountain Car: the car's position, the goal line at 0.45; Pendulum: the pole's angle,
//! the line broken where it wraps at ±π; HalfCheetah-Run: forward velocity; -Flip: the pitch
//! angle, lines at ±π and ±2π) and the action (a one-dimensional action itself, a wider one as
//! max |a_i|), its bounds drawn — against the decision step, one line per planner.

use anyhow::{anyhow, Context};
use plotters::prelude::*;
use std::path::{Path, PathBuf};

use super::figure::{decimals, draw_line, label_styles, legend_entry, split_label};
use super::text::{draw_notes, draw_wrapped, notes_height, Sizes};

/// How an environment's trajectory is drawn: the state column and its axis label, reference
/// lines (the goal, upright, whole turns), and the action bound (every built-in environment's
/// bounds are ±this in each dimension: a test holds it to the registry).
struct Drawn {
    column: &'static str,
    axis: &'static str,
    references: &'static [(f64, &'static str)],
    action_bound: Option<f64>,
}

const PI: f64 = std::f64::consts::PI;

fn quantity(env: &str) -> Drawn {
    let drawn = |column, axis, references, bound| Drawn { column, axis, references, action_bound: bound };
    match env {
        "sparse-mountain-car" => drawn("state_0", "position x", &[(0.45, "goal x = 0.45")], Some(1.0)),
        "pendulum" => drawn("state_0", "angle θ (rad, 0 upright, wrapped to ±π)", &[(0.0, "upright")], Some(2.0)),
        "halfcheetah-run" | "halfcheetah-v5" => drawn("state_9", "forward velocity qvel[0] (m/s)", &[], Some(1.0)),
        "halfcheetah-flip" => drawn(
            "state_2",
            "pitch angle qpos[2] (rad, unwrapped)",
            &[(-2.0 * PI, "±π, ±2π: half and whole turns"), (-PI, ""), (PI, ""), (2.0 * PI, "")],
            Some(1.0),
        ),
        _ => drawn("state_0", "state_0", &[], None),
    }
}

/// One row of an episode: (decision step, the quantity, the action — itself when it has one
/// dimension, else max |a_i| —; none on the final row).
type Row = (f64, f64, Option<f64>);

/// One planner's episode.
struct Episode {
    planner: String,
    steps: Vec<Row>,
    action_dims: usize,
}

/// `points` cut into runs wherever `gap` holds between neighbours.
fn segments(points: Vec<(f64, f64)>, gap: impl Fn(&(f64, f64), &(f64, f64)) -> bool) -> Vec<Vec<(f64, f64)>> {
    let mut out: Vec<Vec<(f64, f64)>> = Vec::new();
    for p in points {
        match out.last_mut() {
            Some(run) if !run.last().is_some_and(|q| gap(q, &p)) => run.push(p),
            _ => out.push(vec![p]),
        }
    }
    out
}

/// The last planned episode of `path` (a `trajectory-<k>.csv`): the rows of its highest `plan`
/// episode, `column` and `action_0` by step.
fn last_planned(path: &Path, column: &str, wrap: bool) -> anyhow::Result<(Vec<Row>, usize)> {
    let text = std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap_or_default().split(',').collect();
    let at = |name: &str| header.iter().position(|h| *h == name).ok_or_else(|| anyhow!("{}: no column {name}", path.display()));
    let (episode, phase, step, value) = (at("episode")?, at("phase")?, at("step")?, at(column)?);
    let actions: Vec<usize> = (0..).map_while(|d| header.iter().position(|h| *h == format!("action_{d}"))).collect();
    if actions.is_empty() {
        return Err(anyhow!("{}: no column action_0", path.display()));
    }
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).filter(|r: &Vec<&str>| r.len() == header.len() && r[phase] == "plan").collect();
    let last = rows.iter().filter_map(|r| r[episode].parse::<i64>().ok()).max().ok_or_else(|| anyhow!("{}: no planned episode", path.display()))?;
    let number = |s: &str| s.parse::<f64>().ok();
    let angle = |x: f64| if wrap { (x + PI).rem_euclid(2.0 * PI) - PI } else { x };
    let action = |r: &[&str]| -> Option<f64> {
        match actions.as_slice() {
            [only] => number(r[*only]),
            all => all.iter().map(|&c| number(r[c]).map(f64::abs)).collect::<Option<Vec<f64>>>().map(|a| a.into_iter().fold(0.0, f64::max)),
        }
    };
    let steps = rows
        .iter()
        .filter(|r| r[episode].parse::<i64>().ok() == Some(last))
        .filter_map(|r| Some((number(r[step])?, angle(number(r[value])?), action(r))))
        .collect();
    Ok((steps, actions.len()))
}

/// `<env>-trajectory.svg` for the median seed (by `score`, `how` says what it is) of those every
/// planner of `env` finished; `None` when no seed is common to them all or no trajectory file is
/// there. `planners`: (label, trial directory, complete seeds).
pub fn write_trajectory_figure(
    out: &Path,
    env: &str,
    planners: &[(String, PathBuf, Vec<u64>)],
    score: &dyn Fn(u64) -> f64,
    how: &str,
    budget: &str,
) -> anyhow::Result<Option<PathBuf>> {
    let common = planners.first().map(|p| p.2.clone()).unwrap_or_default();
    let mut common: Vec<u64> = common.into_iter().filter(|s| planners.iter().all(|p| p.2.contains(s))).collect();
    // The median seed (the lower of the middle two), ties by seed: a typical run, not seed 0.
    common.sort_by(|a, b| score(*a).total_cmp(&score(*b)).then(a.cmp(b)));
    let Some(&seed) = common.get(common.len().saturating_sub(1) / 2) else { return Ok(None) };
    let drawn = quantity(env);
    let column = drawn.column;
    let mut episodes = Vec::new();
    for (label, dir, _) in planners {
        let path = dir.join(format!("trajectory-{seed}.csv"));
        if !path.exists() {
            return Ok(None);
        }
        let (steps, action_dims) = last_planned(&path, column, env == "pendulum")?;
        episodes.push(Episode { planner: label.clone(), steps, action_dims });
    }
    let path = out.join(format!("{env}-trajectory.svg"));
    let title = format!("{env}: the last planned episode of seed {seed}, the median seed by {how}");
    draw(&path, &title, &drawn, &episodes, budget)?;
    Ok(Some(path))
}

fn draw(path: &Path, title: &str, drawn: &Drawn, episodes: &[Episode], budget: &str) -> anyhow::Result<()> {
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
    // The references inside the data's span only (Flip's ±2π when it turns that far).
    let (d_lo, d_hi) = range(&|s| Some(s.1), None);
    let references: Vec<(f64, &str)> = drawn.references.iter().copied().filter(|(y, _)| drawn.references.len() == 1 || (*y >= d_lo && *y <= d_hi)).collect();
    let (q_lo, q_hi) = range(&|s| Some(s.1), references.iter().map(|r| r.0).reduce(f64::max));
    let (q_lo, q_hi) = (q_lo.min(references.iter().map(|r| r.0).fold(q_lo, f64::min)), q_hi);
    // A one-dimensional action is drawn itself, between ±bound; a wider one as max |a_i| ≥ 0,
    // under its one bound.
    let one_dimensional = episodes.iter().all(|e| e.action_dims == 1);
    let bounds: Vec<f64> = drawn.action_bound.map_or(Vec::new(), |b| if one_dimensional { vec![-b, b] } else { vec![b] });
    let (a_lo, a_hi) = range(&|s| s.2, bounds.iter().copied().reduce(f64::max));
    let (a_lo, a_hi) = (bounds.iter().copied().fold(a_lo, f64::min), a_hi);
    let action_axis = if one_dimensional { "action, unclipped (bounds dashed)" } else { "max |action_i| (bound dashed)" };

    const WIDTH: u32 = 1000;
    const LEGEND: u32 = 290;
    let sizes = Sizes::for_width(WIDTH);
    let budget = vec![budget.to_string()];
    // The title wrapped above the panels, the budget beneath.
    let title_lines = super::text::wrap(title, WIDTH - 40, sizes.title).len() as u32;
    let header = title_lines * (sizes.title as f64 * 1.05).ceil() as u32 + 16;
    let root = SVGBackend::new(path, (WIDTH, header + 720 + notes_height(&budget, WIDTH, sizes))).into_drawing_area();
    root.fill(&WHITE).map_err(|e| plot_err(&e))?;
    let (top, rest) = root.split_vertically(header);
    draw_wrapped(&top, title, (20, 10), WIDTH - 40, sizes.title, ("sans-serif", sizes.title)).map_err(|e| plot_err(&e))?;
    let (body, notes) = rest.split_vertically(720);
    let (plots, legend) = body.split_horizontally(WIDTH - LEGEND);
    let panels = plots.split_evenly((2, 1));
    for (p, panel) in panels.iter().enumerate() {
        let (lo, hi, desc) = if p == 0 { (q_lo, q_hi, drawn.axis) } else { (a_lo, a_hi, action_axis) };
        let digits = decimals((hi - lo) / 6.0);
        let mut builder = ChartBuilder::on(panel);
        builder.margin(12).x_label_area_size(2 * sizes.body + 6).y_label_area_size(4 * sizes.body);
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
            .label_style(("sans-serif", sizes.body))
            .axis_desc_style(("sans-serif", sizes.body))
            .draw()
            .map_err(|e| plot_err(&e))?;
        let lines: Vec<f64> = if p == 0 { references.iter().map(|r| r.0).collect() } else { bounds.clone() };
        for y in lines {
            chart.draw_series(DashedLineSeries::new(vec![(0.0, y), (x_hi + 1.0, y)], 8, 6, BLACK.stroke_width(1))).map_err(|e| plot_err(&e))?;
        }
        for (e, style) in episodes.iter().zip(&styles) {
            let points: Vec<(f64, f64)> = e.steps.iter().filter_map(|s| if p == 0 { Some((s.0, s.1)) } else { s.2.map(|a| (s.0, a)) }).collect();
            // A wrapped angle jumps by about 2π where it crosses ±π: the line breaks there,
            // never drawn through "upright".
            for segment in segments(points, |a, b| p == 0 && (b.1 - a.1).abs() > PI) {
                draw_line(&mut chart, segment, style).map_err(|e| plot_err(&e))?;
            }
        }
    }
    let mut y = 60;
    for (e, style) in episodes.iter().zip(&styles) {
        let (base, variant) = split_label(&e.planner);
        let label = if variant.is_empty() { base.to_string() } else { e.planner.clone() };
        let decisions = e.steps.iter().filter(|s| s.2.is_some()).count();
        y = legend_entry(&legend, style, y, (&label, Some(&format!("({decisions} decisions)"))), LEGEND, sizes).map_err(|e| plot_err(&e))?;
    }
    if let Some((_, name)) = references.iter().find(|r| !r.1.is_empty()).or(drawn.references.first()) {
        legend.draw(&PathElement::new(vec![(10, y), (18, y)], BLACK.stroke_width(1))).map_err(|e| plot_err(&e))?;
        legend.draw(&PathElement::new(vec![(26, y), (34, y)], BLACK.stroke_width(1))).map_err(|e| plot_err(&e))?;
        draw_wrapped(&legend, name, (52, y - sizes.line() / 2), LEGEND - 58, sizes.body, ("sans-serif", sizes.body)).map_err(|e| plot_err(&e))?;
    }
    draw_notes(&notes, &budget, WIDTH, sizes).map_err(|e| plot_err(&e))?;
    root.present().map_err(|e| plot_err(&e))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::{quantity, segments};

    #[test]
    fn the_drawn_action_bounds_are_the_environments_own() {
        let mut names = vec!["pendulum", "sparse-mountain-car"];
        if cfg!(feature = "mujoco") {
            names.extend(["halfcheetah-run", "halfcheetah-flip", "halfcheetah-v5"]);
        }
        for name in names {
            let env = crate::env::EnvConfig::from_table(name, toml::Table::new()).unwrap().build();
            let bounds = env.action_bounds();
            let b = quantity(name).action_bound.unwrap();
            assert!(bounds.low.iter().all(|l| *l == -b) && bounds.high.iter().all(|h| *h == b), "{name}: {bounds:?} vs ±{b}");
        }
    }

    #[test]
    fn a_wrapped_angle_is_drawn_in_pieces_broken_where_it_jumps() {
        let points = vec![(0.0, 3.0), (1.0, 3.1), (2.0, -3.1), (3.0, -3.0)];
        let runs = segments(points, |a, b| (b.1 - a.1).abs() > std::f64::consts::PI);
        assert_eq!(runs, [vec![(0.0, 3.0), (1.0, 3.1)], vec![(2.0, -3.1), (3.0, -3.0)]]);
    }
}
