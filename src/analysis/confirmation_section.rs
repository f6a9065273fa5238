//! The front page's "Confirmation" section and its headline lines: every registered test of the
//! analysed confirmations, judged on its fresh seeds under Holm's adjustment across them all (one
//! family), with the pilot, the pooled seeds and the Stouffer combination beside it, labelled
//! descriptive.

use std::fmt::Write;

use super::confirmation::{power_at_pilot, ConfirmationRow, SeedsTest};
use super::index::{ManifestKind, Verdicts};
use super::stats::holm;

/// One registered test, where it was analysed, and its Holm-adjusted fresh p within the family.
pub struct Judged<'a> {
    pub dir: &'a str,
    pub manifest_file: &'a str,
    /// The configuration it confirms, in words ("inside the bounds, 100 simulations").
    pub budget: &'a str,
    pub row: &'a ConfirmationRow,
    pub holm_p: Option<f64>,
    /// The level Holm's step-down judged it at (α over the tests not yet rejected before it).
    pub level: f64,
    /// Whether every test of the family has all its fresh seeds in: until then a verdict is
    /// interim (Holm's adjustment depends on the others' p).
    pub family_complete: bool,
}

/// Every registered test of the analysed confirmations, the family's Holm adjustment applied to
/// their fresh p-values (a test that could not be computed, or is not registered, is left out).
pub fn family(analysed: &[(String, Verdicts)]) -> Vec<Judged<'_>> {
    let rows: Vec<(&str, &Verdicts, &ConfirmationRow)> = analysed
        .iter()
        .filter(|(_, v)| v.kind == ManifestKind::Confirmation)
        .flat_map(|(name, v)| v.confirmations.iter().map(move |r| (name.as_str(), v, r)))
        .collect();
    let p: Vec<f64> = rows.iter().map(|(_, _, r)| if r.not_registered.is_some() { f64::NAN } else { r.fresh.p.unwrap_or(f64::NAN) }).collect();
    let adjusted = holm(&p);
    let family_complete = rows.iter().all(|(_, _, r)| r.complete());
    // Holm's step i (from 0, by ascending p) judges at α / (m − i).
    let m = p.iter().filter(|p| p.is_finite()).count();
    let rank = |i: usize| p.iter().filter(|q| q.is_finite() && **q < p[i]).count();
    rows.into_iter()
        .zip(adjusted)
        .enumerate()
        .map(|(i, ((dir, v, row), a))| Judged {
            dir,
            manifest_file: &v.manifest_file,
            budget: &v.budget,
            row,
            holm_p: a.is_finite().then_some(a),
            level: row.alpha / m.saturating_sub(rank(i)).max(1) as f64,
            family_complete,
        })
        .collect()
}

impl Judged<'_> {
    /// The verdict in words: *confirmed* (Holm-adjusted p ≤ α), *not confirmed*, or why there is
    /// none yet; "interim" while the family is not complete.
    pub fn verdict(&self) -> String {
        let r = self.row;
        if let Some(why) = &r.not_registered {
            return format!("no verdict: not registered before its run ({why})");
        }
        if !r.complete() {
            return format!("{} of {} seeds so far: no verdict yet", r.fresh.seeds.len(), r.expected_seeds);
        }
        let Some(p) = self.holm_p else { return "not testable (fewer than two seeds, or no spread)".into() };
        let word = if p <= r.alpha { "confirmed" } else { "not confirmed" };
        if self.family_complete {
            word.to_string()
        } else {
            format!("{word} so far (interim: the family's other tests are not all in, and Holm's adjustment depends on them)")
        }
    }
}

fn p_words(p: Option<f64>) -> String {
    match p {
        None => "–".into(),
        Some(p) if p < 1e-4 => format!("{p:.1e}"),
        Some(p) => format!("{p:.4}"),
    }
}

fn test_words(t: &SeedsTest) -> String {
    format!("{}, p = {} (exact sign-flip p = {})", t.difference.words(2, true), p_words(t.p), p_words(t.p_exact))
}

