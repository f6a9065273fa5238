//! The seed paper's claims (§5), per environment, and the verdict a results set gives each test
//! of one, from the 95% interval of a paired difference A − B over seeds:
//! - *A beats B* ([`Relation::Better`], or [`Relation::Lower`] for steps to the goal): supported
//!   when the interval lies on the claimed side of zero, contradicted when it lies on the other,
//!   not resolved when it contains zero;
//! - *A brings no significant improvement over B* ([`Relation::NoBetter`], Pendulum's words): a
//!   null claim, which no interval can *support*: it is [`Verdict::Consistent`] when the interval
//!   does not lie above zero (it contains zero: no difference detected; or it lies below: A is
//!   significantly worse), contradicted when it lies above;
//! - *A ≈ B* ([`Relation::Within`], Flip's "nearly identical"), an equivalence test with a margin
//!   M stated before the results: supported only when the interval lies within ±M, contradicted
//!   when it lies wholly outside it, not resolved otherwise (an interval that merely contains 0).
//!
//! With one seed there is no interval, and no verdict ("not testable"). When every paired
//! difference is equal (success rates over few seeds; equal to within float rounding, as
//! 1.0 − 0.8 and 0.4 − 0.2 are) the t interval has no width worth reading; an exact sign test
//! decides the sign instead, at the rule's level of 0.025 a side: p = 2^(−n) a side, significant
//! only from 6 seeds.

use serde::{Deserialize, Serialize};

use super::metrics::{paired, Comparison, PlannerRow, SeedMetrics, METRICS, RETURN_WINDOWS};
use super::stats::{t_interval, Difference, Interval};
use super::success::{SUCCESS_METRICS, SUCCESS_WINDOW};

#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Relation {
    /// A's figure is higher.
    Better,
    /// A's figure is lower (steps to the goal).
    Lower,
    /// A's figure is not significantly higher.
    NoBetter,
    /// A's figure is within ±M of B's, M = this fraction of |B's mean|.
    Within(f64),
}

pub struct Claim {
    pub env: &'static str,
    /// The paper's words (abridged), with the section.
    pub text: &'static str,
    /// (A, B, relation, the figure of merit compared).
    pub tests: &'static [(&'static str, &'static str, Relation, &'static str)],
}

const LAST_20: &str = METRICS[1];
const EARLY: &str = SUCCESS_METRICS[0];
const LATE: &str = SUCCESS_METRICS[1];
const LATE_STEPS: &str = SUCCESS_METRICS[2];

/// Flip's equivalence margin, as a fraction of |CEM's mean last-20% return|: stated in
/// `experiments/paper-2core/halfcheetah_flip.toml` before any result was in.
pub const FLIP_MARGIN: f64 = 0.1;

pub const CLAIMS: &[Claim] = &[
    Claim {
        env: "pendulum",
        text: "“MCTS-CEM consistently outperforms MCTS-Random, [but] does not provide a significant improvement over CEM” (§5.1).",
        tests: &[("mcts-cem", "mcts-random", Relation::Better, LAST_20), ("mcts-cem", "cem", Relation::NoBetter, LAST_20)],
    },
    Claim {
        env: "sparse-mountain-car",
        text: "“Initially, CEM outperforms MCTS-CEM, but as more episodes are played, MCTS-CEM improves significantly, ultimately achieving higher maximum rewards than both CEM and MCTS-Random” (§5.2).",
        // Returns are 0 or 1 here, so the best return saturates: the claim is tested on success
        // (early and late halves of the planned episodes) and on steps to the goal.
        tests: &[
            ("cem", "mcts-cem", Relation::Better, EARLY),
            ("mcts-cem", "cem", Relation::Better, LATE),
            ("mcts-cem", "mcts-random", Relation::Better, LATE),
            ("mcts-cem", "cem", Relation::Lower, LATE_STEPS),
        ],
    },
    Claim {
        env: "halfcheetah-run",
        text: "“MCTS-CEM consistently outperforms both the CEM Planner and MCTS-Random” (§5.3).",
        tests: &[("mcts-cem", "cem", Relation::Better, LAST_20), ("mcts-cem", "mcts-random", Relation::Better, LAST_20)],
    },
    Claim {
        env: "halfcheetah-flip",
        text: "“MCTS-CEM and CEM exhibit nearly identical performance, with no significant advantage observed for the additional planning” (§5.4).",
        tests: &[("mcts-cem", "cem", Relation::Within(FLIP_MARGIN), LAST_20)],
    },
];

