//! Sparse Mountain Car against gymnasium MountainCarContinuous-v0 (fixture from
//! tests/fixtures/mountain_car/make_fixture.py).
//!
//! gymnasium rounds the state to float32 after every step, and by numpy 2's promotion rules
//! computes part of a step in float32 whenever the action or the velocity is clipped (the
//! clipped value is a Python float, which numpy treats as "weak" next to a float32 state). Our
//! environment computes in float64 throughout, as Tschantz's did. So, one step at a time from
//! gymnasium's own state, we must agree to within float32 rounding: at most 1 float32 ulp of
//! the magnitude the step works at (½ for gymnasium's final rounding, ½ for its float32
//! arithmetic in the clipped branches; measured worst 0.73) — for x' = x + v that is ulp(|x| + |v'|), for
//! v' = v + f·0.0015 − 0.0025·cos 3x it is ulp(|v| + 0.004). Over whole trajectories the
//! difference stays below 1e-5 and the goal is reached at the same step.

use crate::common::*;
use mcts_cem::env::{Env, MountainCar};

struct Row {
    traj: usize,
    start: [f64; 2],
    action: f64,
    state: [f64; 2],
    terminated: bool,
}

fn fixture() -> Vec<Row> {
    let text = std::fs::read_to_string(repo().join("tests/fixtures/mountain_car/trajectories.csv")).unwrap();
    text.lines()
        .skip(1)
        .map(|line| {
            let f: Vec<&str> = line.split(',').collect();
            let x = |i: usize| f[i].parse::<f64>().unwrap();
            Row { traj: f[0].parse().unwrap(), start: [x(2), x(3)], action: x(4), state: [x(5), x(6)], terminated: f[7] == "true" }
        })
        .collect()
}

fn f32_ulp(x: f64) -> f64 {
    let x = x as f32;
    (f32::from_bits(x.abs().to_bits() + 1) - x.abs()) as f64
}

#[test]
fn one_step_from_gymnasium_state_agrees_to_float32_rounding() {
    let rows = fixture();
    assert!(rows.iter().map(|r| r.traj).max().unwrap() + 1 >= 5);
    let mut env = MountainCar::new(0.0);
    let (mut worst, mut exact) = (0.0_f64, 0);
    for (i, row) in rows.iter().enumerate() {
        let prev = if i == 0 || rows[i - 1].traj != row.traj { row.start } else { rows[i - 1].state };
        env.reset_to(&prev);
        let step = env.step(&[row.action]);
        assert_eq!(step.terminated, row.terminated, "row {i}: termination");
        let scale = [prev[0].abs() + row.state[1].abs(), prev[1].abs() + 0.004];
        for (k, &scale) in scale.iter().enumerate() {
            let ours = step.obs[k];
            let theirs = row.state[k];
            let ulps = (ours - theirs).abs() / f32_ulp(scale);
            worst = worst.max(ulps);
            assert!(ulps <= 1.0, "row {i} component {k}: {ours} vs gymnasium {theirs} ({ulps:.2} f32 ulps)");
            exact += ((ours as f32) as f64 == theirs) as usize;
        }
    }
    eprintln!("mountain car: worst one-step difference {worst:.2} f32 ulps; {exact} of {} components round to gymnasium's float32", rows.len() * 2);
}

#[test]
fn replayed_trajectories_stay_within_1e5_and_reach_the_goal_at_the_same_step() {
    let rows = fixture();
    let dir = tempfile::tempdir().unwrap();
    let mut worst = 0.0_f64;
    let trajectories = rows.iter().map(|r| r.traj).max().unwrap() + 1;
    for traj in 0..trajectories {
        let traj_rows: Vec<&Row> = rows.iter().filter(|r| r.traj == traj).collect();
        let actions: String = traj_rows.iter().map(|r| format!("{:?}\n", r.action)).collect();
        let path = dir.path().join(format!("actions-{traj}.csv"));
        std::fs::write(&path, actions).unwrap();
        let start = traj_rows[0].start;
        let out = bin()
            .args(["replay", "--env", "sparse-mountain-car", "--state"])
            .arg(format!("{:?},{:?}", start[0], start[1]))
            .arg("--actions")
            .arg(&path)
            .output()
            .unwrap();
        assert!(out.status.success(), "{}", stderr(&out));
        let stdout = String::from_utf8(out.stdout).unwrap();
        let lines: Vec<&str> = stdout.lines().collect();
        assert_eq!(lines[0], "step,obs_0,obs_1,reward,terminated");
        assert_eq!(lines.len() - 1, traj_rows.len(), "trajectory {traj}: same number of steps");
        for (line, row) in lines[1..].iter().zip(&traj_rows) {
            let f: Vec<&str> = line.split(',').collect();
            for k in 0..2 {
                worst = worst.max((f[1 + k].parse::<f64>().unwrap() - row.state[k]).abs());
            }
            let terminated = f[4] == "true";
            assert_eq!(terminated, row.terminated);
            // The sparse reward: +1 exactly at the goal, the step reward (0) everywhere else.
            assert_eq!(f[3].parse::<f64>().unwrap(), if terminated { 1.0 } else { 0.0 });
        }
    }
    assert!(worst < 1e-5, "largest deviation over whole trajectories {worst:e}");
    eprintln!("mountain car: largest deviation over whole trajectories {worst:e}");
}

#[test]
fn the_episode_ends_at_the_goal_or_after_500_raw_steps() {
    use mcts_cem::env::EnvConfig;
    let config = EnvConfig::from_table("sparse-mountain-car", toml::Table::new()).unwrap();
    let mut env = config.build_agent_env();
    let mut rng = mcts_cem::rng::stream(&["test"]);
    env.reset(&mut rng);
    let mut decisions = 0;
    loop {
        decisions += 1;
        let step = env.step(&[0.0]);
        if step.done() {
            assert!(step.truncated && !step.terminated && step.reward == 0.0);
            break;
        }
    }
    assert_eq!((env.elapsed(), decisions), (500, 167), "500 raw steps at repeat 3: 166 full decisions and one of 2");
}
