//! `report/README.md`, the report's front page, regenerated on every analysis from what each
//! analysed directory left in its `verdicts.json`: first the headline (the verdicts per claim,
//! family-wise, and which of them the complete readings change), then the runs' claims, one row
//! per test, judged as one family under Holm; then the readings tables;
//! then one line per ablation with its finding, and one per baselines directory with its pairs
//! (no claim judged); then the hand-written explanations, included from `experiments/explanations.md` (a
//! committed source file, never edited into the output); then each directory's figures, a run
//! not yet complete marked so.

use anyhow::Context;
use std::fmt::Write;
use std::path::Path;

use super::claims::{difference_in_differences, difference_words, p_cell, p_words, registered_words, window_words, TestedClaim, Verdict, PENDING};
use super::metrics::METRICS;
use super::verdicts::{summary_dirs, Finding, Verdicts};

/// The claims figure, `report/claims.svg` (`claims_figure`), embedded at the claims table.
pub const CLAIMS_FIGURE: &str = "claims.svg";

/// The ablations figure, `report/ablations.svg` (`ablations_figure`), embedded at the ablation lines.
pub const ABLATIONS_FIGURE: &str = "ablations.svg";

pub use crate::experiment::ManifestKind;

/// The seed paper's order of its environments (§5.1–5.4): the report's order, whatever the
/// build's registry holds.
const PAPER_ENVS: [&str; 4] = ["pendulum", "sparse-mountain-car", "halfcheetah-run", "halfcheetah-flip"];

/// Where `env` comes in the paper's order of environments, any other after them.
pub(super) fn env_rank(env: &str) -> usize {
    PAPER_ENVS.iter().position(|n| *n == env).unwrap_or(PAPER_ENVS.len())
}

/// One test of the runs' claims as the front page judges it: within the family of every run's
/// claim tests (readings, confirmations and other kinds apart), under Holm.
pub struct FamilyRow<'a> {
    pub dir: &'a str,
    pub verdicts: &'a Verdicts,
    pub test: &'a TestedClaim,
    /// Its Holm-adjusted p (none for a test with no p: not run, not testable).
    pub adjusted: Option<f64>,
    /// The verdict after Holm's adjustment, or "no verdict yet" while its run is under way.
    pub words: &'static str,
    pub verdict: Verdict,
}

/// The runs' claim tests (directories of the paper's and reduced budgets), in the paper's order of
/// environments, one family under Holm: m counts every test with a p, and a test whose run is
/// under way counts as p = 1 until it is complete.
pub fn runs_family(analysed: &[(String, Verdicts)]) -> Vec<FamilyRow<'_>> {
    let mut rows: Vec<(&str, &Verdicts, &TestedClaim)> = analysed
        .iter()
        .filter(|(_, v)| v.kind.tests_claims() && v.kind != ManifestKind::Reading)
        .flat_map(|(n, v)| v.claims.iter().map(move |t| (n.as_str(), v, t)))
        .collect();
    rows.sort_by_key(|(_, _, t)| env_rank(&t.env)); // stable: each directory's tests in order
    let p: Vec<Option<f64>> = rows.iter().map(|(_, v, t)| t.tests.and_then(|x| x.family_p()).map(|p| if v.so_far(t).is_some() { 1.0 } else { p })).collect();
    let tested: Vec<f64> = p.iter().flatten().copied().collect();
    let mut adjusted = super::stats::holm(&tested).into_iter();
    rows.into_iter()
        .zip(p)
        .map(|((dir, v, t), p)| {
            let adjusted = p.and_then(|_| adjusted.next());
            let verdict = t.family_verdict(adjusted);
            let words = if v.so_far(t).is_some() { PENDING } else { verdict.words() };
            FamilyRow { dir, verdicts: v, test: t, adjusted, words, verdict }
        })
        .collect()
}

/// The reader's question first: for each pair of planners a manifest's claims mark `headline`
/// ("does A beat B?"), per environment A − B with its 95% interval and family-wise verdict, one
/// sign convention (positive favours A), a return also as a percentage of B's mean (taken as
/// fixed: the interval is A − B's, rescaled).
fn question(out: &mut String, rows: &[FamilyRow], confirmations: &[super::confirmation_section::Judged]) {
    let marked: Vec<&FamilyRow> = rows.iter().filter(|r| r.test.headline).collect();
    let mut pairs: Vec<(&str, &str)> = marked.iter().map(|r| (r.test.a.as_str(), r.test.b.as_str())).collect();
    pairs.dedup();
    for (a, b) in pairs {
        writeln!(
            out,
            "**Does {a} beat {b}?** Per task, {a} − {b} (positive favours {a}), with its 95% interval and its verdict in the \
             family of the runs' claim tests below; a return also in percent of {b}'s mean return over the same episodes:\n"
        )
        .unwrap();
        for r in marked.iter().filter(|r| (r.test.a.as_str(), r.test.b.as_str()) == (a, b)) {
            let t = r.test;
            let budget = if r.verdicts.kind == ManifestKind::Reduced { " (reduced budget)" } else { "" };
            let Some(d) = t.difference else {
                writeln!(out, "- {}{budget}: no results yet.", t.env).unwrap();
                continue;
            };
            let percent = match (t.metric.ends_with("return"), t.b_mean.filter(|m| m.abs() > 0.0), d.ci_low.zip(d.ci_high)) {
                (true, Some(m), Some((l, h))) => {
                    let pc = |v: f64| 100.0 * v / m.abs();
                    format!("{:+.1}% [{:.1}%, {:.1}%] of {b}'s {:.2}: ", pc(d.mean), pc(l), pc(h), m)
                }
                _ => String::new(),
            };
            let before = if r.verdict != t.verdict && r.words != PENDING { format!(" ({} before Holm)", t.verdict.words()) } else { String::new() };
            let margin = t.margin.filter(|_| r.verdict == Verdict::Equivalent).map_or(String::new(), |m| format!(" (M = {m})"));
            let confirmed = super::confirmation_section::beside_claim(confirmations, &t.claim, &[t.env.as_str()]);
            writeln!(out, "- {}{budget}, {}: {percent}{}: **{}**{margin}{before}.{confirmed}", t.env, t.metric, d.words(2, true), r.words).unwrap();
        }
        out.push('\n');
    }
}

