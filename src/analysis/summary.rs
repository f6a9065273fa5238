//! The summary of a results set in three forms: `summary.md` (tables, the method, the paper's
//! claims tested), `summary.csv` (the same figures, one row each) and `summary.svg` (the main
//! table rendered, for a paper to include).

use std::fmt::Write;
use std::path::{Path, PathBuf};

use plotters::prelude::*;

use super::ablation::{Group, VariantComparison};
use super::claims::{claims_markdown, TestedClaim};
use super::metrics::{Comparison, PlannerRow, COMPUTE};
use super::provenance::TrialRecord;
use super::success::SuccessRow;
use super::text::{draw_notes, draw_wrapped, min_size, monospace_char_width, notes_height, wrap, Sizes};

/// Distinct values, in first-seen order, joined.
fn distinct(values: impl Iterator<Item = String>) -> String {
    let mut seen: Vec<String> = Vec::new();
    for v in values {
        if !seen.contains(&v) {
            seen.push(v);
        }
    }
    seen.join(", ")
}

fn ci(low: f64, high: f64) -> String {
    ci_to(low, high, 2)
}

/// [`ci`] with `d` decimals.
fn ci_to(low: f64, high: f64, d: usize) -> String {
    if low.is_nan() {
        "–".into()
    } else {
        format!("[{low:.d$}, {high:.d$}]")
    }
}

/// `mean ± std` with `d` decimals (the mean alone where there is no std).
fn pm(mean: f64, std: f64, d: usize) -> String {
    if std.is_nan() {
        format!("{mean:.d$}")
    } else {
        format!("{mean:.d$} ± {std:.d$}")
    }
}

/// The "Produced by" line: manifest, budget, seeds and code of the trials.
pub fn produced_by(provenance: &[TrialRecord]) -> String {
    // "1 seed episode", "5 seed episodes", "5, 10 planned episodes".
    let episodes = |counts: String, what: &str| format!("{counts} {what} episode{}", if counts == "1" { "" } else { "s" });
    format!(
        "Produced by {} trial(s) of `{}`: {} per trial after {}, seeds {}; code {}.",
        provenance.len(),
        distinct(provenance.iter().map(|p| p.manifest_file.clone())),
        episodes(distinct(provenance.iter().map(|p| p.config.planned_episodes.to_string())), "planned"),
        episodes(distinct(provenance.iter().map(|p| p.config.seed_episodes.to_string())), "seed"),
        distinct(provenance.iter().map(|p| p.config.seed.to_string())),
        distinct(provenance.iter().map(|p| format!("{}{}", &p.git.commit[..p.git.commit.len().min(12)], if p.git.dirty { " (dirty)" } else { "" }))),
    )
}

/// The budget and code of the trials in one line, for a figure's notes.
pub fn budget_line(provenance: &[TrialRecord]) -> String {
    format!(
        "{}: {} seed + {} planned episodes per trial; code {}.",
        distinct(provenance.iter().map(|p| p.manifest_file.clone())),
        distinct(provenance.iter().map(|p| p.config.seed_episodes.to_string())),
        distinct(provenance.iter().map(|p| p.config.planned_episodes.to_string())),
        distinct(provenance.iter().map(|p| p.git.commit[..p.git.commit.len().min(12)].to_string())),
    )
}

/// The main table: one row per (env, planner), each metric as mean ± std and its interval.
fn main_table(rows: &[PlannerRow]) -> (Vec<String>, Vec<Vec<String>>) {
    let mut header = vec!["env".to_string(), "planner".into(), "seeds".into()];
    // The metrics of one (env, planner), in order: every planner has the same.
    let metrics: Vec<&str> = rows.iter().take_while(|r| rows.first().is_some_and(|f| (&f.env, &f.planner) == (&r.env, &r.planner))).map(|r| r.metric).collect();
    for m in &metrics {
        header.push((*m).to_string());
        header.push("95% CI".into());
    }
    let mut table = Vec::new();
    for chunk in rows.chunks(metrics.len().max(1)) {
        let mut line = vec![chunk[0].env.clone(), chunk[0].planner.clone(), chunk[0].interval.n.to_string()];
        for r in chunk {
            // Returns to two decimals; model evaluations are counts, whole numbers.
            let d = if r.metric == COMPUTE { 0 } else { 2 };
            line.push(pm(r.interval.mean, r.interval.std, d));
            line.push(ci_to(r.interval.low, r.interval.high, d));
        }
        table.push(line);
    }
    (header, table)
}

