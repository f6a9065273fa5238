//! The figures of one explained decision, drawn from the JSON `mcts-cem explain` writes:
//! `…-cem.svg`, the CEM iterations (per iteration the mean ± std of action dimension 0 along the
//! horizon, and the elite's returns split into reward and λ·EV), and for the tree planners
//! `…-tree.svg`, the search tree (nodes by depth, size by visits, colour by Q, the chosen path
//! marked) beside the root children's actions against the CEM mean μ₀.

use anyhow::anyhow;
use plotters::prelude::*;
use serde_json::Value;
use std::path::{Path, PathBuf};

use super::figure::decimals;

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
    let title = format!(
        "{}, episode {}, decision {}",
        json["trial"].as_str().unwrap_or("?"),
        json["episode"].as_u64().unwrap_or(0),
        json["step"].as_u64().unwrap_or(0)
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

fn cem_figure(json: &Value, path: &Path, title: &str) -> anyhow::Result<()> {
    let err = |e: &dyn std::fmt::Display| anyhow!("drawing {}: {e}", path.display());
    let cem = &json["cem"];
    let (h, a) = (cem["horizon"].as_u64().unwrap_or(1) as usize, cem["action_dim"].as_u64().unwrap_or(1) as usize);
    let iterations = cem["iterations"].as_array().cloned().unwrap_or_default();
    let n = iterations.len().max(1);
    let root = SVGBackend::new(path, (1100, 560)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(&e))?;
    let (left, right) = root.split_horizontally(600);
    // Left: mean ± std of action dimension 0 along the horizon, one line per iteration.
    let per_step = |it: &Value, key: &str| -> Vec<f64> { numbers(&it[key]).chunks(a).map(|c| c[0]).collect() };
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for it in &iterations {
        for (m, s) in per_step(it, "mean").iter().zip(per_step(it, "std")) {
            lo = lo.min(m - s);
            hi = hi.max(m + s);
        }
    }
    if !lo.is_finite() {
        (lo, hi) = (-1.0, 1.0);
    }
    let digits = decimals((hi - lo) / 6.0);
    let mut chart = ChartBuilder::on(&left)
        .caption("CEM: the Gaussian after each iteration (action 0)", ("sans-serif", 18))
        .margin(14)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(-0.5..h as f64 - 0.5, lo..hi)
        .map_err(|e| err(&e))?;
    chart
        .configure_mesh()
        .light_line_style(TRANSPARENT)
        .x_desc("horizon step")
        .y_desc("action 0: mean ± std")
        .x_labels(h)
        .x_label_formatter(&|x| if (x - x.round()).abs() < 1e-9 { format!("{x:.0}") } else { String::new() })
        .y_label_formatter(&|y| format!("{y:.digits$}"))
        .draw()
        .map_err(|e| err(&e))?;
    for (i, it) in iterations.iter().enumerate() {
        let t = i as f64 / (n - 1).max(1) as f64;
        let col = RGBColor((200.0 * (1.0 - t)) as u8, (200.0 * (1.0 - t)) as u8, (255.0 - 80.0 * t) as u8);
        let (mean, std) = (per_step(it, "mean"), per_step(it, "std"));
        let band: Vec<(f64, f64)> =
            (0..mean.len()).map(|k| (k as f64, mean[k] + std[k])).chain((0..mean.len()).rev().map(|k| (k as f64, mean[k] - std[k]))).collect();
        chart.draw_series(std::iter::once(Polygon::new(band, col.mix(0.12).filled()))).map_err(|e| err(&e))?;
        chart
            .draw_series(LineSeries::new(mean.iter().enumerate().map(|(k, &m)| (k as f64, m)), col.stroke_width(2)))
            .map_err(|e| err(&e))?
            .label(format!("iteration {}", i + 1))
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], col.stroke_width(2)));
    }
    chart.configure_series_labels().border_style(BLACK).background_style(WHITE.mix(0.9)).draw().map_err(|e| err(&e))?;
    // Right: the elite's returns per iteration, as reward and λ·EV (the elite's means).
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
        .caption(title, ("sans-serif", 15))
        .margin(14)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(0.5..n as f64 + 0.5, rlo..rhi)
        .map_err(|e| err(&e))?;
    chart
        .configure_mesh()
        .light_line_style(TRANSPARENT)
        .x_desc("CEM iteration")
        .y_desc("predicted return of the elite")
        .x_labels(n)
        .x_label_formatter(&|x| format!("{x:.0}"))
        .y_label_formatter(&|y| format!("{y:.digits$}"))
        .draw()
        .map_err(|e| err(&e))?;
    let grey = RGBColor(150, 150, 150);
    for (i, it) in iterations.iter().enumerate() {
        let x = (i + 1) as f64;
        chart.draw_series(numbers(&it["elite_returns"]).into_iter().map(|r| Circle::new((x, r), 2, grey.filled()))).map_err(|e| err(&e))?;
    }
    let (blue, green) = (RGBColor(0, 114, 178), RGBColor(0, 158, 115));
    chart
        .draw_series(LineSeries::new(means.iter().enumerate().map(|(i, m)| ((i + 1) as f64, m.0)), blue.stroke_width(2)))
        .map_err(|e| err(&e))?
        .label("elite mean Σ reward")
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], blue.stroke_width(2)));
    chart
        .draw_series(LineSeries::new(means.iter().enumerate().map(|(i, m)| ((i + 1) as f64, m.1)), green.stroke_width(2)))
        .map_err(|e| err(&e))?
        .label("elite mean λ·Σ EV")
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], green.stroke_width(2)));
    chart.configure_series_labels().border_style(BLACK).background_style(WHITE.mix(0.9)).draw().map_err(|e| err(&e))?;
    root.present().map_err(|e| err(&e))?;
    Ok(())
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
    let root = SVGBackend::new(path, (1200, 560)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(&e))?;
    let (left, right) = root.split_horizontally(720);
    let mut chart = ChartBuilder::on(&left)
        .caption(format!("search tree: size by visits, colour by Q ({qlo:.2} blue … {qhi:.2} red)"), ("sans-serif", 16))
        .margin(14)
        .x_label_area_size(10)
        .y_label_area_size(50)
        .build_cartesian_2d(0.0..1.0, (max_depth as f64 + 0.5)..-0.5)
        .map_err(|e| err(&e))?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .disable_x_axis()
        .light_line_style(TRANSPARENT)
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
        let visits = n["visits"].as_u64().unwrap_or(0) as f64;
        let size = 2.0 + 10.0 * (visits / max_visits).sqrt();
        let t = n["q"].as_f64().map_or(f64::NAN, |q| (q - qlo) / (qhi - qlo).max(1e-12));
        chart.draw_series(std::iter::once(Circle::new((x[i], depth_of(n) as f64), size as i32, heat(t).filled()))).map_err(|e| err(&e))?;
        if chosen.contains(&(i as u64)) {
            chart.draw_series(std::iter::once(Circle::new((x[i], depth_of(n) as f64), size as i32 + 2, BLACK.stroke_width(2)))).map_err(|e| err(&e))?;
        }
    }
    // Right: the root children's action 0 (their visits) against the CEM mean μ₀ and the action taken.
    let children: Vec<&Value> =
        tree["root_children"].as_array().map(|a| a.iter().filter_map(|c| c.as_u64()).map(|c| &nodes[c as usize]).collect()).unwrap_or_default();
    let (low, high) = (numbers(&json["action_bounds"]["low"]), numbers(&json["action_bounds"]["high"]));
    let (lo, hi) = (low.first().copied().unwrap_or(-1.0), high.first().copied().unwrap_or(1.0));
    let mut chart = ChartBuilder::on(&right)
        .caption(title, ("sans-serif", 14))
        .margin(14)
        .x_label_area_size(44)
        .y_label_area_size(60)
        .build_cartesian_2d(lo - 0.1 * (hi - lo)..hi + 0.1 * (hi - lo), 0.0..max_visits * 1.1)
        .map_err(|e| err(&e))?;
    chart.configure_mesh().light_line_style(TRANSPARENT).x_desc("root child's action 0").y_desc("visits").draw().map_err(|e| err(&e))?;
    for c in &children {
        let a = numbers(&c["action"]).first().copied().unwrap_or(f64::NAN);
        let v = c["visits"].as_u64().unwrap_or(0) as f64;
        let t = c["q"].as_f64().map_or(f64::NAN, |q| (q - qlo) / (qhi - qlo).max(1e-12));
        chart.draw_series(std::iter::once(PathElement::new(vec![(a, 0.0), (a, v)], heat(t).stroke_width(3)))).map_err(|e| err(&e))?;
        chart.draw_series(std::iter::once(Circle::new((a, v), 5, heat(t).filled()))).map_err(|e| err(&e))?;
    }
    let mu0 = json["cem"]["iterations"].as_array().and_then(|its| its.last()).map(|it| numbers(&it["mean"])).and_then(|m| m.first().copied());
    if let Some(mu0) = mu0 {
        chart
            .draw_series(DashedLineSeries::new(vec![(mu0, 0.0), (mu0, max_visits * 1.1)], 6, 4, RGBColor(0, 114, 178).stroke_width(2)))
            .map_err(|e| err(&e))?
            .label("CEM mean μ₀")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], RGBColor(0, 114, 178).stroke_width(2)));
    }
    if let Some(&taken) = numbers(&json["action"]).first() {
        chart
            .draw_series(std::iter::once(PathElement::new(vec![(taken, 0.0), (taken, max_visits * 1.1)], BLACK.stroke_width(1))))
            .map_err(|e| err(&e))?
            .label("action taken")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], BLACK.stroke_width(1)));
    }
    chart.configure_series_labels().border_style(BLACK).background_style(WHITE.mix(0.9)).draw().map_err(|e| err(&e))?;
    root.present().map_err(|e| err(&e))?;
    Ok(())
}
