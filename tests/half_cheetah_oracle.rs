//! HalfCheetah on MuJoCo 3.17.0 against MuJoCo's own Python bindings (Tschantz's Run/Flip) and
//! gymnasium's HalfCheetah-v5 (fixtures from tests/fixtures/half_cheetah/make_fixture.py).
//! Same library, same model, f64 actions: every observation and reward must agree to the bit.

use mcts_cem::env::{Env, HalfCheetah, Task};

/// One fixture file: a header and rows of floats (`nan` where a step-0 row has no action).
struct Table {
    columns: Vec<String>,
    rows: Vec<Vec<f64>>,
}

impl Table {
    fn load(name: &str) -> Self {
        let text = std::fs::read_to_string(crate::common::repo().join("tests/fixtures/half_cheetah").join(name)).unwrap();
        let mut lines = text.lines();
        let columns = lines.next().unwrap().split(',').map(str::to_string).collect();
        let rows = lines.map(|l| l.split(',').map(|x| x.parse::<f64>().unwrap()).collect()).collect();
        Self { columns, rows }
    }

    fn col(&self, name: &str) -> usize {
        self.columns.iter().position(|c| c == name).unwrap_or_else(|| panic!("no column {name}"))
    }

    fn slice<'a>(&self, row: &'a [f64], first: &str, n: usize) -> &'a [f64] {
        let i = self.col(first);
        &row[i..i + n]
    }
}

fn bits_equal(what: &str, ours: &[f64], theirs: &[f64]) {
    let differ: Vec<usize> = (0..ours.len()).filter(|&i| ours[i].to_bits() != theirs[i].to_bits()).collect();
    assert!(differ.is_empty(), "{what}: components {differ:?} differ: {ours:?} vs {theirs:?}");
}

/// Replays every trajectory of `table` through `env` and compares with `check` at each step.
fn replay(table: &Table, env: &mut HalfCheetah, mut check: impl FnMut(&str, usize, &mcts_cem::env::Step, &[f64])) -> usize {
    let (traj, step) = (table.col("traj"), table.col("step"));
    let mut steps = 0;
    for (i, row) in table.rows.iter().enumerate() {
        let state: Vec<f64> = table.slice(row, "qpos0", 9).iter().chain(table.slice(row, "qvel0", 9)).copied().collect();
        if row[step] == 0.0 {
            env.reset_to(&state);
            continue;
        }
        let action = table.slice(row, "a0", 6);
        let out = env.step(action);
        let what = format!("trajectory {} step {} (row {i})", row[traj], row[step]);
        bits_equal(&format!("{what}: qpos, qvel"), &env.state(), &state);
        check(&what, i, &out, action);
        steps += 1;
    }
    steps
}

fn ctrl_cost(action: &[f64]) -> f64 {
    0.1 * action.iter().fold(0.0, |s, a| s + a * a)
}

#[test]
fn run_and_flip_match_mujoco_python_to_the_bit_and_their_rewards_follow_from_the_state() {
    let table = Table::load("run_flip.csv");
    let torso_x = table.col("torso_x");
    for task in [Task::Run, Task::Flip] {
        let mut env = HalfCheetah::new(task);
        let mut last_step = 0.0;
        let steps = replay(&table, &mut env, |what, i, out, action| {
            let row = &table.rows[i];
            bits_equal(&format!("{what}: observation"), &out.obs, table.slice(row, "obs0", 19));
            let expected = match task {
                Task::Run => row[table.col("reward_run")],
                _ => row[table.col("reward_flip")],
            };
            assert_eq!(out.reward.to_bits(), expected.to_bits(), "{what}: reward");
            // Recomputed here from the state: Run from the torso's x (its body frame, as of the
            // last kinematics pass), Flip from the root pitch rate qvel[2].
            let independent = match task {
                Task::Run => (row[torso_x] - table.rows[i - 1][torso_x]) / 0.05 - ctrl_cost(action),
                _ => row[table.col("qvel2")] - ctrl_cost(action),
            };
            assert_eq!(out.reward.to_bits(), independent.to_bits(), "{what}: {} vs {independent}", out.reward);
            assert!(!out.terminated && !out.truncated);
            last_step = row[table.col("step")];
        });
        assert!(steps >= 5 * 100 && last_step == 100.0, "5 trajectories of Tschantz's 100 raw steps");
    }
}

#[test]
fn halfcheetah_v5_matches_gymnasium_to_the_bit() {
    let table = Table::load("v5.csv");
    let mut env = HalfCheetah::new(Task::V5);
    let steps = replay(&table, &mut env, |what, i, out, _| {
        let row = &table.rows[i];
        let expected: Vec<f64> = table.slice(row, "qpos1", 8).iter().chain(table.slice(row, "qvel0", 9)).copied().collect();
        bits_equal(&format!("{what}: observation"), &out.obs, &expected);
        assert_eq!(out.reward.to_bits(), row[table.col("reward")].to_bits(), "{what}: reward");
    });
    assert_eq!(steps, 5 * 1000, "5 trajectories of gymnasium's 1000 steps");
}

#[test]
fn halfcheetah_episodes_are_truncated_at_their_length_and_never_terminate() {
    use mcts_cem::env::EnvConfig;
    for (name, raw, decisions) in [("halfcheetah-run", 100, 50), ("halfcheetah-flip", 100, 50), ("halfcheetah-v5", 1000, 1000)] {
        let mut env = EnvConfig::from_table(name, toml::Table::new()).unwrap().build_agent_env();
        env.reset(&mut mcts_cem::rng::stream(&["test"]));
        let mut n = 0;
        loop {
            n += 1;
            let step = env.step(&[0.3; 6]);
            assert!(!step.terminated);
            if step.done() {
                break;
            }
        }
        assert_eq!((env.elapsed(), n), (raw, decisions), "{name}");
    }
}
