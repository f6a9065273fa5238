//! `mcts-cem replay`: step an environment from an explicit physical state through a list of
//! actions, one raw step per line (no action repeat), printing every observation exactly; or
//! (`--trajectory FILE --episode N`) re-run one recorded episode of a trial through its
//! environment, action repeat included, and check every observation, reward and state.

use clap::Args;
use std::fmt::Write;
use std::path::{Path, PathBuf};

use super::envs::default_config;
use crate::error::InputError;
use crate::experiment::{parse_trajectory, Provenance};

#[derive(Args)]
pub struct ReplayArgs {
    /// Environment name (see `mcts-cem envs`).
    #[arg(long, required_unless_present = "trajectory")]
    pub env: Option<String>,
    /// The physical state, comma-separated (Pendulum: θ,θ̇; Mountain Car: x,v).
    #[arg(long, allow_hyphen_values = true, required_unless_present = "trajectory")]
    pub state: Option<String>,
    /// CSV of actions: one raw step per line, comma-separated components, no header.
    #[arg(long, required_unless_present = "trajectory")]
    pub actions: Option<PathBuf>,
    /// A trial's `trajectory-<k>.csv`; its environment's settings come from the `seed-<k>.json`
    /// beside it.
    #[arg(long, conflicts_with_all = ["env", "state", "actions"], requires = "episode")]
    pub trajectory: Option<PathBuf>,
    /// The episode of `--trajectory` to re-run.
    #[arg(long)]
    pub episode: Option<usize>,
}

/// Re-run episode `episode` of the trajectory file `path` from its initial physical state:
/// each recorded (unclipped) action for its recorded raw steps, rewards summed; every
/// observation, reward and state must come out bit-identical. Exit 0 when they do, 1 otherwise.
fn replay_trajectory(path: &Path, episode: usize) -> anyhow::Result<i32> {
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| InputError::new(format!("{file}: {e}")))?;
    let episodes = parse_trajectory(&text).map_err(|e| InputError::new(format!("{file}: {e}")))?;
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("");
    let k = name.strip_prefix("trajectory-").and_then(|n| n.strip_suffix(".csv"));
    let json = k.map(|k| path.with_file_name(format!("seed-{k}.json")));
    let Some(json) = json.filter(|j| j.exists()) else {
        return Err(InputError::new(format!("{file}: expected a trial's trajectory-<k>.csv with its seed-<k>.json beside it")).into());
    };
    let provenance: Provenance =
        serde_json::from_str(&std::fs::read_to_string(&json)?).map_err(|e| InputError::new(format!("{}: does not parse: {e}", json.display())))?;
    let Some(recorded) = episodes.iter().find(|e| e.episode == episode) else {
        return Err(InputError::new(format!("{file}: no episode {episode} (it has {})", episodes.len())).into());
    };
    let mut env = provenance.config.env.build();
    let first = &recorded.steps[0];
    let mut mismatches = Vec::new();
    let mut check = |what: &str, i: usize, got: &[f64], want: &[f64]| {
        if got.iter().map(|x| x.to_bits()).ne(want.iter().map(|x| x.to_bits())) {
            mismatches.push(format!("step {i}: {what} {got:?}, recorded {want:?}"));
        }
    };
    check("observation", 0, &env.reset_to(&first.state), &first.obs);
    for (i, pair) in recorded.steps.windows(2).enumerate() {
        let (now, next) = (&pair[0], &pair[1]);
        let (action, raw_steps) = (now.action.as_ref().expect("a step row"), now.raw_steps.expect("a step row"));
        let mut reward = 0.0;
        let mut obs = Vec::new();
        for _ in 0..raw_steps {
            let step = env.step(action);
            reward += step.reward;
            obs = step.obs;
        }
        check("observation", i + 1, &obs, &next.obs);
        check("state", i + 1, &env.state(), &next.state);
        check("reward", i, &[reward], &[now.reward.expect("a step row")]);
    }
    let steps = recorded.steps.len() - 1;
    match mismatches.first() {
        None => {
            println!(
                "identical  {file} episode {episode}: {steps} agent steps replayed through {}, every observation, reward and state bit for bit",
                provenance.config.env.name()
            );
            Ok(0)
        }
        Some(first) => {
            println!("DIFFERENT  {file} episode {episode}: {} mismatches, the first at {first}", mismatches.len());
            Ok(1)
        }
    }
}

fn numbers(text: &str, what: &str) -> Result<Vec<f64>, InputError> {
    text.split(',').map(|s| s.trim().parse::<f64>().map_err(|_| InputError::new(format!("{what}: `{}` is not a number", s.trim())))).collect()
}

pub fn replay(args: ReplayArgs) -> anyhow::Result<i32> {
    if let (Some(path), Some(episode)) = (&args.trajectory, args.episode) {
        return replay_trajectory(path, episode);
    }
    let (name, state, actions) = (args.env.expect("clap requires it"), args.state.expect("clap requires it"), args.actions.expect("clap requires it"));
    let mut env = default_config(&name)?.build();
    let state = numbers(&state, "--state")?;
    if state.len() != env.state_size() {
        let msg = format!("--state: {name} takes {} state components, got {}", env.state_size(), state.len());
        return Err(InputError::new(msg).into());
    }
    let file = actions.display().to_string();
    let text = std::fs::read_to_string(&actions).map_err(|e| InputError::new(format!("{file}: {e}")))?;
    let dim = env.action_bounds().dim();
    let mut actions = Vec::new();
    for (i, line) in text.lines().enumerate().filter(|(_, l)| !l.trim().is_empty()) {
        let action = numbers(line, &format!("{file}:{}", i + 1))?;
        if action.len() != dim {
            return Err(InputError::new(format!("{file}:{}: {name} takes {dim} action components, got {}", i + 1, action.len())).into());
        }
        actions.push(action);
    }
    if actions.is_empty() {
        return Err(InputError::new(format!("{file}: no actions (one comma-separated action per line)")).into());
    }

    env.reset_to(&state);
    let mut out = String::from("step");
    for i in 0..env.observation_size() {
        write!(out, ",obs_{i}").unwrap();
    }
    out.push_str(",reward,terminated\n");
    for (i, action) in actions.iter().enumerate() {
        let step = env.step(action);
        write!(out, "{}", i + 1).unwrap();
        for x in &step.obs {
            write!(out, ",{x:?}").unwrap();
        }
        writeln!(out, ",{:?},{}", step.reward, step.terminated).unwrap();
        if step.terminated {
            break;
        }
    }
    print!("{out}");
    Ok(0)
}
