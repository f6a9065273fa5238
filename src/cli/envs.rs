//! `mcts-cem envs` and `mcts-cem check-env`.

use clap::Args;

use crate::env::{check_env, EnvConfig};
use crate::error::{InputError, EXIT_TRIAL_FAILED};

#[derive(Args)]
pub struct CheckEnvArgs {
    /// Environment name (see `mcts-cem envs`).
    pub name: String,
    /// Random steps for the finiteness check.
    #[arg(long, default_value_t = 1000)]
    pub steps: usize,
}

/// The default settings of environment `name`, or a bad-input error listing the names.
pub fn default_config(name: &str) -> Result<EnvConfig, InputError> {
    EnvConfig::from_table(name, toml::Table::new()).map_err(|e| InputError::new(format!("environment: {e}")))
}

pub fn list() -> anyhow::Result<i32> {
    println!("{:<22} {:>4} {:>7}  {:<22} {:>13} {:>7}", "name", "obs", "action", "action bounds", "episode steps", "repeat");
    for name in EnvConfig::names() {
        let config = default_config(name)?;
        let env = config.build();
        let b = env.action_bounds();
        let bounds = if b.low.iter().all(|&l| l == b.low[0]) && b.high.iter().all(|&h| h == b.high[0]) {
            format!("[{}, {}]^{}", b.low[0], b.high[0], b.dim())
        } else {
            format!("{:?}..{:?}", b.low, b.high)
        };
        println!("{:<22} {:>4} {:>7}  {:<22} {:>13} {:>7}", name, env.observation_size(), b.dim(), bounds, config.episode_steps(), config.action_repeat());
    }
    Ok(0)
}

pub fn check(args: CheckEnvArgs) -> anyhow::Result<i32> {
    let config = default_config(&args.name)?;
    let checks = check_env(&|| config.build(), args.steps);
    let mut failed = 0;
    for c in &checks {
        match &c.failure {
            None => println!("ok    {}", c.claim),
            Some(why) => {
                failed += 1;
                println!("FAIL  {}: {why}", c.claim);
            }
        }
    }
    println!("{}: {} passed, {failed} failed", args.name, checks.len() - failed);
    Ok(if failed == 0 { 0 } else { EXIT_TRIAL_FAILED })
}
