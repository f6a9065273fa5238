//! The claims a results set is judged on, and the verdict each gets.
//!
//! The claims are data: the `[[claims]]` of the manifest its trials ran from and of its bases (a
//! reading keeps its base's claims; one of its own with the same `id` replaces the base's),
//! each a hypothesis about the mean paired difference Δ = mean over seeds of (A − B) in one
//! per-seed figure (`experiment/claim_spec.rs`). Every verdict rests on the per-seed paired
//! differences alone, at the claim's one-sided level α (0.025 in every shipped manifest: the
//! level of the report's 95% intervals):
//! - `greater` (`less`) than a bound: **supported** when the one-sided test of Δ beyond the bound
//!   rejects at α, **contradicted** when the test of the other side does, else **inconclusive**;
//! - `equivalent` within ±M: **equivalent within ±M** when both one-sided tests (TOST) reject at
//!   α each — the 95% interval inside ±M —, **contradicted** when Δ lies beyond M (or −M) at α,
//!   else inconclusive;
//! - `no-better` (a null claim, "no significant improvement"): **contradicted** when Δ > 0 at α,
//!   **equivalent within ±M** when the TOST rejects, else **consistent** (no improvement detected,
//!   which is not evidence of none).
//!
//! The tests are the paired t test's (`stats::one_sided_t`, `stats::tost`); the exact sign-flip
//! permutation test's p stands beside them, and decides instead where the t model has nothing to
//! say: every difference the same number (a success rate's differences are taken from counts, so
//! ties are exact). A test is **not testable** with one paired seed, or at a ceiling (every
//! episode of both planners in the window at the metric's bound), where no number of seeds
//! decides it. An inconclusive row says what it rules out (Δ outside its 95% interval), the
//! smallest effect the test detects with 80% power at its n, and the seeds the claim's δ needs.
//!
//! A directory's verdicts are unadjusted; the front page judges the runs' claims as one family
//! under Holm ([`TestedClaim::family_verdict`]).

use polars::prelude::DataFrame;
use serde::{Deserialize, Serialize};

use super::metrics::{paired_window, PairedSeed};
use super::stats::{minimum_detectable, one_sided_t, seeds_needed, seeds_needed_tost, sign_flip_p, t_interval, tost, Difference, Side};
use crate::experiment::claim_spec::{ClaimSpec, Hypothesis, Metric, Registered, Window};
use crate::experiment::Manifest;

/// The power every "seeds needed" and minimum detectable effect is computed at.
pub const POWER: f64 = 0.8;

/// What a results set says of one claim.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Verdict {
    /// The one-sided test of the claimed side rejects at α.
    Supported,
    /// The test of the other side rejects at α (for an equivalence: Δ beyond the margin).
    Contradicted,
    /// Both one-sided tests of an equivalence reject: the 95% interval lies inside ±M.
    Equivalent,
    /// A null claim ("no better") that the results do not contradict, nor show as an
    /// equivalence: an absence of evidence, not support.
    Consistent,
    /// Neither side's test rejects: the row says which effects the data rule out.
    Inconclusive,
    /// One paired seed, or a ceiling: no number of seeds of this figure can decide it.
    NotTestable,
    /// No complete trials of both planners.
    NotRun,
}

impl Verdict {
    pub fn words(self) -> &'static str {
        match self {
            Verdict::Supported => "supported",
            Verdict::Contradicted => "contradicted",
            Verdict::Equivalent => "equivalent within ±M",
            Verdict::Consistent => "consistent",
            Verdict::Inconclusive => "inconclusive",
            Verdict::NotTestable => "not testable",
            Verdict::NotRun => "no results yet",
        }
    }

    /// Every verdict, in the order the report counts them.
    pub const ALL: [Verdict; 7] =
        [Verdict::Supported, Verdict::Equivalent, Verdict::Consistent, Verdict::Inconclusive, Verdict::Contradicted, Verdict::NotTestable, Verdict::NotRun];
}

/// The tests behind a verdict: one-sided p of the claimed side and of the other, in the t model
/// and in the exact sign-flip permutation test.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Tests {
    /// The claimed side's p (an equivalence: TOST's, the larger of its two).
    pub p_for: Option<f64>,
    /// The other side's (an equivalence: Δ beyond M or beyond −M, the smaller; a "no better"
    /// claim: Δ > 0).
    pub p_against: Option<f64>,
    pub exact_for: Option<f64>,
    pub exact_against: Option<f64>,
    /// Whether the t model decided; `false` where every difference is the same number and the
    /// exact test did.
    pub t_model: bool,
}

