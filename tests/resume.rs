//! A run stopped after some episodes and resumed equals an uninterrupted run, byte for byte.

use crate::common::*;

/// The halt hook ends the process right after the N-th checkpoint, as a kill there would.
fn halted_run(manifest: &std::path::Path, results: &std::path::Path, after: usize, threads: &str) {
    let out = run(manifest, results, &["--threads", threads], &[("MCTS_CEM_HALT_AFTER", &after.to_string())]);
    assert_eq!(out.status.code(), Some(99), "the hook stops the run: {}", stderr(&out));
}

/// The trials' provenance files of a result tree: (path, JSON text).
fn provenances(files: &std::collections::BTreeMap<String, Vec<u8>>) -> impl Iterator<Item = (&String, String)> {
    files.iter().filter(|(k, _)| k.ends_with(".json")).map(|(k, v)| (k, String::from_utf8_lossy(v).into_owned()))
}

#[test]
fn a_run_halted_and_resumed_equals_an_uninterrupted_run() {
    let dir = tempfile::tempdir().unwrap();
    let manifest = write_manifest(dir.path(), "small.toml", SMALL);
    let reference = dir.path().join("reference");
    assert!(run(&manifest, &reference, &[], &[]).status.success());
    let expected = result_csvs(&reference);

    // 4 trials × 4 episodes = 16 checkpoints; stop after the 1st, then 5 more, then 5 more
    // (each run resuming the same tree), then finish with `resume`.
    let results = dir.path().join("results");
    for after in [1, 5, 5] {
        halted_run(&manifest, &results, after, "2");
        let ckpts = tree(&results).keys().filter(|k| k.ends_with(".ckpt")).count();
        assert!(ckpts >= 1, "an interrupted trial leaves its checkpoint");
    }
    let out = bin().arg("resume").arg(&manifest).arg("--results").arg(&results).output().unwrap();
    assert!(out.status.success(), "{}", stderr(&out));
    assert_eq!(result_csvs(&results), expected);
    let files = tree(&results);
    assert!(!files.keys().any(|k| k.ends_with(".ckpt") || k.ends_with(".tmp")), "{:?}", files.keys());

    // Provenance says where each resumed trial picked up.
    assert!(provenances(&files).any(|(_, json)| !json.contains("\"resumed_at\": []")), "some trial was resumed");
}

#[test]
fn a_run_logging_to_a_file_prints_one_progress_line_per_finished_episode() {
    // `output()` pipes stderr, as nohup or a Slurm log would: no bar can be drawn there.
    let dir = tempfile::tempdir().unwrap();
    let manifest = write_manifest(dir.path(), "small.toml", SMALL);
    let out = run(&manifest, &dir.path().join("results"), &["--threads", "2"], &[]);
    assert!(out.status.success(), "{}", stderr(&out));
    let log = stderr(&out);
    let lines: Vec<&str> = log.lines().filter(|l| l.contains("episodes of 4 trial(s), ETA")).collect();
    assert_eq!(lines.len(), 16, "4 trials × 4 episodes:\n{log}");
    for k in 1..=16 {
        assert_eq!(lines.iter().filter(|l| l.contains(&format!(" {k}/16 episodes"))).count(), 1, "episode {k} of 16 once:\n{log}");
    }
    for trial in ["pendulum/random__action_repeat-1/seed-3", "pendulum/random__action_repeat-2/seed-7"] {
        let of_trial: Vec<&&str> = lines.iter().filter(|l| l.contains(trial)).collect();
        assert_eq!(of_trial.len(), 4, "{trial}:\n{log}");
        assert!(of_trial.iter().all(|l| l.contains(" return ")), "{log}");
    }
    // The first episode to end is a seed episode, which gives no planning pace; once a planned
    // episode has ended, every line has an ETA.
    assert!(lines[0].contains(" episode 0 return") && lines[0].contains("ETA unknown"), "{log}");
    let first_planned = lines.iter().position(|l| !l.contains(" episode 0 return")).unwrap();
    assert!(lines[first_planned..].iter().all(|l| !l.contains("ETA unknown")), "{log}");
}

