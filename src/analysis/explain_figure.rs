//! The figures of one explained decision, drawn from the JSON `mcts-cem explain` writes:
//! `…-cem.svg`, the CEM iterations (per iteration the mean ± std of action dimension 0 along the
//! horizon, the executed action marked, and the elite's returns split into reward and λ·EV), and for the tree planners
//! `…-tree.svg`, the search tree (nodes by depth, size by visits, colour by Q — with a colour bar
//! and a size key — the chosen path marked) beside the root children's actions, zoomed to where
//! they lie, over the density of N(μ₀, σ₀) they were drawn from, with the action bounds. Every
//! figure prints the decision's state; legends sit beside the data, never on it.

use anyhow::anyhow;
use plotters::prelude::*;
use serde_json::Value;
use std::path::{Path, PathBuf};

use super::figure::decimals;
use super::text::{draw_wrapped, Sizes};

fn numbers(v: &Value) -> Vec<f64> {
    v.as_array().map(|a| a.iter().filter_map(Value::as_f64).collect()).unwrap_or_default()
}

/// Blue (low Q) to red (high Q).
fn heat(t: f64) -> RGBColor {
    let t = if t.is_finite() { t.clamp(0.0, 1.0) } else { 0.5 };
    RGBColor((40.0 + 200.0 * t) as u8, (80.0 + 60.0 * (1.0 - (2.0 * t - 1.0).abs())) as u8, (230.0 - 200.0 * t) as u8)
}

/// Write the decision's figures into `out` as `<stem>-cem.svg` and `<stem>-tree.svg` (those the
/// planner has); returns the files written.
pub fn write_explain_figures(json: &Value, out: &Path, stem: &str) -> anyhow::Result<Vec<PathBuf>> {
    let mut written = Vec::new();
    let state: Vec<String> = numbers(&json["observation"]).iter().map(|v| format!("{v:.3}")).collect();
    let results = json["results"].as_str().map(|r| format!("{r}: ")).unwrap_or_default();
    let title = format!(
        "{results}{}, episode {}, decision {}: state [{}]",
        json["trial"].as_str().unwrap_or("?"),
        json["episode"].as_u64().unwrap_or(0),
        json["step"].as_u64().unwrap_or(0),
        state.join(", ")
    );
    if json.get("cem").is_some() {
        let path = out.join(format!("{stem}-cem.svg"));
        cem_figure(json, &path, &title)?;
        written.push(path);
    }
    if json.get("tree").is_some() {
        let path = out.join(format!("{stem}-tree.svg"));
        tree_figure(json, &path, &title)?;
        written.push(path);
    }
    Ok(written)
}

/// The figures' width: both panels stacked, each the figure's width, so that their text prints at
/// 8 pt at 6.5 in.
const WIDTH: u32 = 1000;
/// A panel's height, and its key's beneath it.
const PANEL: u32 = 440;
const KEY: u32 = 92;

fn sizes() -> Sizes {
    Sizes::for_width(WIDTH)
}

/// Body text, in black.
fn font() -> TextStyle<'static> {
    ("sans-serif", sizes().body).into_font().color(&BLACK)
}

/// A panel's title above its chart.
fn panel_title() -> TextStyle<'static> {
    ("sans-serif", sizes().title).into_font().color(&BLACK)
}

/// The `k`th legend entry of a key strip under the data (two columns, then the next row): a
/// sample drawn by `sample` at its left, its words.
fn entry<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    k: usize,
    words: &str,
    sample: impl Fn(&DrawingArea<DB, plotters::coord::Shift>, i32, i32) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>>,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let (x, y) = (20 + (k % 2) as i32 * (WIDTH as i32 / 2), 18 + (k / 2) as i32 * (sizes().line() + 6));
    sample(area, x, y)?;
    area.draw(&Text::new(words.to_string(), (x + 34, y - sizes().line() / 2), font()))
}

