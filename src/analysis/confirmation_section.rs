//! The front page's "Confirmation" section and its headline lines: every registered test of the
//! analysed confirmations, judged on its fresh seeds under Holm's adjustment across them all (one
//! family), with the pilot, the pooled seeds and the Stouffer combination beside it, labelled
//! descriptive.

use std::fmt::Write;

use super::confirmation::{power_at_pilot, ConfirmationRow, SeedsTest};
use super::stats::holm;
use super::verdicts::Verdicts;
use crate::experiment::ManifestKind;

/// One registered test, where it was analysed, and its Holm-adjusted fresh p within the family.
pub struct Judged<'a> {
    pub dir: &'a str,
    pub manifest_file: &'a str,
    /// The configuration it confirms, in words ("inside the bounds, 100 simulations").
    pub budget: &'a str,
    pub row: &'a ConfirmationRow,
    pub holm_p: Option<f64>,
    /// The level Holm's step-down judges it at, α / (m − i) at step i of the tests in so far
    /// (those not in taken to come after it).
    pub level: f64,
    /// m·p, capped at 1: what Holm's adjusted p can be at most whatever the family's other tests
    /// give (Holm never adjusts a p by more than m), so a test whose m·p ≤ α is confirmed before
    /// the family is complete.
    pub bonferroni_p: Option<f64>,
    /// Why it does not count as registered before its run, checked when its directory was
    /// analysed and again now (its manifest's bytes against what its trials recorded).
    pub not_registered: Option<String>,
    /// The tests registered for the family (Holm's m).
    pub family_size: usize,
    /// Whether every registered test has all its fresh seeds in: until then Holm's adjusted p is
    /// not final (it depends on the others' p).
    pub family_complete: bool,
}

/// The tests registered for the family: every `[[claims]]` entry with `registered = "before"`
/// of the confirmation manifests (`kind = "confirmation"`) in the folders the analysed ones
/// came from, as (manifest name, claim id), read tolerantly. The family is what was registered,
/// not what has run: a confirmation not yet started still counts in Holm's m.
pub fn registered(analysed: &[(String, Verdicts)]) -> Vec<(String, String)> {
    let mut folders: Vec<&std::path::Path> =
        analysed.iter().filter(|(_, v)| v.kind == ManifestKind::Confirmation).filter_map(|(_, v)| std::path::Path::new(&v.manifest_file).parent()).collect();
    folders.sort();
    folders.dedup();
    let mut out = Vec::new();
    for folder in folders {
        let mut files: Vec<std::path::PathBuf> =
            std::fs::read_dir(folder).into_iter().flatten().flatten().map(|e| e.path()).filter(|p| p.extension().is_some_and(|x| x == "toml")).collect();
        files.sort();
        for file in files {
            let Some(table) = std::fs::read_to_string(&file).ok().and_then(|t| t.parse::<toml::Table>().ok()) else { continue };
            if table.get("kind").and_then(|k| k.as_str()) != Some("confirmation") {
                continue;
            }
            let name = table.get("name").and_then(|n| n.as_str()).unwrap_or_default().to_string();
            for claim in table.get("claims").and_then(|c| c.as_array()).into_iter().flatten() {
                if claim.get("registered").and_then(|r| r.as_str()) == Some("before") {
                    out.push((name.clone(), claim.get("id").and_then(|i| i.as_str()).unwrap_or_default().to_string()));
                }
            }
        }
    }
    out
}

/// Why `row` (of the directory `v`) is not registered before its run: what its directory's
/// analysis found, or, should the manifest have changed since, that (the front page is rebuilt from
/// stored verdicts whenever any directory is analysed).
fn still_registered(v: &Verdicts, row: &ConfirmationRow) -> Option<String> {
    if let Some(why) = &row.not_registered {
        return Some(why.clone());
    }
    let now = crate::experiment::manifest_sha256(std::path::Path::new(&v.manifest_file));
    match &row.manifest_sha256 {
        Some(then) if *then != now => Some("the manifest changed after its directory was analysed".into()),
        _ => None,
    }
}