#[test]
fn a_running_trials_provenance_counts_the_episodes_finished_so_far() {
    let dir = tempfile::tempdir().unwrap();
    let manifest = write_manifest(dir.path(), "small.toml", SMALL);
    let results = dir.path().join("results");
    // One thread: the first trial's 4 episodes, then the second's 3rd checkpoint stops the
    // run before that episode's CSVs, as a kill there would.
    halted_run(&manifest, &results, 7, "1");
    let files = tree(&results);
    let running: Vec<(&String, String)> = provenances(&files).filter(|(_, json)| json.contains("\"status\": \"running\"")).collect();
    assert_eq!(running.len(), 1, "{:?}", files.keys());
    let (json_path, json) = &running[0];
    let rows = String::from_utf8_lossy(&files[&json_path.replace(".json", ".csv")]).lines().count() - 1;
    assert_eq!(rows, 2, "the halted episode's CSV row is not written");
    assert!(json.contains("\"episodes_done\": 2,"), "as many as the CSV, not the count at the start (0):\n{json}");
}

#[test]
fn a_finished_run_is_skipped_on_rerun_and_dry_run_says_so() {
    let dir = tempfile::tempdir().unwrap();
    let manifest = write_manifest(dir.path(), "small.toml", SMALL);
    let results = dir.path().join("results");
    halted_run(&manifest, &results, 2, "1");
    let dry = bin().arg("run").arg(&manifest).arg("--results").arg(&results).arg("--dry-run").output().unwrap();
    let listing = String::from_utf8_lossy(&dry.stdout).into_owned();
    assert!(dry.status.success());
    assert_eq!(listing.lines().filter(|l| l.starts_with("partial")).count(), 1, "{listing}");
    assert!(listing.contains("2/4"), "episodes done of the partial trial: {listing}");
    assert_eq!(listing.lines().filter(|l| l.starts_with("new")).count(), 3, "{listing}");

    assert!(run(&manifest, &results, &[], &[]).status.success());
    let before = tree(&results);
    let again = run(&manifest, &results, &[], &[]);
    assert!(again.status.success());
    assert!(String::from_utf8_lossy(&again.stdout).contains("0 trial(s) run (0 resumed), 4 already done"));
    assert_eq!(tree(&results), before, "a rerun of a finished manifest writes nothing");
}

#[test]
fn resuming_under_another_commit_is_refused_unless_allowed_and_then_recorded() {
    let dir = tempfile::tempdir().unwrap();
    let manifest = write_manifest(dir.path(), "small.toml", SMALL);
    let results = dir.path().join("results");
    let old = [("MCTS_CEM_GIT_COMMIT", "1111111"), ("MCTS_CEM_HALT_AFTER", "2")];
    let out = run(&manifest, &results, &["--threads", "1"], &old);
    assert_eq!(out.status.code(), Some(99));
    let before = tree(&results);

    let new = [("MCTS_CEM_GIT_COMMIT", "2222222")];
    let refused = run(&manifest, &results, &[], &new);
    assert_eq!(refused.status.code(), Some(2));
    let msg = stderr(&refused);
    assert!(msg.contains("1111111") && msg.contains("--allow-code-change"), "{msg}");
    assert_eq!(tree(&results), before, "a refused run touches nothing");

    let allowed = run(&manifest, &results, &["--allow-code-change"], &new);
    assert!(allowed.status.success(), "{}", stderr(&allowed));
    let json = std::fs::read_to_string(results.join("small/pendulum/random__action_repeat-1/seed-3.json")).unwrap();
    assert!(json.contains("\"from_commit\": \"1111111\"") && json.contains("\"to_commit\": \"2222222\""), "{json}");
}