/// The headline: per claimed relation (`mcts-cem > cem`, …) what became of it on each environment
/// that claims it, family-wise (Holm over the runs' own claim tests, never the readings'), at the
/// budgets that produced them; then the confirmations and the readings.
fn headline(out: &mut String, analysed: &[(String, Verdicts)], no_report: usize) {
    let rows = runs_family(analysed);
    out.push_str("\n## What the replication found\n\n");
    if rows.is_empty() {
        writeln!(out, "No claim tested yet: no run of the paper's claims has results here.").unwrap();
        super::confirmation_section::headline(out, &super::confirmation_section::family(analysed), &[]);
        return;
    }
    question(out, &rows, &super::confirmation_section::family(analysed));
    let count = |x: Verdict| rows.iter().filter(|r| r.words == x.words()).count();
    let pending = rows.iter().filter(|r| r.words == PENDING).count();
    let reduced = rows.iter().filter(|r| r.verdicts.kind == ManifestKind::Reduced && r.verdict != Verdict::NotRun).count();
    let tested = rows.len() - count(Verdict::NotRun);
    let m = rows.iter().filter(|r| r.adjusted.is_some()).count();
    let mut counts: Vec<String> = Verdict::ALL[..6].iter().filter(|v| count(**v) > 0).map(|v| format!("{} {}", count(*v), v.words())).collect();
    if count(Verdict::NotRun) > 0 {
        counts.push(format!("{} with no results yet", count(Verdict::NotRun)));
    }
    if pending > 0 {
        counts.push(format!("{pending} with no verdict yet (its run under way)"));
    }
    let budgets = match reduced {
        0 => "all at the paper's budget".to_string(),
        r if r == tested => "all at reduced budgets".to_string(),
        r => format!("{r} of them at reduced budgets"),
    };
    let alpha = rows.first().map_or(0.025, |r| r.test.alpha);
    writeln!(
        out,
        "{tested} test{} of the paper's §5 claims ({budgets}), judged as **one family**: Holm's step-down adjustment over the {m} \
         with a p, each at α = {alpha} one-sided a side: {}. *Supported* / *contradicted*: the one-sided test of the claimed \
         (other) side rejects after Holm; *equivalent within ±M*: both one-sided tests against the stated margin reject; \
         *consistent*: a claim of no improvement that nothing contradicts (not evidence of none); *inconclusive*: neither \
         side rejects — each such row in the claims table says which differences its data rule out and the seeds its δ \
         needs; *not testable*: one seed, or a ceiling no number of seeds moves.\n",
        if tested == 1 { "" } else { "s" },
        counts.join(", ")
    )
    .unwrap();
    // The exact test's smallest p at n seeds is 2⁻ⁿ: a decided row whose exact p misses α rests on
    // the t model alone, and the reader is told.
    let decided: Vec<&FamilyRow> = rows.iter().filter(|r| matches!(r.verdict, Verdict::Supported | Verdict::Contradicted | Verdict::Equivalent)).collect();
    let t_alone = decided
        .iter()
        .filter(|r| {
            let (t, tests) = (r.test, r.test.tests);
            let exact = tests.and_then(|x| if r.verdict == Verdict::Contradicted { x.exact_against } else { x.exact_for });
            exact.is_some_and(|p| p > t.alpha)
        })
        .count();
    if t_alone > 0 {
        writeln!(
            out,
            "{t_alone} of the {} decided test{} rest{} on the t model alone: the exact sign-flip permutation test, which assumes no \
             distribution, does not reach α there (its smallest p with n seeds is 2⁻ⁿ, 0.031 at n = 5).\n",
            decided.len(),
            if decided.len() == 1 { "" } else { "s" },
            if t_alone == 1 { "s" } else { "" }
        )
        .unwrap();
    }
    let mut claims: Vec<&str> = Vec::new();
    for r in &rows {
        if !claims.contains(&r.test.claim.as_str()) {
            claims.push(&r.test.claim);
        }
    }
    let confirmations = super::confirmation_section::family(analysed);
    let mut lines: Vec<(&str, Vec<&str>)> = Vec::new();
    for claim in claims {
        let on: Vec<&FamilyRow> = rows.iter().filter(|r| r.test.claim == claim).collect();
        let envs: Vec<&str> = on.iter().map(|r| r.test.env.as_str()).collect();
        let place = |r: &&FamilyRow| {
            let t = r.test;
            let metric = if t.metric == METRICS[1] { String::new() } else { format!(", {}", t.metric) };
            let budget = if r.verdicts.kind == ManifestKind::Reduced { ", reduced budget" } else { "" };
            let d = t.difference.map_or(String::new(), |d| format!(": {}", d.words(2, true)));
            let rule_out = match (r.verdict, t.difference.and_then(|d| d.ci_low.zip(d.ci_high))) {
                (Verdict::Inconclusive | Verdict::Consistent, Some((l, h))) => format!(", a difference outside [{l:.2}, {h:.2}] ruled out"),
                _ => String::new(),
            };
            let unadjusted = if r.verdict != t.verdict && r.words != PENDING { format!(", {} before Holm", t.verdict.words()) } else { String::new() };
            format!("{}{metric}{budget}{d}{rule_out}{unadjusted}", t.env)
        };
        let mut parts = Vec::new();
        for words in Verdict::ALL.map(Verdict::words).into_iter().chain([PENDING]) {
            let these: Vec<String> = on.iter().filter(|r| r.words == words).map(place).collect();
            if !these.is_empty() {
                parts.push(format!("**{words}** on {}", these.join("; ")));
            }
        }
        let confirmed = super::confirmation_section::beside_claim(&confirmations, claim, &envs);
        writeln!(out, "- `{claim}`: {}.{confirmed}", parts.join(" — ")).unwrap();
        lines.push((claim, envs));
    }
    super::confirmation_section::headline(out, &confirmations, &lines);
    readings_headline(out, analysed, no_report);
}

/// Under the readings of the paper's open choices, which verdicts change: every complete
/// reading's tests against its nearest base's (a reading of a reading against that reading, so
/// an effect is never counted twice), those that differ named. A reading is read only when its
/// tests pair every seed and so do its base's; the others are
/// counted — not complete (running, stopped or failed; `no_report` more have no finished trial
/// and so no report), or complete with their base not.
fn readings_headline(out: &mut String, analysed: &[(String, Verdicts)], no_report: usize) {
    let base_of = |r: &Verdicts| r.bases.first().and_then(|b| analysed.iter().find(|(n, _)| n == b));
    let readings: Vec<&(String, Verdicts)> = analysed.iter().filter(|(_, v)| v.kind == ManifestKind::Reading).collect();
    if readings.is_empty() && no_report == 0 {
        return;
    }
    let finished = |v: &Verdicts| v.complete() && !v.claims.is_empty() && v.claims.iter().all(|t| t.difference.is_some() && v.so_far(t).is_none());
    let base_ready = |v: &Verdicts| base_of(v).is_some_and(|(_, b)| finished(b));
    let (done, not_complete): (Vec<_>, Vec<_>) = readings.into_iter().partition(|(_, v)| finished(v));
    let (complete, waiting): (Vec<_>, Vec<_>) = done.into_iter().partition(|(_, v)| base_ready(v));
    let mut unread = Vec::new();
    if not_complete.len() + no_report > 0 {
        unread.push(format!("{} more under way or stopped", not_complete.len() + no_report));
    }
    if !waiting.is_empty() {
        unread.push(format!("{} complete whose base is not yet", waiting.len()));
    }
    let under_way = if unread.is_empty() { String::new() } else { format!(" ({}; not read until complete)", unread.join(", ")) };
    let head = "Readings of the paper's open choices (`report/README.md`, Readings):";
    if complete.is_empty() {
        writeln!(out, "\n{head} none complete yet{under_way}.").unwrap();
        return;
    }
    let mut tests = 0;
    let mut changed = Vec::new();
    for (name, r) in &complete {
        let Some((base_name, base)) = base_of(r) else { continue };
        let on = if base.kind == ManifestKind::Reading { format!(" (on `{}`)", base.own_name(base_name)) } else { String::new() };
        for t in &r.claims {
            let same = |b: &&TestedClaim| (&b.env, &b.id) == (&t.env, &t.id) && b.verdict != Verdict::NotRun;
            let Some(b) = base.claims.iter().find(same) else { continue };
            tests += 1;
            if b.verdict != t.verdict {
                let change = difference_in_differences(t, b).map_or(String::new(), |d| format!(" (the change itself: {})", d.words(2, true)));
                changed.push(format!(
                    "`{}` on {}, reading `{}`{on}: {} → **{}**{change}",
                    t.claim,
                    t.env,
                    r.own_name(name),
                    b.verdict.words(),
                    t.verdict.words()
                ));
            }
        }
    }
    let said = match changed.len() {
        0 => "every verdict holds".to_string(),
        1 => format!("one changes its unadjusted verdict: {}", changed[0]),
        k => format!("{k} change their unadjusted verdicts: {}", changed.join("; ")),
    };
    writeln!(out, "\n{head} {} complete{under_way}; of their {tests} claim tests {said}.", complete.len()).unwrap();
}

