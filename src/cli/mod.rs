//! The `mcts-cem` command line: `run`, `resume`, `estimate`, `verify`, `bench-report`, `analyze`,
//! `merge`, `envs`, `check-env`, `replay`, `explain`.

mod envs;
mod estimate;
mod replay;

use clap::{Args, Parser, Subcommand};
use std::path::{Path, PathBuf};

use crate::error::{InputError, EXIT_BAD_INPUT, EXIT_INTERRUPTED, EXIT_TRIAL_FAILED};
use crate::experiment::{plan_trials, run, Manifest, RunOptions, TrialStatus};

/// The results root every command defaults to: `run` writes `<RESULTS>/<manifest name>/`.
const RESULTS: &str = "results";
/// The report root: `analyze` of a tree inside [`RESULTS`] writes its figures and tables here.
const REPORT: &str = "report";

#[derive(Parser)]
#[command(name = "mcts-cem", version, about = "Replication suite for 'Boosting MCTS with Free Energy Minimization'")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run every trial of a manifest that is not finished (resuming interrupted ones).
    Run(RunArgs),
    /// The same as `run`: finished trials are skipped, interrupted ones continue.
    Resume(RunArgs),
    /// Trials and projected wall time of manifests on this machine, from `make bench`'s figures.
    Estimate(estimate::EstimateArgs),
    /// Rerun the first episodes of finished trials and compare their rows byte for byte.
    Verify(VerifyArgs),
    /// Write report/bench.md from results/bench/ (`make bench` runs it after the benchmarks).
    BenchReport(BenchReportArgs),
    /// Read a results directory and write its figures and summary table.
    Analyze(AnalyzeArgs),
    /// Combine results trees copied back from separate machines (shards) into one.
    Merge(MergeArgs),
    /// List the environments: observation and action sizes, bounds, episode length, repeat.
    Envs,
    /// Run gymnasium-style sanity checks on an environment.
    CheckEnv(envs::CheckEnvArgs),
    /// Step an environment from an explicit physical state through a CSV of actions.
    Replay(replay::ReplayArgs),
    /// Re-run one decision of a finished trial, check its action against the recorded one, and
    /// draw what the planner computed (CEM iterations, the search tree).
    Explain(ExplainArgs),
}

#[derive(Args)]
struct ExplainArgs {
    /// The trial's `seed-<k>.json` (its `trajectory-<k>.csv` beside it), e.g.
    /// results/pendulum/pendulum/mcts-cem/seed-0.json.
    #[arg(required_unless_present = "redraw")]
    trial: Option<PathBuf>,
    /// A planned episode of the trial.
    #[arg(long, required_unless_present = "redraw")]
    episode: Option<usize>,
    /// The decision (agent step) within the episode, from 0.
    #[arg(long, required_unless_present = "redraw")]
    step: Option<usize>,
    /// Also write the decision's data (what the figures draw) as JSON to FILE, for a notebook.
    #[arg(long, value_name = "FILE")]
    json: Option<PathBuf>,
    /// Draw the figures again from a decision's JSON (written by `--json`), without re-running it.
    #[arg(long, value_name = "FILE", conflicts_with_all = ["trial", "episode", "step", "json"])]
    redraw: Option<PathBuf>,
    /// Where the figures go (`<report>/explain/`).
    #[arg(long, default_value = REPORT)]
    report: PathBuf,
}

#[derive(Args)]
struct RunArgs {
    /// The manifest (TOML), e.g. experiments/smoke.toml.
    manifest: PathBuf,
    /// Trials run in parallel (results do not depend on it).
    #[arg(long, default_value_t = 2, value_parser = clap::value_parser!(u16).range(1..))]
    threads: u16,
    /// Root of the results tree.
    #[arg(long, default_value = RESULTS)]
    results: PathBuf,
    /// List the trials (identity, config hash, done / partial / new) without running.
    #[arg(long)]
    dry_run: bool,
    /// Run only the trials PATTERN matches (repeatable): whole components of the id
    /// `env/planner/seed-k`, e.g. `cem/seed-1` or `seed-3` (never `mcts-cem/seed-1` or `seed-30`).
    #[arg(long, value_name = "PATTERN")]
    only: Vec<String>,
    /// Run only the I-th of N disjoint slices of the trial list (I from 0), e.g. in a Slurm
    /// array `--shard $SLURM_ARRAY_TASK_ID/N` with N written out (never
    /// `$SLURM_ARRAY_TASK_COUNT`: a resubmitted single task sees a count of 1).
    #[arg(long, value_name = "I/N", value_parser = parse_shard)]
    shard: Option<(usize, usize)>,
    /// Move results of a changed configuration to `stale-<hash>/` and run the trial anew.
    #[arg(long)]
    replace_stale: bool,
    /// Resume trials that were started under a different git commit (recorded in provenance).
    #[arg(long)]
    allow_code_change: bool,
}