impl Tests {
    /// The p that decided each side.
    fn deciding(&self) -> (Option<f64>, Option<f64>) {
        if self.t_model {
            (self.p_for, self.p_against)
        } else {
            (self.exact_for, self.exact_against)
        }
    }

    /// The row's p in its family: the smaller of its two sides' (each side tested at α, so Holm
    /// on it controls a wrong verdict either way).
    pub fn family_p(&self) -> Option<f64> {
        let (f, a) = self.deciding();
        Some(f?.min(a?))
    }
}

/// One claim and its verdict: what `report/README.md`'s claims table shows, kept in each
/// analysed directory's `verdicts.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TestedClaim {
    /// The claim's `id` (unique within its manifest and bases).
    pub id: String,
    pub env: String,
    /// "mcts-cem > cem", "mcts-cem ≈ cem (±4.19)", … ([`ClaimSpec::relation`]).
    pub claim: String,
    /// The planners compared, by label: the difference is A − B.
    pub a: String,
    pub b: String,
    /// The claim in words, with where it comes from.
    pub text: String,
    /// "last-20% mean return", … ([`ClaimSpec::metric_words`]).
    pub metric: String,
    pub verdict: Verdict,
    /// Why, in words, with what the data rule out.
    pub reason: String,
    /// The paired difference A − B with its 95% t interval (absent when not run).
    pub difference: Option<Difference>,
    /// An equivalence's (or a "no better" claim's) margin M.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub margin: Option<f64>,
    /// A one-sided claim's bound (0 for most).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bound: Option<f64>,
    pub alpha: f64,
    /// The smallest effect of interest, where the claim states one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub delta: Option<f64>,
    pub registered: Registered,
    /// Where the claim's numbers came from.
    pub source: String,
    /// Whether the report opens with it (the manifest's `headline`).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub headline: bool,
    /// B's mean figure over the paired seeds: the scale the headline states A − B in.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub b_mean: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tests: Option<Tests>,
    /// The smallest |Δ − bound| the one-sided t test detects with 80% power at this n and
    /// spread, in the metric's units (directional claims).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub minimum_detectable: Option<f64>,
    /// Seeds for 80% power at δ with this spread (directional claims with a δ); for an
    /// equivalence, TOST's within ±M if the true difference were 0 (`stats::seeds_needed_tost`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seeds_at_delta: Option<usize>,
    /// Seeds for 80% power at the observed |mean − bound| with this spread: descriptive, the
    /// estimate being the data's own (directional claims); for an equivalence, TOST's at the
    /// observed mean (none where it lies beyond the margin).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seeds_at_observed: Option<usize>,
    /// The same paired difference over other windows of planned episodes: shown beside the
    /// verdict, never used for it.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub windows: Vec<WindowDifference>,
    /// Every paired seed's difference A − B (the claims figure draws each as a dot).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub per_seed: Vec<SeedDifference>,
}

/// What the report writes for a test of a run under way, in place of a verdict.
pub const PENDING: &str = "no verdict yet";

impl TestedClaim {
    /// "k of n seeds so far" where this test pairs fewer seeds than the `expected` its manifest
    /// asks for (a run under way).
    pub fn so_far(&self, expected: Option<usize>) -> Option<String> {
        expected.zip(self.difference).filter(|(n, d)| d.n < *n).map(|(n, d)| format!("{} of {n} seeds so far", d.n))
    }

    /// The verdict as the report writes it: while the run is under way "no verdict yet", so a
    /// partial run is never read as judged (its interval is still shown beside it).
    pub fn verdict_words(&self, expected: Option<usize>) -> &'static str {
        if self.so_far(expected).is_some() {
            PENDING
        } else {
            self.verdict.words()
        }
    }

    /// The verdict within a family whose Holm-adjusted p for this row is `adjusted`: the
    /// unadjusted verdict where the adjusted p still reaches α, else what no rejection gives
    /// (inconclusive; consistent for a "no better" claim). Rows with no test keep theirs.
    pub fn family_verdict(&self, adjusted: Option<f64>) -> Verdict {
        match (self.verdict, adjusted) {
            (Verdict::Supported | Verdict::Contradicted | Verdict::Equivalent, Some(p)) if p > self.alpha => {
                if self.claim.contains(" no better than ") {
                    Verdict::Consistent
                } else {
                    Verdict::Inconclusive
                }
            }
            (v, _) => v,
        }
    }
}

