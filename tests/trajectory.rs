//! `trajectory-<k>.csv`: the replay buffer before any episode rebuilt from it bit for bit, the
//! model retrained from that buffer giving the run's training figures, and `replay
//! --trajectory` re-running an episode through the environment.

use crate::common::{bin, ran_tiny, run, stderr, stdout, write_manifest, TINY_CEM};
use mcts_cem::experiment::{parse_trajectory, rebuild_buffer, EpisodeStreams, Manifest, TrialState};

#[test]
fn the_buffer_before_an_episode_is_rebuilt_from_the_trajectory_and_retrains_to_the_same_model() {
    let dir = tempfile::tempdir().unwrap();
    let manifest = write_manifest(dir.path(), "tiny.toml", TINY_CEM);
    let (halted, full) = (dir.path().join("halted"), dir.path().join("full"));
    // One thread, halted after the second checkpoint: trial seed-1 has finished episodes 0 and 1.
    let out = run(&manifest, &halted, &["--threads", "1"], &[("MCTS_CEM_HALT_AFTER", "2")]);
    assert_eq!(out.status.code(), Some(99), "{}", stderr(&out));
    assert!(run(&manifest, &full, &[], &[]).status.success());

    let trial_dir = |root: &std::path::Path| root.join("tiny/pendulum/cem");
    let checkpoint = TrialState::load(&trial_dir(&halted).join("seed-1.ckpt")).unwrap();
    let text = std::fs::read_to_string(trial_dir(&full).join("trajectory-1.csv")).unwrap();
    let episodes = parse_trajectory(&text).unwrap();
    assert_eq!(episodes.len(), 3, "seed episode and two planned ones");
    assert_eq!(rebuild_buffer(&episodes, 2), checkpoint.buffer, "the buffer before episode 2, bit for bit");

    // Retrained with the trial's streams, the rebuilt buffer gives the model episode 2 planned
    // with: its training NLL and reward MSE, as the results row prints them.
    let trials = Manifest::parse(&manifest, TINY_CEM).unwrap().trials().unwrap();
    let trial = trials.iter().find(|t| t.seed == 1).unwrap();
    let (mut init, mut batches) = (EpisodeStreams::model_init(trial, 2), EpisodeStreams::minibatches(trial, 2));
    let (_, report) = mcts_cem::model::train(&rebuild_buffer(&episodes, 2), trial.model.as_ref().unwrap(), &mut init, &mut batches).unwrap();
    let csv = std::fs::read_to_string(trial_dir(&full).join("seed-1.csv")).unwrap();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let row: Vec<&str> = csv.lines().nth(3).unwrap().split(',').collect();
    let cell = |name: &str| row[header.iter().position(|h| *h == name).unwrap()];
    assert_eq!(cell("train_nll"), report.final_nll.to_string());
    assert_eq!(cell("reward_mse"), report.final_reward_mse.unwrap().to_string());
}

#[test]
fn replay_re_runs_a_recorded_episode_and_finds_a_changed_action() {
    let (_dir, results) = ran_tiny();
    let file = results.join("tiny/pendulum/cem/trajectory-2.csv");
    let replay = |episode: &str| bin().args(["replay", "--trajectory", file.to_str().unwrap(), "--episode", episode]).output().unwrap();
    for episode in ["0", "2"] {
        let out = replay(episode);
        let text = stdout(&out);
        assert_eq!(out.status.code(), Some(0), "{text}{}", stderr(&out));
        assert!(text.contains(&format!("episode {episode}: 10 agent steps")) && text.contains("bit for bit"), "{text}");
    }
    let original = std::fs::read_to_string(&file).unwrap();
    let mut lines: Vec<String> = original.lines().map(String::from).collect();
    let mut cells: Vec<String> = lines[2].split(',').map(String::from).collect();
    cells[6] = (cells[6].parse::<f64>().unwrap() * 0.5).to_string(); // action_0 of step 1, episode 0
    lines[2] = cells.join(",");
    std::fs::write(&file, lines.join("\n") + "\n").unwrap();
    let out = replay("0");
    let text = stdout(&out);
    assert_eq!(out.status.code(), Some(1), "{text}");
    assert!(text.contains("DIFFERENT") && text.contains("step 2: observation"), "{text}");
    assert_eq!(replay("7").status.code(), Some(2), "an episode the file does not have is bad input");
    // A row that lost its action cells (it used to read as the episode's final row, and replay
    // panicked, exit 101): bad input naming the file and the line.
    let mut cells: Vec<String> = lines[2].split(',').map(String::from).collect();
    let first_action = original.lines().next().unwrap().split(',').position(|h| h == "action_0").unwrap();
    cells[first_action] = String::new();
    cells[first_action + 1] = String::new(); // reward
    cells[first_action + 2] = String::new(); // raw_steps
    lines[2] = cells.join(",");
    std::fs::write(&file, lines.join("\n") + "\n").unwrap();
    let out = replay("0");
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(stderr(&out).contains("trajectory-2.csv: line 4: episode 0 goes on after a row without an action"), "{}", stderr(&out));
}
