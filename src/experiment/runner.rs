//! Running a manifest: check every trial's files, then run what is left on a rayon pool.

use indicatif::{FormattedDuration, HumanDuration, ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::path::PathBuf;
use std::time::{Duration, Instant};

use super::checkpoint::TrialState;
use super::error::TrialError;
use super::manifest::Manifest;
use super::provenance::{git_commit, kernels};
use super::store::{archive_stale, trial_status, TrialPaths, TrialStatus};
use super::trial::TrialConfig;
use super::trial_run::{run_trial, TrialContext, TrialEnd};
use crate::error::InputError;

#[derive(Debug, Clone)]
pub struct RunOptions {
    /// Root of the results tree (`results/` by default).
    pub results: PathBuf,
    pub threads: usize,
    /// Run only trials whose id (`env/planner/seed-k`) one of these matches (`matches_only`: whole components of the id).
    pub only: Vec<String>,
    /// `Some((i, n))`: run only the i-th of n disjoint slices of the trial list (trial j belongs
    /// to slice j mod n), as a Slurm array task would.
    pub shard: Option<(usize, usize)>,
    pub replace_stale: bool,
    pub allow_code_change: bool,
}

/// " In planners/cem/seed-1: `planner.horizon` 5 → 6." — the settings whose values differ between
/// the configuration a stale trial's provenance records and the one the manifest resolves to now
/// (empty when the provenance is not readable).
fn changed_settings(paths: &TrialPaths, now: &TrialConfig) -> String {
    let then: Option<serde_json::Value> = std::fs::read_to_string(&paths.provenance)
        .ok()
        .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
        .and_then(|mut p| p.get_mut("config").map(serde_json::Value::take));
    let (Some(then), Ok(now_value)) = (then, serde_json::to_value(now)) else { return String::new() };
    let mut changed = Vec::new();
    differences(&then, &now_value, "", &mut changed);
    if changed.is_empty() {
        return String::new();
    }
    let shown: Vec<&String> = changed.iter().take(5).collect();
    format!(" In {}: {}{}.", now.id(), shown.iter().map(|s| s.as_str()).collect::<Vec<_>>().join(", "), if changed.len() > 5 { ", …" } else { "" })
}

/// "`key` old → new" for every leaf where `a` and `b` differ (a key on one side only included).
fn differences(a: &serde_json::Value, b: &serde_json::Value, at: &str, out: &mut Vec<String>) {
    use serde_json::Value;
    let key = |k: &str| if at.is_empty() { k.to_string() } else { format!("{at}.{k}") };
    match (a, b) {
        (Value::Object(x), Value::Object(y)) => {
            let mut keys: Vec<&String> = x.keys().chain(y.keys()).collect();
            keys.sort();
            keys.dedup();
            for k in keys {
                differences(x.get(k).unwrap_or(&Value::Null), y.get(k).unwrap_or(&Value::Null), &key(k), out);
            }
        }
        (x, y) if x != y => {
            let show = |v: &Value| if v.is_null() { "(absent)".to_string() } else { v.to_string() };
            out.push(format!("`{at}` {} → {}", show(x), show(y)));
        }
        _ => {}
    }
}

/// Whether `--only PATTERN` selects the trial `id` (`env/planner/seed-k`): the pattern's
/// `/`-separated components are a run of whole components of the id, so `cem/seed-1` is
/// `pendulum/cem/seed-1` and never `pendulum/mcts-cem/seed-1`, and `seed-1` is never `seed-10`.
/// A planner's label also stands for its sweep variants (`mcts-cem` for `mcts-cem__lambda-0.1`).
pub fn matches_only(id: &str, pattern: &str) -> bool {
    let (id, pattern): (Vec<&str>, Vec<&str>) = (id.split('/').collect(), pattern.trim_matches('/').split('/').collect());
    let component = |got: &str, want: &str| got == want || got.split_once("__").is_some_and(|(label, _)| label == want);
    id.windows(pattern.len()).any(|w| w.iter().zip(&pattern).all(|(got, want)| component(got, want)))
}

/// One trial as the run saw it before starting.
#[derive(Debug, Clone)]
pub struct PlannedTrial {
    pub config: TrialConfig,
    pub hash: String,
    pub status: TrialStatus,
}

/// How a run ended, trial by trial, in manifest order.
#[derive(Debug, Default)]
pub struct RunSummary {
    pub skipped: Vec<String>,
    pub completed: Vec<String>,
    pub failed: Vec<(String, String)>,
    /// Trials left partial or not started because the run was interrupted (Ctrl-C, SIGTERM).
    pub interrupted: Vec<String>,
    /// Trials that continued from a checkpoint.
    pub resumed: usize,
    pub seconds: f64,
}

/// The trials selected by `--only`, with the status their files give them.
pub fn plan_trials(manifest: &Manifest, opts: &RunOptions) -> Result<Vec<PlannedTrial>, InputError> {
    let trials = manifest.trials()?;
    let selected: Vec<TrialConfig> = trials
        .into_iter()
        .enumerate()
        .filter(|(j, _)| opts.shard.is_none_or(|(i, n)| j % n == i))
        .map(|(_, t)| t)
        .filter(|t| opts.only.is_empty() || opts.only.iter().any(|p| matches_only(&t.id(), p)))
        .collect();
    if selected.is_empty() && opts.shard.is_some() && opts.only.is_empty() {
        return Ok(Vec::new());
    }
    if selected.is_empty() {
        return Err(InputError::new(format!("{}: no trial matches --only {}", manifest.path.display(), opts.only.join(", "))));
    }
    Ok(selected
        .into_iter()
        .map(|config| {
            let hash = config.hash();
            let status = trial_status(&TrialPaths::new(&opts.results, &config), &hash);
            PlannedTrial { config, hash, status }
        })
        .collect())
}

/// Refuse what must not run silently: results of another configuration, or a resume under
/// other code. Nothing is written before these checks pass.
fn preflight(manifest: &Manifest, planned: &[PlannedTrial], opts: &RunOptions) -> Result<(), InputError> {
    let stale: Vec<&PlannedTrial> = planned.iter().filter(|p| matches!(p.status, TrialStatus::Stale { .. })).collect();
    if !stale.is_empty() && !opts.replace_stale {
        let list: Vec<String> = stale.iter().take(5).map(|p| p.config.id()).collect();
        let changed = changed_settings(&TrialPaths::new(&opts.results, &stale[0].config), &stale[0].config);
        return Err(InputError::new(format!(
            "{}: {} trial(s) have results from a different configuration (changed manifest?): {}{}.{changed} \
             Rerun with --replace-stale to move the old files to stale-<hash>/ beside them, \
             or give the manifest a new `name`",
            manifest.path.display(),
            stale.len(),
            list.join(", "),
            if stale.len() > 5 { ", …" } else { "" }
        )));
    }
    // A checkpoint whose checksum holds but whose body this binary cannot read was written by
    // another version: redoing its trial would throw away finished episodes (hours, for Sparse
    // Mountain Car), so the run stops instead. (A checksum that fails means a damaged file: that
    // trial is redone, with a warning.)
    if let Some((p, path, why)) = planned.iter().find_map(|p| match &p.status {
        TrialStatus::Unreadable { path, why } => Some((p, path, why)),
        _ => None,
    }) {
        return Err(InputError::new(format!(
            "{}: trial {}: the checkpoint is intact (its checksum matches) but this binary cannot read it ({why}); \
             it was written by another version of mcts-cem. Resume the trial with the binary that wrote it \
             (its commit is in {}), or delete the checkpoint to redo the trial from its first episode",
            path.display(),
            p.config.id(),
            TrialPaths::new(&opts.results, &p.config).provenance.display()
        )));
    }
    if !opts.allow_code_change {
        let commit = git_commit();
        for p in planned.iter().filter(|p| matches!(p.status, TrialStatus::Partial { .. })) {
            let paths = TrialPaths::new(&opts.results, &p.config);
            if let Ok(state) = TrialState::load(&paths.checkpoint) {
                let started_with = state.machines.last().map_or("default", |m| m.kernels.as_str());
                if started_with != kernels() {
                    return Err(InputError::new(format!(
                        "{}: trial {} ran under the {started_with} matmul kernels and this binary has the {} ones \
                         (an earlier build's `avx512` feature): they sum in another order, so resuming is refused without \
                         --allow-code-change (the change is then recorded in its provenance)",
                        paths.checkpoint.display(),
                        p.config.id(),
                        kernels()
                    )));
                }
                if state.git_commit != commit {
                    return Err(InputError::new(format!(
                        "{}: trial {} was started under commit {} and this binary is {}; \
                         resuming under changed code is refused without --allow-code-change \
                         (the change is then recorded in its provenance)",
                        paths.checkpoint.display(),
                        p.config.id(),
                        state.git_commit,
                        commit
                    )));
                }
            }
        }
    }
    Ok(())
}

/// Run every selected trial that is not done, `opts.threads` at a time.
pub fn run(manifest: &Manifest, opts: &RunOptions) -> Result<RunSummary, InputError> {
    let started = Instant::now();
    let planned = plan_trials(manifest, opts)?;
    preflight(manifest, &planned, opts)?;
    for p in &planned {
        if let TrialStatus::Stale { found } = &p.status {
            let paths = TrialPaths::new(&opts.results, &p.config);
            let dest = archive_stale(&paths, found).map_err(|e| InputError::new(format!("{}: cannot move stale results aside: {e}", paths.dir.display())))?;
            eprintln!("moved stale results of {} to {}", p.config.id(), dest.display());
        }
    }

    for p in planned.iter().filter(|p| p.status == TrialStatus::Done) {
        let paths = TrialPaths::new(&opts.results, &p.config);
        paths.remove_leftovers(true).map_err(|e| InputError::new(format!("{}: cannot remove a leftover checkpoint: {e}", paths.dir.display())))?;
    }

    let mut summary = RunSummary::default();
    let todo: Vec<&PlannedTrial> = planned.iter().filter(|p| p.status != TrialStatus::Done).collect();
    summary.skipped = planned.iter().filter(|p| p.status == TrialStatus::Done).map(|p| p.config.id()).collect();

    let done_before = |p: &PlannedTrial| match p.status {
        TrialStatus::Partial { episodes_done, .. } => episodes_done,
        _ => 0,
    };
    let remaining: usize = todo.iter().map(|p| p.config.episodes() - done_before(p)).sum();
    let bar = progress_bar(remaining as u64, todo.len());
    // The log line's ETA counts planned episodes only: seed episodes take no planning, so a run's
    // first minutes of them would otherwise promise seconds for hours.
    let planned_left: u64 = todo.iter().map(|p| (p.config.episodes() - done_before(p).max(p.config.seed_episodes)) as u64).sum();
    let planned_done = std::sync::atomic::AtomicU64::new(0);
    let one_at_a_time = std::sync::Mutex::new(());
    let on_episode = |id: &str, episode: usize, ret: f64| {
        // Two trials finishing together would otherwise both log the second count.
        let _turn = one_at_a_time.lock().unwrap_or_else(|poisoned| poisoned.into_inner());
        bar.inc(1);
        if episode >= manifest.seed_episodes {
            planned_done.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        }
        let message = format!("{id} episode {episode} return {ret:.1}");
        if bar.is_hidden() {
            // stderr is a file or a pipe (nohup, a Slurm log): no bar is drawn, so each
            // finished episode gets one plain line instead.
            let planned = (planned_done.load(std::sync::atomic::Ordering::Relaxed), planned_left);
            eprintln!("{}", progress_line(&bar, todo.len(), planned, &message));
        }
        bar.set_message(message);
    };
    let ctx = TrialContext { results: &opts.results, manifest_file: &manifest.path, threads: opts.threads, on_episode: &on_episode };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(opts.threads)
        .build()
        .map_err(|e| InputError::new(format!("cannot start {} threads: {e}", opts.threads)))?;
    // Seed-major (seed 0 of every planner, then seed 1, …), taken from one queue in that
    // order as threads free up: the trials finished at any moment form paired sets. (rayon's
    // `par_iter` would split the list in halves.)
    let queue = seed_major(&todo, &manifest.seeds);
    let next = std::sync::atomic::AtomicUsize::new(0);
    let slots: Vec<std::sync::Mutex<Option<Result<TrialEnd, TrialError>>>> = queue.iter().map(|_| std::sync::Mutex::new(None)).collect();
    pool.scope(|scope| {
        for _ in 0..opts.threads.min(queue.len()) {
            scope.spawn(|_| loop {
                if crate::interrupt::requested() {
                    break; // no new trial after Ctrl-C
                }
                let i = next.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
                let Some(p) = queue.get(i) else { break };
                let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| run_trial(&p.config, &ctx)))
                    .unwrap_or_else(|panic| Err(TrialError::Panicked(panic_message(&panic))));
                *slots[i].lock().expect("a result slot") = Some(result);
            });
        }
    });
    // A trial never started (the run was interrupted) ends as an interrupted one.
    let outcomes = queue.iter().zip(slots).map(|(p, slot)| (p.config.id(), slot.into_inner().expect("a result slot").unwrap_or(Ok(TrialEnd::Interrupted))));
    summary.resumed = queue.iter().filter(|p| matches!(p.status, TrialStatus::Partial { .. })).count();
    bar.finish_and_clear();
    for (id, result) in outcomes {
        match result {
            Ok(TrialEnd::Complete) => summary.completed.push(id),
            Ok(TrialEnd::Interrupted) => summary.interrupted.push(id),
            Err(why) => summary.failed.push((id, why.to_string())),
        }
    }
    summary.seconds = started.elapsed().as_secs_f64();
    Ok(summary)
}