/// A test row with `claim` as its relation and id, `verdict`, and `per_seed` differences (tests of
/// the pages and figures built from rows).
#[cfg(test)]
pub fn example(env: &str, claim: &str, verdict: Verdict, per_seed: &[f64], margin: Option<f64>) -> TestedClaim {
    TestedClaim {
        id: claim.into(),
        env: env.into(),
        claim: claim.into(),
        a: "a".into(),
        b: "b".into(),
        text: "the paper's words".into(),
        metric: "last-20% mean return".into(),
        verdict,
        reason: String::new(),
        difference: (!per_seed.is_empty()).then(|| t_interval(per_seed).into()),
        margin,
        bound: None,
        alpha: 0.025,
        delta: None,
        registered: Registered::Before,
        source: "stated".into(),
        headline: false,
        b_mean: None,
        tests: None,
        minimum_detectable: None,
        seeds_at_delta: None,
        seeds_at_observed: None,
        windows: Vec::new(),
        per_seed: per_seed.iter().enumerate().map(|(seed, &difference)| SeedDifference { seed: seed as i64, difference }).collect(),
    }
}

/// One seed's paired difference A − B.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SeedDifference {
    pub seed: i64,
    pub difference: f64,
}

/// A − B of a claim's figure over another window ("last half", "all planned").
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WindowDifference {
    pub window: String,
    pub difference: Difference,
}

/// The claims a results set of `manifest` is judged on: its own, then each base's whose id it
/// has not stated, nearest base first.
pub fn claims_of(manifest: &Manifest) -> Vec<ClaimSpec> {
    let mut out: Vec<ClaimSpec> = Vec::new();
    for m in std::iter::once(manifest).chain(manifest.bases()) {
        for c in &m.claims {
            if !out.iter().any(|o| o.id == c.id) {
                out.push(c.clone());
            }
        }
    }
    out
}

/// The other windows a claim is shown over beside its verdict: a return's last half and all
/// planned episodes, a success rate's or steps' all planned episodes; never its own.
fn other_windows(claim: &ClaimSpec) -> Vec<(Window, &'static str)> {
    let all = match claim.metric {
        Metric::Return => vec![(Window::LastHalf, "last half"), (Window::AllPlanned, "all planned")],
        Metric::Success | Metric::Steps => vec![(Window::AllPlanned, "all planned")],
    };
    all.into_iter().filter(|(w, _)| *w != claim.window).collect()
}

/// Every claim of `claims` judged on the trials of `frame`.
pub fn tested_claims(claims: &[ClaimSpec], frame: &DataFrame) -> anyhow::Result<Vec<TestedClaim>> {
    let mut out = Vec::new();
    for claim in claims {
        let pairs = paired_window(frame, &claim.env, &claim.a, &claim.b, claim.metric, claim.window)?;
        let mut windows = Vec::new();
        for (window, name) in other_windows(claim) {
            let d: Vec<f64> = paired_window(frame, &claim.env, &claim.a, &claim.b, claim.metric, window)?.iter().map(|p| p.difference).collect();
            if !d.is_empty() {
                windows.push(WindowDifference { window: name.into(), difference: t_interval(&d).into() });
            }
        }
        let mut tested = judge(claim, &pairs);
        tested.windows = windows;
        out.push(tested);
    }
    Ok(out)
}

/// `x` in the report's words: 3 significant figures, scientific below 1e-3.
pub fn p_words(p: f64) -> String {
    if p < 1e-3 {
        format!("{p:.1e}")
    } else {
        format!("{p:.3}")
    }
}

