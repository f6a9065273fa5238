//! `mcts-cem estimate`: the number of trials of some manifests and their projected wall time on
//! this machine, from the `make bench` figures (`experiment::estimate`), counting only the
//! episodes not yet in `results/`.

use clap::Args;
use std::path::PathBuf;

use crate::error::{InputError, EXIT_NEEDS_CONFIRMATION};
use crate::experiment::estimate::{human, makespan, trial_seconds};
use crate::experiment::{plan_trials, Manifest, Rates, RunOptions, TrialStatus};

#[derive(Args)]
pub struct EstimateArgs {
    /// Manifests (TOML) to estimate together.
    #[arg(required = true)]
    manifests: Vec<PathBuf>,
    /// Trials run in parallel.
    #[arg(long, default_value_t = 2, value_parser = clap::value_parser!(u16).range(1..))]
    threads: u16,
    /// Root of the results tree (finished episodes are not counted).
    #[arg(long, default_value = "results")]
    results: PathBuf,
    /// The benchmark figures (plan.json, model.json).
    #[arg(long, default_value = "results/bench")]
    bench: PathBuf,
    /// Exit 3 when the projection exceeds this many hours, unless `--confirmed`.
    #[arg(long, value_name = "HOURS")]
    limit_hours: Option<f64>,
    /// The run is wanted however long it takes (`make replicate CONFIRM=1`).
    #[arg(long)]
    confirmed: bool,
}

pub fn estimate(args: EstimateArgs) -> anyhow::Result<i32> {
    let rates = Rates::load(&args.bench).map_err(InputError::new)?;
    let threads = args.threads as usize;
    let mut all = Vec::new();
    println!("{:<28} {:<24} {:>6} {:>12}  (per trial, remaining episodes)", "manifest", "env / planner", "trials", "each");
    for path in &args.manifests {
        let manifest = Manifest::load(path)?;
        let opts = RunOptions { results: args.results.clone(), threads, only: Vec::new(), shard: None, replace_stale: false, allow_code_change: true };
        let planned = plan_trials(&manifest, &opts)?;
        let mut groups: Vec<(String, usize, f64)> = Vec::new();
        for p in &planned {
            let from = match p.status {
                TrialStatus::Done => continue,
                TrialStatus::Partial { episodes_done } => episodes_done,
                _ => 0,
            };
            let env = p.config.env.build();
            let seconds = trial_seconds(&p.config, from, env.observation_size(), env.action_bounds().dim(), &rates).map_err(InputError::new)?;
            all.push(seconds);
            let key = format!("{} / {}", p.config.env.name(), p.config.planner_label);
            match groups.iter_mut().find(|g| g.0 == key) {
                Some(g) => {
                    g.1 += 1;
                    g.2 = g.2.max(seconds);
                }
                None => groups.push((key, 1, seconds)),
            }
        }
        for (key, n, seconds) in &groups {
            println!("{:<28} {key:<24} {n:>6} {:>12}", manifest.name, human(*seconds));
        }
        if groups.is_empty() {
            println!("{:<28} every trial is finished", manifest.name);
        }
    }
    let wall = makespan(&all, threads);
    println!("{} trial(s) to run; projected wall time on {threads} thread(s): {} (from {}; an upper bound)", all.len(), human(wall), args.bench.display());
    if let Some(limit) = args.limit_hours {
        if wall > limit * 3600.0 && !args.confirmed {
            eprintln!(
                "the projection ({}) is over {limit} h: run the manifests in shards on several machines (README), or confirm (`make replicate CONFIRM=1`)",
                human(wall)
            );
            return Ok(EXIT_NEEDS_CONFIRMATION);
        }
    }
    Ok(0)
}
