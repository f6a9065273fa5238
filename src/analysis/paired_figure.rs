//! `<env>-paired.svg`: what a claim's verdict rests on, per planned episode: A minus B for each
//! pair the manifest compares (`compare`, or its default: the method under study minus each
//! planner before it), paired per seed (planners meet the same initial states), the mean and its 95% t
//! interval across seeds, 0 drawn and the claim's window shaded (the last 20% of the planned
//! episodes for a return claim; Sparse Mountain Car's late half). An interval is clipped to what
//! a difference of two returns can be (± the spread of the environment's returns: ±1 for Sparse
//! Mountain Car's 0/+1). The y-range is set by the
//! middle 90% of the interval ends, so one wild episode cannot flatten the rest; what lies
//! beyond it is drawn at the edge, its value printed. A baselines directory's figure draws its
//! pairs the same way, its window unjudged.

use anyhow::anyhow;
use plotters::prelude::*;
use polars::prelude::*;
use std::path::Path;

use super::curves::{floats, ints, planned_only, strings};
use super::figure::{draw_marker, episode_chart, label_styles, legend_entry, EdgeLabels, Style};
use super::stats::{t_interval, Interval};
use super::success::window;
use super::text::{draw_notes, draw_wrapped, notes_height, text_width, Sizes};

/// A − B per planned episode in one environment.
pub struct PairedCurve {
    pub env: String,
    pub a: String,
    pub b: String,
    pub episodes: Vec<i64>,
    pub intervals: Vec<Interval>,
    /// No difference of two returns can exceed the spread of the environment's planned returns
    /// (max − min over every planner and seed): the interval is drawn clipped to ±this.
    pub bound: f64,
}

/// What a paired figure's pairs are: a manifest's whose claims the paper makes, or the baselines
/// beyond the paper against one another (no claim judged); its title and window say which.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Pairs {
    Claims,
    Baselines,
}

/// Every pair of `pairs` (the manifest's, [`super::metrics::pairs_in`]) both of whose planners
/// have planned episodes in an environment.
pub fn paired_curves(results: &DataFrame, pairs: &[(String, String)]) -> PolarsResult<Vec<PairedCurve>> {
    let planned = planned_only(results)?;
    let (envs, planners) = (strings(&planned, "env")?, strings(&planned, "planner")?);
    let (seeds, episodes, returns) = (ints(&planned, "seed")?, ints(&planned, "episode")?, floats(&planned, "return")?);
    let mut distinct: Vec<&str> = envs.iter().map(String::as_str).collect();
    distinct.sort();
    distinct.dedup();
    let mut out = Vec::new();
    for env in distinct {
        for (a, b) in pairs {
            let (a, b) = (a.as_str(), b.as_str());
            let rows = |p: &str| -> Vec<usize> { (0..envs.len()).filter(|&i| envs[i] == env && planners[i] == p).collect() };
            let (rows_a, rows_b) = (rows(a), rows(b));
            if rows_a.is_empty() || rows_b.is_empty() {
                continue;
            }
            let mut eps: Vec<i64> = rows_a.iter().map(|&i| episodes[i]).collect();
            eps.sort();
            eps.dedup();
            let in_env = (0..envs.len()).filter(|&i| envs[i] == env).map(|i| returns[i]).filter(|r| r.is_finite());
            let bound = in_env.clone().fold(f64::NEG_INFINITY, f64::max) - in_env.fold(f64::INFINITY, f64::min);
            let mut curve = PairedCurve { env: env.into(), a: a.into(), b: b.into(), episodes: Vec::new(), intervals: Vec::new(), bound };
            for e in eps {
                let d: Vec<f64> = rows_a
                    .iter()
                    .filter(|&&i| episodes[i] == e)
                    .filter_map(|&i| rows_b.iter().find(|&&j| episodes[j] == e && seeds[j] == seeds[i]).map(|&j| returns[i] - returns[j]))
                    .collect();
                if !d.is_empty() {
                    curve.episodes.push(e);
                    curve.intervals.push(t_interval(&d));
                }
            }
            if !curve.episodes.is_empty() {
                out.push(curve);
            }
        }
    }
    Ok(out)
}