/// The verdict of `claim` on its paired seeds.
pub fn judge(claim: &ClaimSpec, pairs: &[PairedSeed]) -> TestedClaim {
    let d: Vec<f64> = pairs.iter().map(|p| p.difference).collect();
    let (bound, margin) = match claim.hypothesis {
        Hypothesis::Greater { bound } | Hypothesis::Less { bound } => (Some(bound), None),
        Hypothesis::Equivalent { margin } | Hypothesis::NoBetter { margin } => (None, Some(margin)),
    };
    let mut t = TestedClaim {
        id: claim.id.clone(),
        env: claim.env.clone(),
        claim: claim.relation(),
        a: claim.a.clone(),
        b: claim.b.clone(),
        text: claim.text.clone(),
        metric: claim.metric_words(),
        verdict: Verdict::NotRun,
        reason: "no complete trials of both planners".into(),
        difference: (!d.is_empty()).then(|| t_interval(&d).into()),
        margin,
        bound,
        alpha: claim.alpha,
        delta: claim.delta,
        registered: claim.registered,
        source: claim.source.clone(),
        headline: claim.headline,
        b_mean: (!pairs.is_empty()).then(|| pairs.iter().map(|p| p.b).sum::<f64>() / pairs.len() as f64),
        tests: None,
        minimum_detectable: None,
        seeds_at_delta: None,
        seeds_at_observed: None,
        windows: Vec::new(),
        per_seed: pairs.iter().map(|p| SeedDifference { seed: p.seed, difference: p.difference }).collect(),
    };
    match d.len() {
        0 => return t,
        1 => {
            (t.verdict, t.reason) = (Verdict::NotTestable, "one paired seed gives no interval".into());
            return t;
        }
        _ => {}
    }
    if claim.metric == Metric::Success {
        let at = |v: f64| pairs.iter().all(|p| p.a == v && p.b == v);
        let ceiling = if at(1.0) {
            Some("every episode of both planners in the window reached the goal (a ceiling)")
        } else if at(0.0) {
            Some("no episode of either planner in the window reached the goal (a floor)")
        } else {
            None
        };
        if let Some(why) = ceiling {
            (t.verdict, t.reason) = (Verdict::NotTestable, format!("{why}: no number of seeds of this figure decides it"));
            return t;
        }
    }
    let i = t_interval(&d);
    let t_model = i.std > 0.0;
    let key = format!("claim {} {}", claim.env, claim.id);
    let exact = |bound: f64, side: Side| sign_flip_p(&d, bound, side, &key);
    let tp = |bound: f64, side: Side| Some(one_sided_t(&d, bound, side).p).filter(|p| p.is_finite());
    let tests = match claim.hypothesis {
        Hypothesis::Greater { bound } => Tests {
            p_for: tp(bound, Side::Greater),
            p_against: tp(bound, Side::Less),
            exact_for: exact(bound, Side::Greater),
            exact_against: exact(bound, Side::Less),
            t_model,
        },
        Hypothesis::Less { bound } => Tests {
            p_for: tp(bound, Side::Less),
            p_against: tp(bound, Side::Greater),
            exact_for: exact(bound, Side::Less),
            exact_against: exact(bound, Side::Greater),
            t_model,
        },
        Hypothesis::Equivalent { margin } | Hypothesis::NoBetter { margin } => {
            let tost_p = Some(tost(&d, margin).p).filter(|p| p.is_finite());
            let exact_tost = exact(-margin, Side::Greater).zip(exact(margin, Side::Less)).map(|(l, u)| l.max(u));
            let (p_against, exact_against) = if matches!(claim.hypothesis, Hypothesis::NoBetter { .. }) {
                (tp(0.0, Side::Greater), exact(0.0, Side::Greater))
            } else {
                let min = |x: Option<f64>, y: Option<f64>| x.zip(y).map(|(x, y)| x.min(y));
                (min(tp(margin, Side::Greater), tp(-margin, Side::Less)), min(exact(margin, Side::Greater), exact(-margin, Side::Less)))
            };
            Tests { p_for: tost_p, p_against, exact_for: exact_tost, exact_against, t_model }
        }
    };
    let (p_for, p_against) = tests.deciding();
    let rejects = |p: Option<f64>| p.is_some_and(|p| p <= claim.alpha);
    let verdict = match (claim.hypothesis, rejects(p_for), rejects(p_against)) {
        (_, _, true) => Verdict::Contradicted,
        (Hypothesis::Greater { .. } | Hypothesis::Less { .. }, true, _) => Verdict::Supported,
        (Hypothesis::Equivalent { .. } | Hypothesis::NoBetter { .. }, true, _) => Verdict::Equivalent,
        (Hypothesis::NoBetter { .. }, false, false) => Verdict::Consistent,
        _ => Verdict::Inconclusive,
    };
    if t_model && matches!(claim.hypothesis, Hypothesis::Greater { .. } | Hypothesis::Less { .. }) {
        t.minimum_detectable = Some(minimum_detectable(d.len(), claim.alpha, POWER) * i.std);
        t.seeds_at_delta = claim.delta.and_then(|delta| seeds_needed(delta / i.std, claim.alpha, POWER));
        let bound = bound.unwrap_or(0.0);
        t.seeds_at_observed = seeds_needed((i.mean - bound).abs() / i.std, claim.alpha, POWER);
    }
    // An equivalence's seeds: TOST's within ±M at 80% power, at the observed SD, if the truth
    // were no difference (the design question) and at the observed mean (descriptive).
    if let (true, Hypothesis::Equivalent { margin } | Hypothesis::NoBetter { margin }) = (t_model, claim.hypothesis) {
        t.seeds_at_delta = seeds_needed_tost(0.0, margin / i.std, claim.alpha, POWER);
        t.seeds_at_observed = seeds_needed_tost(i.mean / i.std, margin / i.std, claim.alpha, POWER);
    }
    t.verdict = verdict;
    t.reason = reason(&t, &tests, &i);
    t.tests = Some(tests);
    t
}