#[test]
fn resuming_under_other_matmul_kernels_is_refused_unless_allowed_and_then_recorded() {
    use mcts_cem::experiment::TrialState;
    let dir = tempfile::tempdir().unwrap();
    let manifest = write_manifest(dir.path(), "small.toml", SMALL);
    let results = dir.path().join("results");
    assert_eq!(run(&manifest, &results, &["--threads", "1"], &[("MCTS_CEM_HALT_AFTER", "2")]).status.code(), Some(99));
    // As if the trial had started under the opt-in AVX-512 build (`--features avx512`).
    let ckpt = results.join("small/pendulum/random__action_repeat-1/seed-3.ckpt");
    let mut state = TrialState::load(&ckpt).unwrap();
    assert_eq!(state.machines.len(), 1);
    state.machines[0].kernels = "avx512".into();
    state.save(&ckpt).unwrap();

    let refused = run(&manifest, &results, &[], &[]);
    assert_eq!(refused.status.code(), Some(2));
    assert!(stderr(&refused).contains("avx512 matmul kernels") && stderr(&refused).contains("--allow-code-change"), "{}", stderr(&refused));
    let allowed = run(&manifest, &results, &["--allow-code-change"], &[]);
    assert!(allowed.status.success(), "{}", stderr(&allowed));
    let json = std::fs::read_to_string(results.join("small/pendulum/random__action_repeat-1/seed-3.json")).unwrap();
    let provenance: mcts_cem::experiment::Provenance = serde_json::from_str(&json).unwrap();
    let kernels: Vec<&str> = provenance.machines.iter().map(|m| m.kernels.as_str()).collect();
    assert_eq!(kernels, ["avx512", "default"], "each run's kernels and CPU features are recorded");
    assert_eq!((provenance.machines[1].from_episode, provenance.code_changes.len()), (2, 1));
}

#[test]
fn a_changed_manifest_does_not_reuse_old_results() {
    let dir = tempfile::tempdir().unwrap();
    let manifest = write_manifest(dir.path(), "small.toml", SMALL);
    let results = dir.path().join("results");
    assert!(run(&manifest, &results, &[], &[]).status.success());
    let before = tree(&results);

    let changed = write_manifest(dir.path(), "small.toml", &SMALL.replace("episode_steps = 60", "episode_steps = 30"));
    let refused = run(&changed, &results, &[], &[]);
    assert_eq!(refused.status.code(), Some(2));
    assert!(stderr(&refused).contains("--replace-stale"), "{}", stderr(&refused));
    assert!(stderr(&refused).contains("episode_steps` 60 → 30"), "the refusal names the setting that changed: {}", stderr(&refused));
    assert_eq!(tree(&results), before);

    let replaced = run(&changed, &results, &["--replace-stale"], &[]);
    assert!(replaced.status.success(), "{}", stderr(&replaced));
    let csv = std::fs::read_to_string(results.join("small/pendulum/random__action_repeat-1/seed-3.csv")).unwrap();
    assert!(csv.lines().skip(1).all(|l| l.split(',').nth(3) == Some("30")), "new trials ran: {csv}");
    let archived = tree(&results).into_keys().filter(|k| k.contains("/stale-")).count();
    assert_eq!(archived, 4 * 4, "old csv, timing, trajectory and json of 4 trials kept aside");
}

#[test]
fn editing_a_comment_invalidates_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let manifest = write_manifest(dir.path(), "small.toml", SMALL);
    let results = dir.path().join("results");
    assert!(run(&manifest, &results, &[], &[]).status.success());
    let edited = write_manifest(dir.path(), "small.toml", &format!("# a new comment\n{SMALL}"));
    let out = run(&edited, &results, &[], &[]);
    assert!(out.status.success());
    assert!(stdout(&out).contains("4 already done"));
}