/// What a results set says of one test of a claim.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Verdict {
    /// A detected effect in the claimed direction, or an equivalence within a stated margin.
    Supported,
    /// A null claim ("no significant improvement") that the results do not contradict: no
    /// difference detected, or one against A. Not support: an absence of evidence.
    Consistent,
    Contradicted,
    NotResolved,
    /// One paired seed: no interval.
    NotTestable,
    /// No complete trials of both planners.
    NotRun,
}

impl Verdict {
    pub fn words(self) -> &'static str {
        match self {
            Verdict::Supported => "supported",
            Verdict::Consistent => "consistent",
            Verdict::Contradicted => "contradicted",
            Verdict::NotResolved => "not resolved",
            Verdict::NotTestable => "not testable (one seed)",
            Verdict::NotRun => "no results yet",
        }
    }
}

/// One test of a claim and its verdict: what `report/README.md`'s claims table shows, kept in
/// each analysed directory's `verdicts.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TestedClaim {
    pub env: String,
    /// "mcts-cem > cem", "mcts-cem ≈ cem (±M)", …
    pub claim: String,
    pub metric: String,
    pub verdict: Verdict,
    /// Why, in words ("the interval lies above 0").
    pub reason: String,
    /// The paired difference A − B (absent when not run).
    pub difference: Option<Difference>,
    /// The equivalence margin M, where the claim has one.
    pub margin: Option<f64>,
    /// The same paired difference over other windows of planned episodes: shown beside the
    /// verdict, never used for it (the rule stays as pre-stated).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub windows: Vec<WindowDifference>,
    /// Every paired seed's difference A − B, what the interval summarises (the claims figure
    /// draws each as a dot).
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

/// Every trial's figures over the other windows: returns ([`super::metrics::window_metrics`])
/// and Sparse Mountain Car's success ([`super::success::window_success`]).
#[derive(Default)]
pub struct Windows {
    pub returns: Vec<SeedMetrics>,
    pub success: Vec<SeedMetrics>,
}

impl Windows {
    /// A − B in `env` of `metric` over each other window that has paired seeds.
    fn differences(&self, env: &str, a: &str, b: &str, metric: &str) -> Vec<WindowDifference> {
        let sets: Vec<(&str, &[SeedMetrics], usize)> = if metric == LAST_20 {
            RETURN_WINDOWS.iter().enumerate().map(|(k, w)| (*w, self.returns.as_slice(), k)).collect()
        } else if metric == EARLY || metric == LATE {
            vec![(SUCCESS_WINDOW, self.success.as_slice(), 0)]
        } else if metric == LATE_STEPS {
            vec![(SUCCESS_WINDOW, self.success.as_slice(), 1)]
        } else {
            Vec::new()
        };
        sets.into_iter()
            .filter_map(|(window, set, k)| {
                let d = paired(set, env, a, b, k);
                (!d.is_empty()).then(|| WindowDifference { window: window.into(), difference: t_interval(&d).into() })
            })
            .collect()
    }
}

/// Whether every paired difference behind `i` is the same number: a spread of float rounding
/// alone (the same rational computed from different success-rate pairs, 1.0 − 0.8 and 0.4 − 0.2,
/// leaves a standard deviation near 1e-17, never exactly 0).
fn all_equal(i: &Interval) -> bool {
    i.std <= 1e-12 * i.mean.abs().max(1.0)
}

/// The exact one-sided sign test's p when all `n` differences lie on one side: 2^(−n); the rule's
/// level is 0.025 a side (a 95% interval's), so it decides from 6 seeds.
fn sign_test_p(n: usize) -> f64 {
    0.5f64.powi(n as i32)
}