/// Characters between a table's columns in `summary.svg`.
const GAP: usize = 2;
/// How many ways `summary.svg` has to lay out a row; see [`row_lines`].
const ROW_SHAPES: usize = 3;

/// The lines of one row of metric `m`'s block (columns of [`main_table`]), each with its indent
/// in characters: all on one line (`shape` 0); its identity (env, planner, seeds) over the metric
/// and its interval (1); or env and seeds, the planner, then the metric (2), for long sweep labels.
fn row_lines(shape: usize, m: usize) -> Vec<(usize, Vec<usize>)> {
    const INDENT: usize = 4;
    match shape {
        0 => vec![(0, vec![0, 1, 2, m, m + 1])],
        1 => vec![(0, vec![0, 1, 2]), (INDENT, vec![m, m + 1])],
        _ => vec![(0, vec![0, 2]), (INDENT, vec![1]), (INDENT, vec![m, m + 1])],
    }
}

/// How `summary.svg` draws a table whose columns are `widths` characters wide: the row shape (see
/// [`row_lines`]), the figure's width (px) and its font size. The fewest lines a row that fit at
/// 8 pt; a planner label too long for any (over about 90 characters) runs past the edge.
fn table_layout(widths: &[usize]) -> (usize, u32, u32) {
    let span = |line: &(usize, Vec<usize>)| line.0 + line.1.iter().map(|&c| widths[c] + GAP).sum::<usize>();
    let chars = |shape| (3..widths.len()).step_by(2).flat_map(|m| row_lines(shape, m)).map(|l| span(&l)).max().unwrap_or(40);
    let fitted = (0..ROW_SHAPES).find_map(|shape| fit_width(chars(shape)).map(|(width, size)| (shape, width, size)));
    fitted.unwrap_or((ROW_SHAPES - 1, 1000, min_size(1000)))
}

/// The width (px) and nominal font size at which `chars` monospace characters, with a 24 px
/// margin each side, fit a figure whose text prints at 8 pt: the width fixes the size, the size
/// the width the line needs, so widen until both hold. None where no width does (a line of more
/// than about 95 characters: at 8 pt a 6.5 in page holds no more).
fn fit_width(chars: usize) -> Option<(u32, u32)> {
    // Near 95 characters the widths converge slowly; past it they grow without end.
    let mut width = 1000u32;
    while width <= 20_000 {
        let size = min_size(width);
        let need = (chars as f64 * monospace_char_width(size)).ceil() as u32 + 48;
        if need <= width {
            return Some((width, size));
        }
        width = need;
    }
    None
}

fn markdown_table(out: &mut String, header: &[String], rows: &[Vec<String>]) {
    writeln!(out, "| {} |", header.join(" | ")).unwrap();
    writeln!(out, "|{}|", header.iter().enumerate().map(|(i, _)| if i < 2 { "---" } else { "---:" }).collect::<Vec<_>>().join("|")).unwrap();
    for r in rows {
        writeln!(out, "| {} |", r.join(" | ")).unwrap();
    }
}