#[derive(Args)]
struct MergeArgs {
    /// The results root to merge into (created if needed; existing files are never overwritten).
    out: PathBuf,
    /// Results roots to merge (each holding `<manifest>/<env>/<planner>/...`).
    #[arg(required = true)]
    dirs: Vec<PathBuf>,
    /// Check that every trial of this manifest is there, complete, under its configuration hash.
    #[arg(long)]
    manifest: Option<PathBuf>,
}

#[derive(Args)]
struct VerifyArgs {
    /// The manifest whose results to check.
    manifest: PathBuf,
    /// Episodes to rerun per trial, from the first (by default: the seed episodes and the first
    /// planned episode, so a planner always runs).
    #[arg(long)]
    episodes: Option<usize>,
    /// Root of the results tree.
    #[arg(long, default_value = RESULTS)]
    results: PathBuf,
    /// Only the trials PATTERN matches (repeatable): whole components of the id
    /// `env/planner/seed-k`, e.g. `cem/seed-1`. Without it, one seed per planner.
    #[arg(long, value_name = "PATTERN")]
    only: Vec<String>,
}

#[derive(Args)]
struct BenchReportArgs {
    /// The benchmark figures.
    #[arg(long, default_value = "results/bench")]
    bench: PathBuf,
    /// The results tree whose complete trials check the projections.
    #[arg(long, default_value = RESULTS)]
    results: PathBuf,
    /// The manifests to project.
    #[arg(long, default_values = ["experiments/paper/pendulum.toml", "experiments/paper/sparse_mountain_car.toml", "experiments/paper/halfcheetah_run.toml", "experiments/paper/halfcheetah_flip.toml"])]
    manifests: Vec<PathBuf>,
    /// Trials at once in the projections.
    #[arg(long, default_value_t = 2)]
    threads: usize,
    #[arg(long, default_value = "report/bench.md")]
    out: PathBuf,
}

#[derive(Args)]
struct AnalyzeArgs {
    /// A manifest's results directory, e.g. results/smoke, or the results root (every manifest under
    /// it), or a manifest file, e.g. experiments/paper-2core/halfcheetah_run.toml: the directory `run`
    /// writes it to by default, `results/<its name>` (a manifest's name need not be its file's).
    results: PathBuf,
    /// Where figures and tables go (`<report>/<manifest>/`). Without it, `./report/`, and only for
    /// a results directory inside `./results/`: analysing anything else needs `--report`, so a
    /// scratch tree never rewrites the committed report.
    #[arg(long)]
    report: Option<PathBuf>,
    /// Also draw this per-episode column of `seed-<k>.csv` (`model_error`, `info_gain`, `sigma0`,
    /// `mu0_distance`, …) like the return, as `<env>-<COLUMN>.svg`; repeatable.
    #[arg(long = "metric", value_name = "COLUMN")]
    metrics: Vec<String>,
}

/// `I/N` with 0 ≤ I < N.
fn parse_shard(text: &str) -> Result<(usize, usize), String> {
    let (i, n) = text.split_once('/').ok_or_else(|| format!("`{text}`: expected I/N, e.g. 0/4"))?;
    let (i, n) = (i.trim().parse::<usize>().map_err(|e| format!("`{i}`: {e}"))?, n.trim().parse::<usize>().map_err(|e| format!("`{n}`: {e}"))?);
    if n == 0 || i >= n {
        return Err(format!("`{text}`: need 0 ≤ I < N"));
    }
    Ok((i, n))
}

/// Parse the arguments, run the command, return the exit code.
pub fn main() -> i32 {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(err) => {
            let code = if err.use_stderr() { EXIT_BAD_INPUT } else { 0 };
            let _ = err.print();
            return code;
        }
    };
    let result = match cli.command {
        Command::Run(args) | Command::Resume(args) => run_command(args),
        Command::Estimate(args) => estimate::estimate(args),
        Command::BenchReport(args) => bench_report_command(args),
        Command::Verify(args) => verify_command(args),
        Command::Analyze(args) => analyze_command(args),
        Command::Merge(args) => merge_command(args),
        Command::Envs => envs::list(),
        Command::CheckEnv(args) => envs::check(args),
        Command::Replay(args) => replay::replay(args),
        Command::Explain(args) => explain_command(args),
    };
    match result {
        Ok(code) => code,
        Err(err) => {
            eprintln!("error: {err:#}");
            if err.downcast_ref::<InputError>().is_some() {
                EXIT_BAD_INPUT
            } else {
                EXIT_TRIAL_FAILED
            }
        }
    }
}

