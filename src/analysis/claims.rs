//! The seed paper's claims (§5), per environment, and what a results set says of each: a claim
//! that A beats B is *supported* when the 95% interval of the paired difference A − B lies above
//! zero, *contradicted* when it lies below, and *not resolved* otherwise; a claim that A and B
//! are comparable is *consistent* when the interval contains zero (absence of a detected
//! difference, not proof of equality) and *contradicted* when it does not.

use super::metrics::{Comparison, METRICS};
use super::success::SUCCESS_METRICS;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Relation {
    /// A's figure is higher.
    Better,
    /// A's figure is lower (steps to the goal).
    Lower,
    Comparable,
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

pub const CLAIMS: &[Claim] = &[
    Claim {
        env: "pendulum",
        text: "“MCTS-CEM consistently outperforms MCTS-Random, [but] does not provide a significant improvement over CEM” (§5.1).",
        tests: &[("mcts-cem", "mcts-random", Relation::Better, LAST_20), ("mcts-cem", "cem", Relation::Comparable, LAST_20)],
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
        tests: &[("mcts-cem", "cem", Relation::Comparable, LAST_20)],
    },
];

/// One test of a claim against the comparisons, as a sentence; `None` without the comparison.
fn verdict(comparisons: &[Comparison], env: &str, (a, b, relation, metric): (&str, &str, Relation, &str)) -> Option<String> {
    let c = comparisons.iter().find(|c| c.env == env && c.a == a && c.b == b && c.metric == metric)?;
    let i = c.interval;
    let figure = if i.low.is_nan() {
        format!("{metric}: {a} − {b} = {:.2} over {} paired seed(s)", i.mean, i.n)
    } else {
        format!("{metric}: {a} − {b} = {:.2}, 95% CI [{:.2}, {:.2}] over {} paired seeds", i.mean, i.low, i.high, i.n)
    };
    let word = match (relation, i.sign()) {
        (_, None) if i.low.is_nan() => "not testable (one seed)",
        (Relation::Better, Some(true)) | (Relation::Lower, Some(false)) => "supported",
        (Relation::Better, Some(false)) | (Relation::Lower, Some(true)) => "contradicted (the difference goes the other way)",
        (Relation::Better | Relation::Lower, None) => "not resolved (the interval contains 0)",
        (Relation::Comparable, None) => "consistent (no difference detected; not proof of equality)",
        (Relation::Comparable, Some(_)) => "contradicted (the interval excludes 0)",
    };
    let claim = match relation {
        Relation::Better => format!("{a} > {b}"),
        Relation::Lower => format!("{a} < {b}"),
        Relation::Comparable => format!("{a} ≈ {b}"),
    };
    Some(format!("{claim}: **{word}**: {figure}."))
}

/// Markdown paragraphs, one per environment of `envs` that the paper makes a claim about.
pub fn claims_markdown(envs: &[&str], comparisons: &[Comparison]) -> String {
    let mut out = String::new();
    for claim in CLAIMS.iter().filter(|c| envs.contains(&c.env)) {
        out.push_str(&format!("**{}.** The paper: {}\n\n", claim.env, claim.text));
        for &test in claim.tests {
            let line =
                verdict(comparisons, claim.env, test).unwrap_or_else(|| format!("{} vs {} ({}): no complete trials of both here yet.", test.0, test.1, test.3));
            out.push_str(&format!("- {line}\n"));
        }
        out.push('\n');
    }
    out
}