/// The line that marks a directory's section when its run is not complete: trials it left out
/// (unfinished or failed), or planners with fewer finished seeds than the manifest asks
/// (between trials; its claim tests then pair fewer too).
fn incomplete_marker(v: &Verdicts) -> Option<String> {
    let short = v.expected_seeds.map(|n| v.short_of(n)).unwrap_or_default();
    let provisional = v.claims.iter().any(|t| v.so_far(t).is_some());
    let mut parts = Vec::new();
    if v.left_out > 0 {
        let n = v.left_out;
        parts.push(format!(
            "{n} trial(s) not complete (unfinished or failed) are left out of its figures and tables (listed in its summary.md), so its planners may rest on different seeds"
        ));
    }
    if !short.is_empty() {
        let names: Vec<String> = short.iter().map(|(env, planner)| format!("{planner} on {env}")).collect();
        parts.push(format!(
            "{} {} fewer finished seeds than its manifest asks for, so its tests pair fewer (\"k of n seeds so far\") until its run is complete",
            names.join(", "),
            if short.len() == 1 { "has" } else { "have" }
        ));
    } else if provisional {
        parts.push("its claim tests pair fewer seeds than its manifest asks for (\"k of n seeds so far\") until its run is complete".into());
    }
    (!parts.is_empty()).then(|| format!("**Incomplete:** {}.", parts.join("; ")))
}

/// The claims table: one row per test of the runs' claims, family-wise (Holm), each with its
/// one-sided p in the t model and the exact test, what it rules out, and when its numbers were
/// fixed; then each claim in the paper's words.
fn claims_table(out: &mut String, analysed: &[(String, Verdicts)], figure: bool) {
    out.push_str("\n## The paper's claims\n\n");
    if figure {
        writeln!(
            out,
            "![Every claim test: the paired difference per seed, its mean and 95% interval, 0, ±M and ±δ]({CLAIMS_FIGURE})\n\n\
             *Each row one test (the runs' own first, then the readings'), on its own axis: the dots are the seeds' paired \
             differences, the bar their 95% interval, the shade what the data rule out; a verdict is read from where the bar lies \
             against 0 (or ±M, dashed); ±δ (long-dashed grey) is the smallest effect of interest a directional claim declares.*\n"
        )
        .unwrap();
    }
    let rows = runs_family(analysed);
    let m = rows.iter().filter(|r| r.adjusted.is_some()).count();
    writeln!(
        out,
        "One row per test of a claim, as its manifest's `[[claims]]` state it (`analysis/claims.rs` says how each hypothesis \
         is judged). The difference is A − B in the named metric over paired seeds (planners meet the same initial states), \
         with its 95% t interval; A is the planner on the claim's left (so `cem > mcts-cem` is CEM − MCTS-CEM, and a \
         positive difference in steps means A is slower). *p* is the one-sided p of the side the verdict rests on, in the t \
         model and in the exact sign-flip permutation test (which decides where every difference is equal); *Holm* its \
         adjustment within the family of these {m} tests, the verdict the adjusted one. *Other windows* shows the same \
         difference over other spans of the planned episodes, never used for the verdict. Readings are in their own \
         section; this table is the runs' own.\n"
    )
    .unwrap();
    out.push_str("| environment | claim, as tested | metric | verdict (family-wise) | A − B: mean [95% CI] | p (one-sided) | Holm p | other windows (not judged) | registered | budget | figure |\n");
    out.push_str("|---|---|---|---|---|---|---|---|---|---|---|\n");
    for r in &rows {
        let (t, v, name) = (r.test, r.verdicts, r.dir);
        let mut budget = format!("{} ([{}]({}))", v.budget, v.manifest_file, Path::new("..").join(&v.manifest_file).display());
        if let Some(so_far) = v.so_far(t) {
            budget.push_str(&format!("; **{so_far}**"));
        }
        let before_holm = if r.verdict != t.verdict && r.words != PENDING { format!(" ({} before Holm)", t.verdict.words()) } else { String::new() };
        writeln!(
            out,
            "| {} | `{}`: {} | {} | **{}**{before_holm}: {} | {} | {} | {} | {} | {} | {budget} | [{name}/{}.svg]({name}/{}.svg) |",
            t.env,
            t.id,
            t.claim,
            t.metric,
            r.words,
            t.reason,
            difference_words(t),
            p_cell(t),
            r.adjusted.map_or("–".into(), p_words),
            window_words(t),
            registered_words(t),
            t.env,
            t.env
        )
        .unwrap();
    }
    out.push('\n');
    for r in &rows {
        writeln!(out, "- `{}` ({}): {}. Its numbers ({}): {}.", r.test.id, r.test.env, r.test.text, registered_words(r.test), r.test.source).unwrap();
    }
}