/// Threads for the numerical kernels inside each trial (candle's gemm and element-wise ops read
/// `RAYON_NUM_THREADS`): the cores left per trial, so `--threads` trials never oversubscribe the
/// machine. Nested parallelism on a busy pool spins: with 2 trials on 2 cores, single-threaded
/// kernels made the smoke run 4.8× faster (20.2 s → 4.2 s wall), results byte-identical.
/// Set before any thread exists; a user's own `RAYON_NUM_THREADS` wins.
fn set_kernel_threads(trial_threads: usize) -> usize {
    if let Some(n) = std::env::var("RAYON_NUM_THREADS").ok().and_then(|v| v.parse::<usize>().ok()).filter(|&n| n > 0) {
        return n;
    }
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let n = (cores / trial_threads).max(1);
    std::env::set_var("RAYON_NUM_THREADS", n.to_string());
    n
}

fn run_command(args: RunArgs) -> anyhow::Result<i32> {
    let manifest = Manifest::load(&args.manifest)?;
    set_kernel_threads(args.threads as usize);
    let opts = RunOptions {
        results: args.results,
        threads: args.threads as usize,
        only: args.only,
        shard: args.shard,
        replace_stale: args.replace_stale,
        allow_code_change: args.allow_code_change,
    };
    if args.dry_run {
        let planned = plan_trials(&manifest, &opts)?;
        println!("{:<11} {:>9} {:<12} trial", "status", "episodes", "config");
        for p in &planned {
            let done = match &p.status {
                TrialStatus::Done => p.config.episodes(),
                TrialStatus::Partial { episodes_done, .. } => *episodes_done,
                _ => 0,
            };
            let episodes = format!("{done}/{}", p.config.episodes());
            println!("{:<11} {:>9} {:<12} {}", p.status.label(), episodes, &p.hash[..12], p.config.id());
        }
        return Ok(0);
    }
    writable_dir(&opts.results, "--results")?;
    crate::interrupt::install().map_err(|e| anyhow::anyhow!("cannot install the Ctrl-C handler: {e}"))?;
    let summary = run(&manifest, &opts)?;
    let out = opts.results.join(&manifest.name);
    if !summary.interrupted.is_empty() {
        eprintln!(
            "interrupted: the episodes in flight were abandoned; every finished episode is saved. {} trial(s) are partial \
             or not started: {}.\nRun `{}` again to resume them.",
            summary.interrupted.len(),
            summary.interrupted.join(", "),
            command_line()
        );
    }
    println!(
        "{}: {} trial(s) run ({} resumed), {} already done, {} failed, {} interrupted in {:.1} s; results in {}",
        manifest.path.display(),
        summary.completed.len(),
        summary.resumed,
        summary.skipped.len(),
        summary.failed.len(),
        summary.interrupted.len(),
        summary.seconds,
        out.display()
    );
    if !summary.interrupted.is_empty() {
        return Ok(EXIT_INTERRUPTED);
    }
    if summary.failed.is_empty() {
        return Ok(0);
    }
    eprintln!("failed trials (the others' results stand):");
    for (id, why) in &summary.failed {
        eprintln!("  {id}: {why}");
    }
    Ok(EXIT_TRIAL_FAILED)
}

fn merge_command(args: MergeArgs) -> anyhow::Result<i32> {
    let manifest = args.manifest.as_deref().map(Manifest::load).transpose()?;
    let trials = crate::experiment::merge(&args.out, &args.dirs, manifest.as_ref())?;
    println!("merged {trials} trial(s) into {}", args.out.display());
    Ok(0)
}

fn verify_command(args: VerifyArgs) -> anyhow::Result<i32> {
    let manifest = Manifest::load(&args.manifest)?;
    set_kernel_threads(1);
    let checked = crate::experiment::verify(&manifest, &args.results, args.episodes, &args.only)?;
    let mut differ = 0;
    for v in &checked {
        match &v.difference {
            None => println!("identical  {} ({})", v.trial, episodes_words(v)),
            Some(d) => {
                differ += 1;
                println!("DIFFERENT  {} ({}): {d}", v.trial, episodes_words(v));
            }
        }
    }
    println!("{} trial(s) checked against {}, {differ} different", checked.len(), args.results.join(&manifest.name).display());
    Ok(if differ == 0 { 0 } else { EXIT_TRIAL_FAILED })
}

