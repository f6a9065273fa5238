//! A manifest's `[[claims]]`: the tests its results are judged by, stated in data before (or,
//! said so, after) the results: which planners, which per-seed figure, which hypothesis about
//! the paired difference A − B, against which number, at which level.
//!
//! Every number is fixed in the metric's own units (a margin is never recomputed from the
//! results it judges), and `source` says where it came from. Parsed strictly, like the rest of
//! a manifest: an unknown key, a wrong type or an impossible value names the file, the line,
//! the claim and the key (`experiments/README.md`, "Claims").

use serde::Deserialize;

use crate::settings::{deserialize_table, quoted_list, SettingError};

/// The per-episode figure a claim compares.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Metric {
    /// The episode's return.
    Return,
    /// 1 when the episode reached the goal, else 0 (environments with a goal).
    Success,
    /// Raw steps of the episode: to the goal, or the whole episode when missed.
    Steps,
}

/// Which of a trial's planned episodes its per-seed figure averages (P planned episodes).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, serde::Serialize)]
pub enum Window {
    /// The last ⌈P/5⌉ (at least one): the paper's claims on returns.
    #[serde(rename = "last-20%")]
    Last20,
    /// The last ⌈P/2⌉.
    #[serde(rename = "last-half")]
    LastHalf,
    /// All P.
    #[serde(rename = "all-planned")]
    AllPlanned,
    /// The last one.
    #[serde(rename = "final")]
    Final,
    /// The first ⌈P/2⌉ (Sparse Mountain Car's "initially").
    #[serde(rename = "early-half")]
    EarlyHalf,
    /// The rest, the last ⌊P/2⌋ ("as more episodes are played").
    #[serde(rename = "late-half")]
    LateHalf,
}

impl Window {
    /// The episodes `[from, to)` of `planned` that this window averages.
    pub fn range(self, planned: usize) -> std::ops::Range<usize> {
        let from = match self {
            Window::Last20 => planned - planned.div_ceil(5).max(1),
            Window::LastHalf => planned - planned.div_ceil(2),
            Window::AllPlanned | Window::EarlyHalf => 0,
            Window::Final => planned.saturating_sub(1),
            Window::LateHalf => planned.div_ceil(2),
        };
        let to = if self == Window::EarlyHalf { planned.div_ceil(2) } else { planned };
        from..to
    }
}

/// What a claim asserts about the mean paired difference Δ = mean over seeds of (A − B).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Hypothesis {
    /// Δ > `bound` (one-sided).
    Greater { bound: f64 },
    /// Δ < `bound` (one-sided).
    Less { bound: f64 },
    /// |Δ| < `margin`: two one-sided tests, each at the claim's α.
    Equivalent { margin: f64 },
    /// "A brings no significant improvement over B" (Pendulum's words): a null claim, contradicted
    /// by Δ > 0 (one-sided), shown as an equivalence within ±`margin` (TOST), and otherwise
    /// *consistent* — no result can support a null claim but the equivalence.
    NoBetter { margin: f64 },
}

/// Whether a claim's numbers were fixed before the results it is judged on, or after them.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Registered {
    Before,
    After,
}

