//! `mcts-cem estimate`: the number of trials of some manifests and their projected wall time on
//! this machine, from the `make bench` figures (`experiment::estimate`), counting only the
//! episodes not yet in `results/`.

use clap::Args;
use std::path::PathBuf;

use crate::error::{InputError, EXIT_NEEDS_CONFIRMATION};
use crate::experiment::estimate::{human, project, wall_seconds};
use crate::experiment::{Manifest, Rates};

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
    println!("{:<22} {:<44} {:>6} {:>12}", "manifest", "env / planner", "trials", "each (longest)");
    for path in &args.manifests {
        let manifest = Manifest::load(path)?;
        let projection = project(&manifest, Some(&args.results), &rates)?;
        for (key, n, seconds) in &projection.groups {
            println!("{:<22} {key:<44} {n:>6} {:>12}", manifest.name, human(*seconds));
        }
        if projection.groups.is_empty() {
            println!("{:<22} every trial is finished", manifest.name);
        }
        all.extend(projection.trials);
    }
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let wall = wall_seconds(&all, threads, cores);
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