/// The readings tables: per run that has analysed readings (the root of their chains of bases),
/// one row per test of its claims, one column per reading (the run first, a reading of a reading
/// after its base), each cell the verdict and the paired difference, so which verdicts hold under
/// every reading shows at once.
fn readings_tables(out: &mut String, analysed: &[(String, Verdicts)]) {
    let readings: Vec<&(String, Verdicts)> = analysed.iter().filter(|(_, v)| v.kind == ManifestKind::Reading).collect();
    out.push_str("\n## Readings\n\n");
    if readings.is_empty() {
        out.push_str("None analysed yet (the manifests of `experiments/readings/`).\n");
        return;
    }
    out.push_str(
        "Each claim tested again under one of the paper's open readings or the reduced budget's choices \
         (`experiments/readings/`; each manifest's header says what it changes, why, and what it predicted before \
         the run). A reading runs only the planners it changes and is paired per seed with its base's trials of the \
         others (the same resets, seed episodes and model streams). One table per run, its own verdicts first; a \
         cell is the verdict — unadjusted: readings are read one by one, not as a family — and A − B, mean [95% CI] (n), then, for a reading, its **change** against its nearest base: the reading's gap minus the base's, paired per seed, mean [95% CI] (n) — a verdict that flips between two wide intervals is no evidence the reading matters; an interval of the change that excludes 0 is. The claims table above stays the runs' own.\n",
    );
    let mut roots: Vec<&str> = readings.iter().filter_map(|(_, v)| v.bases.last().map(String::as_str)).collect();
    roots.sort();
    roots.dedup();
    for root in roots {
        let mut of_root: Vec<&(String, Verdicts)> = readings.iter().copied().filter(|(_, v)| v.bases.last().map(String::as_str) == Some(root)).collect();
        // By the length of their chain of bases, then by name (`analysed` is in name order).
        of_root.sort_by_key(|(_, v)| v.bases.len());
        let columns: Vec<&(String, Verdicts)> = analysed.iter().filter(|(name, _)| name == root).chain(of_root).collect();
        // The rows: the run's claim tests (a reading's, where the run itself is not analysed here).
        let Some((_, first)) = columns.first() else { continue };
        let rows: Vec<&TestedClaim> = first.claims.iter().collect();
        writeln!(out, "\n### {root} and its readings\n").unwrap();
        let head: Vec<String> = columns.iter().map(|(name, v)| format!("[{name}]({})", Path::new("..").join(&v.manifest_file).display())).collect();
        writeln!(out, "| environment | claim, as tested | metric | {} |", head.join(" | ")).unwrap();
        writeln!(out, "|---|---|---|{}", "---|".repeat(columns.len())).unwrap();
        for t in rows {
            let cells: Vec<String> = columns
                .iter()
                .map(|(_, v)| match v.claims.iter().find(|c| c.env == t.env && c.id == t.id) {
                    Some(c) if c.difference.is_some() => {
                        let so_far = v.so_far(c).map_or(String::new(), |s| format!("; **{s}**"));
                        // A reading's change against its nearest base: the difference of the gaps.
                        let base = v.bases.first().and_then(|b| analysed.iter().find(|(n, _)| n == b));
                        let change = base
                            .and_then(|(b, bv)| {
                                let x = bv.claims.iter().find(|x| x.env == c.env && x.id == c.id)?;
                                Some(format!("; change vs `{}`: {}", bv.own_name(b), difference_in_differences(c, x)?.words(2, true)))
                            })
                            .unwrap_or_default();
                        format!("**{}**: {}{so_far}{change}", v.verdict_words(c), difference_words(c))
                    }
                    Some(c) => c.verdict.words().to_string(),
                    None => "–".into(),
                })
                .collect();
            writeln!(out, "| {} | {} | {} | {} |", t.env, t.claim, t.metric, cells.join(" | ")).unwrap();
        }
    }
}

/// One line per ablation directory: each variant against its reference; an ablation without
/// sweeps (the compute-matched CEM) against the paper manifest's MCTS-CEM on the same
/// environment, paired per seed.
fn ablation_lines(out: &mut String, analysed: &[(String, Verdicts)], figure: bool) {
    let ablations = ablation_findings(analysed);
    if ablations.is_empty() {
        out.push_str("\n## Ablations\n\nNone analysed yet (the manifests of `experiments/ablations/`).\n");
        return;
    }
    out.push_str(
        "\n## Ablations\n\nOne line per ablation manifest: the last-20% mean return of each variant minus the reference \
         (the sweep's first value), paired per seed, mean [95% CI]; an ablation without sweeps against the paper \
         manifest's MCTS-CEM on the same environment.\n\n",
    );
    if figure {
        writeln!(
            out,
            "![Every ablation finding: the paired difference per seed, its mean and 95% interval]({ABLATIONS_FIGURE})\n\n\
             *Each row one finding below, on its own axis: the dots are the seeds' paired differences against the reference, the bar \
             their 95% interval, the shade what the data rule out; where the bar lies against 0 is the finding, and its size in \
             percent of the reference's mean is written beside it.*\n"
        )
        .unwrap();
    }
    for (name, v, findings) in ablations {
        let words: Vec<String> = findings.iter().map(Finding::words).collect();
        let said = if words.is_empty() { "no paired trials yet".to_string() } else { words.join("; ") };
        writeln!(out, "- **{name}** ([{}]({}), [summary]({name}/summary.md)): {said}.", v.manifest_file, Path::new("..").join(&v.manifest_file).display())
            .unwrap();
    }
}

/// The order of the front page's directory sections; from `Other` on, harness checks.
const KIND_ORDER: [ManifestKind; 9] = [
    ManifestKind::Paper,
    ManifestKind::Reduced,
    ManifestKind::Reading,
    ManifestKind::Confirmation,
    ManifestKind::Ablation,
    ManifestKind::Baseline,
    ManifestKind::Extension,
    ManifestKind::Other,
    ManifestKind::Smoke,
];

/// One line per baselines directory: each pair it compares whose planners both ran
/// (its own trials or its base's), paired per seed, and its compute figure; while its run is under
/// way, said before the pairs. Not a claim test.
fn baseline_lines(out: &mut String, analysed: &[(String, Verdicts)], report: &Path) {
    let baselines: Vec<&(String, Verdicts)> = analysed.iter().filter(|(_, v)| v.kind == ManifestKind::Baseline).collect();
    out.push_str("\n## Baselines beyond the paper\n\n");
    if baselines.is_empty() {
        out.push_str("None analysed yet (the manifests of `experiments/baselines/`).\n");
        return;
    }
    out.push_str(
        "Planners the paper does not run (iCEM, MPPI, and MCTS-CEM with iCEM as its root fit; `experiments/baselines/`) on \
         the same learned ensemble, objective and random streams, paired per seed: the last-20% mean return of A − B, mean \
         [95% CI]. These are additions beyond the paper: no claim of the paper is judged on them. Each directory's \
         `<env>-compute.svg` sets the return beside the model evaluations per decision.\n\n",
    );
    for (name, v) in baselines {
        let findings = baseline_findings(v);
        let words: Vec<String> = findings.iter().map(Finding::words).collect();
        let said = if words.is_empty() { "no paired trials yet".to_string() } else { words.join("; ") };
        let figures: Vec<String> = environments(v)
            .iter()
            .map(|env| format!("{name}/{env}-compute.svg"))
            .filter(|f| report.join(f).is_file())
            .map(|f| format!("[compute]({f})"))
            .collect();
        let links = std::iter::once(format!("[{}]({})", v.manifest_file, Path::new("..").join(&v.manifest_file).display()))
            .chain(std::iter::once(format!("[summary]({name}/summary.md)")))
            .chain(figures)
            .collect::<Vec<_>>()
            .join(", ");
        let under_way = if v.complete() { "" } else { " *under way*, each pair over the seeds both planners have finished so far:" };
        writeln!(out, "- **{name}** ({links}):{under_way} {said}.").unwrap();
    }
}

/// A baselines directory's pairs ([`Verdicts::comparisons`]), per environment, over the seeds
/// both planners completed.
fn baseline_findings(v: &Verdicts) -> Vec<Finding> {
    let mut out = Vec::new();
    for env in environments(v) {
        for (a, b) in &v.comparisons {
            let of = |planner: &str, seed: i64| v.seeds.iter().find(|s| s.env == env && s.planner == planner && s.seed == seed).map(|s| s.last_20);
            let d: Vec<f64> = v.seeds.iter().filter(|s| s.env == env && s.planner == *a).filter_map(|s| Some(s.last_20 - of(b, s.seed)?)).collect();
            if !d.is_empty() {
                out.push(Finding::new(env, format!("{a} − {b}"), d));
            }
        }
    }
    out
}

/// The environments a directory's seeds ran on, sorted, each once.
fn environments(v: &Verdicts) -> Vec<&str> {
    let mut envs: Vec<&str> = v.seeds.iter().map(|s| s.env.as_str()).collect();
    envs.sort();
    envs.dedup();
    envs
}

