//! Pendulum against gymnasium Pendulum-v1 (fixture from tests/fixtures/pendulum/make_fixture.py):
//! the state (θ, θ̇) and the reward, in f64, must agree to the last bit.

use mcts_cem::env::{Env, Pendulum};

struct Row {
    traj: usize,
    state0: [f64; 2],
    action: f64,
    state: [f64; 2],
    reward: f64,
}

fn fixture() -> Vec<Row> {
    let path = crate::common::repo().join("tests/fixtures/pendulum/trajectories.csv");
    let text = std::fs::read_to_string(&path).unwrap();
    text.lines()
        .skip(1)
        .map(|line| {
            let f: Vec<&str> = line.split(',').collect();
            let x = |i: usize| f[i].parse::<f64>().unwrap();
            Row { traj: f[0].parse().unwrap(), state0: [x(2), x(3)], action: x(4), state: [x(5), x(6)], reward: x(7) }
        })
        .collect()
}

#[test]
fn pendulum_matches_gymnasium_to_the_bit() {
    let rows = fixture();
    let trajectories = rows.iter().map(|r| r.traj).max().unwrap() + 1;
    assert!(trajectories >= 5 && rows.len() >= trajectories * 200);
    assert!(rows.iter().any(|r| r.action.abs() > 2.0), "the fixture exercises the torque clip");

    let mut env = Pendulum::new();
    let mut current = usize::MAX;
    let mut mismatches = Vec::new();
    for (i, row) in rows.iter().enumerate() {
        if row.traj != current {
            current = row.traj;
            env.reset_to(&row.state0);
        }
        let step = env.step(&[row.action]);
        let state = env.state();
        for (what, ours, theirs) in [("theta", state[0], row.state[0]), ("theta_dot", state[1], row.state[1]), ("reward", step.reward, row.reward)] {
            if ours.to_bits() != theirs.to_bits() {
                mismatches.push(format!("row {i} {what}: {ours:e} vs gymnasium {theirs:e}"));
            }
        }
        // The observation is (cos θ, sin θ, θ̇) of the new state.
        assert_eq!(step.obs, vec![state[0].cos(), state[0].sin(), state[1]]);
    }
    assert!(mismatches.is_empty(), "{} mismatches, first: {:?}", mismatches.len(), &mismatches[..mismatches.len().min(5)]);
}

#[test]
fn replay_prints_gymnasium_trajectories_exactly() {
    use crate::common::*;
    let rows = fixture();
    let dir = tempfile::tempdir().unwrap();
    for traj in 0..=rows.iter().map(|r| r.traj).max().unwrap() {
        let traj_rows: Vec<&Row> = rows.iter().filter(|r| r.traj == traj).collect();
        let path = dir.path().join(format!("actions-{traj}.csv"));
        std::fs::write(&path, traj_rows.iter().map(|r| format!("{:?}\n", r.action)).collect::<String>()).unwrap();
        let [th, thdot] = traj_rows[0].state0;
        let out = bin().args(["replay", "--env", "pendulum", "--state"]).arg(format!("{th:?},{thdot:?}")).arg("--actions").arg(&path).output().unwrap();
        assert!(out.status.success(), "{}", stderr(&out));
        let stdout = String::from_utf8(out.stdout).unwrap();
        let lines: Vec<&str> = stdout.lines().collect();
        assert_eq!(lines[0], "step,obs_0,obs_1,obs_2,reward,terminated");
        assert_eq!(lines.len(), traj_rows.len() + 1);
        for (i, (line, row)) in lines[1..].iter().zip(&traj_rows).enumerate() {
            let f: Vec<&str> = line.split(',').collect();
            let x = |k: usize| f[k].parse::<f64>().unwrap().to_bits();
            assert_eq!(f[0], (i + 1).to_string());
            assert_eq!(x(1), row.state[0].cos().to_bits());
            assert_eq!(x(2), row.state[0].sin().to_bits());
            assert_eq!(x(3), row.state[1].to_bits(), "θ̇ at step {}", i + 1);
            assert_eq!(x(4), row.reward.to_bits(), "reward at step {}", i + 1);
            assert_eq!(f[5], "false");
        }
    }
}

#[test]
fn replay_rejects_malformed_input_with_exit_2() {
    use crate::common::*;
    let dir = tempfile::tempdir().unwrap();
    let write = |name: &str, text: &str| {
        let p = dir.path().join(name);
        std::fs::write(&p, text).unwrap();
        p
    };
    let good = write("good.csv", "0.5\n");
    let cases = [
        ("pendulum", "1,2,3", good.clone(), "state components"),
        ("pendulum", "1,x", good.clone(), "not a number"),
        ("pendulum", "1,2", write("wide.csv", "0.5,0.1\n"), "action components"),
        ("pendulum", "1,2", write("nan.csv", "abc\n"), "not a number"),
        ("pendulum", "1,2", write("empty.csv", ""), "no actions"),
        ("pendulum", "1,2", dir.path().join("missing.csv"), "missing.csv"),
        ("cartpole", "1,2", good.clone(), "cartpole"),
    ];
    for (env, state, actions, needle) in cases {
        let out = bin().args(["replay", "--env", env, "--state", state, "--actions"]).arg(&actions).output().unwrap();
        assert_eq!(out.status.code(), Some(2), "{env} {state} {}: {}", actions.display(), stderr(&out));
        assert!(stderr(&out).contains(needle), "{}", stderr(&out));
    }
}