/// The verdict of one relation on an interval; `margin` is M for [`Relation::Within`].
fn judge(relation: Relation, i: &Interval, margin: Option<f64>) -> (Verdict, String) {
    if i.low.is_nan() {
        return (Verdict::NotTestable, "one paired seed gives no interval".into());
    }
    // Every paired difference equal (a discrete figure, few seeds): the t interval has no width
    // worth reading; the exact sign test stands in, one-sided p = 2^(−n) for n differences of one
    // sign, significant at 0.025 a side from n = 6.
    let degenerate = all_equal(i) && i.mean.abs() > 1e-12;
    let sign = if degenerate { (sign_test_p(i.n) <= 0.025).then_some(i.mean > 0.0) } else { i.sign() };
    let (v, why) = match (relation, sign) {
        (Relation::Better, Some(true)) | (Relation::Lower, Some(false)) => (Verdict::Supported, "the interval excludes 0 on the claimed side"),
        (Relation::Better, Some(false)) | (Relation::Lower, Some(true)) => (Verdict::Contradicted, "the interval excludes 0 on the other side"),
        (Relation::Better | Relation::Lower, None) if degenerate => (Verdict::NotResolved, "the sign test is not significant"),
        (Relation::Better | Relation::Lower, None) => (Verdict::NotResolved, "the interval contains 0"),
        (Relation::NoBetter, Some(true)) => (Verdict::Contradicted, "the interval lies above 0: a significant improvement"),
        (Relation::NoBetter, Some(false)) => (Verdict::Consistent, "the interval lies below 0: A is significantly worse"),
        (Relation::NoBetter, None) if degenerate => (Verdict::Consistent, "the sign test is not significant: no difference detected"),
        (Relation::NoBetter, None) => (Verdict::Consistent, "the interval contains 0: no difference detected"),
        (Relation::Within(_), _) => return judge_within(i, margin),
    };
    let mut why = why.to_string();
    if degenerate {
        let p = sign_test_p(i.n);
        why.push_str(&format!(" (all {} paired differences equal {:.2}, a zero-width t interval; one-sided sign test p = {p:.3})", i.n, i.mean));
    } else if all_equal(i) {
        why.push_str(&format!(" (all {} paired differences are 0)", i.n));
    }
    (v, why)
}

/// Equivalence within ±M. The interval must lie within ±M (ends included) to support it, wholly
/// beyond it to contradict it. When every paired difference is equal the zero-width interval says
/// nothing of their spread; the exact sign test of each bound stands in (two one-sided tests: all
/// n differences strictly inside ±M, p = 2^(−n) per side, significant at the rule's 0.025 a side
/// from n = 6; all beyond one bound likewise). No margin (B's mean unknown) resolves nothing.
fn judge_within(i: &Interval, margin: Option<f64>) -> (Verdict, String) {
    let Some(m) = margin.filter(|m| m.is_finite() && *m >= 0.0) else {
        return (Verdict::NotResolved, "no equivalence margin: B's mean is not known".into());
    };
    if all_equal(i) {
        let p = sign_test_p(i.n);
        let significant = p <= 0.025;
        let all = format!("all {} paired differences equal {:.2}, a zero-width t interval; sign test p = {p:.3} per bound", i.n, i.mean);
        return match (i.mean.abs() < m, i.mean.abs() > m, significant) {
            (true, _, true) => (Verdict::Supported, format!("every difference lies within ±{m:.2} ({all})")),
            (_, true, true) => (Verdict::Contradicted, format!("every difference lies beyond ±{m:.2} ({all})")),
            _ => (Verdict::NotResolved, format!("the sign test against ±{m:.2} is not significant ({all})")),
        };
    }
    if i.low >= -m && i.high <= m {
        (Verdict::Supported, format!("the interval lies within ±{m:.2}"))
    } else if i.low > m || i.high < -m {
        (Verdict::Contradicted, format!("the interval lies wholly outside ±{m:.2}"))
    } else {
        (Verdict::NotResolved, format!("the interval reaches beyond ±{m:.2}"))
    }
}