/// "first 6 episodes: 5 seed, 1 planned".
fn episodes_words(v: &crate::experiment::Verified) -> String {
    let plural = |n: usize, what: &str| format!("{n} {what} episode{}", if n == 1 { "" } else { "s" });
    let first = if v.episodes == 1 { "the first episode".to_string() } else { format!("the first {} episodes", v.episodes) };
    match (v.episodes - v.planned, v.planned) {
        (_, 0) => format!("{first}: seed episodes only, no planner ran"),
        (0, p) => format!("{first}: {}", plural(p, "planned")),
        (s, p) => format!("{first}: {}, {}", plural(s, "seed"), plural(p, "planned")),
    }
}

fn bench_report_command(args: BenchReportArgs) -> anyhow::Result<i32> {
    let written = crate::experiment::bench_report(&args.bench, &args.results, &args.manifests, args.threads, &args.out)?;
    println!("wrote {}", written.display());
    Ok(0)
}

fn analyze_command(mut args: AnalyzeArgs) -> anyhow::Result<i32> {
    if args.results.is_file() && args.results.extension().is_some_and(|e| e == "toml") {
        let manifest = Manifest::load(&args.results)?;
        let tree = Path::new(RESULTS).join(&manifest.name);
        if !tree.is_dir() {
            return Err(InputError::new(format!(
                "{}: its results directory {} does not exist yet; run `mcts-cem run {}` first",
                args.results.display(),
                tree.display(),
                args.results.display()
            ))
            .into());
        }
        args.results = tree;
    }
    let report = match args.report {
        Some(report) => report,
        None if inside(&args.results, Path::new(RESULTS)) => PathBuf::from(REPORT),
        None => {
            return Err(InputError::new(format!(
                "{}: not inside ./results/, so its figures would overwrite ./report/ (the report of the committed results); \
                 say where they go with --report DIR",
                args.results.display()
            ))
            .into())
        }
    };
    writable_dir(&report, "--report")?;
    // `results/` itself: every manifest's tree under it, in name order.
    let root = !holds_trials(&args.results, 3) && holds_trials(&args.results, 4);
    let trees: Vec<PathBuf> = if !root {
        vec![args.results.clone()]
    } else {
        let mut dirs: Vec<PathBuf> = std::fs::read_dir(&args.results)?.flatten().map(|e| e.path()).filter(|p| holds_trials(p, 3)).collect();
        dirs.sort();
        dirs
    };
    let mut failed = 0;
    for tree in &trees {
        // Under `results/`, a manifest with no finished trial has nothing to report yet: said,
        // and the others analysed (`analyze` of that directory alone says it is bad input). A
        // failed trial among its trials is an error, named, after the others are analysed.
        if root {
            let trials = crate::analysis::trial_records(tree);
            if !trials.iter().any(|(_, r)| r.is_complete()) {
                let failures: Vec<_> = trials.iter().filter(|(_, r)| r.is_failed()).collect();
                for (json, r) in &failures {
                    eprintln!("error: {}: the trial failed: {}", json.display(), r.failure.as_deref().unwrap_or("no reason recorded"));
                }
                failed += failures.len();
                let (n, f) = (trials.len() - failures.len(), failures.len());
                println!("skipped {}: no trial finished yet ({n} under way or stopped, {f} failed)", tree.display());
                continue;
            }
        }
        for path in crate::analysis::analyze(tree, &report, &args.metrics)? {
            println!("wrote {}", path.display());
        }
    }
    if failed > 0 {
        eprintln!("error: {failed} failed trial(s) in manifests with no finished trial (above); the others are analysed");
        return Ok(1);
    }
    Ok(0)
}