#[test]
fn a_corrupt_checkpoint_is_reported_and_its_trial_redone() {
    let dir = tempfile::tempdir().unwrap();
    let manifest = write_manifest(dir.path(), "small.toml", SMALL);
    let reference = dir.path().join("reference");
    assert!(run(&manifest, &reference, &[], &[]).status.success());

    let results = dir.path().join("results");
    halted_run(&manifest, &results, 3, "1");
    let ckpt = results.join("small/pendulum/random__action_repeat-1/seed-3.ckpt");
    let text = std::fs::read_to_string(&ckpt).unwrap();
    std::fs::write(&ckpt, &text[..text.len() / 2]).unwrap();

    let dry = bin().arg("run").arg(&manifest).arg("--results").arg(&results).arg("--dry-run").output().unwrap();
    assert!(String::from_utf8_lossy(&dry.stdout).lines().any(|l| l.starts_with("corrupt")));
    let out = run(&manifest, &results, &[], &[]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(stderr(&out).contains("seed-3.ckpt") && stderr(&out).contains("checksum"), "{}", stderr(&out));
    assert_eq!(result_csvs(&results), result_csvs(&reference));
}

#[test]
fn only_runs_the_matching_trials_and_an_unmatched_pattern_is_bad_input() {
    let dir = tempfile::tempdir().unwrap();
    let manifest = write_manifest(dir.path(), "small.toml", SMALL);
    let results = dir.path().join("results");
    let out = run(&manifest, &results, &["--only", "random__action_repeat-2/seed-7"], &[]);
    assert!(out.status.success(), "{}", stderr(&out));
    let csvs: Vec<String> = result_csvs(&results).into_keys().collect();
    assert_eq!(csvs, ["small/pendulum/random__action_repeat-2/seed-7.csv"]);
    // Whole path components only: a part of a label matches nothing.
    let part = run(&manifest, &results, &["--only", "action_repeat-2/seed-7"], &[]);
    assert_eq!(part.status.code(), Some(2), "{}", stderr(&part));
    let none = run(&manifest, &results, &["--only", "no-such-trial"], &[]);
    assert_eq!(none.status.code(), Some(2));
    assert!(stderr(&none).contains("no-such-trial"));
}

#[test]
fn shards_are_disjoint_and_together_give_the_unsharded_results() {
    let dir = tempfile::tempdir().unwrap();
    let manifest = write_manifest(dir.path(), "small.toml", SMALL);
    let whole = dir.path().join("whole");
    assert!(run(&manifest, &whole, &[], &[]).status.success());
    // Three shards of four trials, each into its own tree (as on separate machines) and all
    // into one shared tree (as on a shared filesystem).
    let shared = dir.path().join("shared");
    let mut union = std::collections::BTreeMap::new();
    for i in 0..3 {
        let own = dir.path().join(format!("shard-{i}"));
        for results in [&own, &shared] {
            let out = run(&manifest, results, &["--shard", &format!("{i}/3")], &[]);
            assert!(out.status.success(), "{}", stderr(&out));
        }
        let files = result_csvs(&own);
        assert!(files.keys().all(|k| !union.contains_key(k)), "shards overlap");
        union.extend(files);
    }
    assert_eq!(union, result_csvs(&whole));
    assert_eq!(result_csvs(&shared), result_csvs(&whole));
    for bad in ["3/3", "1/0", "x/2", "2"] {
        let out = run(&manifest, &shared, &["--shard", bad], &[]);
        assert_eq!(out.status.code(), Some(2), "--shard {bad}");
    }
}

#[test]
fn merge_combines_shard_trees_and_refuses_gaps_and_conflicts() {
    let dir = tempfile::tempdir().unwrap();
    let manifest = write_manifest(dir.path(), "small.toml", SMALL);
    let whole = dir.path().join("whole");
    assert!(run(&manifest, &whole, &[], &[]).status.success());
    let shards: Vec<std::path::PathBuf> = (0..2).map(|i| dir.path().join(format!("machine-{i}"))).collect();
    for (i, s) in shards.iter().enumerate() {
        assert!(run(&manifest, s, &["--shard", &format!("{i}/2")], &[]).status.success());
    }
    let merge = |out: &std::path::Path, dirs: &[&std::path::PathBuf]| {
        bin().arg("merge").arg(out).args(dirs.iter().map(|d| d.as_os_str())).arg("--manifest").arg(&manifest).output().unwrap()
    };
    // A shard missing: refused, naming the missing trials; nothing written.
    let out = dir.path().join("merged");
    let gap = merge(&out, &[&shards[0]]);
    assert_eq!(gap.status.code(), Some(2));
    assert!(stderr(&gap).contains("missing"), "{}", stderr(&gap));
    assert!(!out.exists());
    // Both shards: the unsharded results, byte for byte; merging twice changes nothing.
    let ok = merge(&out, &[&shards[0], &shards[1]]);
    assert!(ok.status.success(), "{}", stderr(&ok));
    assert_eq!(result_csvs(&out), result_csvs(&whole));
    assert!(merge(&out, &[&shards[0], &shards[1]]).status.success());
    // The same trial with different results in two trees: refused.
    let csv = shards[1].join("small/pendulum/random__action_repeat-1/seed-7.csv");
    let copy = dir.path().join("copy");
    std::fs::create_dir_all(copy.join("small/pendulum/random__action_repeat-1")).unwrap();
    for name in ["seed-7.csv", "seed-7.json", "timing-7.csv"] {
        let from = csv.parent().unwrap().join(name);
        let text = std::fs::read_to_string(&from).unwrap();
        let text = if name == "seed-7.csv" { text.replacen("plan", "plan ", 1) } else { text };
        std::fs::write(copy.join("small/pendulum/random__action_repeat-1").join(name), text).unwrap();
    }
    let conflict = merge(&dir.path().join("merged-2"), &[&shards[0], &shards[1], &copy]);
    assert_eq!(conflict.status.code(), Some(2));
    assert!(stderr(&conflict).contains("seed-7") && stderr(&conflict).contains("different"), "{}", stderr(&conflict));
}

/// A run of `manifest` into `results` whose stderr lines arrive on a channel, so a test can wait
/// for a fault point's announcement (with a deadline) before it signals.
fn spawn_watched(manifest: &std::path::Path, results: &std::path::Path, env: &[(&str, &str)]) -> (std::process::Child, std::sync::mpsc::Receiver<String>) {
    use std::io::BufRead;
    let mut cmd = bin();
    cmd.arg("run").arg(manifest).arg("--results").arg(results).args(["--threads", "1"]).stderr(std::process::Stdio::piped());
    for (k, v) in env {
        cmd.env(k, v);
    }
    let mut child = cmd.spawn().unwrap();
    let (tx, rx) = std::sync::mpsc::channel();
    let stderr = child.stderr.take().unwrap();
    std::thread::spawn(move || {
        for line in std::io::BufReader::new(stderr).lines().map_while(Result::ok) {
            if tx.send(line).is_err() {
                break;
            }
        }
    });
    (child, rx)
}

/// Lines until one contains `what` (all of them, that one last); fails after two minutes.
fn wait_for(rx: &std::sync::mpsc::Receiver<String>, what: &str) -> Vec<String> {
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(120);
    let mut seen = Vec::new();
    loop {
        let left = deadline.saturating_duration_since(std::time::Instant::now());
        match rx.recv_timeout(left) {
            Ok(line) => {
                let found = line.contains(what);
                seen.push(line);
                if found {
                    return seen;
                }
            }
            Err(_) => panic!("no `{what}` on stderr within 2 minutes: {seen:?}"),
        }
    }
}

/// The child's exit, within `secs` seconds (killed and failed otherwise).
fn exit_within(child: &mut std::process::Child, secs: u64) -> std::process::ExitStatus {
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(secs);
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            return status;
        }
        if std::time::Instant::now() > deadline {
            child.kill().unwrap();
            panic!("the run did not exit within {secs} s of the signal");
        }
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
}

