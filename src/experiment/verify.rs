//! `mcts-cem verify`: rerun the first episodes of finished trials in a scratch directory and
//! compare their rows of `seed-<k>.csv` and `trajectory-<k>.csv` byte for byte with the results tree, so a reader can
//! check that committed figures came from this code. Every random stream is keyed on the
//! episode index (docs/design.md §5), so a trial cut to its first N episodes runs them exactly as
//! the whole trial did.

use std::path::Path;

use super::trial_run::{run_trial, TrialContext};
use super::{plan_trials, Manifest, RunOptions, TrialPaths, TrialStatus};
use crate::error::InputError;

/// What one trial's check found.
#[derive(Debug, Clone, PartialEq)]
pub struct Verified {
    pub trial: String,
    pub episodes: usize,
    /// Of those, the planned ones (the rest are seed episodes, which exercise no planner).
    pub planned: usize,
    /// `None` when the rows are identical; otherwise the first differing line, both versions.
    pub difference: Option<String>,
}

/// Verify the finished trials of `manifest` in `results` that `only` selects, each over its first
/// `episodes` episodes. By default (`only` empty) one trial per planner (its first finished seed),
/// and (`episodes` none) through the first planned episode, whatever the seed episodes: the check
/// always exercises a planner.
pub fn verify(manifest: &Manifest, results: &Path, episodes: Option<usize>, only: &[String]) -> Result<Vec<Verified>, InputError> {
    let opts = RunOptions { results: results.to_path_buf(), threads: 1, only: only.to_vec(), shard: None, replace_stale: false, allow_code_change: false };
    // Finished trials, and finished trials whose rows no longer match their checksum (edited or
    // truncated since): those are what this compares.
    let done: Vec<_> = plan_trials(manifest, &opts)?
        .into_iter()
        .filter(|p| match &p.status {
            TrialStatus::Done => true,
            TrialStatus::Corrupt { path, .. } => {
                let paths = TrialPaths::new(results, &p.config);
                *path == paths.episodes || *path == paths.trajectory
            }
            _ => false,
        })
        .collect();
    // One seed per planner unless `--only` chose the trials.
    let mut seen: Vec<(String, String)> = Vec::new();
    let done: Vec<_> = done
        .into_iter()
        .filter(|p| {
            let key = (p.config.env.name().to_string(), p.config.planner_label.clone());
            let first = !seen.contains(&key);
            seen.push(key);
            !only.is_empty() || first
        })
        .collect();
    if done.is_empty() {
        return Err(InputError::new(format!("{}: no finished trial of {} to verify", results.join(&manifest.name).display(), manifest.path.display())));
    }
    let scratch = tempfile::tempdir().map_err(|e| InputError::new(format!("cannot create a scratch directory: {e}")))?;
    let mut out = Vec::new();
    for planned in done {
        let mut trial = planned.config.clone();
        // The first `episodes` episodes (by default through the first planned one): seed episodes
        // first, then planned ones.
        let episodes = episodes.unwrap_or(trial.seed_episodes + 1);
        trial.seed_episodes = episodes.min(trial.seed_episodes);
        trial.planned_episodes = episodes.min(trial.episodes()) - trial.seed_episodes;
        let ctx = TrialContext { results: scratch.path(), manifest_file: &manifest.path, threads: 1, on_episode: &|_, _, _| {} };
        let difference = match run_trial(&trial, &ctx) {
            Err(why) => Some(format!("the rerun failed: {why}")),
            Ok(_) => {
                let read = |path: &Path| std::fs::read_to_string(path).map_err(|e| InputError::new(format!("{}: {e}", path.display())));
                let (committed_paths, rerun_paths) = (TrialPaths::new(results, &planned.config), TrialPaths::new(scratch.path(), &trial));
                let first = trial.episodes();
                // seed-<k>.csv: the header and one row an episode.
                let rows = compare(&read(&committed_paths.episodes)?, &read(&rerun_paths.episodes)?, |i, _| i <= first);
                // trajectory-<k>.csv: the header and every row of the first episodes.
                let in_first = |i: usize, line: &str| i == 0 || line.split(',').next().and_then(|e| e.parse::<usize>().ok()).is_some_and(|e| e < first);
                let steps = compare(&read(&committed_paths.trajectory)?, &read(&rerun_paths.trajectory)?, in_first);
                rows.map(|d| format!("seed-{}.csv {d}", trial.seed)).or(steps.map(|d| format!("trajectory-{}.csv {d}", trial.seed)))
            }
        };
        out.push(Verified { trial: planned.config.id(), episodes: trial.episodes(), planned: trial.planned_episodes, difference });
    }
    Ok(out)
}

/// The first difference between the committed lines that `keep` selects (by index and text) and
/// the rerun's lines, if any.
fn compare(committed: &str, rerun: &str, keep: impl Fn(usize, &str) -> bool) -> Option<String> {
    let kept: Vec<&str> = committed.lines().enumerate().filter(|(i, l)| keep(*i, l)).map(|(_, l)| l).collect();
    let rerun: Vec<&str> = rerun.lines().collect();
    kept.iter()
        .zip(&rerun)
        .enumerate()
        .find(|(_, (a, b))| a != b)
        .map(|(i, (a, b))| format!("line {}: committed `{a}`, rerun `{b}`", i + 1))
        .or_else(|| (kept.len() != rerun.len()).then(|| format!("{} rows committed, {} rerun", kept.len(), rerun.len())))
}