/// Every test of every claim about `envs`, judged on `comparisons` (paired differences) and
/// `rows` (per planner means, for margins); each shown over the other `windows` too.
pub fn tested_claims(envs: &[&str], comparisons: &[Comparison], rows: &[PlannerRow], windows: &Windows) -> Vec<TestedClaim> {
    let mut out = Vec::new();
    for claim in CLAIMS.iter().filter(|c| envs.contains(&c.env)) {
        for &(a, b, relation, metric) in claim.tests {
            let margin = match relation {
                Relation::Within(fraction) => {
                    rows.iter().find(|r| r.env == claim.env && r.planner == b && r.metric == metric).map(|r| fraction * r.interval.mean.abs())
                }
                _ => None,
            };
            let text = match relation {
                Relation::Better => format!("{a} > {b}"),
                Relation::Lower => format!("{a} < {b}"),
                Relation::NoBetter => format!("{a} not significantly > {b}"),
                Relation::Within(fraction) => format!("{a} ≈ {b} (within ±M, M = {:.0}% of the magnitude of {b}'s mean)", fraction * 100.0),
            };
            let found = comparisons.iter().find(|c| c.env == claim.env && c.a == a && c.b == b && c.metric == metric);
            let windows = windows.differences(claim.env, a, b, metric);
            let tested = match found {
                None => TestedClaim {
                    env: claim.env.into(),
                    claim: text,
                    metric: metric.into(),
                    verdict: Verdict::NotRun,
                    reason: "no complete trials of both planners".into(),
                    difference: None,
                    margin,
                    windows,
                    per_seed: Vec::new(),
                },
                Some(c) => {
                    let (verdict, reason) = judge(relation, &c.interval, margin);
                    TestedClaim {
                        env: claim.env.into(),
                        claim: text,
                        metric: metric.into(),
                        verdict,
                        reason,
                        difference: Some(c.interval.into()),
                        margin,
                        windows,
                        per_seed: c.per_seed.iter().map(|&(seed, difference)| SeedDifference { seed, difference }).collect(),
                    }
                }
            };
            out.push(tested);
        }
    }
    out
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

/// Markdown paragraphs, one per claim with tests in `tested`, of a run whose manifest asks for
/// `expected` seeds (a test pairing fewer is marked, and judged only once they are all in).
pub fn claims_markdown(tested: &[TestedClaim], expected: Option<usize>) -> String {
    let mut out = String::new();
    for claim in CLAIMS.iter().filter(|c| tested.iter().any(|t| t.env == c.env)) {
        out.push_str(&format!("**{}.** The paper: {}\n\n", claim.env, claim.text));
        for t in tested.iter().filter(|t| t.env == claim.env) {
            let margin = t.margin.map_or(String::new(), |m| format!(", M = {m:.2}"));
            let so_far = t.so_far(expected).map_or(String::new(), |s| format!(" ({s})"));
            out.push_str(&format!(
                "- {} ({}): **{}**{so_far}: {}{margin}; {}: {}.\n",
                t.claim,
                t.metric,
                t.verdict_words(expected),
                t.reason,
                "difference, 95% CI",
                difference_words(t)
            ));
        }
        out.push('\n');
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::stats::t_interval;

    fn interval(low: f64, high: f64) -> Interval {
        Interval { n: 5, mean: (low + high) / 2.0, std: 1.0, low, high }
    }

    /// Every relation against every kind of interval, each cell's intended verdict written first
    /// (from the rules in the module comment), then checked against `judge`.
    #[test]
    fn every_relation_against_every_kind_of_interval() {
        use Verdict::*;
        let (above, below, straddle) = (interval(0.5, 3.0), interval(-3.0, -0.5), interval(-0.5, 3.0));
        let equal = |d: f64, n: usize| t_interval(&vec![d; n]);
        let one = t_interval(&[1.0]);
        let cases: Vec<(&str, Relation, Interval, Option<f64>, Verdict)> = vec![
            ("better, above 0", Relation::Better, above, None, Supported),
            ("better, below 0", Relation::Better, below, None, Contradicted),
            ("better, straddling 0", Relation::Better, straddle, None, NotResolved),
            ("better, equal positive ×5 (p = 1/16)", Relation::Better, equal(0.2, 5), None, NotResolved),
            ("better, equal positive ×6 (p = 1/32)", Relation::Better, equal(0.2, 6), None, Supported),
            ("better, equal negative ×6", Relation::Better, equal(-0.2, 6), None, Contradicted),
            ("better, equal negative ×5", Relation::Better, equal(-0.2, 5), None, NotResolved),
            ("better, all zero", Relation::Better, equal(0.0, 5), None, NotResolved),
            ("better, one seed", Relation::Better, one, None, NotTestable),
            ("lower, above 0", Relation::Lower, above, None, Contradicted),
            ("lower, below 0", Relation::Lower, below, None, Supported),
            ("lower, straddling 0", Relation::Lower, straddle, None, NotResolved),
            ("lower, equal negative ×6", Relation::Lower, equal(-3.0, 6), None, Supported),
            ("lower, equal positive ×6", Relation::Lower, equal(3.0, 6), None, Contradicted),
            ("lower, equal negative ×5", Relation::Lower, equal(-3.0, 5), None, NotResolved),
            ("lower, one seed", Relation::Lower, one, None, NotTestable),
            ("no better, above 0", Relation::NoBetter, above, None, Contradicted),
            ("no better, below 0", Relation::NoBetter, below, None, Consistent),
            ("no better, straddling 0", Relation::NoBetter, straddle, None, Consistent),
            ("no better, equal positive ×5 (not significant)", Relation::NoBetter, equal(0.2, 5), None, Consistent),
            ("no better, equal positive ×6 (significant)", Relation::NoBetter, equal(0.2, 6), None, Contradicted),
            ("no better, equal negative ×6", Relation::NoBetter, equal(-0.2, 6), None, Consistent),
            ("no better, all zero", Relation::NoBetter, equal(0.0, 4), None, Consistent),
            ("no better, one seed", Relation::NoBetter, one, None, NotTestable),
            ("within, inside ±M", Relation::Within(0.1), interval(-9.0, 9.5), Some(10.0), Supported),
            ("within, exactly ±M", Relation::Within(0.1), interval(-10.0, 10.0), Some(10.0), Supported),
            ("within, straddling M", Relation::Within(0.1), interval(-5.0, 12.0), Some(10.0), NotResolved),
            ("within, containing 0 but wider than ±M", Relation::Within(0.1), interval(-30.0, 25.0), Some(10.0), NotResolved),
            ("within, wholly above M", Relation::Within(0.1), interval(11.0, 40.0), Some(10.0), Contradicted),
            ("within, wholly below −M", Relation::Within(0.1), interval(-40.0, -10.5), Some(10.0), Contradicted),
            ("within, touching M from outside", Relation::Within(0.1), interval(10.0, 20.0), Some(10.0), NotResolved),
            ("within, equal inside ±M ×5 (p = 1/32 per bound > 0.025)", Relation::Within(0.1), equal(1.0, 5), Some(10.0), NotResolved),
            ("within, equal inside ±M ×6 (p = 1/64)", Relation::Within(0.1), equal(1.0, 6), Some(10.0), Supported),
            ("within, all zero ×5", Relation::Within(0.1), equal(0.0, 5), Some(10.0), NotResolved),
            ("within, all zero ×6", Relation::Within(0.1), equal(0.0, 6), Some(10.0), Supported),
            ("within, equal beyond M ×5", Relation::Within(0.1), equal(12.0, 5), Some(10.0), NotResolved),
            ("within, equal beyond M ×6", Relation::Within(0.1), equal(12.0, 6), Some(10.0), Contradicted),
            ("within, equal beyond M ×2", Relation::Within(0.1), equal(12.0, 2), Some(10.0), NotResolved),
            ("within, M = 0, all zero", Relation::Within(0.1), equal(0.0, 6), Some(0.0), NotResolved),
            ("within, M = 0, an interval", Relation::Within(0.1), interval(-0.5, 0.5), Some(0.0), NotResolved),
            ("within, no margin", Relation::Within(0.1), interval(-1.0, 1.0), None, NotResolved),
            ("within, one seed", Relation::Within(0.1), one, Some(10.0), NotTestable),
        ];
        for (what, relation, i, margin, intended) in cases {
            let (verdict, why) = judge(relation, &i, margin);
            assert_eq!(verdict, intended, "{what}: {why}");
            assert!(!why.contains("NaN"), "{what}: {why}");
        }
    }

    #[test]
    fn equivalence_needs_the_whole_interval_inside_the_margin() {
        let within = |l, h| judge(Relation::Within(0.1), &interval(l, h), Some(10.0)).0;
        assert_eq!(within(-9.0, 9.5), Verdict::Supported);
        // Contains 0, but reaches beyond M: only "not resolved".
        assert_eq!(within(-30.0, 25.0), Verdict::NotResolved);
        assert_eq!(within(-5.0, 12.0), Verdict::NotResolved);
        assert_eq!(within(11.0, 40.0), Verdict::Contradicted);
        assert_eq!(within(-40.0, -10.5), Verdict::Contradicted);
    }

    #[test]
    fn better_and_no_better_read_the_sign_of_the_interval() {
        assert_eq!(judge(Relation::Better, &interval(0.5, 3.0), None).0, Verdict::Supported);
        assert_eq!(judge(Relation::Better, &interval(-0.5, 3.0), None).0, Verdict::NotResolved);
        assert_eq!(judge(Relation::Lower, &interval(0.5, 3.0), None).0, Verdict::Contradicted);
        assert_eq!(judge(Relation::NoBetter, &interval(-0.5, 3.0), None).0, Verdict::Consistent);
        assert_eq!(judge(Relation::NoBetter, &interval(0.5, 3.0), None).0, Verdict::Contradicted);
        assert_eq!(judge(Relation::Better, &t_interval(&[1.0]), None).0, Verdict::NotTestable);
        // Equal differences: a sign test, p = 2^(1 − n): 5 seeds are not enough, 6 are.
        assert_eq!(judge(Relation::Better, &t_interval(&[0.2; 5]), None).0, Verdict::NotResolved);
        assert_eq!(judge(Relation::Better, &t_interval(&[0.2; 6]), None).0, Verdict::Supported);
        assert_eq!(judge(Relation::Lower, &t_interval(&[0.2; 6]), None).0, Verdict::Contradicted);
        assert_eq!(judge(Relation::NoBetter, &t_interval(&[0.2; 2]), None).0, Verdict::Consistent);
        assert_eq!(judge(Relation::Better, &t_interval(&[0.0; 3]), None).0, Verdict::NotResolved);
        // The statistics issue's case: five differences of 0.2 from different success-rate pairs
        // (std 4.8e-17, not 0) are a tie too, and 5 seeds do not decide it.
        let float_tie = [1.0 - 0.8, 0.4 - 0.2, 0.6 - 0.4, 1.0 - 0.8, 0.8 - 0.6];
        assert!(t_interval(&float_tie).std > 0.0, "the case needs a spread of rounding alone");
        assert_eq!(judge(Relation::Better, &t_interval(&float_tie), None).0, Verdict::NotResolved);
        let mut six = float_tie.to_vec();
        six.push(0.4 - 0.2);
        assert_eq!(judge(Relation::Better, &t_interval(&six), None).0, Verdict::Supported);
        // The tied equivalence follows the same level: 5 equal differences inside ±M do not show
        // it (2^−5 = 0.031 > 0.025 a side), 6 do.
        assert_eq!(judge_within(&t_interval(&[0.1; 5]), Some(1.0)).0, Verdict::NotResolved);
        assert_eq!(judge_within(&t_interval(&[0.1; 6]), Some(1.0)).0, Verdict::Supported);
    }

    #[test]
    fn the_flip_margin_is_a_tenth_of_cems_mean_and_missing_pairs_are_not_run() {
        let rows = vec![PlannerRow { env: "halfcheetah-flip".into(), planner: "cem".into(), metric: LAST_20, interval: t_interval(&[-40.0, -60.0]) }];
        let diffs = [1.0, -2.0, 2.5, 0.5, -1.0];
        let comparisons = vec![Comparison {
            env: "halfcheetah-flip".into(),
            a: "mcts-cem".into(),
            b: "cem".into(),
            metric: LAST_20,
            interval: t_interval(&diffs),
            method: "",
            per_seed: diffs.iter().enumerate().map(|(s, d)| (s as i64, *d)).collect(),
        }];
        let t = tested_claims(&["halfcheetah-flip", "halfcheetah-run"], &comparisons, &rows, &Windows::default());
        assert_eq!(t[0].env, "halfcheetah-run");
        assert_eq!((t[0].verdict, t[1].verdict), (Verdict::NotRun, Verdict::NotRun));
        let flip = &t[2];
        assert_eq!(flip.margin, Some(5.0));
        // mean 0.2, s = 1.79, t(0.975, 4) · s / √5 = 2.22: [−2.02, 2.42] ⊂ [−5, 5].
        assert_eq!(flip.verdict, Verdict::Supported, "{flip:?}");
        let d = flip.difference.unwrap();
        assert!(d.ci_high.unwrap() < 5.0 && d.ci_low.unwrap() > -5.0 && d.n == 5, "{d:?}");
    }
}