/// One `[[claims]]` entry, validated.
#[derive(Debug, Clone, PartialEq)]
pub struct ClaimSpec {
    /// Names the claim in the report (unique within the manifest).
    pub id: String,
    /// The claim in words, with where it comes from ("the paper, §5.1").
    pub text: String,
    /// The environment it is judged in (the manifest's only one when not given).
    pub env: String,
    pub a: String,
    pub b: String,
    pub metric: Metric,
    pub window: Window,
    pub hypothesis: Hypothesis,
    /// The smallest effect of interest, in the metric's units: what power and seeds needed are
    /// computed at.
    pub delta: Option<f64>,
    /// The one-sided level of each test (an equivalence: of each of its two tests).
    pub alpha: f64,
    pub registered: Registered,
    /// Where the numbers (bound, margin, δ) came from.
    pub source: String,
    /// Whether the report opens with this claim: the reader's question ("does A beat B?"),
    /// answered per environment before anything else.
    pub headline: bool,
    /// The manifest line of the entry.
    pub line: usize,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawClaim {
    id: String,
    claim: String,
    #[serde(default)]
    env: Option<String>,
    a: String,
    b: String,
    metric: Metric,
    window: Window,
    hypothesis: String,
    #[serde(default)]
    bound: Option<f64>,
    #[serde(default)]
    margin: Option<f64>,
    #[serde(default)]
    delta: Option<f64>,
    alpha: f64,
    registered: Registered,
    source: String,
    #[serde(default)]
    headline: bool,
}

/// The hypotheses a claim may state.
pub const HYPOTHESES: [&str; 4] = ["greater", "less", "equivalent", "no-better"];

impl ClaimSpec {
    /// Parse one `[[claims]]` table. `envs`: the manifest's environments; `labels`: the planners
    /// its analysis holds (its own and its bases').
    pub fn from_table(table: toml::Table, line: usize, envs: &[&str], labels: &[String]) -> Result<ClaimSpec, SettingError> {
        let raw: RawClaim = deserialize_table(table)?;
        let finite = |key: &str, v: f64| if v.is_finite() { Ok(v) } else { Err(SettingError::new(key, format!("= {v} must be a finite number"))) };
        let hypothesis = match raw.hypothesis.as_str() {
            "greater" | "less" => {
                if raw.margin.is_some() {
                    return Err(SettingError::new(
                        "margin",
                        format!("belongs to `hypothesis = \"equivalent\"`; a \"{}\" claim is tested against `bound`", raw.hypothesis),
                    ));
                }
                let bound = finite("bound", raw.bound.unwrap_or(0.0))?;
                if raw.hypothesis == "greater" {
                    Hypothesis::Greater { bound }
                } else {
                    Hypothesis::Less { bound }
                }
            }
            "equivalent" | "no-better" => {
                if raw.bound.is_some() {
                    return Err(SettingError::new("bound", "belongs to \"greater\" and \"less\" claims; an equivalence is tested against ±`margin`"));
                }
                let margin = raw.margin.ok_or_else(|| SettingError::new("margin", "is missing: an equivalence needs its margin M, in the metric's units"))?;
                if finite("margin", margin)? <= 0.0 {
                    return Err(SettingError::new("margin", format!("= {margin} must be greater than 0")));
                }
                if raw.hypothesis == "equivalent" {
                    Hypothesis::Equivalent { margin }
                } else {
                    Hypothesis::NoBetter { margin }
                }
            }
            other => return Err(SettingError::unknown_variant("hypothesis", other, &HYPOTHESES)),
        };
        if let Some(delta) = raw.delta {
            if finite("delta", delta)? <= 0.0 {
                return Err(SettingError::new("delta", format!("= {delta} must be greater than 0 (an effect size, in the metric's units)")));
            }
        }
        if !(raw.alpha > 0.0 && raw.alpha <= 0.5) {
            return Err(SettingError::new("alpha", format!("= {} must lie in (0, 0.5]: the one-sided level of each test", raw.alpha)));
        }
        for (key, value) in [("id", &raw.id), ("claim", &raw.claim), ("source", &raw.source)] {
            if value.trim().is_empty() {
                return Err(SettingError::new(key, "is empty"));
            }
        }
        let env = match raw.env {
            Some(env) if envs.contains(&env.as_str()) => env,
            Some(env) => {
                return Err(SettingError::new("env", format!("= \"{env}\" is not an environment of this manifest (its environments: {})", quoted_list(envs))))
            }
            None if envs.len() == 1 => envs[0].to_string(),
            None => return Err(SettingError::new("env", format!("is missing: the manifest has several environments ({})", quoted_list(envs)))),
        };
        for (key, label) in [("a", &raw.a), ("b", &raw.b)] {
            if !labels.contains(label) {
                let known: Vec<&str> = labels.iter().map(String::as_str).collect();
                return Err(SettingError::new(
                    key,
                    format!("= \"{label}\" names no planner of this manifest or its bases (planners: {})", quoted_list(&known)),
                ));
            }
        }
        if raw.a == raw.b {
            return Err(SettingError::new("b", format!("= \"{}\" is also `a`: a claim compares two planners", raw.b)));
        }
        Ok(ClaimSpec {
            id: raw.id,
            text: raw.claim,
            env,
            a: raw.a,
            b: raw.b,
            metric: raw.metric,
            window: raw.window,
            hypothesis,
            delta: raw.delta,
            alpha: raw.alpha,
            registered: raw.registered,
            source: raw.source,
            headline: raw.headline,
            line,
        })
    }

    /// "mcts-cem − cem > 0", "mcts-cem − cem within ±12.6", … : the hypothesis in symbols.
    pub fn hypothesis_words(&self) -> String {
        let d = format!("{} − {}", self.a, self.b);
        match self.hypothesis {
            Hypothesis::Greater { bound } => format!("{d} > {bound}"),
            Hypothesis::Less { bound } => format!("{d} < {bound}"),
            Hypothesis::Equivalent { margin } => format!("{d} within ±{margin}"),
            Hypothesis::NoBetter { margin } => format!("{d} not > 0 (equivalent within ±{margin})"),
        }
    }

    /// The claim as a relation between the planners, the way a reader states it: "mcts-cem >
    /// cem", "mcts-cem < cem" (a lower figure, such as steps to the goal), "mcts-cem ≈ cem (±4.19)",
    /// "mcts-cem no better than cem (±12.6)"; a non-zero bound is written in.
    pub fn relation(&self) -> String {
        let (a, b) = (&self.a, &self.b);
        let by = |bound: f64| if bound == 0.0 { String::new() } else { format!(" by {bound:+}") };
        match self.hypothesis {
            Hypothesis::Greater { bound } => format!("{a} > {b}{}", by(bound)),
            Hypothesis::Less { bound } => format!("{a} < {b}{}", by(bound)),
            Hypothesis::Equivalent { margin } => format!("{a} ≈ {b} (±{margin})"),
            Hypothesis::NoBetter { margin } => format!("{a} no better than {b} (±{margin})"),
        }
    }

