//! gymnasium `Pendulum-v1`, exactly (docs/design.md §4), in f64.

use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

use super::registry::{validate_timing, EnvSettings, Envs};
use super::{clip, ActionBounds, Env, Step, TrueReward};
use crate::registry::{Settings, Typed};
use crate::rng::uniform;
use crate::settings::SettingError;

const G: f64 = 10.0;
const M: f64 = 1.0;
const L: f64 = 1.0;
const DT: f64 = 0.05;
const MAX_SPEED: f64 = 8.0;
const MAX_TORQUE: f64 = 2.0;

/// Manifest settings of `pendulum`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PendulumConfig {
    /// Episode length in raw environment steps (gymnasium's TimeLimit: 200).
    #[serde(default = "PendulumConfig::default_episode_steps")]
    pub episode_steps: usize,
    /// Raw steps per agent decision, rewards summed (Tschantz's Pendulum config: 3).
    #[serde(default = "PendulumConfig::default_action_repeat")]
    pub action_repeat: usize,
}

impl PendulumConfig {
    fn default_episode_steps() -> usize {
        200
    }
    fn default_action_repeat() -> usize {
        3
    }
}

/// `pendulum` in the environment registry.
pub static KIND: Typed<Envs, PendulumConfig> = Typed::new("pendulum");

impl Settings for PendulumConfig {
    fn validate(&self) -> Result<(), SettingError> {
        validate_timing(self.episode_steps, self.action_repeat)
    }
}

impl EnvSettings for PendulumConfig {
    fn episode_steps(&self) -> usize {
        self.episode_steps
    }
    fn action_repeat(&self) -> usize {
        self.action_repeat
    }
    fn build(&self) -> Box<dyn Env> {
        Box::new(Pendulum::new())
    }
    fn true_reward(&self) -> TrueReward {
        TrueReward::Pendulum { repeat: self.action_repeat }
    }
    fn bench_config(&self) -> &'static str {
        "pendulum"
    }
}

impl Default for PendulumConfig {
    fn default() -> Self {
        Self { episode_steps: Self::default_episode_steps(), action_repeat: Self::default_action_repeat() }
    }
}

/// The swing-up pendulum: state (θ, θ̇), observation (cos θ, sin θ, θ̇), torque in [−2, 2].
#[derive(Debug, Clone)]
pub struct Pendulum {
    theta: f64,
    theta_dot: f64,
    bounds: ActionBounds,
}

impl Default for Pendulum {
    fn default() -> Self {
        Self::new()
    }
}

impl Pendulum {
    pub fn new() -> Self {
        Self { theta: 0.0, theta_dot: 0.0, bounds: ActionBounds { low: vec![-MAX_TORQUE], high: vec![MAX_TORQUE] } }
    }

    fn obs(&self) -> Vec<f64> {
        vec![self.theta.cos(), self.theta.sin(), self.theta_dot]
    }
}

/// gymnasium's `angle_normalize`: `((x + π) % 2π) − π` with Python's float modulo
/// (the result takes the divisor's sign), so θ maps into [−π, π).
fn angle_normalize(x: f64) -> f64 {
    python_mod(x + PI, 2.0 * PI) - PI
}

/// Python's (and numpy's) float `%`: `fmod`, shifted by the divisor when the signs differ.
fn python_mod(a: f64, b: f64) -> f64 {
    let m = a % b;
    if m == 0.0 {
        0.0_f64.copysign(b)
    } else if (b < 0.0) != (m < 0.0) {
        m + b
    } else {
        m
    }
}

impl Env for Pendulum {
    fn name(&self) -> &'static str {
        "pendulum"
    }

    fn observation_size(&self) -> usize {
        3
    }

    fn action_bounds(&self) -> &ActionBounds {
        &self.bounds
    }

    fn state_size(&self) -> usize {
        2
    }

    /// θ ~ U(−π, π), θ̇ ~ U(−1, 1), as gymnasium's `reset` with no options.
    fn reset(&mut self, rng: &mut ChaCha8Rng) -> Vec<f64> {
        self.theta = uniform(rng, -PI, PI);
        self.theta_dot = uniform(rng, -1.0, 1.0);
        self.obs()
    }

    fn reset_to(&mut self, state: &[f64]) -> Vec<f64> {
        assert_eq!(state.len(), 2, "pendulum state is (theta, theta_dot)");
        self.theta = state[0];
        self.theta_dot = state[1];
        self.obs()
    }

    fn state(&self) -> Vec<f64> {
        vec![self.theta, self.theta_dot]
    }

    /// gymnasium `PendulumEnv.step`, operation for operation, so that f64 results agree
    /// to the bit: cost = norm(θ)² + 0.1·θ̇² + 0.001·u², then semi-implicit Euler.
    fn step(&mut self, action: &[f64]) -> Step {
        let u = clip(action[0], -MAX_TORQUE, MAX_TORQUE);
        let (th, thdot) = (self.theta, self.theta_dot);
        let norm_th = angle_normalize(th);
        let cost = norm_th * norm_th + 0.1 * (thdot * thdot) + 0.001 * (u * u);
        let new_thdot = thdot + (3.0 * G / (2.0 * L) * th.sin() + 3.0 / (M * L * L) * u) * DT;
        let new_thdot = clip(new_thdot, -MAX_SPEED, MAX_SPEED);
        self.theta = th + new_thdot * DT;
        self.theta_dot = new_thdot;
        Step { obs: self.obs(), reward: -cost, terminated: false, truncated: false }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn python_modulo_takes_the_divisor_sign() {
        // Values from CPython: -1.0 % 3.0 == 2.0, 1.0 % -3.0 == -2.0, -6.0 % 3.0 == 0.0.
        assert_eq!(python_mod(-1.0, 3.0), 2.0);
        assert_eq!(python_mod(1.0, -3.0), -2.0);
        assert_eq!(python_mod(-6.0, 3.0).to_bits(), 0.0_f64.to_bits());
        assert_eq!(angle_normalize(PI), -PI);
        assert!((angle_normalize(3.0 * PI / 2.0) + PI / 2.0).abs() < 1e-15);
    }

    #[test]
    fn torque_outside_the_bounds_is_clipped() {
        let mut a = Pendulum::new();
        let mut b = Pendulum::new();
        a.reset_to(&[0.3, 0.1]);
        b.reset_to(&[0.3, 0.1]);
        assert_eq!(a.step(&[7.5]), b.step(&[2.0]));
    }

    #[test]
    fn resets_are_reproducible_and_in_range() {
        let draw = || Pendulum::new().reset(&mut crate::rng::stream(&["test"]));
        assert_eq!(draw(), draw());
        let mut env = Pendulum::new();
        let mut rng = crate::rng::stream(&["range"]);
        for _ in 0..1000 {
            env.reset(&mut rng);
            let [th, thdot] = env.state()[..] else { unreachable!() };
            assert!((-PI..PI).contains(&th) && (-1.0..1.0).contains(&thdot));
        }
    }
}