/// Why the verdict, in words: the deciding test, and for a row that decides nothing what the
/// data rule out and what more seeds would take.
fn reason(t: &TestedClaim, tests: &Tests, i: &super::stats::Interval) -> String {
    let (p_for, p_against) = tests.deciding();
    let p = |p: Option<f64>| p.map_or("–".into(), p_words);
    let model =
        if tests.t_model { "t test".to_string() } else { format!("all {} paired differences equal {:.2}: no t model; exact sign-flip test", i.n, i.mean) };
    let alpha = t.alpha;
    let decided = match t.verdict {
        Verdict::Supported => format!("the claimed side's one-sided p = {} ≤ α = {alpha} ({model})", p(p_for)),
        Verdict::Equivalent => format!("both one-sided tests against ±{} reject, p = {} ≤ α = {alpha} ({model})", t.margin.unwrap_or(f64::NAN), p(p_for)),
        Verdict::Contradicted => format!("the other side's one-sided p = {} ≤ α = {alpha} ({model})", p(p_against)),
        Verdict::Consistent | Verdict::Inconclusive => {
            format!("neither side's one-sided test reaches α = {alpha}: p = {} for, {} against ({model})", p(p_for), p(p_against))
        }
        Verdict::NotTestable | Verdict::NotRun => return t.reason.clone(),
    };
    if !matches!(t.verdict, Verdict::Consistent | Verdict::Inconclusive) || !tests.t_model {
        return decided;
    }
    let mut out = format!("{decided}; a difference outside [{:.2}, {:.2}] is ruled out", i.low, i.high);
    if let Some(m) = t.margin {
        let shown = i.low.abs().max(i.high.abs());
        out.push_str(&format!(" (these data show equivalence only within ±{shown:.2}, not ±{m})"));
        let seeds = |n: Option<usize>| n.map_or("more than 100,000".to_string(), |n| n.to_string());
        out.push_str(&format!(
            "; equivalence within ±{m} at 80% power (TOST, the observed SD) needs {} seeds if the true difference is 0",
            seeds(t.seeds_at_delta)
        ));
        if i.mean.abs() >= m {
            out.push_str(&format!(", and none at the observed {:.2}, beyond the margin (descriptive)", i.mean));
        } else {
            out.push_str(&format!(", {} at the observed {:.2} (descriptive)", seeds(t.seeds_at_observed), i.mean));
        }
    }
    if let Some(mde) = t.minimum_detectable {
        out.push_str(&format!("; at n = {} the test detects |Δ − bound| ≥ {mde:.2} with 80% power", i.n));
    }
    match (t.delta, t.seeds_at_delta) {
        _ if t.margin.is_some() => {} // an equivalence's seeds are said above
        (Some(delta), Some(n)) => out.push_str(&format!("; δ = {delta} needs {n} seeds")),
        (Some(delta), None) if t.minimum_detectable.is_some() => out.push_str(&format!("; δ = {delta} needs more than 100,000 seeds")),
        _ => {}
    }
    if t.minimum_detectable.is_some() {
        let d = (i.mean - t.bound.unwrap_or(0.0)).abs();
        match t.seeds_at_observed {
            Some(n) => out.push_str(&format!("; the observed {d:.2} would need {n} (descriptive)")),
            None => out.push_str(&format!("; the observed {d:.2} would need more than 100,000 (descriptive)")),
        }
    }
    out
}

