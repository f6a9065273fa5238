//! One SVG per environment and quantity: a per-episode column's mean line and ±1 std band per
//! planner across seeds (the paper's Figs. 5, 7, 9, 11).
//!
//! Drawn to be printed: one colour per planner and one marker shape per planner (so curves that
//! coincide, as CEM and MCTS-CEM do on Pendulum, stay visible, their markers dodged sideways), a
//! dash per sweep variant, the seed episodes — the same data for every planner — drawn once in
//! grey, the legend beside the plot, no minor grid, tick labels with the decimals the range
//! needs, and notes under the plot (budget, code, planners missing or short of seeds).

use anyhow::anyhow;
use plotters::coord::types::RangedCoordf64;
use plotters::coord::{CoordTranslate, Shift};
use plotters::prelude::*;
use std::path::Path;

use super::text::{draw_notes, draw_wrapped, notes_height, wrap, Sizes};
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
const GREY: RGBColor = RGBColor(120, 120, 120);

/// A planner label's base planner (before a sweep suffix `__key-value`) and its variant.
pub fn split_label(label: &str) -> (&str, &str) {
    label.split_once("__").unwrap_or((label, ""))
}

/// The paper's planners keep their colours (cem blue, mcts-random orange, mcts-cem green), also
/// as another run's comparator (`mcts-cem (pendulum)`).
fn fixed_colour(planner: &str) -> Option<usize> {
    match planner.split(' ').next().unwrap_or(planner) {
        "cem" => Some(0),
        "mcts-random" => Some(1),
        "mcts-cem" => Some(2),
        _ => None,
    }
}

/// Marker shapes, one per base planner.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Marker {
    Circle,
    Triangle,
    Square,
    Diamond,
    Cross,
}

const MARKERS: [Marker; 5] = [Marker::Circle, Marker::Triangle, Marker::Square, Marker::Diamond, Marker::Cross];

/// How one curve is drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Style {
    pub colour: RGBColor,
    pub marker: Marker,
    /// 0: solid; 1, 2, …: the dash patterns of [`dash_pattern`].
    pub dash: usize,
}

/// The dash of pattern `dash` (0 solid): (dash, gap) in px, each pattern told apart from the
/// others at a glance and when printed in grey, with gaps that show beside a legend's marker.
pub fn dash_pattern(dash: usize) -> Option<(i32, i32)> {
    const PATTERNS: [(i32, i32); 6] = [(10, 5), (5, 4), (2, 3), (12, 3), (3, 7), (8, 8)];
    dash.checked_sub(1).map(|d| PATTERNS[d % PATTERNS.len()])
}

/// One style per curve: colour and marker per base planner (the paper's planners keep their
/// colours), dash per sweep variant in order of appearance.
pub fn styles(curves: &[&Curve]) -> Vec<Style> {
    label_styles(&curves.iter().map(|c| c.planner.as_str()).collect::<Vec<_>>())
}

/// [`styles`] of planner labels: what every figure that tells planners apart uses. Planners are
/// told apart three ways — colour, marker and dash — so that a figure reads in grey and under
/// colour-vision loss: the paper's planners keep their colours (cem blue, mcts-random orange,
/// mcts-cem green), each base planner has its marker, and its dash by its place among the bases.
/// A base swept over several variants gives each variant a colour and a dash of its own, the
/// first (the reference, when the labels come in the manifest's order) the base's colour, solid.
pub fn label_styles(labels: &[&str]) -> Vec<Style> {
    let mut bases: Vec<&str> = Vec::new();
    let mut variants: Vec<(&str, Vec<&str>)> = Vec::new();
    for label in labels {
        let (base, variant) = split_label(label);
        if !bases.contains(&base) {
            bases.push(base);
            variants.push((base, Vec::new()));
        }
        let list = &mut variants.iter_mut().find(|(b, _)| *b == base).expect("pushed above").1;
        if !list.contains(&variant) {
            list.push(variant);
        }
    }
    let mut used: Vec<usize> = bases.iter().filter_map(|b| fixed_colour(b)).collect();
    let mut next = 0;
    let mut fresh = || {
        while used.contains(&(next % PALETTE.len())) && used.len() < PALETTE.len() {
            next += 1;
        }
        let i = next % PALETTE.len();
        used.push(i);
        next += 1;
        i
    };
    // A colour per (base, variant): the base's for its first variant, a fresh one for the others.
    let mut colour_of: Vec<Vec<usize>> = Vec::new();
    for (base, list) in &variants {
        let first = fixed_colour(base).unwrap_or_else(&mut fresh);
        let mut colours = vec![first];
        colours.extend((1..list.len()).map(|_| fresh()));
        colour_of.push(colours);
    }
    labels
        .iter()
        .map(|label| {
            let (base, variant) = split_label(label);
            let b = bases.iter().position(|x| *x == base).expect("collected above");
            let v = variants[b].1.iter().position(|x| *x == variant).expect("collected above");
            let dash = if variants[b].1.len() > 1 { v } else { b };
            Style { colour: PALETTE[colour_of[b][v]], marker: MARKERS[b % MARKERS.len()], dash }
        })
        .collect()
}