/// A part of an SVG figure, in pixels.
type Area<'a> = DrawingArea<SVGBackend<'a>, plotters::coord::Shift>;

/// The figure's frame: the title (wrapped) on top, then `panels` panels each with its key strip;
/// returns (panel, key) areas.
fn frame<'a>(path: &'a Path, title: &str, panels: usize) -> Result<Vec<(Area<'a>, Area<'a>)>, DrawingAreaErrorKind<std::io::Error>> {
    let sizes = sizes();
    let title_lines = super::text::wrap(title, WIDTH - 28, sizes.body).len() as u32;
    let head = title_lines * sizes.line() as u32 + 20;
    let root = SVGBackend::new(path, (WIDTH, head + panels as u32 * (PANEL + KEY))).into_drawing_area();
    root.fill(&WHITE)?;
    let (header, mut rest) = root.split_vertically(head);
    draw_wrapped(&header, title, (14, 10), WIDTH - 28, sizes.body, font())?;
    let mut out = Vec::new();
    for _ in 0..panels {
        let (panel, below) = rest.split_vertically(PANEL);
        let (key, next) = below.split_vertically(KEY);
        out.push((panel, key));
        rest = next;
    }
    Ok(out)
}

/// The last CEM iteration's mean and std of action dimension 0: μ₀ and σ₀, what the tree draws from.
fn root_gaussian(json: &Value) -> Option<(f64, f64)> {
    let last = json["cem"]["iterations"].as_array()?.last()?;
    Some((numbers(&last["mean"]).first().copied()?, numbers(&last["std"]).first().copied()?))
}

/// The words of a fit figure, which differ by what the planner's population is: CEM's and iCEM's
/// elites (iCEM's include the elites kept from the iteration before), or MPPI's every sample,
/// whose mean and spread are weighted by return.
struct FitWords {
    distribution: &'static str,
    returns: &'static str,
    iteration: &'static str,
    member: &'static str,
    reward_mean: &'static str,
    ev_mean: &'static str,
}

impl FitWords {
    /// `planner` is the fitting planner's kind; `tree_root` says that the fit is a tree's root fit,
    /// whose last Gaussian the tree draws its children and rollouts from.
    fn of(planner: &str, tree_root: bool) -> Self {
        let elites = |distribution, returns, iteration| FitWords {
            distribution,
            returns,
            iteration,
            member: "an elite's return",
            reward_mean: "elite mean Σ reward",
            ev_mean: "elite mean λ·Σ EV",
        };
        match planner {
            "mppi" => FitWords {
                distribution: "MPPI: the return-weighted mean ± spread after each iteration (action 0)",
                returns: "every sample's predicted return",
                iteration: "MPPI iteration",
                member: "a sample's return",
                reward_mean: "mean Σ reward (unweighted)",
                ev_mean: "mean λ·Σ EV (unweighted)",
            },
            "icem" if tree_root => elites(
                "iCEM: the Gaussian after each iteration (action 0); the last is the tree's root",
                "the elite's predicted returns (kept elites included)",
                "iCEM iteration",
            ),
            "icem" => elites("iCEM: the Gaussian after each iteration (action 0)", "the elite's predicted returns (kept elites included)", "iCEM iteration"),
            _ => elites("CEM: the Gaussian after each iteration (action 0); the last is μ₀", "the elite's predicted returns", "CEM iteration"),
        }
    }
}