/// The section, after the claims table: nothing when no confirmation has been analysed.
pub fn section(out: &mut String, analysed: &[(String, Verdicts)]) {
    let judged = family(analysed);
    if judged.is_empty() {
        return;
    }
    out.push_str("\n## Confirmation\n\n");
    writeln!(
        out,
        "Tests registered in a confirmation manifest (`experiments/confirm/`, `[[claims]]`) before its first trial, each \
         judged on **fresh seeds alone** — the committed seeds of its base are the *pilot*, which chose the test and its \
         size — by a one-sided paired t test at the stated α (an equivalence: two one-sided tests), the {} test{} below one \
         family under Holm's step-down adjustment. The pilot, all seeds pooled and the Stouffer combination of the pilot's \
         and the fresh one-sided p (weights √(nᵢ/N)) are **descriptive**: the weights were chosen after the pilot. \
         Differences are A − B, mean [95% t interval] (n).\n",
        judged.len(),
        if judged.len() == 1 { "" } else { "s" }
    )
    .unwrap();
    out.push_str("| test | hypothesis (H₁) | configuration | fresh seeds: A − B, one-sided p | Holm-adjusted p | verdict | power at the pilot's estimate, at the level Holm judged it (descriptive) | pilot (descriptive) | all seeds pooled (descriptive) | Stouffer p (descriptive) |\n");
    out.push_str("|---|---|---|---|---|---|---|---|---|---|\n");
    for j in &judged {
        let r = j.row;
        writeln!(
            out,
            "| `{}` ([{}]({}/summary.md)) | {}, {} over the {} window, α = {} | {} ([{}]({})) | {} | {} | **{}** | {} | {} | {} | {} |",
            r.id,
            j.dir,
            j.dir,
            r.hypothesis,
            r.metric,
            r.window,
            r.alpha,
            j.budget,
            j.manifest_file,
            std::path::Path::new("..").join(j.manifest_file).display(),
            test_words(&r.fresh),
            p_words(j.holm_p),
            j.verdict(),
            power_at_pilot(r, r.expected_seeds, j.level).map_or("–".to_string(), |p| format!("{p:.2} at α = {:.5}", j.level)),
            test_words(&r.pilot),
            r.pooled.words(2, true),
            p_words(r.combined_p)
        )
        .unwrap();
    }
    out.push('\n');
    for j in &judged {
        writeln!(out, "- `{}`: {} (source of its numbers: {}).", j.row.id, j.row.claim, j.row.source).unwrap();
    }
}

/// Whether `claim` (a headline line's relation, "mcts-cem > cem") compares the planners `row` does.
fn compares(claim: &str, row: &ConfirmationRow) -> bool {
    let tokens: Vec<&str> = claim.split_whitespace().collect();
    tokens.contains(&row.a.as_str()) && tokens.contains(&row.b.as_str())
}

/// What the headline adds to the line of `claim` on `envs`: each confirmation of it, its verdict on
/// its fresh seeds and its configuration named (the run's own verdict stays beside it).
pub fn beside_claim(judged: &[Judged], claim: &str, envs: &[&str]) -> String {
    judged
        .iter()
        .filter(|j| envs.contains(&j.row.env.as_str()) && compares(claim, j.row))
        .map(|j| format!(" Confirmation on {} ({}; {} fresh seeds), `{}`: **{}**.", j.row.env, j.budget, j.row.expected_seeds, j.row.hypothesis, j.verdict()))
        .collect()
}

/// The headline's lines for the confirmations no claim line of the headline carries
/// (`claims`: those lines' relations and environments).
pub fn headline(out: &mut String, judged: &[Judged], claims: &[(&str, Vec<&str>)]) {
    let alone: Vec<&Judged> = judged.iter().filter(|j| !claims.iter().any(|(c, envs)| envs.contains(&j.row.env.as_str()) && compares(c, j.row))).collect();
    if alone.is_empty() {
        return;
    }
    writeln!(out, "\nConfirmations on fresh seeds (registered before their runs; Holm across all {}; Confirmation, below):", judged.len()).unwrap();
    for j in alone {
        let r = j.row;
        writeln!(
            out,
            "- `{}` on {} ({}; {} fresh seeds): **{}**; fresh A − B {}.",
            r.hypothesis,
            r.env,
            j.budget,
            r.expected_seeds,
            j.verdict(),
            r.fresh.difference.words(2, true)
        )
        .unwrap();
    }
}