fn signal(child: &std::process::Child, name: &str) {
    assert!(std::process::Command::new("kill").args([&format!("-{name}"), &child.id().to_string()]).status().unwrap().success());
}

#[test]
fn ctrl_c_or_sigterm_abandons_the_episode_in_flight_keeps_the_finished_ones_and_a_rerun_resumes_exactly() {
    let dir = tempfile::tempdir().unwrap();
    // 100 decisions an episode: decision 110 is the 10th of the first planned episode of seed 1
    // (one trial at a time). The fault point waits there for the signal, so it always lands
    // inside that episode, however fast the machine.
    let text = TINY_CEM.replace("episode_steps = 30", "episode_steps = 300").replace("planned_episodes = 2", "planned_episodes = 1");
    let manifest = write_manifest(dir.path(), "tiny.toml", &text);
    let whole = dir.path().join("whole");
    assert!(run(&manifest, &whole, &[], &[]).status.success());
    for name in ["INT", "TERM"] {
        let interrupted = dir.path().join(format!("interrupted-{name}"));
        let (mut child, rx) = spawn_watched(&manifest, &interrupted, &[("MCTS_CEM_AWAIT_SIGNAL", "110")]);
        wait_for(&rx, "awaiting a signal before decision 110");
        signal(&child, name);
        let status = exit_within(&mut child, 60);
        let err: Vec<String> = rx.try_iter().collect();
        let err = err.join("\n");
        assert_eq!(status.code(), Some(130), "SIG{name}: {err}");
        assert!(err.contains("interrupted") && err.contains("again to resume"), "SIG{name}: {err}");
        // The hint repeats the command as given, so pasted back it resumes *these* results.
        let given = format!("run {} --results {} --threads 1` again to resume", manifest.display(), interrupted.display());
        assert!(err.contains(&given), "SIG{name}: the hint is not the command given ({given}): {err}");
        let ckpt = interrupted.join("tiny/pendulum/cem/seed-1.ckpt");
        let kept = mcts_cem::experiment::TrialState::load(&ckpt).expect("the checkpoint of the finished episodes is intact");
        assert_eq!(kept.episodes_done(), 1, "SIG{name}: the seed episode kept, the planned one abandoned");
        let provenance = std::fs::read_to_string(interrupted.join("tiny/pendulum/cem/seed-1.json")).unwrap();
        assert!(provenance.contains("\"status\": \"interrupted\""), "an interrupted trial says so, and is not a failed one: {provenance}");
        let dry = bin().arg("run").arg(&manifest).arg("--results").arg(&interrupted).arg("--dry-run").output().unwrap();
        let listing = String::from_utf8_lossy(&dry.stdout);
        assert!(listing.lines().any(|l| l.starts_with("interrupted") && l.ends_with("pendulum/cem/seed-1")), "SIG{name}: --dry-run: {listing}");
        assert!(!interrupted.join("tiny/pendulum/cem/seed-2.json").exists(), "SIG{name}: no new trial starts after the signal");

        let again = run(&manifest, &interrupted, &[], &[]);
        assert!(again.status.success(), "{}", stderr(&again));
        assert!(String::from_utf8_lossy(&again.stdout).contains("resumed)"), "{}", String::from_utf8_lossy(&again.stdout));
        let deterministic = |t: std::collections::BTreeMap<String, Vec<u8>>| -> std::collections::BTreeMap<String, Vec<u8>> {
            t.into_iter().filter(|(k, _)| k.contains("/seed-") && k.ends_with(".csv") || k.contains("/trajectory-")).collect()
        };
        assert_eq!(deterministic(tree(&interrupted)), deterministic(tree(&whole)), "SIG{name}: resumed = uninterrupted, byte for byte");
    }
}

