//! The fault suite: a real child process killed with SIGKILL at chosen and at random points
//! (mid-write, mid-training, anywhere), a full disk, corrupt files, NaN returns, and a check
//! that a run writes only inside `results/`, `report/` and the temp dir. Every fault ends with
//! the finished episodes kept, the run resumable to byte-identical results, and a clear word.

use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use rand::RngExt;

use crate::common::*;

/// Two planners (one model-based), two seeds, five episodes: training before each planned
/// episode, dozens of atomic writes.
fn killable() -> String {
    let cem = TINY_CEM.replace("planned_episodes = 2", "planned_episodes = 4").replace("hidden = 8", "hidden = 16").replace("epochs = 2", "epochs = 40");
    format!("{}\n[[planners]]\nkind = \"random\"\nlabel = \"random\"\n", cem.replace("candidates = 12", "candidates = 30"))
}

fn lines(text: &[u8]) -> Vec<String> {
    String::from_utf8_lossy(text).lines().map(String::from).collect()
}

/// After a kill: every `seed-<k>.csv` is a prefix of the uninterrupted run's (nothing torn,
/// nothing duplicated), and lags its checkpoint by at most the episode in flight.
fn check_after_kill(results: &Path, reference: &std::collections::BTreeMap<String, Vec<u8>>, what: &str) {
    for (path, bytes) in result_csvs(results) {
        let (got, want) = (lines(&bytes), lines(&reference[&path]));
        assert!(got.len() <= want.len() && got[..] == want[..got.len()], "{what}: {path} is not a prefix of the uninterrupted run's");
        let ckpt = results.join(path.replace(".csv", ".ckpt"));
        if ckpt.exists() {
            let state = mcts_cem::experiment::TrialState::load(&ckpt).unwrap_or_else(|e| panic!("{what}: {}: {e}", ckpt.display()));
            let rows = got.len().saturating_sub(1);
            assert!(
                rows == state.episodes_done() || rows + 1 == state.episodes_done(),
                "{what}: {path}: {rows} rows, checkpoint has {}",
                state.episodes_done()
            );
        }
    }
}

/// Start `run` on `manifest`; SIGKILL it when `until` says so (given its stderr so far).
fn run_and_kill(manifest: &Path, results: &Path, threads: &str, env: &[(&str, &str)], until: impl Fn(&str, Duration) -> bool) -> bool {
    let mut cmd = bin();
    cmd.arg("run").arg(manifest).arg("--results").arg(results).args(["--threads", threads]);
    cmd.envs(env.iter().copied()).stderr(Stdio::piped()).stdout(Stdio::null());
    let mut child = cmd.spawn().unwrap();
    let stderr = child.stderr.take().unwrap();
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        for line in BufReader::new(stderr).lines().map_while(Result::ok) {
            let _ = tx.send(line);
        }
    });
    let (start, mut seen) = (Instant::now(), String::new());
    loop {
        while let Ok(line) = rx.try_recv() {
            seen.push_str(&line);
            seen.push('\n');
        }
        if let Some(status) = child.try_wait().unwrap() {
            assert!(status.success(), "the run ended on its own, badly: {seen}");
            return false; // finished before the kill point
        }
        if until(&seen, start.elapsed()) {
            child.kill().unwrap(); // SIGKILL
            child.wait().unwrap();
            return true;
        }
        assert!(start.elapsed() < Duration::from_secs(120), "no kill point within 2 min: {seen}");
        std::thread::sleep(Duration::from_millis(2));
    }
}

