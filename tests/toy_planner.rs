//! A new planner is one file plus one registry line: this file is the whole of a toy planner
//! (settings, validation, the planner itself, its kind), `register(&CONSTANT)` its registry line
//! (for a planner inside the crate, the line goes into `plan::registry::BUILT_IN`), and it runs
//! through a manifest like the shipped ones.

use serde::{Deserialize, Serialize};

use mcts_cem::env::ActionBounds;
use mcts_cem::experiment::{run, Manifest, RunOptions};
use mcts_cem::plan::{Decision, DecisionStats, DecisionStreams, Dynamics, PlanError, Planner, PlannerConfig, PlannerSettings, Planners};
use mcts_cem::registry::{register, Settings, Typed};
use mcts_cem::settings::SettingError;

/// `kind = "constant"`: always the same action, `fraction` of the way from the low bound to the high one.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct ConstantConfig {
    fraction: f64,
}

struct ConstantPlanner(Vec<f64>);

impl Planner for ConstantPlanner {
    fn plan(&self, _obs: &[f64], _model: Option<&dyn Dynamics>, _streams: &mut DecisionStreams) -> Result<Decision, PlanError> {
        Ok(Decision { action: self.0.clone(), stats: DecisionStats::default(), explanation: Default::default() })
    }
}

impl Settings for ConstantConfig {
    fn validate(&self) -> Result<(), SettingError> {
        if (0.0..=1.0).contains(&self.fraction) {
            Ok(())
        } else {
            Err(SettingError::new("fraction", format!("= {} must lie in [0, 1]", self.fraction)))
        }
    }
}

impl PlannerSettings for ConstantConfig {
    fn needs_model(&self) -> bool {
        false
    }
    fn build(&self, bounds: &ActionBounds) -> Box<dyn Planner> {
        Box::new(ConstantPlanner(bounds.low.iter().zip(&bounds.high).map(|(lo, hi)| lo + self.fraction * (hi - lo)).collect()))
    }
}

static CONSTANT: Typed<Planners, ConstantConfig> = Typed::new("constant");

const MANIFEST: &str = r#"
name = "toy"
seeds = [0]
planned_episodes = 2
seed_episodes = 0

[[envs]]
name = "pendulum"
episode_steps = 12

[[planners]]
kind = "constant"
fraction = 0.75
"#;

#[test]
fn a_planner_in_one_file_and_one_registry_line_runs_through_a_manifest() {
    let _ = register(&CONSTANT); // the registry line (idempotent across tests in one binary)
    assert!(PlannerConfig::kinds().contains(&"constant"));
    assert!(register(&CONSTANT).unwrap_err().to_string().contains("already registered"));

    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("toy.toml");
    std::fs::write(&path, MANIFEST).unwrap();
    let manifest = Manifest::parse(&path, MANIFEST).unwrap();
    let opts = RunOptions { results: dir.path().join("results"), threads: 1, only: Vec::new(), shard: None, replace_stale: false, allow_code_change: false };
    let summary = run(&manifest, &opts).unwrap();
    assert_eq!(summary.completed.len(), 1, "{summary:?}");
    let trial = dir.path().join("results/toy/pendulum/constant");
    let trajectory = std::fs::read_to_string(trial.join("trajectory-0.csv")).unwrap();
    // Each episode: 4 decisions (12 raw steps at Pendulum's action repeat 3), then its final
    // observation with no action.
    let actions: Vec<&str> = trajectory.lines().skip(1).map(|l| l.split(',').nth(6).unwrap()).filter(|a| !a.is_empty()).collect();
    assert_eq!(actions.len(), 2 * 4, "two episodes of 4 decisions: {trajectory}");
    assert!(actions.iter().all(|a| a.parse::<f64>().unwrap() == 1.0), "pendulum's torque in [-2, 2] at 0.75: {actions:?}");
    // Its settings serialise into the trial's configuration like a shipped planner's.
    let json: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(trial.join("seed-0.json")).unwrap()).unwrap();
    assert_eq!(json["config"]["planner"], serde_json::json!({"kind": "constant", "fraction": 0.75}));

    // Bad input is caught as for any planner: the key, what was expected.
    let bad = Manifest::parse(&path, &MANIFEST.replace("0.75", "1.5")).unwrap_err().message;
    assert!(bad.contains("fraction") && bad.contains("[0, 1]"), "{bad}");
    let unknown = Manifest::parse(&path, &MANIFEST.replace("\"constant\"", "\"constnat\"")).unwrap_err().message;
    assert!(unknown.contains("\"constant\"") && unknown.contains("\"mcts-cem\""), "{unknown}");
}