    /// "last-20% mean return", "early success rate", "late mean steps": the per-seed figure.
    pub fn metric_words(&self) -> String {
        let window = match self.window {
            Window::Last20 => "last-20%",
            Window::LastHalf => "last-half",
            Window::AllPlanned => "all-planned",
            Window::Final => "final",
            Window::EarlyHalf => "early",
            Window::LateHalf => "late",
        };
        let metric = match self.metric {
            Metric::Return => "mean return",
            Metric::Success => "success rate",
            Metric::Steps => "mean steps (the episode's length when missed)",
        };
        format!("{window} {metric}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table(text: &str) -> toml::Table {
        text.parse().unwrap()
    }

    const OK: &str = "id = \"x\"\nclaim = \"A beats B\"\na = \"a\"\nb = \"b\"\nmetric = \"return\"\nwindow = \"last-20%\"\n\
                      alpha = 0.025\nregistered = \"before\"\nsource = \"stated here\"\n";

    fn parse(extra: &str) -> Result<ClaimSpec, SettingError> {
        ClaimSpec::from_table(table(&format!("{OK}{extra}")), 1, &["pendulum"], &["a".into(), "b".into()])
    }

    #[test]
    fn each_hypothesis_takes_its_own_number_and_refuses_the_others() {
        assert_eq!(parse("hypothesis = \"greater\"").unwrap().hypothesis, Hypothesis::Greater { bound: 0.0 });
        assert_eq!(parse("hypothesis = \"less\"\nbound = -4.19").unwrap().hypothesis, Hypothesis::Less { bound: -4.19 });
        assert_eq!(parse("hypothesis = \"equivalent\"\nmargin = 12.6").unwrap().hypothesis, Hypothesis::Equivalent { margin: 12.6 });
        assert_eq!(parse("hypothesis = \"no-better\"\nmargin = 12.6").unwrap().hypothesis, Hypothesis::NoBetter { margin: 12.6 });
        let key = |extra: &str| parse(extra).unwrap_err().key;
        assert_eq!(key("hypothesis = \"equivalent\""), "margin");
        assert_eq!(key("hypothesis = \"no-better\""), "margin");
        assert_eq!(key("hypothesis = \"no-better\"\nbound = 0.0\nmargin = 1.0"), "bound");
        assert_eq!(key("hypothesis = \"equivalent\"\nmargin = 0.0"), "margin");
        assert_eq!(key("hypothesis = \"equivalent\"\nmargin = 1.0\nbound = 1.0"), "bound");
        assert_eq!(key("hypothesis = \"greater\"\nmargin = 1.0"), "margin");
        assert_eq!(key("hypothesis = \"bigger\""), "hypothesis");
        assert_eq!(key("hypothesis = \"greater\"\nbound = nan"), "bound");
        assert_eq!(key("hypothesis = \"greater\"\ndelta = -1.0"), "delta");
        assert_eq!(key("hypothesis = \"greater\"\ncolour = 1"), "colour");
    }

    #[test]
    fn a_claim_names_planners_and_an_environment_the_manifest_has() {
        let with = |a: &str, b: &str| {
            let text = OK.replace("a = \"a\"", &format!("a = \"{a}\"")).replace("b = \"b\"", &format!("b = \"{b}\"")) + "hypothesis = \"greater\"";
            ClaimSpec::from_table(table(&text), 1, &["pendulum"], &["a".into(), "b".into()])
        };
        assert_eq!(with("a", "zz").unwrap_err().key, "b");
        assert_eq!(with("a", "a").unwrap_err().key, "b");
        assert_eq!(parse("hypothesis = \"greater\"\nenv = \"mountain\"").unwrap_err().key, "env");
        assert_eq!(parse("hypothesis = \"greater\"").unwrap().env, "pendulum");
        let two = ClaimSpec::from_table(table(&format!("{OK}hypothesis = \"greater\"")), 1, &["p", "q"], &["a".into(), "b".into()]);
        assert_eq!(two.unwrap_err().key, "env");
        let alpha = parse("hypothesis = \"greater\"").map(|_| ()).and(parse_alpha("0.7"));
        assert_eq!(alpha.unwrap_err().key, "alpha");
    }

    fn parse_alpha(alpha: &str) -> Result<(), SettingError> {
        let text = OK.replace("alpha = 0.025", &format!("alpha = {alpha}")) + "hypothesis = \"greater\"";
        ClaimSpec::from_table(table(&text), 1, &["pendulum"], &["a".into(), "b".into()]).map(|_| ())
    }

    #[test]
    fn windows_pick_the_episodes_the_report_has_always_used() {
        assert_eq!(Window::Last20.range(10), 8..10);
        assert_eq!(Window::Last20.range(30), 24..30);
        assert_eq!(Window::Last20.range(3), 2..3);
        assert_eq!(Window::LastHalf.range(5), 2..5);
        assert_eq!(Window::EarlyHalf.range(5), 0..3);
        assert_eq!(Window::LateHalf.range(5), 3..5);
        assert_eq!(Window::Final.range(10), 9..10);
        assert_eq!(Window::AllPlanned.range(10), 0..10);
    }
}