#[test]
fn sigkill_anywhere_then_resume_gives_the_uninterrupted_results() {
    let dir = tempfile::tempdir().unwrap();
    let manifest = write_manifest(dir.path(), "kill.toml", &killable());
    let reference_dir = dir.path().join("reference");
    let t = Instant::now();
    assert!(run(&manifest, &reference_dir, &["--threads", "2"], &[]).status.success());
    let duration = t.elapsed();
    let reference = result_csvs(&reference_dir);
    assert_eq!(reference.len(), 4);

    // Chosen points (one trial at a time, so each point is one place): mid-write (the
    // temporary file synced, not renamed) early, in the middle and late; mid-training, in the
    // first and in a later training. Then five kills at random times with two trials at once.
    // (what, threads, environment)
    type Kill<'a> = (String, String, Vec<(&'a str, String)>);
    let mut kills: Vec<Kill> = ["write:1", "write:17", "write:40", "train:1", "train:95"]
        .iter()
        .map(|point| (format!("stalled at {point}"), "1".to_string(), vec![("MCTS_CEM_STALL", point.to_string())]))
        .collect();
    let mut rng = mcts_cem::rng::stream(&["fault-suite-kill-times"]);
    let random_ms: Vec<u64> = (0..5).map(|_| rng.random_range(0..duration.as_millis() as u64)).collect();
    for ms in &random_ms {
        kills.push((format!("after {ms} ms"), "2".to_string(), Vec::new()));
    }
    let mut killed = Vec::new();
    for (i, (what, threads, env)) in kills.iter().enumerate() {
        let results = dir.path().join(format!("killed-{i}"));
        let env: Vec<(&str, &str)> = env.iter().map(|(k, v)| (*k, v.as_str())).collect();
        let stall = env.first().map(|(_, p)| format!("stalled at {}", p.replace(':', " ")));
        let deadline = what.strip_prefix("after ").map(|s| Duration::from_millis(s.trim_end_matches(" ms").parse().unwrap()));
        let was_killed = run_and_kill(&manifest, &results, threads, &env, |stderr, elapsed| match (&stall, deadline) {
            (Some(line), _) => stderr.contains(line.as_str()),
            (None, Some(at)) => elapsed >= at,
            _ => unreachable!(),
        });
        if was_killed {
            killed.push(what.clone());
            check_after_kill(&results, &reference, what);
            if what.contains("write") {
                assert!(tree(&results).keys().any(|k| k.ends_with(".tmp")), "{what}: killed mid-write, a temporary file is left");
            }
        }
        let out = run(&manifest, &results, &["--threads", "2"], &[]);
        assert!(out.status.success(), "{what}: resume failed: {}", stderr(&out));
        assert_eq!(result_csvs(&results), reference, "{what}: resumed results differ from the uninterrupted run");
        let leftovers: Vec<String> = tree(&results).into_keys().filter(|k| k.ends_with(".tmp") || k.ends_with(".ckpt")).collect();
        assert!(leftovers.is_empty(), "{what}: left behind {leftovers:?}");
    }
    // Every chosen point is reached; a random time may fall after the run has finished.
    assert!(kills[..5].iter().all(|k| killed.contains(&k.0)), "killed: {killed:?}");
    eprintln!("killed {} of {} runs: {killed:?}", killed.len(), kills.len());
}

#[test]
fn runs_are_byte_identical_three_times_over_with_one_and_two_threads() {
    let dir = tempfile::tempdir().unwrap();
    let manifest = write_manifest(dir.path(), "tiny.toml", TINY_CEM);
    let runs: Vec<_> = ["1", "2", "1", "2", "1", "2"]
        .iter()
        .enumerate()
        .map(|(i, threads)| {
            let results = dir.path().join(format!("r{i}"));
            assert!(run(&manifest, &results, &["--threads", threads], &[]).status.success());
            result_csvs(&results)
        })
        .collect();
    assert_eq!(runs[0].len(), 2);
    assert!(runs.iter().all(|r| *r == runs[0]), "six runs, 1 and 2 threads, not identical");
}

#[test]
fn a_full_disk_is_a_clear_error_and_keeps_earlier_results() {
    let dir = tempfile::tempdir().unwrap();
    let manifest = write_manifest(dir.path(), "tiny.toml", TINY_CEM);
    let reference_dir = dir.path().join("reference");
    assert!(run(&manifest, &reference_dir, &["--threads", "1"], &[]).status.success());
    let reference = result_csvs(&reference_dir);
    // The 1st write is a trial's provenance, later ones checkpoints and CSVs of both trials.
    for n in [1, 2, 5, 9, 14] {
        let results = dir.path().join(format!("full-{n}"));
        let out = run(&manifest, &results, &["--threads", "1"], &[("MCTS_CEM_FAIL_WRITE", &n.to_string())]);
        let err = stderr(&out);
        assert_eq!(out.status.code(), Some(1), "write {n}: {err}");
        assert!(err.contains("no space left on device") && err.contains(results.to_str().unwrap()), "write {n}: the message names the file: {err}");
        // What was written stays consistent: a prefix of the real results, no torn file.
        check_after_kill(&results, &reference, &format!("full disk at write {n}"));
        let out = run(&manifest, &results, &["--threads", "1"], &[]);
        assert!(out.status.success(), "write {n}: after the disk is freed: {}", stderr(&out));
        assert_eq!(result_csvs(&results), reference, "write {n}");
    }
}

#[test]
fn a_truncated_or_garbled_results_file_is_detected_and_its_trial_redone() {
    let dir = tempfile::tempdir().unwrap();
    let manifest = write_manifest(dir.path(), "tiny.toml", TINY_CEM);
    let results = dir.path().join("results");
    assert!(run(&manifest, &results, &[], &[]).status.success());
    let reference = result_csvs(&results);
    let csv = results.join("tiny/pendulum/cem/seed-1.csv");
    let json = results.join("tiny/pendulum/cem/seed-2.json");
    let original = std::fs::read(&csv).unwrap();
    std::fs::write(&csv, &original[..original.len() - 7]).unwrap(); // truncated
    std::fs::write(&json, b"{\"trial\": \"pendulum/cem/seed-2\", \"stat").unwrap(); // garbled
    let dry = bin().args(["run", manifest.to_str().unwrap(), "--results", results.to_str().unwrap(), "--dry-run"]).output().unwrap();
    let listing = String::from_utf8_lossy(&dry.stdout);
    assert_eq!(listing.matches("corrupt").count(), 2, "{listing}");
    let out = run(&manifest, &results, &[], &[]);
    let err = stderr(&out);
    assert!(out.status.success(), "{err}");
    for path in [&csv, &json] {
        assert!(err.contains(path.to_str().unwrap()) && err.contains("redoing trial"), "names {}: {err}", path.display());
    }
    assert_eq!(result_csvs(&results), reference, "both trials redone to the same bytes");
}