/// One legend entry on `legend` (`width` px wide) whose first line is centred at `y`: `style`'s
/// line sample and marker, `label` wrapped beside them, and `sub` beneath it in grey; the y of
/// the next entry.
pub fn legend_entry<DB: DrawingBackend>(
    legend: &DrawingArea<DB, Shift>,
    style: &Style,
    y: i32,
    (label, sub): (&str, Option<&str>),
    width: u32,
    sizes: Sizes,
) -> Result<i32, DrawingAreaErrorKind<DB::ErrorType>> {
    for segment in legend_sample(style, (6, 46), y) {
        legend.draw(&PathElement::new(segment, style.colour.stroke_width(2)))?;
    }
    draw_marker(legend, style.marker, (25, y), style.colour)?;
    let top = y - sizes.line() / 2;
    let after = draw_wrapped(legend, label, (52, top), width.saturating_sub(58), sizes.body, ("sans-serif", sizes.body))?;
    let after = match sub {
        Some(sub) => {
            draw_wrapped(legend, sub, (52, after), width.saturating_sub(58), sizes.body, ("sans-serif", sizes.body).into_font().color(&RGBColor(80, 80, 80)))?
        }
        None => after,
    };
    Ok(after + sizes.line() / 2 + 8)
}

/// Where values beyond a figure's range are written at its edge: one label per edge within
/// `spacing` episodes, so the labels of neighbouring episodes and planners never pile up.
pub struct EdgeLabels {
    taken: Vec<(bool, f64)>,
    spacing: f64,
}

impl EdgeLabels {
    /// Labels about 60 px wide on a plot `plot_px` wide showing `episodes` episodes.
    pub fn new(episodes: f64, plot_px: f64) -> Self {
        EdgeLabels { taken: Vec::new(), spacing: (episodes * 60.0 / plot_px).max(1.0) }
    }

    /// Whether a label at episode `x` on the top (`true`) or bottom edge is free; claims it if so.
    pub fn claim(&mut self, top: bool, x: f64) -> bool {
        let free = self.taken.iter().all(|&(t, at)| t != top || (at - x).abs() >= self.spacing);
        if free {
            self.taken.push((top, x));
        }
        free
    }
}

/// A legend's line sample from x = `from` to `to` at height `y`, in `style`'s dash.
pub fn legend_sample(style: &Style, (from, to): (i32, i32), y: i32) -> Vec<Vec<(i32, i32)>> {
    match dash_pattern(style.dash) {
        None => vec![vec![(from, y), (to, y)]],
        Some((on, off)) => (from..to).step_by((on + off) as usize).map(|x| vec![(x, y), ((x + on).min(to), y)]).collect(),
    }
}