pub struct Summary<'a> {
    pub manifest: &'a str,
    /// The paper's claims tested here (a manifest of `experiments/paper/` or
    /// `experiments/paper-2core/`; none elsewhere).
    pub claims: &'a [TestedClaim],
    /// The seeds the manifest asks for (where known): a claim test pairing fewer is not judged yet.
    pub expected_seeds: Option<usize>,
    /// Sweep variants against their reference (manifests with `[[sweeps]]`).
    pub groups: &'a [Group],
    pub ablations: &'a [VariantComparison],
    pub rows: &'a [PlannerRow],
    pub comparisons: &'a [Comparison],
    /// A baselines manifest's: its comparisons set planners beyond the paper side by side.
    pub beyond_the_paper: bool,
    /// Why there are no comparisons although two planners or more ran (the manifest that names
    /// the pairs did not load), said where the table would be.
    pub no_pairs: Option<String>,
    pub success: &'a [SuccessRow],
    pub incomplete: &'a [(PathBuf, String)],
    pub provenance: &'a [TrialRecord],
}

impl Summary<'_> {
    pub fn markdown(&self) -> String {
        let mut out = String::new();
        writeln!(out, "# {}: returns per environment and planner\n", self.manifest).unwrap();
        writeln!(out, "{}\n", produced_by(self.provenance)).unwrap();
        // The seed counts the rows have, said as they are (never a count the data do not have).
        let mut counts: Vec<usize> = self.rows.iter().map(|r| r.interval.n).collect();
        counts.sort();
        counts.dedup();
        let seeds = match counts.as_slice() {
            [] => String::new(),
            [n] => format!("; with {n} seed{} a planner it is wide", if *n == 1 { "" } else { "s" }),
            [lo, .., hi] => format!("; with {lo} to {hi} seeds a planner it is wide"),
        };
        writeln!(
            out,
            "Per trial, over its *planned* episodes only (seed episodes act at random and count for no planner): the \
             *final* episode's return, the mean return over its *last 20%* of planned episodes, and its *best* planned \
             episode's return; beside them the compute, the *model evaluations per decision* (member-forward \
             evaluations, `model_evals`, each trial's mean over its planned episodes). Per planner: the mean over seeds ± \
             the sample standard deviation (ddof = 1), and the 95% confidence interval of the mean (Student's t, n − 1 \
             degrees of freedom{seeds}).\n"
        )
        .unwrap();
        let (header, table) = main_table(self.rows);
        markdown_table(&mut out, &header, &table);
        if let Some(why) = &self.no_pairs {
            writeln!(out, "\n## Comparisons\n\nNone: {why}").unwrap();
        }
        if !self.comparisons.is_empty() {
            writeln!(
                out,
                "\n## Comparisons\n\nA minus B for each pair the manifest compares (its `compare`, or by default the last planner listed minus each \
                 planner before it; a swept planner at each of its values). Per environment: the paired difference per seed (planners meet the \
                 same initial states and seed-episode data, docs/design.md §5), its mean and 95% t interval. *Pooled*: each \
                 environment's differences divided by that environment's range of the metric (all planners and seeds), \
                 averaged over environments; 95% percentile bootstrap, 10,000 resamples of the seeds within each environment, \
                 fixed seed (as rliable).\n"
            )
            .unwrap();
            if self.beyond_the_paper {
                writeln!(out, "Planners beyond the paper (docs/design.md §9): no claim of the paper is judged on these comparisons.\n").unwrap();
            }
            writeln!(out, "| env | difference | metric | paired seeds | mean | 95% CI |").unwrap();
            writeln!(out, "|---|---|---|---:|---:|---:|").unwrap();
            for c in self.comparisons {
                let i = c.interval;
                writeln!(out, "| {} | {} − {} | {} | {} | {:.3} | {} |", c.env, c.a, c.b, c.metric, i.n, i.mean, ci(i.low, i.high)).unwrap();
            }
        }
        let mut envs: Vec<&str> = self.rows.iter().map(|r| r.env.as_str()).collect();
        envs.dedup();
        if !self.groups.is_empty() {
            writeln!(
                out,
                "\n## Ablation: each variant against the reference\n\nThe reference is each planner's variant with every sweep at its \
                 first value in the manifest. Per seed the variant's figure minus the reference's (same seeds, same initial states), \
                 the mean difference and its 95% t interval. Figures: `ablation-<env>-<planner>.svg` (each variant minus the \
                 reference in last-20% mean return, every seed a dot).\n"
            )
            .unwrap();
            writeln!(out, "| env | variant | reference | metric | paired seeds | mean difference | 95% CI |").unwrap();
            writeln!(out, "|---|---|---|---|---:|---:|---:|").unwrap();
            for c in self.ablations {
                let i = c.interval;
                writeln!(out, "| {} | {} | {} | {} | {} | {:.3} | {} |", c.env, c.variant, c.reference, c.metric, i.n, i.mean, ci(i.low, i.high)).unwrap();
            }
            for g in self.groups.iter().filter(|g| !g.from_manifest) {
                writeln!(
                    out,
                    "\n{} / {}: the manifest was not readable here, so the variants are in label order and the first is the reference.",
                    g.env, g.planner
                )
                .unwrap();
            }
        }
        let claims = claims_markdown(self.claims, self.expected_seeds);
        if !claims.is_empty() {
            writeln!(out, "\n## The paper's claims\n\n{claims}").unwrap();
        }
        if !self.success.is_empty() {
            writeln!(
                out,
                "\n## Sparse Mountain Car: success per episode\n\nSuccess: the car reached the goal (the episode's return includes the +1). \
                           Per planner and episode: the fraction of seeds that succeeded, and the mean raw steps to the goal over those that did.\n"
            )
            .unwrap();
            writeln!(out, "| planner | episode | seeds | success rate | steps to goal |").unwrap();
            writeln!(out, "|---|---:|---:|---:|---:|").unwrap();
            for s in self.success {
                let steps = if s.steps_to_goal.is_nan() { "–".to_string() } else { format!("{:.0}", s.steps_to_goal) };
                writeln!(out, "| {} | {} | {} | {:.2} | {steps} |", s.planner, s.episode, s.seeds, s.success_rate).unwrap();
            }
        }
        if !self.incomplete.is_empty() {
            writeln!(out, "\nLeft out of every figure and table, not complete ({}):\n", self.incomplete.len()).unwrap();
            for (path, state) in self.incomplete {
                writeln!(out, "- `{}`: {state}", path.display()).unwrap();
            }
        }
        out
    }

    /// One row per figure: kind, env, planner (or `a − b`), metric, n, mean, std, CI, method.
    pub fn csv(&self) -> String {
        let mut out = String::from("kind,env,planner,metric,n,mean,std,ci_low,ci_high,method\n");
        for r in self.rows {
            let i = r.interval;
            writeln!(out, "planner,{},{},{},{},{},{},{},{},mean over seeds; 95% t interval", r.env, r.planner, r.metric, i.n, i.mean, i.std, i.low, i.high)
                .unwrap();
        }
        for c in self.ablations {
            let i = c.interval;
            let method = "paired difference per seed against the reference variant; 95% t interval";
            writeln!(out, "variant,{},{} − {},{},{},{},{},{},{},{method}", c.env, c.variant, c.reference, c.metric, i.n, i.mean, i.std, i.low, i.high).unwrap();
        }
        for c in self.comparisons {
            let i = c.interval;
            writeln!(
                out,
                "difference,{},{} − {},{},{},{},{},{},{},{}",
                c.env,
                c.a,
                c.b,
                c.metric,
                i.n,
                i.mean,
                i.std,
                i.low,
                i.high,
                c.method.replace(',', ";")
            )
            .unwrap();
        }
        out
    }

    /// The main table drawn as an SVG (plotters), with the "Produced by" line under it: one block
    /// per metric (env, planner, seeds, the metric, its interval), stacked, so that the table fits
    /// a page's width with its text at 8 pt.
    pub fn write_svg(&self, path: &Path) -> anyhow::Result<()> {
        let (header, table) = main_table(self.rows);
        let widths: Vec<usize> =
            (0..header.len()).map(|c| table.iter().map(|r| r[c].chars().count()).chain([header[c].chars().count()]).max().unwrap_or(1)).collect();
        let metrics: Vec<usize> = (3..header.len()).step_by(2).collect();
        let (shape, width, size) = table_layout(&widths);
        let char_w = monospace_char_width(size);
        let sizes = Sizes::for_width(width);
        let row_h = sizes.line() + 6;
        let note = vec![produced_by(self.provenance)];
        let title = format!("{}: returns per environment and planner (mean ± std over seeds, 95% t CI)", self.manifest);
        let title_lines = wrap(&title, width - 32, size).len() as i32;
        let lines_per_row = row_lines(shape, 3).len() as i32;
        let block_h = (table.len() as i32 + 1) * lines_per_row * row_h + 16;
        let top = title_lines * sizes.line() + 24;
        let height = top + block_h * metrics.len() as i32 + notes_height(&note, width, sizes) as i32;
        let err = |e: &dyn std::fmt::Display| anyhow::anyhow!("drawing {}: {e}", path.display());
        let root = SVGBackend::new(path, (width, height as u32)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| err(&e))?;
        let font = |bold: bool| {
            let f = ("monospace", size).into_font();
            if bold {
                f.style(FontStyle::Bold).color(&BLACK)
            } else {
                f.color(&BLACK)
            }
        };
        draw_wrapped(&root, &title, (16, 12), width - 32, size, ("sans-serif", size).into_font().color(&BLACK)).map_err(|e| err(&e))?;
        for (b, &m) in metrics.iter().enumerate() {
            let y0 = top + b as i32 * block_h;
            for (r, row) in std::iter::once(&header).chain(&table).enumerate() {
                let y = y0 + r as i32 * lines_per_row * row_h;
                if r % 2 == 1 {
                    let bottom = y + lines_per_row * row_h - 3;
                    root.draw(&Rectangle::new([(16, y - 3), (width as i32 - 16, bottom)], RGBColor(240, 240, 240).filled())).map_err(|e| err(&e))?;
                }
                for (l, (indent, columns)) in row_lines(shape, m).into_iter().enumerate() {
                    let mut x = 24.0 + indent as f64 * char_w;
                    for c in columns {
                        root.draw(&Text::new(row[c].clone(), (x as i32, y + l as i32 * row_h), font(r == 0))).map_err(|e| err(&e))?;
                        x += (widths[c] + GAP) as f64 * char_w;
                    }
                }
            }
        }
        let (_, below) = root.split_vertically(top + block_h * metrics.len() as i32);
        draw_notes(&below, &note, width, sizes).map_err(|e| err(&e))?;
        root.present().map_err(|e| err(&e))?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The line of `chars` characters fits the width at the size that width prints at 8 pt.
    fn fits(chars: usize, width: u32, size: u32) -> bool {
        size == min_size(width) && chars as f64 * monospace_char_width(size) + 48.0 <= width as f64
    }

    #[test]
    fn a_fitted_width_holds_its_line_at_8_pt() {
        for chars in [10, 60, 80, 90] {
            let (width, size) = fit_width(chars).unwrap_or_else(|| panic!("{chars} characters fit"));
            assert!(fits(chars, width, size), "{chars} characters in {width} px at {size}");
        }
        // At 8 pt a glyph prints 0.61 · 8 = 4.9 pt wide: 468 pt hold 95 of them, margins aside.
        assert_eq!(fit_width(96), None);
    }

    #[test]
    fn rows_take_more_lines_only_when_one_does_not_fit() {
        // env, planner, seeds, then one metric and its interval.
        let short = [15, 12, 5, 14, 16];
        assert_eq!(table_layout(&short).0, 0);
        // A sweep label as long as smoke's: the identity over the metric.
        let swept = [15, 58, 5, 14, 16];
        let (shape, width, size) = table_layout(&swept);
        assert_eq!(shape, 1);
        for line in row_lines(shape, 3) {
            let chars = line.0 + line.1.iter().map(|&c| swept[c] + GAP).sum::<usize>();
            assert!(fits(chars, width, size), "{line:?}");
        }
        // Longer still: the planner on a line of its own.
        assert_eq!(table_layout(&[15, 80, 5, 14, 16]).0, 2);
    }
}