#[test]
fn a_second_signal_exits_at_once_even_where_the_first_cannot_be_heard() {
    // Stalled inside training for good (MCTS_CEM_STALL parks the thread; training checks for an
    // interrupt only between epochs): the first SIGINT is asked for but never acted on, the second
    // exits with code 130 at once.
    let dir = tempfile::tempdir().unwrap();
    let manifest = write_manifest(dir.path(), "tiny.toml", TINY_CEM);
    let (mut child, rx) = spawn_watched(&manifest, &dir.path().join("results"), &[("MCTS_CEM_STALL", "train:1")]);
    wait_for(&rx, "stalled at train 1");
    signal(&child, "INT");
    std::thread::sleep(std::time::Duration::from_millis(200));
    assert!(child.try_wait().unwrap().is_none(), "the first signal cannot reach a parked thread");
    signal(&child, "INT");
    assert_eq!(exit_within(&mut child, 10).code(), Some(130), "the second signal exits at once");
}

#[test]
fn an_intact_checkpoint_this_binary_cannot_read_stops_the_run_and_nothing_is_redone() {
    use sha2::{Digest, Sha256};
    let dir = tempfile::tempdir().unwrap();
    let manifest = write_manifest(dir.path(), "small.toml", SMALL);
    let results = dir.path().join("results");
    halted_run(&manifest, &results, 3, "1");
    // As another version would write it: a field renamed, the checksum recomputed so the file is
    // intact as far as its header can tell.
    let ckpt = results.join("small/pendulum/random__action_repeat-1/seed-3.ckpt");
    let text = std::fs::read_to_string(&ckpt).unwrap();
    let (header, body) = text.split_once('\n').unwrap();
    let body = body.replacen("\"records\"", "\"records_v9\"", 1);
    let digest: String = Sha256::digest(body.as_bytes()).iter().map(|b| format!("{b:02x}")).collect();
    let magic = header.rsplit_once('=').unwrap().0;
    std::fs::write(&ckpt, format!("{magic}={digest}\n{body}")).unwrap();
    let before = tree(&results);

    let out = run(&manifest, &results, &[], &[]);
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("seed-3.ckpt") && err.contains("cannot read it") && err.contains("another version"), "{err}");
    assert_eq!(tree(&results), before, "nothing written, nothing redone");
}

