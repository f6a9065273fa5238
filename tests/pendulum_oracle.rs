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
        for (what, ours, theirs) in
            [("theta", state[0], row.state[0]), ("theta_dot", state[1], row.state[1]), ("reward", step.reward, row.reward)]
        {
            if ours.to_bits() != theirs.to_bits() {
                mismatches.push(format!("row {i} {what}: {ours:e} vs gymnasium {theirs:e}"));
            }
        }
        // The observation is (cos θ, sin θ, θ̇) of the new state.
        assert_eq!(step.obs, vec![state[0].cos(), state[0].sin(), state[1]]);
    }
    assert!(mismatches.is_empty(), "{} mismatches, first: {:?}", mismatches.len(), &mismatches[..mismatches.len().min(5)]);
}