/// The `q`-quantile (0..1) of `values` (finite ones), by the nearest rank.
fn quantile(values: &mut [f64], q: f64) -> f64 {
    values.sort_by(f64::total_cmp);
    values[((values.len() - 1) as f64 * q).round() as usize]
}

/// Where labels go: each `widths[i]` wide and `height` tall, wanted at its own height `ys[i]`
/// from `x0` on, none above `top`. A label that would overlap one placed before it moves right
/// past it; where that would take it beyond `right`, it tries again a line higher (a line lower
/// where higher would pass `top`; up to four lines), so near-equal values sit side by side, then
/// stacked, never on one another. A label that overlaps nothing stays where it is wanted, even if
/// it is wider than the room to `right`; where no line has room, it takes the line where it
/// starts furthest left. In `ys`' order, (x, y) each.
fn place_labels(ys: &[f64], widths: &[f64], x0: f64, right: f64, top: f64, height: f64) -> Vec<(f64, f64)> {
    let mut placed: Vec<(f64, f64, f64)> = Vec::with_capacity(ys.len());
    for (&wanted, &w) in ys.iter().zip(widths) {
        let overlapping =
            |x: f64, y: f64, placed: &[(f64, f64, f64)]| placed.iter().copied().find(|&(px, py, pw)| (py - y).abs() < height && px < x + w && x < px + pw);
        let mut best: Option<(f64, f64)> = None;
        for line in 0..5 {
            let up = wanted + line as f64 * height;
            let y = if up > top { wanted - line as f64 * height } else { up };
            let mut x = x0;
            while let Some((px, _, pw)) = overlapping(x, y, &placed) {
                x = px + pw;
            }
            if best.is_none_or(|(bx, _)| x < bx) {
                best = Some((x, y));
            }
            if x + w <= right || x == x0 {
                best = Some((x, y));
                break;
            }
        }
        let (x, y) = best.expect("five lines tried");
        placed.push((x, y, w));
    }
    placed.into_iter().map(|(x, y, _)| (x, y)).collect()
}

