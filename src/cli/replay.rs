//! `mcts-cem replay`: step an environment from an explicit physical state through a list of
//! actions, one raw step per line (no action repeat), printing every observation exactly.

use clap::Args;
use std::fmt::Write;
use std::path::PathBuf;

use super::envs::default_config;
use crate::error::InputError;

#[derive(Args)]
pub struct ReplayArgs {
    /// Environment name (see `mcts-cem envs`).
    #[arg(long)]
    pub env: String,
    /// The physical state, comma-separated (Pendulum: θ,θ̇; Mountain Car: x,v).
    #[arg(long, allow_hyphen_values = true)]
    pub state: String,
    /// CSV of actions: one raw step per line, comma-separated components, no header.
    #[arg(long)]
    pub actions: PathBuf,
}

fn numbers(text: &str, what: &str) -> Result<Vec<f64>, InputError> {
    text.split(',')
        .map(|s| s.trim().parse::<f64>().map_err(|_| InputError::new(format!("{what}: `{}` is not a number", s.trim()))))
        .collect()
}

pub fn replay(args: ReplayArgs) -> anyhow::Result<i32> {
    let mut env = default_config(&args.env)?.build();
    let state = numbers(&args.state, "--state")?;
    if state.len() != env.state_size() {
        let msg = format!("--state: {} takes {} state components, got {}", args.env, env.state_size(), state.len());
        return Err(InputError::new(msg).into());
    }
    let file = args.actions.display().to_string();
    let text = std::fs::read_to_string(&args.actions).map_err(|e| InputError::new(format!("{file}: {e}")))?;
    let dim = env.action_bounds().dim();
    let mut actions = Vec::new();
    for (i, line) in text.lines().enumerate().filter(|(_, l)| !l.trim().is_empty()) {
        let action = numbers(line, &format!("{file}:{}", i + 1))?;
        if action.len() != dim {
            return Err(InputError::new(format!("{file}:{}: {} takes {dim} action components, got {}", i + 1, args.env, action.len())).into());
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