/// Every ablation directory with its findings: each variant against its reference, or for an
/// ablation without sweeps (the compute-matched CEM) against the paper manifest's MCTS-CEM.
pub fn ablation_findings(analysed: &[(String, Verdicts)]) -> Vec<(&str, &Verdicts, Vec<Finding>)> {
    analysed
        .iter()
        .filter(|(_, v)| v.kind == ManifestKind::Ablation)
        .map(|(name, v)| {
            let findings = if v.ablations.is_empty() { against_paper_mcts_cem(v, analysed) } else { v.ablations.clone() };
            (name.as_str(), v, findings)
        })
        .collect()
}

/// An ablation without sweeps against the method under study of the paper run on its
/// environment (the A of that run's first comparison), paired per seed.
fn against_paper_mcts_cem(v: &Verdicts, analysed: &[(String, Verdicts)]) -> Vec<Finding> {
    let mut out = Vec::new();
    let mut keys: Vec<(&str, &str)> = v.seeds.iter().map(|s| (s.env.as_str(), s.planner.as_str())).collect();
    keys.dedup();
    for (env, planner) in keys {
        let method = |p: &Verdicts| p.comparisons.first().map(|(a, _)| a.clone());
        let Some((paper, reference, method)) = analysed
            .iter()
            .filter(|(_, p)| p.kind == ManifestKind::Paper)
            .find_map(|(name, p)| method(p).filter(|m| p.seeds.iter().any(|s| s.env == env && s.planner == *m)).map(|m| (name, p, m)))
        else {
            continue;
        };
        let d: Vec<f64> = v
            .seeds
            .iter()
            .filter(|s| s.env == env && s.planner == planner)
            .filter_map(|a| reference.seeds.iter().find(|b| b.env == env && b.planner == method && b.seed == a.seed).map(|b| a.last_20 - b.last_20))
            .collect();
        if !d.is_empty() {
            out.push(Finding::new(env, format!("{planner} − {paper}'s {method}"), d));
        }
    }
    out
}

/// `report/README.md`: the claims table, the ablation lines, the explanations a person wrote
/// (`experiments/explanations.md` beside `report/`, when there is one), and every analysed
/// directory with its figures embedded, the budget and code behind them.
/// `no_report`: the readings whose first trial has not finished (no report yet), counted as under
/// way in the headline.
pub fn report_index(report: &Path, analysed: &[(String, Verdicts)], no_report: usize) -> anyhow::Result<String> {
    let mut out = String::from(
        "# Report\n\nGenerated by `mcts-cem analyze` from the files in `results/` (never edited by hand). \
         Each directory's `summary.md` says which manifest, budget and code produced it; figures from \
         `experiments/paper-2core/` are at **reduced budgets** and say so. `smoke/` is the harness's end-to-end \
         check with tiny models and budgets, not a replication of the paper. `bench.md`: the speed benchmarks.\n",
    );
    let dirs = summary_dirs(report)?;
    headline(&mut out, analysed, no_report);
    claims_table(&mut out, analysed, report.join(CLAIMS_FIGURE).is_file());
    super::confirmation_section::section(&mut out, analysed);
    readings_tables(&mut out, analysed);
    super::cross_task::section(&mut out, analysed);
    ablation_lines(&mut out, analysed, report.join(ABLATIONS_FIGURE).is_file());
    baseline_lines(&mut out, analysed, report);
    let explanations = report.parent().unwrap_or(Path::new("")).join("experiments").join("explanations.md");
    if let Ok(text) = std::fs::read_to_string(&explanations) {
        writeln!(out, "\n## Explanations\n\n*Written by hand in [`experiments/explanations.md`](../experiments/explanations.md), included here as written.*\n")
            .unwrap();
        out.push_str(text.split_once('\n').filter(|(first, _)| first.starts_with("# ")).map_or(text.as_str(), |(_, rest)| rest).trim());
        out.push('\n');
    }
    // The runs that test or ablate the paper first; harness checks (the smoke run) after them,
    // under their own heading, so a tiny run never sits among the replication's figures.
    // Before them: the paper's budget, the reduced ones, the readings, the ablations, the
    // baselines, each in the paper's order of environments (`KIND_ORDER`).
    let verdicts_of = |d: &std::path::PathBuf| analysed.iter().find(|(n, _)| *n == d.file_name().unwrap_or_default().to_string_lossy()).map(|(_, v)| v);
    let order = |d: &std::path::PathBuf| {
        let Some(v) = verdicts_of(d) else { return (KIND_ORDER.len(), usize::MAX) };
        let kind = KIND_ORDER.iter().position(|k| *k == v.kind);
        let env = v.seeds.first().map_or(usize::MAX, |s| env_rank(&s.env));
        (kind.unwrap_or(KIND_ORDER.len()), env)
    };
    let mut dirs = dirs;
    dirs.sort_by_key(|d| order(d)); // stable: by name within a kind and environment
    let checks_from = KIND_ORDER.iter().position(|k| *k == ManifestKind::Other).expect("listed");
    let (checks, runs): (Vec<std::path::PathBuf>, Vec<std::path::PathBuf>) = dirs.into_iter().partition(|d| order(d).0 >= checks_from);
    let first_check = runs.len();
    for (k, dir) in runs.into_iter().chain(checks).enumerate() {
        if k == first_check {
            out.push_str("\n## Harness checks (not replications)\n\nEnd-to-end runs of the harness itself, tiny models and budgets: they show the pipeline works, not what the planners do.\n");
        }
        let name = dir.file_name().unwrap_or_default().to_string_lossy().into_owned();
        let mut figures: Vec<String> = std::fs::read_dir(&dir)?
            .flatten()
            .filter_map(|e| e.file_name().to_str().map(str::to_string))
            .filter(|f| f.ends_with(".svg") && f != "summary.svg")
            .collect();
        // Per environment: the return curve, the paired curve, then the rest.
        figures.sort_by_key(|f| (figure_rank(f), f.clone()));
        let summary = std::fs::read_to_string(dir.join("summary.md")).with_context(|| format!("reading {}", dir.join("summary.md").display()))?;
        writeln!(out, "\n## {name}\n").unwrap();
        if let Some(line) = summary.lines().find(|l| l.starts_with("Produced by")) {
            let reduced = if line.contains("paper-2core") { "**Reduced budget.** " } else { "" };
            writeln!(out, "{reduced}{line}\n").unwrap();
        }
        if let Some(marker) = verdicts_of(&dir).and_then(incomplete_marker) {
            writeln!(out, "{marker}\n").unwrap();
        }
        writeln!(out, "Tables: [summary.md]({name}/summary.md), [summary.csv]({name}/summary.csv), [summary.svg]({name}/summary.svg).\n").unwrap();
        let kind = verdicts_of(&dir).map_or(ManifestKind::Other, |v| v.kind);
        for f in figures {
            writeln!(out, "![{name}: {f}]({name}/{f})\n\n*{}*\n", caption(&f, kind)).unwrap();
        }
    }
    Ok(out)
}