/// A reading's test against its base's of the same claim, as a change: the difference of the two
/// gaps, (A − B under the reading) − (A − B under the base), paired per seed, with its 95% t
/// interval (a verdict flipping between two wide intervals is not evidence that the reading
/// matters; this is). `None` when no seed is in both.
pub fn difference_in_differences(reading: &TestedClaim, base: &TestedClaim) -> Option<Difference> {
    let d: Vec<f64> = reading.per_seed.iter().filter_map(|r| base.per_seed.iter().find(|b| b.seed == r.seed).map(|b| r.difference - b.difference)).collect();
    (!d.is_empty()).then(|| t_interval(&d).into())
}

/// "mean [low, high] (n = …)", or "–" when not run.
pub fn difference_words(t: &TestedClaim) -> String {
    t.difference.map_or("–".into(), |d| d.words(2, false))
}

/// "last half: mean [low, high]; all planned: …", or "–" where there are none.
pub fn window_words(t: &TestedClaim) -> String {
    if t.windows.is_empty() {
        return "–".into();
    }
    t.windows.iter().map(|w| format!("{}: {}", w.window, w.difference.words(2, false))).collect::<Vec<_>>().join("; ")
}

/// "for: t 0.020, exact 0.062": the one-sided p of the side the verdict rests on (the claimed side,
/// or the other for a contradiction), in the t model and in the exact test.
pub fn p_cell(t: &TestedClaim) -> String {
    let Some(tests) = t.tests else { return "–".into() };
    let p = |p: Option<f64>| p.map_or("–".into(), p_words);
    let (side, tp, ep) =
        if t.verdict == Verdict::Contradicted { ("against", tests.p_against, tests.exact_against) } else { ("for", tests.p_for, tests.exact_for) };
    if tests.t_model {
        format!("{side}: t {}, exact {}", p(tp), p(ep))
    } else {
        format!("{side}: exact {} (no t model)", p(ep))
    }
}

/// "test fixed before the run" or "… after the results": when the claim's test (hypothesis,
/// metric, window, bound or margin) was fixed; its `source` says the same of δ.
pub fn registered_words(t: &TestedClaim) -> &'static str {
    match t.registered {
        Registered::Before => "test fixed before the run",
        Registered::After => "test fixed after the results",
    }
}