/// Every registered test of the analysed confirmations, the family's Holm adjustment applied to
/// their fresh p-values (a test that could not be computed, or is not registered, is left out),
/// the family's size m at least the tests registered (`registered`).
pub fn family(analysed: &[(String, Verdicts)]) -> Vec<Judged<'_>> {
    let rows: Vec<(&str, &Verdicts, &ConfirmationRow)> = analysed
        .iter()
        .filter(|(_, v)| v.kind == ManifestKind::Confirmation)
        .flat_map(|(name, v)| v.confirmations.iter().map(move |r| (name.as_str(), v, r)))
        .collect();
    let size = registered(analysed).len().max(rows.len());
    // A test that is not registered before its run (its manifest changed since, checked again
    // here), or that could not be computed, stays in the family as a failure (p = 1), and so does
    // every registered test not in yet: Holm's m is the family's size, never fewer.
    let not_registered: Vec<Option<String>> = rows.iter().map(|(_, v, r)| still_registered(v, r)).collect();
    let p: Vec<f64> = rows.iter().zip(&not_registered).map(|((_, _, r), why)| if why.is_some() { 1.0 } else { r.fresh.p.unwrap_or(1.0) }).collect();
    let padded: Vec<f64> = p.iter().copied().chain(std::iter::repeat_n(1.0, size - rows.len())).collect();
    let adjusted = holm(&padded);
    let family_complete = size == rows.len() && rows.iter().all(|(_, _, r)| r.complete());
    // Holm's step i (from 0, by ascending p) judges at α / (m − i); the tests not in yet are
    // taken to come after these (as the pilots planned: Pendulum's first).
    let m = size;
    let rank = |i: usize| p.iter().filter(|q| q.is_finite() && **q < p[i]).count();
    rows.into_iter()
        .zip(adjusted)
        .zip(not_registered)
        .enumerate()
        .map(|(i, (((dir, v, row), a), not_registered))| Judged {
            dir,
            manifest_file: &v.manifest_file,
            budget: &v.budget,
            row,
            holm_p: (row.fresh.p.is_some() && not_registered.is_none()).then_some(a),
            level: row.alpha / m.saturating_sub(rank(i)).max(1) as f64,
            bonferroni_p: row.fresh.p.filter(|_| not_registered.is_none()).map(|p| (p * size as f64).min(1.0)),
            not_registered,
            family_size: size,
            family_complete,
        })
        .collect()
}