/// The chart every figure of this module family draws on: f64 by f64.
pub type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// The chart of a per-episode figure on `plot`: `caption` above, episodes `x` (whole numbers
/// labelled) by `y`, a light grid, ticks with the decimals the range needs, the axes described by
/// `desc` (x, y), in `sizes` (the figure's: at least 8 pt when it is printed 6.5 in wide).
pub fn episode_chart<'a, DB: DrawingBackend>(
    plot: &'a DrawingArea<DB, Shift>,
    caption: &str,
    (x_lo, x_hi): (i64, i64),
    (lo, hi): (f64, f64),
    desc: (&str, &str),
    sizes: Sizes,
) -> Result<Chart<'a, DB>, DrawingAreaErrorKind<DB::ErrorType>> {
    let digits = decimals((hi - lo) / 8.0);
    // The caption left-aligned above the chart, wrapped to its width (a budget note makes it long).
    let lines = if caption.is_empty() { Vec::new() } else { wrap(caption, plot.dim_in_pixel().0.saturating_sub(32), sizes.title) };
    let line = (sizes.title as f64 * 1.1).ceil() as i32;
    for (j, l) in lines.iter().enumerate() {
        plot.draw(&Text::new(l.clone(), (16, 8 + line * j as i32), ("sans-serif", sizes.title)))?;
    }
    let mut chart = ChartBuilder::on(plot)
        .margin(16)
        .margin_top(16 + line * lines.len() as i32)
        .x_label_area_size(2 * sizes.body + 12)
        .y_label_area_size(4 * sizes.body)
        .build_cartesian_2d(x_lo as f64 - 0.5..x_hi as f64 + 0.5, lo..hi)?;
    chart
        .configure_mesh()
        .light_line_style(TRANSPARENT)
        .bold_line_style(RGBColor(225, 225, 225))
        .x_desc(desc.0)
        .x_labels(((x_hi - x_lo + 1) as usize).min(12))
        .x_label_formatter(&|x| if x.fract() == 0.0 { format!("{x:.0}") } else { String::new() })
        .y_labels(8)
        .y_label_formatter(&|y| format!("{y:.digits$}"))
        .y_desc(desc.1)
        .label_style(("sans-serif", sizes.body))
        .axis_desc_style(("sans-serif", sizes.body))
        .draw()?;
    Ok(chart)
}

/// Draw `points` as `style`'s line, in its dash.
pub fn draw_line<DB: DrawingBackend>(chart: &mut Chart<'_, DB>, points: Vec<(f64, f64)>, style: &Style) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let line = style.colour.stroke_width(2);
    match dash_pattern(style.dash) {
        None => chart.draw_series(LineSeries::new(points, line)).map(|_| ()),
        Some((on, off)) => chart.draw_series(DashedLineSeries::new(points, on as u32, off as u32, line)).map(|_| ()),
    }
}

/// The ±1 std band of curve `c` over its entries `rows` (NaN std: no width), as a polygon, kept
/// within the lowest and highest seed's value of each episode.
fn band(c: &Curve, rows: &[usize]) -> Vec<(f64, f64)> {
    let std = |i: usize| if c.std[i].is_finite() { c.std[i] } else { 0.0 };
    let high = |i: usize| (c.mean[i] + std(i)).min(c.max.get(i).copied().filter(|m| m.is_finite()).unwrap_or(f64::INFINITY));
    let low = |i: usize| (c.mean[i] - std(i)).max(c.min.get(i).copied().filter(|m| m.is_finite()).unwrap_or(f64::NEG_INFINITY));
    rows.iter().map(|&i| (c.episodes[i] as f64, high(i))).chain(rows.iter().rev().map(|&i| (c.episodes[i] as f64, low(i)))).collect()
}

/// The y-range of a figure: set by the *planned* episodes (random seed episodes never set it)
/// and robust to one wild episode — from the 5th to the 95th percentile of the planned means
/// and their ±1 std band ends, widened to every mean of the last fifth of the planned episodes
/// (where the claims are judged, so the window is always in view).
fn y_range(curves: &[&Curve]) -> (f64, f64) {
    let mut ends = Vec::new();
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for c in curves {
        let planned: Vec<usize> = (0..c.episodes.len()).filter(|&i| !c.seed_phase[i] && c.mean[i].is_finite()).collect();
        for &i in &planned {
            let s = if c.std[i].is_finite() { c.std[i] } else { 0.0 };
            let (min, max) = (c.min.get(i).copied().unwrap_or(f64::NEG_INFINITY), c.max.get(i).copied().unwrap_or(f64::INFINITY));
            ends.extend([(c.mean[i] - s).max(min), c.mean[i], (c.mean[i] + s).min(max)]);
        }
        for &i in &planned[planned.len() - planned.len().div_ceil(5)..] {
            (lo, hi) = (lo.min(c.mean[i]), hi.max(c.mean[i]));
        }
    }
    if ends.is_empty() {
        // No planned episode: whatever there is.
        ends = curves.iter().flat_map(|c| c.mean.iter().copied()).filter(|v| v.is_finite()).collect();
    }
    if ends.is_empty() {
        return (0.0, 1.0);
    }
    ends.sort_by(f64::total_cmp);
    let at = |q: f64| ends[((ends.len() - 1) as f64 * q).round() as usize];
    (at(0.05).min(lo), at(0.95).max(hi))
}