/// The trials in the order the runner takes them: by the seed's place in the manifest, then in
/// manifest order (environment, planner, sweep value).
fn seed_major<'a>(trials: &[&'a PlannedTrial], seeds: &[u64]) -> Vec<&'a PlannedTrial> {
    let mut queue = trials.to_vec();
    queue.sort_by_key(|p| seeds.iter().position(|&s| s == p.config.seed));
    queue
}

fn progress_bar(episodes: u64, trials: usize) -> ProgressBar {
    let bar = ProgressBar::with_draw_target(Some(episodes), ProgressDrawTarget::stderr());
    bar.set_style(
        ProgressStyle::with_template(&format!("{{elapsed_precise}} [{{bar:30}}] {{pos}}/{{len}} episodes of {trials} trial(s), ETA {{eta}}  {{msg}}"))
            .expect("a valid template")
            .progress_chars("=> "),
    );
    bar
}

/// The bar's state as one line of a log: elapsed, episodes done of all, trials, ETA, message.
/// The ETA is the run's mean pace over its planned episodes (`planned`: done, and all this run
/// had left when it started) times the planned episodes left (indicatif's own estimate follows
/// the last few episodes, and one quick seed episode made it read minutes for hours).
fn progress_line(bar: &ProgressBar, trials: usize, planned: (u64, u64), message: &str) -> String {
    let (done, all, elapsed) = (bar.position(), bar.length().unwrap_or(0), bar.elapsed());
    let eta = match time_left(elapsed, planned.0, planned.1) {
        Some(eta) => HumanDuration(eta).to_string(),
        None => "unknown until a planned episode ends".into(),
    };
    format!("{} {done}/{all} episodes of {trials} trial(s), ETA {eta}: {message}", FormattedDuration(elapsed))
}