impl Judged<'_> {
    /// The verdict in words: *confirmed* (Holm-adjusted p ≤ α), *not confirmed*, or why there is
    /// none yet; "interim" while the family is not complete.
    pub fn verdict(&self) -> String {
        let r = self.row;
        if let Some(why) = &self.not_registered {
            return format!("no verdict: not registered before its run ({why})");
        }
        if !r.complete() {
            return format!("{} of {} seeds so far: no verdict yet", r.fresh.seeds.len(), r.expected_seeds);
        }
        let Some(p) = self.holm_p else { return "not testable (fewer than two seeds, or no spread)".into() };
        if self.family_complete {
            return if p <= r.alpha { "confirmed" } else { "not confirmed" }.into();
        }
        match self.bonferroni_p {
            Some(b) if b <= r.alpha => {
                format!("confirmed (m·p = {} ≤ α with m = {}: whatever the family's other tests give)", p_words(Some(b)), self.family_size)
            }
            _ => {
                format!("no verdict yet: the family's other tests are not all in, and Holm's adjustment depends on them (m·p = {})", p_words(self.bonferroni_p))
            }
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
         size — by a one-sided paired t test at the stated α (an equivalence: two one-sided tests), the {} test{} registered \
         in `experiments/confirm/` one family under Holm's step-down adjustment (until every one is in, a test is confirmed \
         only where m·p ≤ α, which no other test's result can undo). The pilot, all seeds pooled and the Stouffer combination of the pilot's \
         and the fresh one-sided p (weights √(nᵢ/N)) are **descriptive**: the weights were chosen after the pilot. \
         Differences are A − B, mean [95% t interval] (n).\n",
        judged[0].family_size,
        if judged[0].family_size == 1 { "" } else { "s" }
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
            match (j.family_complete, j.bonferroni_p) {
                (false, Some(b)) => format!("≤ {} (m·p, m = {}: the family is not all in)", p_words(Some(b)), j.family_size),
                _ => p_words(j.holm_p),
            },
            j.verdict(),
            power_at_pilot(r, r.expected_seeds, j.level).map_or("–".to_string(), |p| format!("{p:.2} at α = {:.5}", j.level)),
            test_words(&r.pilot),
            r.pooled.words(2, true),
            p_words(r.combined_p)
        )
        .unwrap();
    }
    for (name, id) in registered(analysed) {
        if !judged.iter().any(|j| j.dir == name && j.row.id == id) {
            writeln!(out, "| `{id}` ({name}) | – | – | not started: none of its fresh seeds has finished | – | **no verdict yet** | – | – | – | – |").unwrap();
        }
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
    writeln!(out, "\nConfirmations on fresh seeds (registered before their runs; Holm across all {} registered; Confirmation, below):", judged[0].family_size)
        .unwrap();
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::confirmation::example_row;

    fn manifest(name: &str, ids: &[&str]) -> String {
        let claims: String = ids.iter().map(|id| format!("[[claims]]\nid = \"{id}\"\nregistered = \"before\"\n")).collect();
        format!("name = \"{name}\"\nkind = \"confirmation\"\n{claims}")
    }

    fn confirmation(dir: &std::path::Path, name: &str, rows: Vec<ConfirmationRow>) -> (String, Verdicts) {
        let file = dir.join(format!("{name}.toml")).display().to_string();
        (name.to_string(), Verdicts { confirmations: rows, ..Verdicts::new(name, &file, None, Some(3), Vec::new(), &[], &[], None) })
    }

    #[test]
    fn holm_runs_over_every_registered_test_and_interim_verdicts_need_m_p_at_most_alpha() {
        let dir = tempfile::tempdir().unwrap();
        let folder = dir.path().join("confirm");
        std::fs::create_dir_all(&folder).unwrap();
        std::fs::write(folder.join("a.toml"), manifest("a", &["a1", "a2"])).unwrap();
        std::fs::write(folder.join("b.toml"), manifest("b", &["b1"])).unwrap();
        let d = [1.0, 2.0, 3.0];
        let a = confirmation(&folder, "a", vec![example_row("a1", 0.001, &d, &d), example_row("a2", 0.02, &d, &d)]);
        // Only a's tests in: m = 3 all the same, b1 listed as not started.
        let only_a = vec![a.clone()];
        let judged = family(&only_a);
        assert_eq!(judged.iter().map(|j| j.family_size).collect::<Vec<_>>(), [3, 3]);
        assert!(judged[0].verdict().starts_with("confirmed (m·p = 0.0030"), "{}", judged[0].verdict());
        assert!(judged[1].verdict().starts_with("no verdict yet"), "3 × 0.02 > 0.025: {}", judged[1].verdict());
        let mut page = String::new();
        section(&mut page, &only_a);
        assert!(page.contains("| `b1` (b) |") && page.contains("not started"), "{page}");
        // The whole family in: Holm over 0.001, 0.02, 0.5 adjusts to 0.003, 0.04, 0.5.
        let all = vec![a, confirmation(&folder, "b", vec![example_row("b1", 0.5, &d, &d)])];
        let judged = family(&all);
        let holm: Vec<f64> = judged.iter().map(|j| j.holm_p.unwrap()).collect();
        for (got, want) in holm.iter().zip([0.003, 0.04, 0.5]) {
            assert!((got - want).abs() < 1e-12, "{holm:?}");
        }
        assert_eq!(judged.iter().map(Judged::verdict).collect::<Vec<_>>(), ["confirmed", "not confirmed", "not confirmed"]);
        // A test not registered before its run is judged nothing, and stays in m as a failure.
        let mut late = all.clone();
        late[0].1.confirmations[0].not_registered = Some("the manifest changed after its trials began".into());
        let judged = family(&late);
        assert!(judged[0].verdict().starts_with("no verdict: not registered before its run"), "{}", judged[0].verdict());
        assert!((judged[1].holm_p.unwrap() - 0.06).abs() < 1e-12, "0.02 is now the smallest of three: 3 × 0.02");
    }
}