/// What a figure plots: its title's quantity and its y-axis label.
pub struct Quantity {
    pub title: String,
    pub axis: String,
}

impl Quantity {
    pub fn new(title: &str, axis: &str) -> Self {
        Self { title: title.into(), axis: axis.into() }
    }
    pub fn ret() -> Self {
        Self::new("return per episode", "return (mean ± std across seeds)")
    }
    pub fn running_max() -> Self {
        Self::new("best return so far (planned episodes)", "running max of the return (mean ± std across seeds)")
    }
}

/// Decimals for tick labels `step` apart: none for steps of 1 or more, else enough to tell
/// neighbouring ticks apart.
pub fn decimals(step: f64) -> usize {
    if !(step.is_finite() && step > 0.0) || step >= 1.0 {
        0
    } else {
        ((-step.log10()).ceil() as usize).min(6)
    }
}

/// A figure: its title, what it plots, its curves and the notes printed under it.
pub struct Figure<'a> {
    pub env: &'a str,
    pub quantity: Quantity,
    pub curves: &'a [&'a Curve],
    pub notes: Vec<String>,
    /// Every seed's planned episodes (planner label, points), drawn thin under the planners'
    /// means so the spread behind a band shows; empty to draw none.
    pub seed_lines: &'a [super::curves::SeedLine],
    /// Labels the legend names "(reference)": the first variant of a sweep.
    pub references: &'a [String],
    /// Whether to draw, beneath the legend, the claims' window zoomed (the return figure).
    pub zoom: bool,
}

const WIDTH: u32 = 1040;
const LEGEND: u32 = 300;

/// Draw `marker` centred at `at`, in a chart's coordinates or a legend's pixels alike.
pub fn draw_marker<DB: DrawingBackend, CT: CoordTranslate>(
    area: &DrawingArea<DB, CT>,
    marker: Marker,
    at: CT::From,
    colour: RGBColor,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let (fill, at) = (colour.filled(), EmptyElement::at(at));
    match marker {
        Marker::Circle => area.draw(&(at + Circle::new((0, 0), 4, fill))),
        Marker::Triangle => area.draw(&(at + TriangleMarker::new((0, 0), 5, fill))),
        Marker::Square => area.draw(&(at + Rectangle::new([(-4, -4), (4, 4)], fill))),
        Marker::Diamond => area.draw(&(at + Polygon::new(vec![(0, -5), (5, 0), (0, 5), (-5, 0)], fill))),
        Marker::Cross => area.draw(&(at + Cross::new((0, 0), 4, colour.stroke_width(2)))),
    }
}