fn explain_command(args: ExplainArgs) -> anyhow::Result<i32> {
    writable_dir(&args.report, "--report")?;
    let out = args.report.join("explain");
    // `<results>-<env>-<planner>-seed-<k>-episode-<e>-step-<s>`: a JSON from before the
    // `results` key (the committed decisions of 2026-12) keeps the name it was drawn under.
    let stem_of = |json: &serde_json::Value| {
        let trial = json["trial"].as_str().unwrap_or("trial").replace('/', "-");
        let results = json["results"].as_str().map(|r| format!("{r}-")).unwrap_or_default();
        format!("{results}{trial}-episode-{}-step-{}", json["episode"].as_u64().unwrap_or(0), json["step"].as_u64().unwrap_or(0))
    };
    if let Some(file) = &args.redraw {
        let text = std::fs::read_to_string(file).map_err(|e| InputError::new(format!("--redraw {}: {e}", file.display())))?;
        let json: serde_json::Value = serde_json::from_str(&text)
            .map_err(|e| InputError::new(format!("--redraw {}: not a decision's JSON (`explain --json` writes one): {e}", file.display())))?;
        if json.get("trial").is_none() || (json.get("cem").is_none() && json.get("tree").is_none()) {
            return Err(InputError::new(format!("--redraw {}: not a decision's JSON: expected the keys `trial` and `cem` or `tree`", file.display())).into());
        }
        std::fs::create_dir_all(&out)?;
        for path in crate::analysis::write_explain_figures(&json, &out, &stem_of(&json))? {
            println!("wrote {}", path.display());
        }
        return Ok(0);
    }
    let (Some(trial), Some(episode), Some(step)) = (&args.trial, args.episode, args.step) else {
        unreachable!("clap requires the trial, --episode and --step without --redraw")
    };
    let explained = crate::experiment::explain(trial, episode, step)?;
    if let Some(path) = &args.json {
        let text = serde_json::to_string_pretty(&explained.json)? + "\n";
        if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
            std::fs::create_dir_all(parent).map_err(|e| InputError::new(format!("--json {}: {e}", path.display())))?;
        }
        std::fs::write(path, text).map_err(|e| InputError::new(format!("--json {}: {e}", path.display())))?;
        println!("wrote {}", path.display());
    }
    std::fs::create_dir_all(&out)?;
    for path in crate::analysis::write_explain_figures(&explained.json, &out, &stem_of(&explained.json))? {
        println!("wrote {}", path.display());
    }
    if explained.matches {
        println!("reproduced: the re-run decision's action {:?} equals the recorded one, bit for bit", explained.action);
        Ok(0)
    } else if let Some(earlier) = &explained.earlier_mismatch {
        eprintln!(
            "error: not reproduced: replaying the episode to this decision, decision {} chose {:?}, the trial recorded {:?}",
            earlier.step, earlier.action, earlier.recorded
        );
        Ok(1)
    } else {
        eprintln!("error: not reproduced: the re-run decision chose {:?}, the trial recorded {:?}", explained.action, explained.recorded);
        Ok(1)
    }
}

/// Whether some `seed-<k>.json` lies `depth` directories below `dir` (3 for a manifest's results
/// tree `<env>/<planner>/`, 4 for the results root).
fn holds_trials(dir: &Path, depth: usize) -> bool {
    let Ok(entries) = std::fs::read_dir(dir) else { return false };
    entries.flatten().map(|e| e.path()).any(|p| {
        let name = p.file_name().and_then(|n| n.to_str()).unwrap_or("");
        if depth == 1 {
            name.starts_with("seed-") && name.ends_with(".json")
        } else {
            p.is_dir() && !name.starts_with("stale-") && holds_trials(&p, depth - 1)
        }
    })
}

/// `path` is, or can be made, a directory this process writes in: else one bad-input error that
/// names the flag, before anything runs.
/// The command as it was given, every argument shell-quoted where it needs to be, to paste back.
fn command_line() -> String {
    std::env::args()
        .map(|a| {
            if !a.is_empty() && a.chars().all(|c| c.is_ascii_alphanumeric() || "-_./=:,+@%".contains(c)) {
                a
            } else {
                format!("'{}'", a.replace('\'', "'\\''"))
            }
        })
        .collect::<Vec<_>>()
        .join(" ")
}

/// Whether `path` is `dir` or lies inside it, both as they resolve on disk (false when either
/// does not exist).
fn inside(path: &Path, dir: &Path) -> bool {
    match (path.canonicalize(), dir.canonicalize()) {
        (Ok(path), Ok(dir)) => path.starts_with(dir),
        _ => false,
    }
}

fn writable_dir(path: &Path, flag: &str) -> Result<(), InputError> {
    let bad = |why: &str| InputError::new(format!("{flag} {}: {why}", path.display()));
    let existing = path.ancestors().find(|a| a.exists()).unwrap_or(Path::new("."));
    if !existing.is_dir() {
        return Err(bad(&format!("{} is a file, expected a directory", existing.display())));
    }
    tempfile::tempdir_in(existing).map(drop).map_err(|e| bad(&format!("cannot write in {}: {e}", existing.display())))
}