/// Draw one environment's paired curves. `title_note` ends the title ("reduced budget: …").
pub fn write_paired_figure(path: &Path, env: &str, curves: &[&PairedCurve], pairs: Pairs, title_note: &str, notes: &[String]) -> anyhow::Result<()> {
    let plot_err = |e: &dyn std::fmt::Display| anyhow!("drawing {}: {e}", path.display());
    let mut ends: Vec<f64> = curves.iter().flat_map(|c| c.intervals.iter().flat_map(|i| [i.low, i.high, i.mean])).filter(|v| v.is_finite()).collect();
    let (mut lo, mut hi) = if ends.is_empty() { (-1.0, 1.0) } else { (quantile(&mut ends, 0.05), quantile(&mut ends, 0.95)) };
    (lo, hi) = (lo.min(0.0), hi.max(0.0));
    let pad = ((hi - lo) * 0.08).max(1e-6);
    let (lo, hi) = (lo - pad, hi + pad);
    let clamp = |y: f64| y.clamp(lo, hi);
    let episodes: Vec<i64> = curves.first().map(|c| c.episodes.clone()).unwrap_or_default();
    let (x_lo, x_hi) = (episodes.first().copied().unwrap_or(0), episodes.last().copied().unwrap_or(1));

    const WIDTH: u32 = 1000;
    const LEGEND: u32 = 300;
    let sizes = Sizes::for_width(WIDTH);
    let root = SVGBackend::new(path, (WIDTH, 560 + notes_height(notes, WIDTH, sizes))).into_drawing_area();
    root.fill(&WHITE).map_err(|e| plot_err(&e))?;
    let (body, below) = root.split_vertically(560);
    let (plot, legend) = body.split_horizontally(WIDTH - LEGEND);
    // One A for every curve (the default's method under study): the legend names each B.
    let one_a = curves.first().map(|c| c.a.as_str()).filter(|a| curves.iter().all(|c| c.a == *a));
    let caption = match (pairs, one_a) {
        (Pairs::Claims, Some(a)) => format!("{env}: {a} minus each planner, paired per seed{title_note}"),
        (Pairs::Claims, None) => format!("{env}: each compared pair, A minus B, paired per seed{title_note}"),
        (Pairs::Baselines, _) => format!("{env}: the baselines beyond the paper, A minus B, paired per seed{title_note}"),
    };
    let mut chart = episode_chart(&plot, &caption, (x_lo, x_hi), (lo, hi), ("planned episode", "return difference (mean, 95% t interval)"), sizes)
        .map_err(|e| plot_err(&e))?;
    // Light enough that the bands inside stay readable; its edges dashed.
    let shade = RGBColor(240, 228, 66).mix(0.12);
    // Beyond the paper the window is the same span, but no claim is judged on it.
    let window = window(env, &episodes).map(|(from, to, what)| match pairs {
        Pairs::Claims => (from, to, what.to_string()),
        Pairs::Baselines => (from, to, format!("{} (no claim judged)", what.trim_start_matches("claims' window: "))),
    });
    if let Some((from, to, _)) = window {
        chart.draw_series(std::iter::once(Rectangle::new([(from as f64 - 0.5, lo), (to as f64 + 0.5, hi)], shade.filled()))).map_err(|e| plot_err(&e))?;
        for x in [from as f64 - 0.5, to as f64 + 0.5] {
            chart.draw_series(DashedLineSeries::new(vec![(x, lo), (x, hi)], 6, 4, RGBColor(150, 140, 30).stroke_width(1))).map_err(|e| plot_err(&e))?;
        }
    }
    chart
        .draw_series(std::iter::once(PathElement::new(vec![(x_lo as f64 - 0.5, 0.0), (x_hi as f64 + 0.5, 0.0)], BLACK.stroke_width(1))))
        .map_err(|e| plot_err(&e))?;
    // The baseline's colour and marker, as in the return figure; the baselines' pairs share
    // planners, so each pair gets its own.
    let labels: Vec<String> = match (pairs, one_a) {
        (Pairs::Claims, Some(_)) => curves.iter().map(|c| c.b.clone()).collect(),
        _ => curves.iter().map(|c| format!("{} − {}", c.a, c.b)).collect(),
    };
    let styles: Vec<Style> = label_styles(&labels.iter().map(String::as_str).collect::<Vec<_>>());
    let mut edge_labels = EdgeLabels::new((x_hi - x_lo + 1) as f64, (WIDTH - LEGEND - 4 * sizes.body - 32) as f64);
    // The window means' values: (mean, where its label goes, colour), drawn once all are known.
    let mut window_labels: Vec<(f64, f64, RGBColor)> = Vec::new();
    for (c, style) in curves.iter().zip(&styles) {
        let at = |k: usize| c.episodes[k] as f64;
        let with_ci: Vec<usize> = (0..c.episodes.len()).filter(|&k| c.intervals[k].low.is_finite()).collect();
        let possible = |y: f64| clamp(y.clamp(-c.bound, c.bound));
        let band: Vec<(f64, f64)> = with_ci
            .iter()
            .map(|&k| (at(k), possible(c.intervals[k].high)))
            .chain(with_ci.iter().rev().map(|&k| (at(k), possible(c.intervals[k].low))))
            .collect();
        chart.draw_series(std::iter::once(Polygon::new(band, style.colour.mix(0.15).filled()))).map_err(|e| plot_err(&e))?;
        let points: Vec<(f64, f64)> = (0..c.episodes.len()).map(|k| (at(k), clamp(c.intervals[k].mean))).collect();
        super::figure::draw_line(&mut chart, points.clone(), style).map_err(|e| plot_err(&e))?;
        for &p in &points {
            draw_marker(chart.plotting_area(), style.marker, p, style.colour).map_err(|e| plot_err(&e))?;
        }
        // Over the claim's window, the mean of the paired means (what the verdict's difference
        // averages, where every seed has every episode): a thick segment with its value.
        if let Some((from, to, _)) = window.as_ref().map(|(f, t, w)| (*f, *t, w)) {
            let inside: Vec<f64> = (0..c.episodes.len()).filter(|&k| (from..=to).contains(&c.episodes[k])).map(|k| c.intervals[k].mean).collect();
            if !inside.is_empty() {
                let m = inside.iter().sum::<f64>() / inside.len() as f64;
                let segment = vec![(from as f64 - 0.4, clamp(m)), (to as f64 + 0.4, clamp(m))];
                chart.draw_series(std::iter::once(PathElement::new(segment, style.colour.stroke_width(5)))).map_err(|e| plot_err(&e))?;
                window_labels.push((m, clamp(m) + pad * 0.9, style.colour));
            }
        }
        for k in (0..c.episodes.len()).filter(|&k| clamp(c.intervals[k].mean) != c.intervals[k].mean) {
            if !edge_labels.claim(c.intervals[k].mean > hi, at(k)) {
                continue;
            }
            let label = format!("{:.0}", c.intervals[k].mean);
            let y = if c.intervals[k].mean > hi { hi - pad * 0.9 } else { lo + pad * 0.9 };
            chart
                .draw_series(std::iter::once(Text::new(label, (at(k) + 0.1, y), ("sans-serif", sizes.body).into_font().color(&style.colour))))
                .map_err(|e| plot_err(&e))?;
        }
    }
    // Near-equal means would print their values over one another: such labels go side by side
    // (stacked where the window is too narrow).
    if let Some((from, _, _)) = window {
        let (px_w, px_h) = chart.plotting_area().dim_in_pixel();
        let texts: Vec<String> = window_labels.iter().map(|l| format!("{:.1}", l.0)).collect();
        let ys: Vec<f64> = window_labels.iter().map(|l| l.1.min(hi)).collect();
        // A space's worth beyond the text, in episodes.
        let widths: Vec<f64> =
            texts.iter().map(|t| (text_width(t, sizes.body) + sizes.body / 2) as f64 * (x_hi - x_lo + 1) as f64 / px_w.max(1) as f64).collect();
        let spots = place_labels(&ys, &widths, from as f64 - 0.4, x_hi as f64 + 0.5, hi, sizes.line() as f64 * (hi - lo) / px_h.max(1) as f64);
        for ((text, &(_, _, colour)), (x, y)) in texts.into_iter().zip(&window_labels).zip(spots) {
            let label = Text::new(text, (x, y), ("sans-serif", sizes.body).into_font().color(&colour));
            chart.draw_series(std::iter::once(label)).map_err(|e| plot_err(&e))?;
        }
    }
    let mut y = 70;
    for (c, style) in curves.iter().zip(&styles) {
        let n = c.intervals.iter().map(|i| i.n).max().unwrap_or(0);
        y = legend_entry(&legend, style, y, (&format!("{} − {}", c.a, c.b), Some(&format!("(n = {n})"))), LEGEND, sizes).map_err(|e| plot_err(&e))?;
    }
    if let Some((_, _, what)) = &window {
        legend.draw(&Rectangle::new([(10, y - 8), (40, y + 8)], shade.filled())).map_err(|e| plot_err(&e))?;
        draw_wrapped(&legend, &format!("shaded: {what}; thick: its mean"), (52, y - sizes.line() / 2), LEGEND - 58, sizes.body, ("sans-serif", sizes.body))
            .map_err(|e| plot_err(&e))?;
    }
    draw_notes(&below, notes, WIDTH, sizes).map_err(|e| plot_err(&e))?;
    root.present().map_err(|e| plot_err(&e))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame(rows: &[(&str, i64, i64, &str, f64)]) -> DataFrame {
        df!(
            "env" => rows.iter().map(|_| "pendulum").collect::<Vec<_>>(),
            "planner" => rows.iter().map(|r| r.0).collect::<Vec<_>>(),
            "seed" => rows.iter().map(|r| r.1).collect::<Vec<_>>(),
            "episode" => rows.iter().map(|r| r.2).collect::<Vec<_>>(),
            "phase" => rows.iter().map(|r| r.3).collect::<Vec<_>>(),
            "return" => rows.iter().map(|r| r.4).collect::<Vec<_>>(),
        )
        .unwrap()
    }

    #[test]
    fn the_paired_curve_is_the_per_episode_difference_over_common_seeds_planned_episodes_only() {
        let f = frame(&[
            ("mcts-cem", 0, 0, "seed", 100.0),
            ("cem", 0, 0, "seed", 0.0),
            ("mcts-cem", 0, 1, "plan", -10.0),
            ("cem", 0, 1, "plan", -14.0),
            ("mcts-cem", 1, 1, "plan", -20.0),
            ("cem", 1, 1, "plan", -22.0),
            ("mcts-cem", 2, 1, "plan", -5.0), // no cem seed 2: not paired
        ]);
        let pairs = [("mcts-cem", "cem"), ("mcts-cem", "mcts-random")].map(|(a, b)| (a.to_string(), b.to_string()));
        let curves = paired_curves(&f, &pairs).unwrap();
        assert_eq!(curves.len(), 1, "mcts-cem − cem only (no mcts-random)");
        let c = &curves[0];
        assert_eq!((c.a.as_str(), c.b.as_str(), c.episodes.clone()), ("mcts-cem", "cem", vec![1]));
        assert_eq!((c.intervals[0].n, c.intervals[0].mean), (2, 3.0));
        assert_eq!(c.bound, 17.0, "the planned returns' spread, −5 − (−22)");
        assert_eq!(window("pendulum", &[5, 6, 7, 8, 9, 10, 11, 12, 13, 14]), Some((13, 14, "claims' window: last 20%")));
        assert_eq!(window(crate::analysis::success::ENV, &[1, 2, 3, 4, 5]).map(|w| (w.0, w.1)), Some((4, 5)));
    }

    #[test]
    fn labels_of_near_equal_means_go_side_by_side_then_stack_and_distant_ones_stay_at_the_start() {
        // Heights 0, 0.5 (overlapping the first), 5 (free), 0.2 (overlapping both near it).
        let spots = place_labels(&[0.0, 0.5, 5.0, 0.2], &[2.0, 3.0, 2.0, 1.0], 10.0, 100.0, 50.0, 1.0);
        assert_eq!(spots, vec![(10.0, 0.0), (12.0, 0.5), (10.0, 5.0), (15.0, 0.2)]);
        assert_eq!(place_labels(&[-30.0, -29.6], &[1.0, 1.0], 0.0, 9.0, 50.0, 0.0), vec![(0.0, -30.0), (0.0, -29.6)], "no height: no overlap");
        // Room for two side by side: the third goes a line up, at the start.
        let spots = place_labels(&[0.0, 0.0, 0.0], &[2.0, 2.0, 2.0], 0.0, 4.0, 50.0, 1.0);
        assert_eq!(spots, vec![(0.0, 0.0), (2.0, 0.0), (0.0, 1.0)]);
        // At the top edge the stack goes down instead: no label above `top`, none on another.
        assert_eq!(place_labels(&[1.0, 1.0, 1.0], &[2.0, 2.0, 2.0], 0.0, 4.0, 1.0, 1.0), vec![(0.0, 1.0), (2.0, 1.0), (0.0, 0.0)]);
        // A label wider than the room overlaps nothing: it stays where it is wanted, not four lines up.
        assert_eq!(place_labels(&[3.0], &[9.0], 0.0, 4.0, 50.0, 1.0), vec![(0.0, 3.0)]);
        // No line has room (every line blocked by a wide label): the leftmost start wins, the first such line.
        let walls = place_labels(&[0.0, 1.0, 2.0, 3.0, 4.0, 0.0], &[3.0, 3.0, 3.0, 3.0, 3.0, 2.0], 0.0, 4.0, 50.0, 1.0);
        assert_eq!(walls[5], (3.0, 0.0));
    }

    #[test]
    fn the_figure_draws_the_manifests_pairs_in_its_order_whatever_their_labels() {
        let f = frame(&[("mcts-cem-big", 0, 1, "plan", -10.0), ("cem", 0, 1, "plan", -14.0), ("icem", 0, 1, "plan", -11.0), ("mppi", 0, 1, "plan", -20.0)]);
        let pairs = [("icem", "cem"), ("mcts-cem-big", "icem"), ("mppi", "cem")].map(|(a, b)| (a.to_string(), b.to_string()));
        let found: Vec<(String, String, f64)> = paired_curves(&f, &pairs).unwrap().into_iter().map(|c| (c.a, c.b, c.intervals[0].mean)).collect();
        let own = |a: &str, b: &str, d: f64| (a.to_string(), b.to_string(), d);
        assert_eq!(found, vec![own("icem", "cem", 3.0), own("mcts-cem-big", "icem", 1.0), own("mppi", "cem", -6.0)]);
    }
}