/// Markdown, one line per claim in `tested`, of a run whose manifest asks for `expected` seeds
/// (a test pairing fewer is marked, and judged only once they are all in). Unadjusted: the front
/// page judges the runs' claims as a family.
pub fn claims_markdown(tested: &[TestedClaim], expected: Option<usize>) -> String {
    let mut out = String::new();
    for t in tested {
        let so_far = t.so_far(expected).map_or(String::new(), |s| format!(" ({s})"));
        out.push_str(&format!(
            "- `{}` {} ({}): **{}**{so_far} (unadjusted): {}; difference, 95% CI: {}. {}. Its numbers ({}): {}.\n",
            t.id,
            t.claim,
            t.metric,
            t.verdict_words(expected),
            t.reason,
            difference_words(t),
            t.text,
            registered_words(t),
            t.source
        ));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::experiment::claim_spec::Window;

    fn claim(hypothesis: Hypothesis, metric: Metric) -> ClaimSpec {
        ClaimSpec {
            id: "c".into(),
            text: "A beats B".into(),
            env: "e".into(),
            a: "a".into(),
            b: "b".into(),
            metric,
            window: Window::Last20,
            hypothesis,
            delta: Some(1.0),
            alpha: 0.025,
            registered: Registered::Before,
            source: "here".into(),
            headline: false,
            line: 1,
        }
    }

    fn pairs(d: &[f64]) -> Vec<PairedSeed> {
        d.iter().enumerate().map(|(s, &d)| PairedSeed { seed: s as i64, a: d, b: 0.0, difference: d }).collect()
    }

    fn verdict(h: Hypothesis, d: &[f64]) -> Verdict {
        judge(&claim(h, Metric::Return), &pairs(d)).verdict
    }

    /// Every hypothesis against every kind of sample, each cell's intended verdict written first
    /// (from the rules in the module comment), then checked against `judge`.
    #[test]
    fn every_hypothesis_against_every_kind_of_sample() {
        use Verdict::*;
        let (g, l) = (Hypothesis::Greater { bound: 0.0 }, Hypothesis::Less { bound: 0.0 });
        let (eq, nb) = (Hypothesis::Equivalent { margin: 10.0 }, Hypothesis::NoBetter { margin: 10.0 });
        let above = [2.0, 3.0, 2.5, 3.5, 2.8];
        let below: Vec<f64> = above.iter().map(|v| -v).collect();
        let straddle = [-2.0, 3.0, 1.0, -1.5, 0.5];
        let small = [0.4, -0.3, 0.2, -0.1, 0.1];
        let far = [30.0, 32.0, 28.0, 31.0, 29.0];
        let cases: Vec<(&str, Hypothesis, Vec<f64>, Verdict)> = vec![
            ("greater, above 0", g, above.to_vec(), Supported),
            ("greater, below 0", g, below.clone(), Contradicted),
            ("greater, straddling 0", g, straddle.to_vec(), Inconclusive),
            ("greater, bound above the data", Hypothesis::Greater { bound: 5.0 }, above.to_vec(), Contradicted),
            ("less, below 0", l, below.clone(), Supported),
            ("less, above 0", l, above.to_vec(), Contradicted),
            ("equal positive ×5 (exact p = 1/32 > 0.025)", g, vec![0.2; 5], Inconclusive),
            ("equal positive ×6 (exact p = 1/64)", g, vec![0.2; 6], Supported),
            ("equal negative ×6", g, vec![-0.2; 6], Contradicted),
            ("all zero", g, vec![0.0; 6], Inconclusive),
            ("one seed", g, vec![1.0], NotTestable),
            ("equivalent, small differences", eq, small.to_vec(), Equivalent),
            ("equivalent, far beyond M", eq, far.to_vec(), Contradicted),
            ("equivalent, straddling M", eq, vec![5.0, 15.0, 2.0, 20.0, 8.0], Inconclusive),
            ("equivalent, equal inside ×5", eq, vec![1.0; 5], Inconclusive),
            ("equivalent, equal inside ×6", eq, vec![1.0; 6], Equivalent),
            ("no better, small differences", nb, small.to_vec(), Equivalent),
            ("no better, above 0", nb, above.to_vec(), Contradicted),
            ("no better, straddling and wide", nb, vec![-30.0, 25.0, 5.0, -12.0, 20.0], Consistent),
            ("no better, far below −M", nb, far.iter().map(|v| -v).collect(), Consistent),
        ];
        for (what, h, d, intended) in cases {
            let t = judge(&claim(h, Metric::Return), &pairs(&d));
            assert_eq!(t.verdict, intended, "{what}: {}", t.reason);
            assert!(!t.reason.contains("NaN"), "{what}: {}", t.reason);
        }
        assert_eq!(verdict(g, &[]), NotRun);
    }

    #[test]
    fn an_inconclusive_row_says_what_it_rules_out_and_what_seeds_would_take() {
        let t = judge(&claim(Hypothesis::Greater { bound: 0.0 }, Metric::Return), &pairs(&[-2.0, 3.0, 1.0, -1.5, 0.5]));
        let d = t.difference.unwrap();
        assert!(t.reason.contains(&format!("outside [{:.2}, {:.2}] is ruled out", d.ci_low.unwrap(), d.ci_high.unwrap())), "{}", t.reason);
        // MDE at n = 5, α = 0.025, 80% power: 1.68 SD (statsmodels TTestPower).
        let sd = t_interval(&[-2.0, 3.0, 1.0, -1.5, 0.5]).std;
        assert!((t.minimum_detectable.unwrap() / sd - 1.68).abs() < 0.01, "{:?}", t.minimum_detectable);
        assert!(t.seeds_at_delta.unwrap() > 5 && t.reason.contains("δ = 1 needs"), "{}", t.reason);
        // At the observed mean 0.2 with SD 2.06 (d ≈ 0.1), far more seeds than at δ = 1.
        assert!(t.seeds_at_observed.unwrap() > t.seeds_at_delta.unwrap() && t.reason.contains("(descriptive)"), "{}", t.reason);
    }

    #[test]
    fn an_inconclusive_equivalence_says_the_seeds_tost_needs_at_no_difference_and_at_the_observed() {
        let d = [5.0, 15.0, 2.0, 20.0, 8.0, -3.0];
        let t = judge(&claim(Hypothesis::Equivalent { margin: 10.0 }, Metric::Return), &pairs(&d));
        assert_eq!(t.verdict, Verdict::Inconclusive, "{}", t.reason);
        let i = t_interval(&d);
        let at_zero = seeds_needed_tost(0.0, 10.0 / i.std, 0.025, 0.8).unwrap();
        assert_eq!(t.seeds_at_delta, Some(at_zero));
        assert!(t.reason.contains(&format!("needs {at_zero} seeds if the true difference is 0")), "{}", t.reason);
        // The observed mean 7.83 lies inside ±10: more seeds than at 0, said as descriptive.
        assert!(t.seeds_at_observed.unwrap() > at_zero && t.reason.contains(&format!("at the observed {:.2} (descriptive)", i.mean)), "{}", t.reason);
        assert!(!t.reason.contains("δ = "), "an equivalence's seeds are said once: {}", t.reason);
        // Beyond the margin no number of seeds shows the equivalence.
        let t = judge(&claim(Hypothesis::Equivalent { margin: 10.0 }, Metric::Return), &pairs(&[-30.0, 25.0, -5.0, -32.0, 20.0, -40.0]));
        assert!(t.seeds_at_observed.is_none() && t.reason.contains("beyond the margin"), "{}", t.reason);
    }

    #[test]
    fn success_rates_tie_exactly_and_a_ceiling_is_not_testable() {
        // Five differences of one episode in five from different pairs: equal numbers, so the
        // exact test decides, and at n = 5 it cannot (2⁻⁵ > 0.025).
        let rates = [(1.0, 0.8), (0.4, 0.2), (0.6, 0.4), (1.0, 0.8), (0.8, 0.6)];
        let p: Vec<PairedSeed> = rates
            .iter()
            .enumerate()
            .map(|(s, &(a, b))| PairedSeed { seed: s as i64, a, b, difference: ((a * 5.0f64).round() - (b * 5.0f64).round()) / 5.0 })
            .collect();
        let t = judge(&claim(Hypothesis::Greater { bound: 0.0 }, Metric::Success), &p);
        assert_eq!(t.verdict, Verdict::Inconclusive, "{}", t.reason);
        assert!(!t.tests.unwrap().t_model && t.reason.contains("exact sign-flip"), "{}", t.reason);
        let ceiling: Vec<PairedSeed> = (0..5).map(|s| PairedSeed { seed: s, a: 1.0, b: 1.0, difference: 0.0 }).collect();
        let t = judge(&claim(Hypothesis::Greater { bound: 0.0 }, Metric::Success), &ceiling);
        assert_eq!(t.verdict, Verdict::NotTestable);
        assert!(t.reason.contains("a ceiling"), "{}", t.reason);
    }

    #[test]
    fn a_readings_change_is_its_gap_minus_its_bases_paired_per_seed() {
        let mut reading = example("e", "a > b", Verdict::Inconclusive, &[5.0, 1.0, 4.0], None);
        reading.per_seed[2].seed = 7; // seed 7: not in the base
        let base = example("e", "a > b", Verdict::Supported, &[2.0, 3.0, 9.0], None);
        let d = difference_in_differences(&reading, &base).unwrap();
        // Seeds 0 and 1 pair: 5 − 2 and 1 − 3.
        assert_eq!((d.n, d.mean), (2, 0.5));
        let i = t_interval(&[3.0, -2.0]);
        assert_eq!((d.ci_low, d.ci_high), (Some(i.low), Some(i.high)));
        reading.per_seed.truncate(0);
        assert_eq!(difference_in_differences(&reading, &base), None);
    }

    #[test]
    fn holm_turns_an_unadjusted_verdict_into_what_no_rejection_gives() {
        let t = judge(&claim(Hypothesis::Greater { bound: 0.0 }, Metric::Return), &pairs(&[2.0, 3.0, 2.5, 3.5, 2.8]));
        assert_eq!(t.family_verdict(Some(0.01)), Verdict::Supported);
        assert_eq!(t.family_verdict(Some(0.03)), Verdict::Inconclusive);
        let nb = judge(&claim(Hypothesis::NoBetter { margin: 10.0 }, Metric::Return), &pairs(&[0.4, -0.3, 0.2, -0.1, 0.1]));
        assert_eq!(nb.verdict, Verdict::Equivalent);
        assert_eq!(nb.family_verdict(Some(0.5)), Verdict::Consistent);
        assert_eq!(nb.tests.unwrap().family_p(), nb.tests.unwrap().p_for.zip(nb.tests.unwrap().p_against).map(|(f, a)| f.min(a)));
    }
}
