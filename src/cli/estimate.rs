//! `mcts-cem estimate`: the number of trials of some manifests and their projected wall time on
//! this machine, from the `make bench` figures (`experiment::estimate`), counting only the
//! episodes not yet in `results/`.

use clap::Args;
use std::path::{Path, PathBuf};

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
    /// Root of the results tree (finished episodes are not counted); by default the repository's
    /// `results/` (found from the working directory, else from the first manifest's path).
    #[arg(long)]
    results: Option<PathBuf>,
    /// The benchmark figures (plan.json, model.json); by default the repository's `results/bench`.
    #[arg(long)]
    bench: Option<PathBuf>,
    /// Exit 3 when the projection exceeds this many hours, unless `--confirmed`.
    #[arg(long, value_name = "HOURS")]
    limit_hours: Option<f64>,
    /// The run is wanted however long it takes (`make replicate CONFIRM=1`).
    #[arg(long)]
    confirmed: bool,
}

/// The repository the manifests belong to: the working directory when it has `results/bench`,
/// else the nearest directory above the first manifest that has it.
fn repository(manifests: &[PathBuf]) -> PathBuf {
    let has_bench = |dir: &Path| dir.join("results/bench/plan.json").exists();
    if has_bench(Path::new(".")) {
        return PathBuf::from(".");
    }
    let first = manifests.first().and_then(|m| std::fs::canonicalize(m).ok());
    first.as_deref().and_then(|m| m.ancestors().find(|d| has_bench(d)).map(Path::to_path_buf)).unwrap_or_else(|| PathBuf::from("."))
}

pub fn estimate(args: EstimateArgs) -> anyhow::Result<i32> {
    let repo = repository(&args.manifests);
    let bench = args.bench.clone().unwrap_or_else(|| repo.join("results/bench"));
    let results = args.results.clone().unwrap_or_else(|| repo.join(super::RESULTS));
    let rates = Rates::load(&bench).map_err(|e| InputError::new(e.to_string()))?;
    let threads = args.threads as usize;
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let mut all = Vec::new();
    let mut rows = Vec::new(); // (manifest, group, trials, longest)
    let mut totals = Vec::new(); // (manifest, trials, wall seconds)
    for path in &args.manifests {
        let manifest = Manifest::load(path)?;
        let projection = project(&manifest, Some(&results), &rates)?;
        for (key, n, seconds) in &projection.groups {
            rows.push((manifest.name.clone(), key.clone(), n.to_string(), human(*seconds)));
        }
        if projection.groups.is_empty() {
            rows.push((manifest.name.clone(), "every trial is finished".into(), "0".into(), "–".into()));
        }
        totals.push((manifest.name.clone(), projection.trials.len(), wall_seconds(&projection.trials, threads, cores)));
        all.extend(projection.trials);
    }
    let width = |cells: Vec<&String>, title: &str| cells.iter().map(|c| c.chars().count()).chain([title.chars().count()]).max().unwrap_or(0);
    let (wm, wg) = (width(rows.iter().map(|r| &r.0).collect(), "manifest"), width(rows.iter().map(|r| &r.1).collect(), "env / planner"));
    println!("{:<wm$}  {:<wg$}  {:>6}  {:>14}", "manifest", "env / planner", "trials", "each (longest)");
    for (m, g, n, longest) in &rows {
        println!("{m:<wm$}  {g:<wg$}  {n:>6}  {longest:>14}");
    }
    println!();
    for (m, n, seconds) in &totals {
        match n {
            0 => println!("{m:<wm$}  nothing left to run"),
            _ => println!("{m:<wm$}  {n:>4} trial(s) to run, projected {} on {threads} thread(s)", human(*seconds)),
        }
    }
    let wall = wall_seconds(&all, threads, cores);
    println!(
        "{} trial(s) to run; projected wall time on {threads} thread(s): {} (from {}: an upper bound on the machine that ran `make bench`, not on a slower one; run `make bench` here for this machine's)",
        all.len(),
        human(wall),
        bench.display()
    );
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
