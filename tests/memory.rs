//! Memory across decisions, kept exact: a planner that remembers (iCEM's warm start) gets back,
//! at each decision, what it returned at the episode's previous one, and nothing at an episode's
//! start; `explain` replays an episode's decisions to the one asked for, checking each.

use serde::{Deserialize, Serialize};

use crate::common::*;
use mcts_cem::env::ActionBounds;
use mcts_cem::experiment::{run as run_manifest, Manifest, RunOptions};
use mcts_cem::plan::{Decision, DecisionStats, DecisionStreams, Dynamics, Memory, PlanError, Planner, PlannerSettings, Planners};
use mcts_cem::registry::{register, Settings, Typed};
use mcts_cem::settings::SettingError;

/// `kind = "counting"`: its action is `step` · (how many decisions of this episode it has made
/// before), which only its memory knows.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct CountingConfig {
    step: f64,
}

struct CountingPlanner(f64);

impl Planner for CountingPlanner {
    fn plan(&self, obs: &[f64], model: Option<&dyn Dynamics>, streams: &mut DecisionStreams) -> Result<Decision, PlanError> {
        self.plan_with_memory(obs, model, streams, None).map(|(d, _)| d)
    }
    fn remembers(&self) -> bool {
        true
    }
    fn plan_with_memory(
        &self,
        _obs: &[f64],
        _model: Option<&dyn Dynamics>,
        _streams: &mut DecisionStreams,
        memory: Option<Memory>,
    ) -> Result<(Decision, Option<Memory>), PlanError> {
        let before = memory.and_then(|m| m.downcast::<usize>().ok()).map_or(0, |n| *n);
        let decision = Decision { action: vec![self.0 * before as f64], stats: DecisionStats::default(), explanation: Default::default() };
        Ok((decision, Some(Box::new(before + 1))))
    }
}

impl Settings for CountingConfig {
    fn validate(&self) -> Result<(), SettingError> {
        Ok(())
    }
}

impl PlannerSettings for CountingConfig {
    fn needs_model(&self) -> bool {
        false
    }
    fn build(&self, _bounds: &ActionBounds) -> Box<dyn Planner> {
        Box::new(CountingPlanner(self.step))
    }
}

static COUNTING: Typed<Planners, CountingConfig> = Typed::new("counting");

#[test]
fn the_runner_hands_a_planner_its_memory_within_an_episode_and_none_at_the_next_episodes_start() {
    let _ = register(&COUNTING);
    let text = "name = \"memory\"\nseeds = [0]\nplanned_episodes = 2\nseed_episodes = 0\n[[envs]]\nname = \"pendulum\"\nepisode_steps = 12\n\
                [[planners]]\nkind = \"counting\"\nstep = 0.25\n";
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("memory.toml");
    std::fs::write(&path, text).unwrap();
    let manifest = Manifest::parse(&path, text).unwrap();
    let opts = RunOptions { results: dir.path().join("results"), threads: 1, only: Vec::new(), shard: None, replace_stale: false, allow_code_change: false };
    assert_eq!(run_manifest(&manifest, &opts).unwrap().completed.len(), 1);
    let trajectory = std::fs::read_to_string(dir.path().join("results/memory/pendulum/counting/trajectory-0.csv")).unwrap();
    let actions: Vec<f64> = trajectory.lines().skip(1).filter_map(|l| l.split(',').nth(6).filter(|a| !a.is_empty())?.parse().ok()).collect();
    // Pendulum at action repeat 3: 4 decisions per 12-step episode, counting from 0 in each.
    assert_eq!(actions, vec![0.0, 0.25, 0.5, 0.75, 0.0, 0.25, 0.5, 0.75], "{trajectory}");
}

#[test]
fn an_icem_trial_runs_and_explain_replays_its_episode_to_the_decision_bit_for_bit() {
    let dir = tempfile::tempdir().unwrap();
    let results = dir.path().join("results");
    let manifest = dir.path().join("icem.toml");
    let text = std::fs::read_to_string(repo().join("tests/fixtures/checkpoint/tiny.toml"))
        .unwrap()
        .replace("name = \"checkpoint-fixture\"", "name = \"icem\"")
        .replace("kind = \"mcts-cem\"\nlabel = \"mcts-cem\"", "kind = \"icem\"\nlabel = \"icem\"")
        .replace("[planners.tree]\nsimulations = 6\nchildren = 2\nmax_depth = 2", "[planners.icem]\nbeta = 2.0");
    std::fs::write(&manifest, &text).unwrap();
    let out = run(&manifest, &results, &[], &[]);
    assert!(out.status.success(), "{}\n{text}", stderr(&out));
    let trial = results.join("icem/pendulum/icem");
    let csv = std::fs::read_to_string(trial.join("seed-0.csv")).unwrap();
    assert!(csv.lines().count() == 4, "1 seed + 2 planned episodes: {csv}");
    let json = dir.path().join("decision.json");
    let out = bin()
        .arg("explain")
        .arg(trial.join("seed-0.json"))
        .args(["--episode", "2", "--step", "4", "--report"])
        .arg(dir.path().join("report"))
        .args(["--json", json.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", stderr(&out));
    let data: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(data["matches"], true, "decision 4 after replaying 0 … 3 with their memory");
    assert_eq!(data["cem"]["iterations"].as_array().unwrap().len(), 2);

    let trajectory = std::fs::read_to_string(trial.join("trajectory-0.csv")).unwrap();
    let row = trajectory.lines().find(|l| l.starts_with("2,plan,1,")).unwrap().to_string();
    let recorded: f64 = row.split(',').nth(6).unwrap().parse().unwrap();
    // An earlier decision edited: the replay catches it, exit 1, naming the decision.
    std::fs::write(trial.join("trajectory-0.csv"), trajectory.replace(&row, &row.replacen(&format!(",{recorded},"), ",0.123,", 1))).unwrap();
    let out = bin()
        .arg("explain")
        .arg(trial.join("seed-0.json"))
        .args(["--episode", "2", "--step", "4", "--report"])
        .arg(dir.path().join("report"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    assert!(stderr(&out).contains("decision 1 chose") && stderr(&out).contains("0.123"), "{}", stderr(&out));
}