fn cem_figure(json: &Value, path: &Path, title: &str) -> anyhow::Result<()> {
    let err = |e: &dyn std::fmt::Display| anyhow!("drawing {}: {e}", path.display());
    // What was fitted: the planner's own kind, or a tree's root fit where `explain` names one.
    let root_fit = json["root_fit"].as_str();
    let words = FitWords::of(root_fit.or(json["planner"].as_str()).unwrap_or("cem"), root_fit.is_some());
    let cem = &json["cem"];
    let (h, a) = (cem["horizon"].as_u64().unwrap_or(1) as usize, cem["action_dim"].as_u64().unwrap_or(1) as usize);
    let iterations = cem["iterations"].as_array().cloned().unwrap_or_default();
    let n = iterations.len().max(1);
    let areas = frame(path, title, 2).map_err(|e| err(&e))?;
    let [(left, left_key), (right, right_key)] = <[_; 2]>::try_from(areas).map_err(|_| anyhow!("two panels"))?;
    // Left: mean ± std of action dimension 0 along the horizon, one line per iteration, the
    // action bounds drawn (the range always holds them).
    let per_step = |it: &Value, key: &str| -> Vec<f64> { numbers(&it[key]).chunks(a).map(|c| c[0]).collect() };
    let (low, high) = (numbers(&json["action_bounds"]["low"]).first().copied(), numbers(&json["action_bounds"]["high"]).first().copied());
    let (mut lo, mut hi) = (low.unwrap_or(f64::INFINITY), high.unwrap_or(f64::NEG_INFINITY));
    for it in &iterations {
        for (m, s) in per_step(it, "mean").iter().zip(per_step(it, "std")) {
            lo = lo.min(m - s);
            hi = hi.max(m + s);
        }
    }
    // What the planner executed (action 0): μ₀'s first entry for CEM, the best sequence's first
    // action for iCEM, the return-weighted mean's for MPPI, the tree's choice for MCTS — so it is
    // drawn, not assumed.
    let executed = numbers(&json["action"]).first().copied();
    if let Some(x) = executed {
        (lo, hi) = (lo.min(x), hi.max(x));
    }
    if !lo.is_finite() || !hi.is_finite() {
        (lo, hi) = (-1.0, 1.0);
    }
    let pad = 0.04 * (hi - lo).max(1e-9);
    let digits = decimals((hi - lo) / 6.0);
    let mut chart = ChartBuilder::on(&left)
        .caption(words.distribution, panel_title())
        .margin(14)
        .x_label_area_size(2 * sizes().body + 6)
        .y_label_area_size(4 * sizes().body)
        .build_cartesian_2d(-0.5..h as f64 - 0.5, lo - pad..hi + pad)
        .map_err(|e| err(&e))?;
    chart
        .configure_mesh()
        .light_line_style(TRANSPARENT)
        .label_style(font())
        .axis_desc_style(font())
        .x_desc("horizon step")
        .y_desc("action 0: mean ± std")
        .x_labels(h.min(16))
        .x_label_formatter(&|x| if (x - x.round()).abs() < 1e-9 { format!("{x:.0}") } else { String::new() })
        .y_label_formatter(&|y| format!("{y:.digits$}"))
        .draw()
        .map_err(|e| err(&e))?;
    let grey = RGBColor(120, 120, 120);
    for bound in [low, high].into_iter().flatten() {
        chart.draw_series(DashedLineSeries::new(vec![(-0.5, bound), (h as f64 - 0.5, bound)], 8, 5, grey.stroke_width(2))).map_err(|e| err(&e))?;
    }
    let ramp = |i: usize| {
        let t = i as f64 / (n - 1).max(1) as f64;
        RGBColor((200.0 * (1.0 - t)) as u8, (200.0 * (1.0 - t)) as u8, (255.0 - 80.0 * t) as u8)
    };
    for (i, it) in iterations.iter().enumerate() {
        let col = ramp(i);
        let (mean, std) = (per_step(it, "mean"), per_step(it, "std"));
        let band: Vec<(f64, f64)> =
            (0..mean.len()).map(|k| (k as f64, mean[k] + std[k])).chain((0..mean.len()).rev().map(|k| (k as f64, mean[k] - std[k]))).collect();
        chart.draw_series(std::iter::once(Polygon::new(band, col.mix(0.12).filled()))).map_err(|e| err(&e))?;
        chart.draw_series(LineSeries::new(mean.iter().enumerate().map(|(k, &m)| (k as f64, m)), col.stroke_width(2))).map_err(|e| err(&e))?;
    }
    let red = RGBColor(213, 94, 0);
    if let Some(x) = executed {
        chart.draw_series(std::iter::once(Cross::new((0.0, x), 7, red.stroke_width(3)))).map_err(|e| err(&e))?;
    }
    let line = |col: RGBColor, width: u32| {
        move |area: &DrawingArea<_, _>, x: i32, y: i32| area.draw(&PathElement::new(vec![(x, y), (x + 26, y)], col.stroke_width(width)))
    };
    for (k, i) in [0, n - 1].into_iter().enumerate() {
        entry(&left_key, k, &format!("iteration {}", i + 1), line(ramp(i), 3)).map_err(|e| err(&e))?;
    }
    let dashed = |area: &DrawingArea<SVGBackend, plotters::coord::Shift>, x: i32, y: i32| {
        area.draw(&PathElement::new(vec![(x, y), (x + 10, y)], grey.stroke_width(2)))?;
        area.draw(&PathElement::new(vec![(x + 16, y), (x + 26, y)], grey.stroke_width(2)))
    };
    entry(&left_key, 2, "action bounds", dashed).map_err(|e| err(&e))?;
    entry(&left_key, 3, "bands: ± an iteration's std", |_: &DrawingArea<SVGBackend, _>, _, _| Ok(())).map_err(|e| err(&e))?;
    if executed.is_some() {
        let cross = |area: &DrawingArea<SVGBackend, plotters::coord::Shift>, x: i32, y: i32| area.draw(&Cross::new((x + 13, y), 7, red.stroke_width(3)));
        entry(&left_key, 4, "the executed action", cross).map_err(|e| err(&e))?;
    }
    // Right: the elite's (MPPI: every sample's) returns per iteration, as reward and λ·EV (their means).
    let means: Vec<(f64, f64)> = iterations
        .iter()
        .map(|it| {
            let mean = |v: Vec<f64>| v.iter().sum::<f64>() / v.len().max(1) as f64;
            (mean(numbers(&it["elite_rewards"])), mean(numbers(&it["elite_lambda_ev"])))
        })
        .collect();
    let all: Vec<f64> = iterations.iter().flat_map(|it| numbers(&it["elite_returns"])).chain(means.iter().flat_map(|&(r, e)| [r, e])).collect();
    let (rlo, rhi) = all.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &v| (l.min(v), h.max(v)));
    let (rlo, rhi) = if rlo.is_finite() { (rlo - 0.05 * (rhi - rlo + 1e-9), rhi + 0.05 * (rhi - rlo + 1e-9)) } else { (0.0, 1.0) };
    let digits = decimals((rhi - rlo) / 6.0);
    let mut chart = ChartBuilder::on(&right)
        .caption(words.returns, panel_title())
        .margin(14)
        .x_label_area_size(2 * sizes().body + 6)
        .y_label_area_size(4 * sizes().body)
        .build_cartesian_2d(0.5..n as f64 + 0.5, rlo..rhi)
        .map_err(|e| err(&e))?;
    chart
        .configure_mesh()
        .light_line_style(TRANSPARENT)
        .label_style(font())
        .axis_desc_style(font())
        .x_desc(words.iteration)
        .y_desc("predicted return")
        .x_labels(n)
        .x_label_formatter(&|x| format!("{x:.0}"))
        .y_label_formatter(&|y| format!("{y:.digits$}"))
        .draw()
        .map_err(|e| err(&e))?;
    let dots = RGBColor(150, 150, 150);
    for (i, it) in iterations.iter().enumerate() {
        let x = (i + 1) as f64;
        chart.draw_series(numbers(&it["elite_returns"]).into_iter().map(|r| Circle::new((x, r), 2, dots.filled()))).map_err(|e| err(&e))?;
    }
    let (blue, green) = (RGBColor(0, 114, 178), RGBColor(0, 158, 115));
    chart.draw_series(LineSeries::new(means.iter().enumerate().map(|(i, m)| ((i + 1) as f64, m.0)), blue.stroke_width(2))).map_err(|e| err(&e))?;
    chart.draw_series(DashedLineSeries::new(means.iter().enumerate().map(|(i, m)| ((i + 1) as f64, m.1)), 8, 5, green.stroke_width(2))).map_err(|e| err(&e))?;
    let dot = |area: &DrawingArea<SVGBackend, plotters::coord::Shift>, x: i32, y: i32| area.draw(&Circle::new((x + 13, y), 3, dots.filled()));
    entry(&right_key, 0, words.member, dot).map_err(|e| err(&e))?;
    entry(&right_key, 2, words.reward_mean, line(blue, 2)).map_err(|e| err(&e))?;
    entry(&right_key, 3, words.ev_mean, dashed_in(green)).map_err(|e| err(&e))?;
    right.present().map_err(|e| err(&e))?;
    Ok(())
}