#[test]
fn nan_returns_fail_their_trial_are_reported_and_kept_out_of_the_figures() {
    let dir = tempfile::tempdir().unwrap();
    let manifest = write_manifest(dir.path(), "tiny.toml", &format!("{TINY_CEM}\n[[planners]]\nkind = \"random\"\nlabel = \"random\"\n"));
    let results = dir.path().join("results");
    let out = run(&manifest, &results, &[], &[("MCTS_CEM_NAN_RETURNS", "1")]);
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("NaN candidate returns") && err.contains("episode 1"), "{err}");
    let json = std::fs::read_to_string(results.join("tiny/pendulum/cem/seed-1.json")).unwrap();
    assert!(json.contains("\"status\": \"failed\"") && json.contains("NaN candidate returns"), "{json}");
    // The random planner's trials (which never fit CEM) finished.
    assert!(std::fs::read_to_string(results.join("tiny/pendulum/random/seed-1.json")).unwrap().contains("\"status\": \"complete\""));
    let report = dir.path().join("report");
    let out = bin().arg("analyze").arg(results.join("tiny")).arg("--report").arg(&report).output().unwrap();
    assert!(out.status.success(), "{}", stderr(&out));
    let summary = std::fs::read_to_string(report.join("tiny/summary.md")).unwrap();
    assert!(summary.contains("**failed**: episode 1: the planner saw") && !summary.contains("| pendulum | cem |"), "{summary}");
    assert!(!std::fs::read_to_string(report.join("tiny/pendulum.svg")).unwrap().contains(">cem ("), "the failed planner is not drawn");
}

#[test]
fn a_run_and_its_analysis_write_only_inside_results_report_and_the_temp_dir() {
    let scratch = tempfile::tempdir().unwrap();
    let root = scratch.path();
    for sub in ["work", "home", "tmp"] {
        std::fs::create_dir(root.join(sub)).unwrap();
    }
    let work = root.join("work");
    write_manifest(&work, "tiny.toml", TINY_CEM);
    // Beyond the scratch root, the repository the binary was built from (the one other place
    // it knows): its files' sizes and times, less the build output and the committed results
    // and report, which background runs of this checkout may be writing.
    let repo_files = || -> std::collections::BTreeMap<String, (u64, std::time::SystemTime)> {
        let mut out = std::collections::BTreeMap::new();
        fn walk(dir: &Path, root: &Path, out: &mut std::collections::BTreeMap<String, (u64, std::time::SystemTime)>) {
            for entry in std::fs::read_dir(dir).into_iter().flatten().flatten() {
                let path = entry.path();
                let rel = path.strip_prefix(root).unwrap().to_string_lossy().into_owned();
                if ["target", ".git", "results", "report"].contains(&rel.as_str()) {
                    continue;
                }
                let meta = entry.metadata().unwrap();
                if meta.is_dir() {
                    walk(&path, root, out);
                } else {
                    out.insert(rel, (meta.len(), meta.modified().unwrap()));
                }
            }
        }
        walk(&repo(), &repo(), &mut out);
        out
    };
    let repo_before = repo_files();
    let before = tree(root);
    let env = |cmd: &mut Command| {
        cmd.current_dir(&work).env("HOME", root.join("home")).env("TMPDIR", root.join("tmp"));
    };
    let mut run_cmd = bin();
    run_cmd.args(["run", "tiny.toml"]);
    env(&mut run_cmd);
    assert!(run_cmd.output().unwrap().status.success());
    let mut analyze = bin();
    analyze.args(["analyze", "results/tiny"]);
    env(&mut analyze);
    assert!(analyze.output().unwrap().status.success());
    let after = tree(root);
    let new: Vec<&String> = after.keys().filter(|k| !before.contains_key(*k)).collect();
    assert!(new.iter().any(|k| k.starts_with("work/results/")) && new.iter().any(|k| k.starts_with("work/report/")));
    let outside: Vec<&&String> = new.iter().filter(|k| !(k.starts_with("work/results/") || k.starts_with("work/report/") || k.starts_with("tmp/"))).collect();
    assert!(outside.is_empty(), "written outside results/, report/ and the temp dir: {outside:?}");
    assert_eq!(after["work/tiny.toml"], before["work/tiny.toml"], "the manifest is untouched");
    let repo_after = repo_files();
    let touched: Vec<&String> = repo_after.keys().filter(|k| repo_before.get(*k) != repo_after.get(*k)).collect();
    assert!(touched.is_empty(), "written in the repository: {touched:?}");
}
