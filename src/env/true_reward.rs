//! The environments' own reward functions, as functions of an agent-level transition
//! (s, a, s') in observation space: what planners score with under `reward = "true"` (an
//! ablation of the learned reward model).
//!
//! Exact for `action_repeat = 1`. With a repeat of k the model predicts only the decision's end
//! state, so the k raw rewards are approximated: Pendulum and HalfCheetah score k times the
//! reward of the first raw step (Pendulum's depends on the pre-step state, HalfCheetah's on the
//! end velocity); Mountain Car pays +1 if s' is at the goal, else k·step_reward.

use super::MountainCar;

#[derive(Debug, Clone, PartialEq)]
pub enum TrueReward {
    /// −(norm(θ)² + 0.1·θ̇² + 0.001·clip(u)²) with θ = atan2(sin θ, cos θ) from the observation.
    Pendulum { repeat: usize },
    /// +1 at the goal, `step_reward` elsewhere.
    MountainCar { repeat: usize, step_reward: f64 },
    /// `obs'[index] − 0.1·Σa²`: index 0 (x velocity) for Run, 12 (pitch rate) for Flip, and for
    /// v5 index 8 (`qvel[0]`, the end-of-step x velocity, standing in for `Δqpos[0]/dt`).
    HalfCheetah { repeat: usize, index: usize },
}

impl TrueReward {
    pub fn reward(&self, state: &[f64], action: &[f64], next: &[f64]) -> f64 {
        match *self {
            TrueReward::Pendulum { repeat } => {
                let theta = state[1].atan2(state[0]);
                let u = super::clip(action[0], -2.0, 2.0);
                -(theta * theta + 0.1 * state[2] * state[2] + 0.001 * u * u) * repeat as f64
            }
            TrueReward::MountainCar { repeat, step_reward } => {
                if MountainCar::at_goal(next[0], next[1]) {
                    1.0
                } else {
                    step_reward * repeat as f64
                }
            }
            TrueReward::HalfCheetah { repeat, index } => (next[index] - 0.1 * action.iter().map(|a| a * a).sum::<f64>()) * repeat as f64,
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::env::EnvConfig;

    fn config(name: &str, table: &str) -> EnvConfig {
        EnvConfig::from_table(name, toml::from_str(table).unwrap()).unwrap()
    }

    #[test]
    fn with_no_repeat_the_true_reward_is_the_environments() {
        let mut rng = crate::rng::stream(&["true-reward"]);
        // halfcheetah-v5's reward needs Δqpos[0], which its observation lacks: approximate by
        // construction, so not compared here.
        for name in EnvConfig::names().iter().filter(|n| **n != "halfcheetah-v5") {
            let cfg = config(name, "action_repeat = 1");
            let reward = cfg.true_reward();
            let mut env = cfg.build();
            let bounds = env.action_bounds().clone();
            let mut obs = env.reset(&mut rng);
            for _ in 0..50 {
                let action = bounds.sample(&mut rng);
                let step = env.step(&action);
                let ours = reward.reward(&obs, &action, &step.obs);
                let tol = 1e-12 * step.reward.abs().max(1.0);
                assert!((ours - step.reward).abs() <= tol, "{name}: {ours} vs {}", step.reward);
                obs = step.obs;
            }
        }
    }

    #[test]
    fn with_a_repeat_pendulum_scores_k_times_its_first_raw_step_and_halfcheetah_k_times_its_last() {
        // The documented approximation (module comment), against the environments' raw steps.
        let mut rng = crate::rng::stream(&["true-reward-repeat"]);
        let mut names = vec!["pendulum"];
        if cfg!(feature = "mujoco") {
            names.extend(["halfcheetah-run", "halfcheetah-flip"]);
        }
        for name in names {
            let repeat = if name == "pendulum" { 3 } else { 2 };
            let reward = config(name, &format!("action_repeat = {repeat}")).true_reward();
            let mut env = config(name, "action_repeat = 1").build();
            let bounds = env.action_bounds().clone();
            let mut obs = env.reset(&mut rng);
            for _ in 0..20 {
                let action = bounds.sample(&mut rng);
                let raw: Vec<crate::env::Step> = (0..repeat).map(|_| env.step(&action)).collect();
                let end = &raw[repeat - 1].obs;
                let expected = if name == "pendulum" { raw[0].reward } else { raw[repeat - 1].reward } * repeat as f64;
                let ours = reward.reward(&obs, &action, end);
                assert!((ours - expected).abs() <= 1e-12 * expected.abs().max(1.0), "{name}: {ours} vs {expected}");
                obs = end.clone();
            }
        }
    }

    #[test]
    fn mountain_car_pays_only_at_the_goal() {
        let r = config("sparse-mountain-car", "step_reward = -0.01").true_reward();
        assert_eq!(r.reward(&[0.4, 0.05], &[1.0], &[0.46, 0.05]), 1.0);
        assert_eq!(r.reward(&[0.4, 0.05], &[1.0], &[0.44, 0.05]), -0.03, "three raw steps of −0.01");
    }
}