impl Figure<'_> {
    /// The claims' window (`success::window`: the last 20% of the planned episodes, Sparse
    /// Mountain Car's late half) on its own axis in `area`: each planner's mean and band there,
    /// the y-range fitted to them, so the gap a verdict rests on is visible however wide the
    /// main plot's range.
    fn zoomed_window<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        styles: &[Style],
        sizes: Sizes,
    ) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
        let Some(first) = self.curves.first() else { return Ok(()) };
        let planned: Vec<i64> = first.episodes.iter().zip(&first.seed_phase).filter(|(_, &s)| !s).map(|(&e, _)| e).collect();
        let Some((from, to, what)) = super::success::window(self.env, &planned) else { return Ok(()) };
        let rows = |c: &Curve| -> Vec<usize> {
            (0..c.episodes.len()).filter(|&i| !c.seed_phase[i] && (from..=to).contains(&c.episodes[i]) && c.mean[i].is_finite()).collect()
        };
        let values: Vec<f64> =
            self.curves.iter().flat_map(|c| band(c, &rows(c)).into_iter().map(|(_, y)| y).chain(rows(c).into_iter().map(|i| c.mean[i]))).collect();
        let (lo, hi) = values.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &v| (l.min(v), h.max(v)));
        if !lo.is_finite() {
            return Ok(());
        }
        let pad = 0.06 * (hi - lo).max(1e-6);
        let digits = decimals((hi - lo) / 4.0);
        let mut chart = ChartBuilder::on(area)
            .caption(format!("zoom: {}", what.trim_start_matches("claims' window: ")), ("sans-serif", sizes.body))
            .margin(8)
            .x_label_area_size(sizes.body + 10)
            .y_label_area_size(3 * sizes.body)
            .build_cartesian_2d(from as f64 - 0.5..to as f64 + 0.5, lo - pad..hi + pad)?;
        chart
            .configure_mesh()
            .light_line_style(TRANSPARENT)
            .label_style(("sans-serif", sizes.body))
            .x_labels((to - from + 1).min(4) as usize)
            .x_label_formatter(&|x| if (x - x.round()).abs() < 1e-9 { format!("{x:.0}") } else { String::new() })
            .y_labels(4)
            .y_label_formatter(&|y| format!("{y:.digits$}"))
            .draw()?;
        let n = self.curves.len() as f64;
        for (k, (c, style)) in self.curves.iter().zip(styles).enumerate() {
            let rows = rows(c);
            chart.draw_series(std::iter::once(Polygon::new(band(c, &rows), style.colour.mix(0.10).filled())))?;
            let points: Vec<(f64, f64)> = rows.iter().map(|&i| (c.episodes[i] as f64, c.mean[i])).collect();
            draw_line(&mut chart, points.clone(), style)?;
            let dodge = if n > 1.0 { 0.24 * (k as f64 / (n - 1.0) - 0.5) } else { 0.0 };
            for (x, y) in points {
                draw_marker(chart.plotting_area(), style.marker, (x + dodge, y), style.colour)?;
            }
        }
        Ok(())
    }

    pub fn write(&self, path: &Path) -> anyhow::Result<()> {
        let plot_err = |e: &dyn std::fmt::Display| anyhow!("drawing {}: {e}", path.display());
        let curves = self.curves;
        let finite = |v: f64| v.is_finite();
        let (x_lo, x_hi) = curves.iter().flat_map(|c| c.episodes.iter().copied()).fold((i64::MAX, i64::MIN), |(a, b), e| (a.min(e), b.max(e)));
        let (x_lo, x_hi) = if x_lo > x_hi { (0, 1) } else { (x_lo, x_hi) };
        let (lo, hi) = y_range(curves);
        let pad = ((hi - lo) * 0.05).max(1e-6);
        let (lo, hi) = (lo - pad, hi + pad);
        // What lies beyond the range is drawn at its edge (a mean's value printed there).
        let clamp = |y: f64| y.clamp(lo, hi);

        let sizes = Sizes::for_width(WIDTH);
        let note_height = notes_height(&self.notes, WIDTH, sizes);
        let root = SVGBackend::new(path, (WIDTH, 560 + note_height)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| plot_err(&e))?;
        let (body, notes) = root.split_vertically(560);
        let (plot, legend) = body.split_horizontally(WIDTH - LEGEND);
        let caption = format!("{}: {}", self.env, self.quantity.title);
        let mut chart = episode_chart(&plot, &caption, (x_lo, x_hi), (lo, hi), ("episode", &self.quantity.axis), sizes).map_err(|e| plot_err(&e))?;

        // Seed episodes act uniformly at random on the same data for every planner: one grey
        // ground, one grey curve (the first curve's), and the planners from their first planned
        // episode on.
        let mut seed_shown = false;
        let seed_end = curves.first().and_then(|c| c.episodes.iter().zip(&c.seed_phase).filter(|(_, &s)| s).map(|(&e, _)| e).max());
        if let (Some(last_seed), Some(first)) = (seed_end, curves.first()) {
            chart
                .draw_series(std::iter::once(Rectangle::new([(x_lo as f64 - 0.5, lo), (last_seed as f64 + 0.5, hi)], GREY.mix(0.08).filled())))
                .map_err(|e| plot_err(&e))?;
            let seeds: Vec<usize> = (0..first.episodes.len()).filter(|&i| first.seed_phase[i] && finite(first.mean[i])).collect();
            let seed_band: Vec<(f64, f64)> = band(first, &seeds).into_iter().map(|(x, y)| (x, clamp(y))).collect();
            chart.draw_series(std::iter::once(Polygon::new(seed_band, GREY.mix(0.15).filled()))).map_err(|e| plot_err(&e))?;
            let seed_points: Vec<(f64, f64)> = seeds.iter().map(|&i| (first.episodes[i] as f64, clamp(first.mean[i]))).collect();
            seed_shown = !seed_points.is_empty();
            chart.draw_series(LineSeries::new(seed_points.clone(), GREY.stroke_width(2))).map_err(|e| plot_err(&e))?;
            chart.draw_series(seed_points.iter().map(|&p| Circle::new(p, 3, GREY.filled()))).map_err(|e| plot_err(&e))?;
            // Random seed episodes far below (or above) the planners': their mean, written once.
            if let Some(&i) = seeds.iter().find(|&&i| clamp(first.mean[i]) != first.mean[i]) {
                let y = if first.mean[i] > hi { hi - pad * 0.8 } else { lo + pad * 1.2 };
                let label =
                    Text::new(format!("seed episodes: mean {:.0}", first.mean[i]), (x_lo as f64 - 0.3, y), ("sans-serif", sizes.body).into_font().color(&GREY));
                chart.draw_series(std::iter::once(label)).map_err(|e| plot_err(&e))?;
            }
        }
        let styles = styles(curves);
        for (planner, points) in self.seed_lines {
            if let Some(style) = curves.iter().position(|c| &c.planner == planner).map(|k| styles[k]) {
                let points: Vec<(f64, f64)> = points.iter().map(|&(x, y)| (x, clamp(y))).collect();
                chart.draw_series(LineSeries::new(points, style.colour.mix(0.35).stroke_width(1))).map_err(|e| plot_err(&e))?;
            }
        }
        let n = curves.len() as f64;
        let mut edge_labels = EdgeLabels::new((x_hi - x_lo + 1) as f64, (WIDTH - LEGEND - 4 * sizes.body - 32) as f64);
        for (k, (c, style)) in curves.iter().zip(&styles).enumerate() {
            let planned: Vec<usize> = (0..c.episodes.len()).filter(|&i| !c.seed_phase[i] && finite(c.mean[i])).collect();
            let col = style.colour;
            let planned_band: Vec<(f64, f64)> = band(c, &planned).into_iter().map(|(x, y)| (x, clamp(y))).collect();
            chart.draw_series(std::iter::once(Polygon::new(planned_band, col.mix(0.10).filled()))).map_err(|e| plot_err(&e))?;
            let points: Vec<(f64, f64)> = planned.iter().map(|&i| (c.episodes[i] as f64, clamp(c.mean[i]))).collect();
            for &i in planned.iter().filter(|&&i| clamp(c.mean[i]) != c.mean[i]) {
                if !edge_labels.claim(c.mean[i] > hi, c.episodes[i] as f64) {
                    continue;
                }
                let y = if c.mean[i] > hi { hi - pad * 0.8 } else { lo + pad * 1.4 };
                let label = Text::new(format!("{:.0}", c.mean[i]), (c.episodes[i] as f64 + 0.15, y), ("sans-serif", sizes.body).into_font().color(&col));
                chart.draw_series(std::iter::once(label)).map_err(|e| plot_err(&e))?;
            }
            draw_line(&mut chart, points.clone(), style).map_err(|e| plot_err(&e))?;
            // Markers dodged sideways, so that coinciding curves show every planner.
            let dodge = if n > 1.0 { 0.24 * (k as f64 / (n - 1.0) - 0.5) } else { 0.0 };
            let dodged: Vec<(f64, f64)> = points.iter().map(|&(x, y)| (x + dodge, y)).collect();
            for p in dodged {
                draw_marker(chart.plotting_area(), style.marker, p, col).map_err(|e| plot_err(&e))?;
            }
        }

        // The legend, beside the plot: each planner's label, and beneath it the seeds (and
        // the reference); a sweep's labels are long, so they wrap.
        let mut y = 50;
        if seed_shown {
            legend.draw(&PathElement::new(vec![(10, y), (40, y)], GREY.stroke_width(2))).map_err(|e| plot_err(&e))?;
            y = draw_wrapped(&legend, "seed episodes (random)", (52, y - sizes.line() / 2), LEGEND - 58, sizes.body, ("sans-serif", sizes.body))
                .map_err(|e| plot_err(&e))?
                + sizes.line() / 2
                + 8;
        }
        for (c, style) in curves.iter().zip(&styles) {
            let seeds = c.seeds.iter().max().copied().unwrap_or(0);
            let role = if self.references.contains(&c.planner) { "reference, " } else { "" };
            let sub = format!("({role}n = {seeds})");
            y = legend_entry(&legend, style, y, (&c.planner, Some(&sub)), LEGEND, sizes).map_err(|e| plot_err(&e))?;
        }
        // The zoom beneath the legend, where at least 240 px are left.
        let room = 560 - y - 10;
        if self.zoom && room >= 240 {
            self.zoomed_window(&legend.split_vertically(560 - room.min(300)).1, &styles, sizes).map_err(|e| plot_err(&e))?;
        }
        draw_notes(&notes, &self.notes, WIDTH, sizes).map_err(|e| plot_err(&e))?;
        root.present().map_err(|e| plot_err(&e))?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn planners_differ_in_colour_marker_and_dash_and_so_does_each_sweep_variant() {
        let labels = ["cem", "mcts-random", "mcts-cem", "random"];
        let s = label_styles(&labels);
        assert_eq!(s.iter().map(|x| x.colour).collect::<Vec<_>>()[..3], [PALETTE[0], PALETTE[1], PALETTE[2]], "the paper's planners keep their colours");
        for i in 0..s.len() {
            for j in 0..i {
                let (a, b) = (s[i], s[j]);
                assert!(a.colour != b.colour && a.marker != b.marker && a.dash != b.dash, "{} and {}: {a:?} {b:?}", labels[i], labels[j]);
            }
        }
        // A sweep: the first variant (the reference, in the manifest's order) in the base's
        // colour and solid; every other its own colour and dash; one marker for the planner.
        let swept = ["mcts-cem__c-1", "mcts-cem__c-0.1", "mcts-cem__c-10", "cem"];
        let v = label_styles(&swept);
        assert_eq!((v[0].colour, v[0].dash), (PALETTE[2], 0));
        assert_eq!((v[1].marker, v[2].marker), (v[0].marker, v[0].marker));
        for i in 0..3 {
            for j in 0..i {
                assert!(v[i].colour != v[j].colour && v[i].dash != v[j].dash, "{} and {}", swept[i], swept[j]);
            }
        }
        assert_eq!(v[3].colour, PALETTE[0]);
        assert!(dash_pattern(0).is_none() && (1..=6).map(dash_pattern).collect::<std::collections::HashSet<_>>().len() == 6);
    }

    #[test]
    fn a_band_stays_within_what_the_seeds_reached_and_the_range_ignores_seed_episodes() {
        // A Pendulum-like curve: returns ≤ 0, std wide enough to cross 0 at episode 2.
        let c = Curve {
            env: "pendulum".into(),
            planner: "cem".into(),
            episodes: vec![0, 1, 2],
            mean: vec![-1300.0, -200.0, -10.0],
            std: vec![100.0, 50.0, 30.0],
            min: vec![-1400.0, -260.0, -50.0],
            max: vec![-1200.0, -170.0, -2.0],
            seeds: vec![5, 5, 5],
            seed_phase: vec![true, false, false],
        };
        let b = band(&c, &[1, 2]);
        assert_eq!(b, [(1.0, -170.0), (2.0, -2.0), (2.0, -40.0), (1.0, -250.0)], "mean ± std, inside [min, max]");
        let (lo, hi) = y_range(&[&c]);
        assert!(lo > -1000.0 && hi <= -2.0, "planned episodes set the range, never above the highest seed: {lo} {hi}");
    }

    #[test]
    fn tick_labels_have_the_decimals_their_step_needs() {
        assert_eq!(decimals(50.0), 0);
        assert_eq!(decimals(1.0), 0);
        assert_eq!(decimals(0.1), 1);
        assert_eq!(decimals(0.125), 1);
        assert_eq!(decimals(0.03), 2);
    }
}