#[test]
fn a_checkpoint_written_by_the_previous_binary_resumes_under_this_one_to_the_same_bytes() {
    // tests/fixtures/checkpoint: a tiny MCTS-CEM trial halted after 2 of its 3 episodes by the
    // binary of an earlier commit (make_fixture.sh), and the same trial run to its end by it.
    let fixture = repo().join("tests/fixtures/checkpoint");
    let dir = tempfile::tempdir().unwrap();
    let results = dir.path().join("results");
    let trial = results.join("checkpoint-fixture/pendulum/mcts-cem");
    std::fs::create_dir_all(&trial).unwrap();
    for entry in std::fs::read_dir(fixture.join("partial")).unwrap() {
        let path = entry.unwrap().path();
        std::fs::copy(&path, trial.join(path.file_name().unwrap())).unwrap();
    }
    let manifest = fixture.join("tiny.toml");
    let refused = run(&manifest, &results, &[], &[]);
    assert_eq!(refused.status.code(), Some(2), "another commit's checkpoint needs --allow-code-change: {}", stderr(&refused));
    let out = run(&manifest, &results, &["--allow-code-change"], &[]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(stdout(&out).contains("(1 resumed)"), "{}", stdout(&out));
    for file in ["seed-0.csv", "trajectory-0.csv"] {
        let expected = std::fs::read(fixture.join("expected").join(file)).unwrap();
        assert_eq!(std::fs::read(trial.join(file)).unwrap(), expected, "{file}: resumed under this binary vs the earlier binary's whole run");
    }
    let provenance: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(trial.join("seed-0.json")).unwrap()).unwrap();
    assert_eq!(provenance["code_changes"][0]["from_commit"], "6621e6e96cac0b5cf8179a017298287708fb22d4", "the change is recorded");
}