/// The known figure kinds by file name: `<env>.svg`, `-paired`, `-running-max`, `-trajectory`,
/// `ablation-…`, and any `--metric` column's.
fn figure_kind(file: &str) -> &'static str {
    let stem = file.trim_end_matches(".svg");
    if stem.starts_with("ablation-") {
        "ablation"
    } else if stem.ends_with("-paired") {
        "paired"
    } else if stem.ends_with("-compute") {
        "compute"
    } else if stem.ends_with("-success") {
        "success"
    } else if stem.ends_with("-running-max") {
        "running-max"
    } else if stem.ends_with("-trajectory") {
        "trajectory"
    } else if !stem.contains('-') || crate::env::EnvConfig::names().contains(&stem) {
        "return"
    } else {
        "column"
    }
}

/// The order figures are shown in: the environment's return curve, its paired curve, the rest.
fn figure_rank(file: &str) -> usize {
    match figure_kind(file) {
        "return" => 0,
        "paired" => 1,
        "success" => 1,
        "running-max" => 2,
        "trajectory" => 3,
        "compute" => 4,
        "column" => 5,
        _ => 6,
    }
}

/// One sentence under each figure: what to look at.
fn caption(file: &str, kind: ManifestKind) -> String {
    match figure_kind(file) {
        "paired" if kind == ManifestKind::Baseline => "The baselines beyond the paper against one another per planned episode (A − B), paired per seed, mean and 95% interval; shaded, the window the pairs above are measured on (the last 20% of the planned episodes; no claim of the paper is judged on them).".into(),
        "return" if kind == ManifestKind::Baseline => "The return per episode, mean ± std across seeds per planner; the seed episodes (random actions, the same data for every planner) in grey; the inset zooms on the last 20% of the planned episodes, where the baselines' pairs are measured.".into(),
        "return" => "The return per episode, mean ± std across seeds per planner; the seed episodes (random actions, the same data for every planner) in grey; the inset zooms on the claims' window (the last 20% of the planned episodes, Sparse Mountain Car's late half).".into(),
        "paired" => "What the verdicts rest on: A minus B for each pair the manifest compares, per planned episode, paired per seed, mean and 95% interval; look at the shaded window, where the claims are judged.".into(),
        "success" => "What Sparse Mountain Car's claims are tested on: each planner's success rate per planned episode (k of n seeds, 95% Wilson interval) and every seed's steps to the goal (× a miss), the early and late halves split.".into(),
        "running-max" => "The best return so far, planned episodes only, mean ± std across seeds.".into(),
        "trajectory" => "One seed's last planned episode step by step: the task's state quantity and the action.".into(),
        "compute" => "Quality against cost: each planner's last-20% mean return against its model evaluations per decision (log scale), every seed a dot, the mean with its 95% intervals.".into(),
        "ablation" => "Each variant minus the reference in last-20% mean return, paired per seed (the dots), with its 95% interval: the findings of the ablation lines above.".into(),
        _ => format!("The per-episode column of `{}`, mean ± std across seeds.", file.trim_end_matches(".svg")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::reading_of::reduced_values;
    use crate::analysis::stats::Difference;
    use crate::analysis::verdicts::SeedValue;

    #[test]
    fn a_reduced_manifest_names_its_reduced_values_once_each_in_order() {
        // The committed Flip manifest: candidates and top_k appear in two planners, once here.
        let values = reduced_values(&std::fs::read_to_string("experiments/paper-2core/halfcheetah_flip.toml").unwrap());
        assert_eq!(values, "planned_episodes 30, ensemble_size 5, epochs 25, candidates 300, top_k 30, simulations 43");
        assert_eq!(ManifestKind::of("experiments/paper-2core/halfcheetah_flip.toml"), ManifestKind::Reduced);
        assert_eq!(ManifestKind::of("/tmp/x/experiments/ablations/a.toml"), ManifestKind::Ablation);
        assert!(!ManifestKind::of("experiments/smoke.toml").tests_claims());
    }

    #[test]
    fn a_finding_says_higher_lower_or_no_difference_from_its_interval() {
        let f = |d: &[f64]| Finding::new("pendulum", "b − a".into(), d.to_vec()).words();
        assert!(f(&[5.0, 6.0, 7.0]).ends_with("**higher**"), "{}", f(&[5.0, 6.0, 7.0]));
        assert!(f(&[-5.0, -6.0, -7.0]).ends_with("**lower**"));
        assert!(f(&[-5.0, 6.0, 1.0]).ends_with("**no difference detected**"));
        assert!(f(&[2.0]).contains("one seed"));
        assert!(f(&[5.0, 6.0, 7.0]).starts_with("b − a: +6.0 [3.5, 8.5] (n = 3)"), "{}", f(&[5.0, 6.0, 7.0]));
    }

    #[cfg(feature = "mujoco")]
    #[test]
    fn a_manifest_based_on_a_reading_keeps_none_of_the_root_budget_values_that_reading_changed() {
        // The HalfCheetah-Run baselines sit on the 100-simulation reading of paper-2core: the
        // budget words are the root's reduced values less the reading's `simulations 100`.
        let file = "experiments/baselines/halfcheetah_run-2core.toml";
        let manifest = crate::experiment::Manifest::load(Path::new(file)).unwrap();
        let budget = crate::analysis::reading_of::ReadingOf::new(&manifest, &std::fs::read_to_string(file).unwrap()).budget;
        assert!(budget.starts_with("reduced, its base's: planned_episodes 30"), "{budget}");
        assert!(!budget.contains("simulations"), "{budget}");
    }

    /// A test of `claim` on Flip with `n` paired seeds.
    fn flip_test(claim: &str, verdict: Verdict, n: usize) -> TestedClaim {
        let mut t = super::super::claims::example("halfcheetah-flip", claim, verdict, &[], None);
        t.difference = Some(Difference { n, mean: 1.0, ci_low: Some(0.0), ci_high: Some(2.0) });
        t
    }

    /// An analysed directory of 5 expected seeds; a reading's bases nearest first.
    fn analysed_dir(name: &str, file: &str, bases: &[&str], claims: Vec<TestedClaim>) -> (String, Verdicts) {
        let mut v = Verdicts::new(name, file, None, Some(5), claims, &[], &[], None);
        v.bases = bases.iter().map(|b| b.to_string()).collect();
        (name.to_string(), v)
    }

    #[test]
    fn a_reading_of_a_reading_has_its_column_after_its_base() {
        let run = analysed_dir("flip-2core", "experiments/paper-2core/flip.toml", &[], vec![flip_test("a ≈ b", Verdict::Contradicted, 5)]);
        let sims = analysed_dir(
            "flip-2core-sims100",
            "experiments/readings/flip-2core-sims100.toml",
            &["flip-2core"],
            vec![flip_test("a ≈ b", Verdict::Inconclusive, 5)],
        );
        // "clip" sorts before "sims100" by name, but reads sims100's trials.
        let clip = analysed_dir(
            "flip-2core-clip",
            "experiments/readings/flip-2core-clip.toml",
            &["flip-2core-sims100", "flip-2core"],
            vec![flip_test("a ≈ b", Verdict::Supported, 5)],
        );
        let mut out = String::new();
        readings_tables(&mut out, &[run, clip, sims]);
        let header = out.lines().find(|l| l.starts_with("| environment |")).expect("a table");
        let at = |name: &str| header.find(&format!("[{name}]")).unwrap_or_else(|| panic!("{name}: {header}"));
        assert!(at("flip-2core") < at("flip-2core-sims100") && at("flip-2core-sims100") < at("flip-2core-clip"), "{header}");
    }

    #[test]
    fn the_headline_names_the_verdicts_a_complete_reading_changes_against_its_nearest_base() {
        let headline = |analysed: &[(String, Verdicts)]| {
            let mut out = String::new();
            readings_headline(&mut out, analysed, 0);
            out
        };
        let run = analysed_dir(
            "flip-2core",
            "experiments/paper-2core/flip.toml",
            &[],
            vec![flip_test("a ≈ b", Verdict::Contradicted, 5), flip_test("a > c", Verdict::Supported, 5)],
        );
        let sims = |n| {
            let claims = vec![flip_test("a ≈ b", Verdict::Inconclusive, n), flip_test("a > c", Verdict::Supported, n)];
            analysed_dir("flip-2core-sims100", "experiments/readings/flip-2core-sims100.toml", &["flip-2core"], claims)
        };
        // A reading of the reading: clipping keeps sims100's "inconclusive", and is not credited
        // with the change sims100 made.
        let clip = |verdict| {
            analysed_dir(
                "flip-2core-clip",
                "experiments/readings/flip-2core-clip.toml",
                &["flip-2core-sims100", "flip-2core"],
                vec![flip_test("a ≈ b", verdict, 5)],
            )
        };
        let out = headline(&[run.clone(), sims(5), clip(Verdict::Inconclusive)]);
        assert!(out.contains("2 complete; of their 3 claim tests one changes its unadjusted verdict"), "{out}");
        assert!(out.contains("`a ≈ b` on halfcheetah-flip, reading `sims100`: contradicted → **inconclusive**"), "{out}");
        let out = headline(&[run.clone(), sims(5), clip(Verdict::Supported)]);
        assert!(out.contains("reading `clip` (on `sims100`): inconclusive → **supported**"), "{out}");
        // Under way: counted, never read.
        let out = headline(&[
            run.clone(),
            sims(5),
            analysed_dir(
                "flip-2core-clip",
                "experiments/readings/flip-2core-clip.toml",
                &["flip-2core-sims100", "flip-2core"],
                vec![flip_test("a ≈ b", Verdict::Supported, 2)],
            ),
        ]);
        assert!(
            out.contains("1 complete (1 more under way or stopped; not read until complete); of their 2 claim tests one changes its unadjusted verdict")
                && !out.contains("clip"),
            "{out}"
        );
        let out = headline(&[run.clone(), sims(3)]);
        assert!(out.contains("none complete yet (1 more under way or stopped; not read until complete)."), "{out}");
        // A complete reading whose base reading is not: neither is read, both counted.
        let out = headline(&[run.clone(), sims(3), clip(Verdict::Supported)]);
        assert!(
            out.contains("none complete yet (1 more under way or stopped, 1 complete whose base is not yet; not read until complete).")
                && !out.contains("supported"),
            "{out}"
        );
        // Every test pairs all seeds, but a trial is left out (running, or failed): not read.
        let (name, mut stopped) = clip(Verdict::Supported);
        stopped.left_out = 1;
        let out = headline(&[run.clone(), sims(5), (name, stopped)]);
        assert!(out.contains("1 complete (1 more under way or stopped; not read until complete)"), "{out}");
        // A complete reading whose base was not analysed here: not read either.
        let out = headline(&[run.clone(), clip(Verdict::Supported)]);
        assert!(out.contains("none complete yet (1 complete whose base is not yet; not read until complete)."), "{out}");
        // A reading with no finished trial has no report: counted from the results tree.
        let mut out = String::new();
        readings_headline(&mut out, &[run.clone(), sims(5)], 1);
        assert!(out.contains("1 complete (1 more under way or stopped; not read until complete)"), "{out}");
        let mut out = String::new();
        readings_headline(&mut out, &[run], 1);
        assert!(out.contains("none complete yet (1 more under way or stopped; not read until complete)."), "{out}");
    }

    #[test]
    fn the_headline_opens_with_the_readers_question_in_percent_of_bs_mean() {
        let mut t = super::super::claims::example("halfcheetah-run", "mcts-cem > cem", Verdict::Inconclusive, &[-10.0, 20.0, 5.0], None);
        (t.a, t.b, t.headline, t.b_mean) = ("mcts-cem".into(), "cem".into(), true, Some(-50.0));
        let other = super::super::claims::example("halfcheetah-run", "mcts-cem > mcts-random", Verdict::Supported, &[1.0, 2.0, 3.0], None);
        let (name, v) = analysed_dir("run-2core", "experiments/paper-2core/run.toml", &[], vec![other, t.clone()]);
        let run = (name, Verdicts { kind: ManifestKind::Reduced, expected_seeds: Some(3), ..v });
        let mut out = String::new();
        headline(&mut out, std::slice::from_ref(&run), 0);
        let opening = out.split("\n\n").nth(1).unwrap();
        assert!(opening.starts_with("**Does mcts-cem beat cem?**"), "the question comes first: {out}");
        // mean 5 on |−50|: +10%, the interval's ends rescaled the same way.
        let d = t.difference.unwrap();
        let line = format!(
            "- halfcheetah-run (reduced budget), last-20% mean return: +10.0% [{:.1}%, {:.1}%] of cem's -50.00: +5.00 [",
            100.0 * d.ci_low.unwrap() / 50.0,
            100.0 * d.ci_high.unwrap() / 50.0
        );
        assert!(out.contains(&line), "{line} in {out}");
        assert!(!out.contains("Does mcts-cem beat mcts-random"), "only the claims marked `headline`: {out}");
    }

    #[test]
    fn the_headline_gives_a_run_under_way_no_verdict_and_reads_no_reading_of_it() {
        let (name, partial) = analysed_dir(
            "flip-2core",
            "experiments/paper-2core/flip.toml",
            &[],
            vec![flip_test("a ≈ b", Verdict::Contradicted, 3), flip_test("a > c", Verdict::Supported, 5)],
        );
        let run = (name, Verdicts { kind: ManifestKind::Reduced, ..partial });
        let mut out = String::new();
        headline(&mut out, std::slice::from_ref(&run), 0);
        assert!(out.contains("2 tests of the paper's §5 claims (all at reduced budgets), judged as **one family**"), "{out}");
        assert!(out.contains(": 1 supported, 1 with no verdict yet (its run under way)."), "{out}");
        assert!(
            out.contains("- `a ≈ b`: **no verdict yet** on halfcheetah-flip, reduced budget: +1.00 [0.00, 2.00] (n = 3).")
                && !out.contains("contradicted before"),
            "{out}"
        );
        // A complete reading of it waits for its base.
        let sims = analysed_dir(
            "flip-2core-sims100",
            "experiments/readings/flip-2core-sims100.toml",
            &["flip-2core"],
            vec![flip_test("a ≈ b", Verdict::Inconclusive, 5)],
        );
        let mut out = String::new();
        readings_headline(&mut out, &[run, sims], 0);
        assert!(out.contains("none complete yet (1 complete whose base is not yet; not read until complete)."), "{out}");
    }

    #[test]
    fn a_section_is_marked_incomplete_by_the_trials_its_summary_left_out_or_by_its_seeds_so_far() {
        let done = analysed_dir("r", "experiments/readings/r.toml", &["b"], vec![flip_test("a ≈ b", Verdict::Inconclusive, 5)]);
        let partial = analysed_dir("r", "experiments/readings/r.toml", &["b"], vec![flip_test("a ≈ b", Verdict::Inconclusive, 2)]);
        let left_out = |v: &Verdicts, n: usize| Verdicts { left_out: n, ..v.clone() };
        assert_eq!(incomplete_marker(&done.1), None);
        let between_trials = incomplete_marker(&partial.1).unwrap();
        assert!(between_trials.starts_with("**Incomplete:** its claim tests pair fewer seeds"), "{between_trials}");
        let running = incomplete_marker(&left_out(&partial.1, 2)).unwrap();
        assert!(running.contains("2 trial(s) not complete (unfinished or failed)") && running.contains("seeds so far"), "{running}");
        assert!(incomplete_marker(&left_out(&done.1, 1)).unwrap().contains("1 trial(s) not complete"));
        // Between trials of a directory with no claim tests (an ablation, a baselines run): the
        // planners short of seeds are named.
        let seed = |planner: &str, seed: i64| SeedValue { env: "pendulum".into(), planner: planner.into(), seed, last_20: 0.0 };
        let (_, mut ablation) = analysed_dir("a", "experiments/ablations/a.toml", &[], Vec::new());
        ablation.seeds = (0..5).map(|k| seed("cem", k)).chain((0..3).map(|k| seed("mcts-cem", k))).collect();
        let marker = incomplete_marker(&ablation).unwrap();
        assert!(marker.contains("mcts-cem on pendulum has fewer finished seeds") && !marker.contains("cem on pendulum, "), "{marker}");
        assert!(!ablation.complete());
        ablation.seeds.extend((3..5).map(|k| seed("mcts-cem", k)));
        assert_eq!(incomplete_marker(&ablation), None);
        assert!(ablation.complete());
        assert!(!Verdicts { left_out: 1, ..ablation.clone() }.complete(), "a trial left out");
        assert!(!Verdicts { expected_seeds: None, ..ablation }.complete(), "seeds unknown");
    }

    #[test]
    fn a_test_of_a_run_under_way_says_how_many_of_its_seeds_it_pairs_so_far() {
        let (_, v) = analysed_dir("r", "experiments/readings/r.toml", &[], Vec::new());
        assert_eq!(v.so_far(&flip_test("a", Verdict::Inconclusive, 2)).as_deref(), Some("2 of 5 seeds so far"));
        assert_eq!(v.so_far(&flip_test("a", Verdict::Inconclusive, 5)), None, "complete: no marker");
        let unknown = Verdicts { expected_seeds: None, ..v };
        assert_eq!(unknown.so_far(&flip_test("a", Verdict::Inconclusive, 2)), None, "a manifest not readable here: nothing claimed");
    }

    #[test]
    fn a_test_of_a_run_under_way_is_given_no_verdict_in_either_table_until_its_seeds_are_in() {
        let run = analysed_dir("flip-2core", "experiments/paper-2core/flip.toml", &[], vec![flip_test("a ≈ b", Verdict::Contradicted, 5)]);
        let partial =
            analysed_dir("flip-2core-clip", "experiments/readings/flip-2core-clip.toml", &["flip-2core"], vec![flip_test("a ≈ b", Verdict::Supported, 3)]);
        let mut readings = String::new();
        readings_tables(&mut readings, &[run.clone(), partial.clone()]);
        let row = readings.lines().find(|l| l.starts_with("| halfcheetah-flip |")).expect("a row");
        assert!(row.contains("**contradicted**: 1.00 [0.00, 2.00] (n = 5)"), "the complete base keeps its verdict: {row}");
        assert!(row.contains("**no verdict yet**: 1.00 [0.00, 2.00] (n = 3); **3 of 5 seeds so far**") && !row.contains("supported"), "{row}");
        let mut claims = String::new();
        claims_table(&mut claims, &[run, (partial.0.clone(), Verdicts { kind: ManifestKind::Paper, ..partial.1.clone() })], false);
        let under_way = claims.lines().find(|l| l.contains("seeds so far")).expect("the run under way's row");
        assert!(under_way.contains("| **no verdict yet**: ") && !under_way.contains("supported"), "{under_way}");
        let summary = super::super::claims::claims_markdown(&partial.1.claims, Some(5));
        assert!(summary.contains("**no verdict yet** (3 of 5 seeds so far)") && !summary.contains("supported"), "{summary}");
        assert!(super::super::claims::claims_markdown(&partial.1.claims, Some(3)).contains("**supported**"), "all its seeds in");
    }

    #[test]
    fn a_baselines_directory_pairs_each_baseline_pair_over_the_seeds_both_planners_completed() {
        assert_eq!(ManifestKind::of("experiments/baselines/pendulum.toml"), ManifestKind::Baseline);
        assert!(!ManifestKind::Baseline.tests_claims() && ManifestKind::Baseline.pairs_with_base());
        let seed = |planner: &str, seed: i64, last_20: f64| SeedValue { env: "pendulum".into(), planner: planner.into(), seed, last_20 };
        let seeds = vec![
            seed("cem", 0, -150.0),
            seed("cem", 1, -160.0),
            seed("cem", 2, -170.0),
            seed("icem", 0, -140.0),
            seed("icem", 1, -155.0), // icem's seed 2 has not finished: two pairs with cem
            seed("mcts-cem", 0, -141.0),
            seed("mcts-cem", 1, -150.0),
            seed("mcts-cem", 2, -171.0),
            seed("mcts-random", 0, -900.0), // in no baseline pair
        ];
        let mut v = Verdicts::new("baselines_pendulum", "experiments/baselines/pendulum.toml", None, Some(3), Vec::new(), &[], &[], None);
        v.seeds = seeds;
        v.comparisons = [("mcts-cem", "icem"), ("mcts-icem", "icem"), ("icem", "cem"), ("mppi", "cem")].map(|(a, b)| (a.to_string(), b.to_string())).to_vec();
        let found: Vec<(String, Vec<f64>)> = baseline_findings(&v).into_iter().map(|f| (f.label, f.per_seed)).collect();
        // In the manifest's order; mcts-icem and mppi did not run.
        assert_eq!(found, vec![("mcts-cem − icem".to_string(), vec![-1.0, 5.0]), ("icem − cem".to_string(), vec![10.0, 5.0])]);
        let line = |v: &Verdicts| {
            let mut out = String::new();
            baseline_lines(&mut out, &[("baselines_pendulum".into(), v.clone())], Path::new("/nonexistent"));
            out
        };
        let links = "- **baselines_pendulum** ([experiments/baselines/pendulum.toml](../experiments/baselines/pendulum.toml), [summary](baselines_pendulum/summary.md)):";
        let out = line(&v);
        assert!(out.contains("no claim of the paper is judged on them"), "{out}");
        assert!(out.contains(&format!("{links} *under way*, each pair over the seeds both planners have finished so far: mcts-cem − icem: +2.0")), "{out}");
        // Every planner at its 3 seeds: the run is complete and the line says nothing of it.
        v.seeds.push(seed("icem", 2, -172.0));
        v.seeds.push(seed("mcts-random", 1, -900.0));
        v.seeds.push(seed("mcts-random", 2, -900.0));
        assert!(v.complete());
        assert!(line(&v).contains(&format!("{links} mcts-cem − icem: +1.7 [")), "{}", line(&v));
    }
}