/// The wall time the `all - done` planned episodes still to run will take at this run's mean
/// pace so far (`elapsed / done`; the seed episodes' few seconds count as planning time).
/// `done` and `all` count this run's episodes only, so a resumed run's pace is not flattered by
/// episodes an earlier run finished. `None` before the first planned episode ends (no pace yet).
fn time_left(elapsed: Duration, done: u64, all: u64) -> Option<Duration> {
    (done > 0).then(|| elapsed.mul_f64(all.saturating_sub(done) as f64 / done as f64))
}

fn panic_message(panic: &Box<dyn std::any::Any + Send>) -> String {
    panic.downcast_ref::<String>().cloned().or_else(|| panic.downcast_ref::<&str>().map(|s| s.to_string())).unwrap_or_else(|| "unknown panic".into())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn time_left_is_the_mean_pace_times_the_episodes_left() {
        let minutes = |m: u64| Duration::from_secs(60 * m);
        // 2 episodes in 10 min: 5 min each, 8 left.
        assert_eq!(time_left(minutes(10), 2, 10), Some(minutes(40)));
        assert_eq!(time_left(minutes(30), 3, 4), Some(minutes(10)));
        assert_eq!(time_left(minutes(30), 4, 4), Some(Duration::ZERO));
        // More done than counted (an undercount) never underflows.
        assert_eq!(time_left(minutes(30), 5, 4), Some(Duration::ZERO));
        // No planned episode yet: no pace to project from.
        assert_eq!(time_left(minutes(7), 0, 3), None);
    }

    #[test]
    fn trials_are_taken_seed_major() {
        let text = "name = \"t\"\nseeds = [4, 2]\nplanned_episodes = 1\n[[envs]]\nname = \"pendulum\"\n\
                    [[planners]]\nkind = \"random\"\nlabel = \"a\"\n[[planners]]\nkind = \"random\"\nlabel = \"b\"\n";
        let manifest = Manifest::parse(std::path::Path::new("t.toml"), text).unwrap();
        let planned: Vec<PlannedTrial> =
            manifest.trials().unwrap().into_iter().map(|config| PlannedTrial { hash: config.hash(), config, status: TrialStatus::New }).collect();
        let refs: Vec<&PlannedTrial> = planned.iter().collect();
        let ids: Vec<String> = seed_major(&refs, &manifest.seeds).iter().map(|p| p.config.id()).collect();
        assert_eq!(ids, ["pendulum/a/seed-4", "pendulum/b/seed-4", "pendulum/a/seed-2", "pendulum/b/seed-2"]);
    }

    #[test]
    fn only_matches_runs_of_whole_path_components() {
        let id = "pendulum/random__action_repeat-2/seed-7";
        for yes in [
            "seed-7",
            "random__action_repeat-2",
            "random__action_repeat-2/seed-7",
            "pendulum/random__action_repeat-2",
            id,
            "/seed-7",
            "random",
            "random/seed-7",
        ] {
            assert!(matches_only(id, yes), "{yes}");
        }
        for no in ["action_repeat-2/seed-7", "action_repeat-2", "seed-", "seed-70", "pendulum/seed-7", "rand", "seed-7/pendulum", ""] {
            assert!(!matches_only(id, no), "{no}");
        }
        assert!(matches_only("pendulum/cem/seed-1", "cem/seed-1"));
        assert!(!matches_only("pendulum/mcts-cem/seed-1", "cem/seed-1"));
        assert!(!matches_only("pendulum/cem/seed-10", "cem/seed-1"));
    }
}