/// A dashed legend sample in `col`.
fn dashed_in(col: RGBColor) -> impl Fn(&DrawingArea<SVGBackend, plotters::coord::Shift>, i32, i32) -> Result<(), DrawingAreaErrorKind<std::io::Error>> {
    move |area, x, y| {
        area.draw(&PathElement::new(vec![(x, y), (x + 10, y)], col.stroke_width(2)))?;
        area.draw(&PathElement::new(vec![(x + 16, y), (x + 26, y)], col.stroke_width(2)))
    }
}

fn tree_figure(json: &Value, path: &Path, title: &str) -> anyhow::Result<()> {
    let err = |e: &dyn std::fmt::Display| anyhow!("drawing {}: {e}", path.display());
    let tree = &json["tree"];
    let nodes = tree["nodes"].as_array().cloned().unwrap_or_default();
    let chosen: Vec<u64> = tree["chosen_path"].as_array().map(|a| a.iter().filter_map(Value::as_u64).collect()).unwrap_or_default();
    let depth_of = |n: &Value| n["depth"].as_u64().unwrap_or(0) as usize;
    let max_depth = nodes.iter().map(depth_of).max().unwrap_or(0);
    let qs: Vec<f64> = nodes.iter().filter_map(|n| n["q"].as_f64()).collect();
    let (qlo, qhi) = qs.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &q| (l.min(q), h.max(q)));
    let max_visits = nodes.iter().filter_map(|n| n["visits"].as_u64()).max().unwrap_or(1).max(1) as f64;
    let radius = |visits: f64| 2.0 + 10.0 * (visits / max_visits).sqrt();
    let shade = |q: Option<f64>| heat(q.map_or(f64::NAN, |q| (q - qlo) / (qhi - qlo).max(1e-12)));
    // x: nodes of a depth spread evenly, in id order within their parent's order.
    let mut x: Vec<f64> = vec![0.0; nodes.len()];
    for d in 0..=max_depth {
        let mut at: Vec<usize> = (0..nodes.len()).filter(|&i| depth_of(&nodes[i]) == d).collect();
        let parent_x = |i: usize| -> f64 { nodes[i]["parent"].as_u64().map_or(0.0, |p| x[p as usize]) };
        at.sort_by(|&i, &j| parent_x(i).total_cmp(&parent_x(j)).then(i.cmp(&j)));
        let m = at.len();
        for (k, &i) in at.iter().enumerate() {
            x[i] = (k as f64 + 0.5) / m as f64;
        }
    }
    let areas = frame(path, title, 2).map_err(|e| err(&e))?;
    let [(left, left_key), (right, right_key)] = <[_; 2]>::try_from(areas).map_err(|_| anyhow!("two panels"))?;
    let mut chart = ChartBuilder::on(&left)
        .caption("the search tree (black: the path of the action taken)", panel_title())
        .margin(14)
        .x_label_area_size(10)
        .y_label_area_size(3 * sizes().body)
        .build_cartesian_2d(0.0..1.0, (max_depth as f64 + 0.5)..-0.5)
        .map_err(|e| err(&e))?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .disable_x_axis()
        .light_line_style(TRANSPARENT)
        .label_style(font())
        .axis_desc_style(font())
        .y_desc("depth")
        .y_labels(max_depth + 1)
        .y_label_formatter(&|y| format!("{y:.0}"))
        .draw()
        .map_err(|e| err(&e))?;
    for (i, n) in nodes.iter().enumerate() {
        if let Some(p) = n["parent"].as_u64() {
            let on_path = chosen.contains(&(i as u64)) && chosen.contains(&p);
            let style = if on_path { BLACK.stroke_width(3) } else { RGBColor(200, 200, 200).stroke_width(1) };
            chart
                .draw_series(std::iter::once(PathElement::new(vec![(x[p as usize], depth_of(&nodes[p as usize]) as f64), (x[i], depth_of(n) as f64)], style)))
                .map_err(|e| err(&e))?;
        }
    }
    for (i, n) in nodes.iter().enumerate() {
        let size = radius(n["visits"].as_u64().unwrap_or(0) as f64);
        chart.draw_series(std::iter::once(Circle::new((x[i], depth_of(n) as f64), size as i32, shade(n["q"].as_f64()).filled()))).map_err(|e| err(&e))?;
        if chosen.contains(&(i as u64)) {
            chart.draw_series(std::iter::once(Circle::new((x[i], depth_of(n) as f64), size as i32 + 2, BLACK.stroke_width(2)))).map_err(|e| err(&e))?;
        }
    }
    // The keys, beside the tree: Q's colour bar and the node sizes.
    let digits = decimals((qhi - qlo).abs().max(1e-9) / 4.0);
    left_key.draw(&Text::new("Q", (20, 14), font())).map_err(|e| err(&e))?;
    for k in 0..240 {
        let colour = heat(k as f64 / 239.0);
        left_key.draw(&Rectangle::new([(48 + k, 12), (49 + k, 34)], colour.filled())).map_err(|e| err(&e))?;
    }
    let (q_low, q_high) = (format!("{qlo:.digits$}"), format!("{qhi:.digits$}"));
    left_key.draw(&Text::new(q_low, (44, 42), font())).map_err(|e| err(&e))?;
    left_key.draw(&Text::new(q_high.clone(), (288 - super::text::text_width(&q_high, sizes().body) as i32, 42), font())).map_err(|e| err(&e))?;
    left_key.draw(&Text::new("visits", (WIDTH as i32 / 2, 14), font())).map_err(|e| err(&e))?;
    let mut at = WIDTH as i32 / 2 + 80;
    for visits in [1.0, (max_visits / 4.0).round().max(1.0), max_visits] {
        let r = radius(visits) as i32;
        left_key.draw(&Circle::new((at + r, 22), r, RGBColor(150, 150, 150).filled())).map_err(|e| err(&e))?;
        left_key.draw(&Text::new(format!("{visits:.0}"), (at + 2 * r + 6, 14), font())).map_err(|e| err(&e))?;
        at += 2 * r + 70;
    }
    // Right: the root children's action 0 and visits, zoomed to where they lie, over the density
    // of N(μ₀, σ₀) (scaled to the most visited child) they were drawn from.
    let children: Vec<&Value> =
        tree["root_children"].as_array().map(|a| a.iter().filter_map(|c| c.as_u64()).map(|c| &nodes[c as usize]).collect()).unwrap_or_default();
    let child_actions: Vec<f64> = children.iter().filter_map(|c| numbers(&c["action"]).first().copied()).collect();
    let taken = numbers(&json["action"]).first().copied();
    let gaussian = root_gaussian(json);
    let (low, high) = (numbers(&json["action_bounds"]["low"]).first().copied(), numbers(&json["action_bounds"]["high"]).first().copied());
    let mut span: Vec<f64> = child_actions.clone();
    span.extend(taken);
    if let Some((mu, sigma)) = gaussian {
        span.extend([mu - 2.0 * sigma, mu + 2.0 * sigma]);
    }
    let (mut xlo, mut xhi) = span.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &v| (l.min(v), h.max(v)));
    if !xlo.is_finite() {
        (xlo, xhi) = (low.unwrap_or(-1.0), high.unwrap_or(1.0));
    }
    let pad = 0.08 * (xhi - xlo).max(1e-6);
    let (xlo, xhi) = (xlo - pad, xhi + pad);
    let top = children.iter().filter_map(|c| c["visits"].as_u64()).max().unwrap_or(1).max(1) as f64 * 1.15;
    let digits = decimals((xhi - xlo) / 5.0);
    let mut chart = ChartBuilder::on(&right)
        .caption("the root's children (stems: visits, coloured by Q)", panel_title())
        .margin(14)
        .x_label_area_size(2 * sizes().body + 6)
        .y_label_area_size(3 * sizes().body)
        .build_cartesian_2d(xlo..xhi, 0.0..top)
        .map_err(|e| err(&e))?;
    chart
        .configure_mesh()
        .light_line_style(TRANSPARENT)
        .label_style(font())
        .axis_desc_style(font())
        .x_desc("action 0 of the child")
        .y_desc("visits")
        .x_labels(6)
        .x_label_formatter(&|v| format!("{v:.digits$}"))
        .draw()
        .map_err(|e| err(&e))?;
    let blue = RGBColor(0, 114, 178);
    if let Some((mu, sigma)) = gaussian.filter(|g| g.1 > 0.0) {
        let density: Vec<(f64, f64)> =
            (0..=200).map(|k| xlo + (xhi - xlo) * k as f64 / 200.0).map(|a| (a, 0.9 * top * (-0.5 * ((a - mu) / sigma).powi(2)).exp())).collect();
        chart
            .draw_series(std::iter::once(Polygon::new(density.iter().copied().chain([(xhi, 0.0), (xlo, 0.0)]).collect::<Vec<_>>(), blue.mix(0.10).filled())))
            .map_err(|e| err(&e))?;
        chart.draw_series(LineSeries::new(density, blue.stroke_width(1))).map_err(|e| err(&e))?;
        chart.draw_series(DashedLineSeries::new(vec![(mu, 0.0), (mu, top)], 8, 5, blue.stroke_width(2))).map_err(|e| err(&e))?;
    }
    let grey = RGBColor(120, 120, 120);
    for bound in [low, high].into_iter().flatten().filter(|b| (xlo..=xhi).contains(b)) {
        chart.draw_series(DashedLineSeries::new(vec![(bound, 0.0), (bound, top)], 3, 4, grey.stroke_width(2))).map_err(|e| err(&e))?;
    }
    for c in &children {
        let (Some(&a), v) = (numbers(&c["action"]).first(), c["visits"].as_u64().unwrap_or(0) as f64) else { continue };
        let colour = shade(c["q"].as_f64());
        chart.draw_series(std::iter::once(PathElement::new(vec![(a, 0.0), (a, v)], colour.stroke_width(3)))).map_err(|e| err(&e))?;
        chart.draw_series(std::iter::once(Circle::new((a, v), 6, colour.filled()))).map_err(|e| err(&e))?;
    }
    if let Some(taken) = taken {
        chart.draw_series(std::iter::once(PathElement::new(vec![(taken, 0.0), (taken, top)], BLACK.stroke_width(2)))).map_err(|e| err(&e))?;
    }
    let line = |col: RGBColor, width: u32| {
        move |area: &DrawingArea<SVGBackend, plotters::coord::Shift>, x: i32, y: i32| {
            area.draw(&PathElement::new(vec![(x, y), (x + 26, y)], col.stroke_width(width)))
        }
    };
    let sigma_words = gaussian.map_or("N(μ₀, σ₀)".to_string(), |(mu, sigma)| format!("N(μ₀ = {mu:.3}, σ₀ = {sigma:.3}), scaled"));
    entry(&right_key, 0, &sigma_words, dashed_in(blue)).map_err(|e| err(&e))?;
    entry(&right_key, 1, "the action taken", line(BLACK, 2)).map_err(|e| err(&e))?;
    let bounds_words = match (low, high) {
        (Some(l), Some(h)) if (xlo..=xhi).contains(&l) || (xlo..=xhi).contains(&h) => format!("bounds [{l}, {h}] (dotted)"),
        (Some(l), Some(h)) => format!("bounds [{l}, {h}]: outside this view"),
        _ => "no action bounds".into(),
    };
    let dotted = |area: &DrawingArea<SVGBackend, plotters::coord::Shift>, x: i32, y: i32| {
        (0..4).try_for_each(|k| area.draw(&PathElement::new(vec![(x + 7 * k, y), (x + 7 * k + 3, y)], grey.stroke_width(2))))
    };
    entry(&right_key, 2, &bounds_words, dotted).map_err(|e| err(&e))?;
    right.present().map_err(|e| err(&e))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A one-step, two-iteration fit of `planner`, its executed action 0.5.
    fn fit(planner: &str) -> Value {
        let iteration =
            serde_json::json!({"mean": [0.2], "std": [0.5], "elite_returns": [1.0, 0.5], "elite_rewards": [0.8, 0.4], "elite_lambda_ev": [0.2, 0.1]});
        serde_json::json!({
            "trial": format!("pendulum/{planner}/seed-0"), "planner": planner, "episode": 1, "step": 0, "observation": [0.0],
            "action": [0.5], "action_bounds": {"low": [-2.0], "high": [2.0]},
            "cem": {"horizon": 1, "action_dim": 1, "iterations": [iteration.clone(), iteration]}
        })
    }

    #[test]
    fn a_fit_figure_names_what_its_planner_fits_and_marks_the_executed_action() {
        let dir = std::env::temp_dir().join(format!("explain-figure-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let svg = |planner: &str| {
            let written = write_explain_figures(&fit(planner), &dir, planner).unwrap();
            std::fs::read_to_string(&written[0]).unwrap()
        };
        let (cem, icem, mppi) = (svg("cem"), svg("icem"), svg("mppi"));
        assert!(cem.contains("the last is μ₀") && cem.contains("an elite&apos;s return"), "CEM: elites, μ₀");
        assert!(icem.contains("kept elites included") && !icem.contains("μ₀"), "iCEM executes its best sample, not μ₀");
        assert!(mppi.contains("every sample") && mppi.contains("return-weighted") && !mppi.contains("elite"), "MPPI has no elites");
        assert!([&cem, &icem, &mppi].iter().all(|s| s.contains("the executed action")));
        // The cross itself, in its colour: two strokes on the chart, two in the key.
        let crosses = |svg: &str| svg.matches("stroke=\"#D55E00\"").count();
        assert!(crosses(&cem) >= 4, "{}", crosses(&cem));
        let mut unexecuted = fit("cem");
        unexecuted["action"] = serde_json::json!([]);
        let written = write_explain_figures(&unexecuted, &dir, "none").unwrap();
        assert_eq!(crosses(&std::fs::read_to_string(&written[0]).unwrap()), 0, "no action recorded: no cross");
        let mut mcts_icem = fit("mcts-cem");
        mcts_icem["root_fit"] = "icem".into();
        let written = write_explain_figures(&mcts_icem, &dir, "mcts-icem").unwrap();
        let tree_root = std::fs::read_to_string(&written[0]).unwrap();
        assert!(tree_root.contains("iCEM:"), "a tree names its root fit");
        assert!(tree_root.contains("the last is the tree&apos;s root"), "and says its last Gaussian is the tree's root");
        assert!(!icem.contains("tree"), "a plain iCEM fit has no tree");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
