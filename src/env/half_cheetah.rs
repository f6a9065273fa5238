//! HalfCheetah on real MuJoCo 3.17.0 (gymnasium 1.4.0's `half_cheetah.xml`, embedded at build
//! time): Tschantz's Run and Flip tasks, and gymnasium's HalfCheetah-v5 (docs/design.md §4).
//!
//! One `MjModel`/`MjData` pair per environment, so per trial: no global state.

use mujoco_rs::prelude::*;
use mujoco_rs::wrappers::mj_data::MjData;
use mujoco_rs::wrappers::mj_model::MjModel;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::registry::{validate_timing, EnvSettings, Envs};
use super::{ActionBounds, Env, Step, TrueReward};
use crate::registry::{Kind, Settings, Typed};
use crate::rng::{standard_normal, uniform};
use crate::settings::{deserialize_table, SettingError};

/// gymnasium 1.4.0's `half_cheetah.xml` (timestep 0.01), copied from the pinned wheel by
/// `make mujoco`.
const HALF_CHEETAH_XML: &str = include_str!(env!("MCTS_CEM_HALF_CHEETAH_XML"));
/// Physics steps per environment step (Tschantz and gymnasium: 5, so dt = 0.05).
const FRAME_SKIP: usize = 5;
/// Scale of the reset noise: qpos + U(−0.1, 0.1), qvel + 0.1·N(0, 1).
const RESET_NOISE: f64 = 0.1;
/// Weight of the control cost Σa² in every task.
const CTRL_COST: f64 = 0.1;

/// Which reward and observation (docs/design.md §4).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Task {
    /// Tschantz's HalfCheetah-Run: reward `obs[0] − 0.1·Σa²`, 19-d observation.
    #[default]
    Run,
    /// Tschantz's HalfCheetah-Flip: reward `obs[12]` (the root pitch rate) − 0.1·Σa².
    Flip,
    /// gymnasium HalfCheetah-v5: 17-d observation `qpos[1:] ++ qvel`, reward from `qpos[0]`.
    V5,
}

/// Manifest settings of `halfcheetah-run` and `halfcheetah-flip` (Tschantz's protocol).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HalfCheetahConfig {
    /// Episode length in raw environment steps (Tschantz: 100).
    #[serde(default = "HalfCheetahConfig::default_episode_steps")]
    pub episode_steps: usize,
    /// Raw steps per agent decision, rewards summed (Tschantz: 2).
    #[serde(default = "HalfCheetahConfig::default_action_repeat")]
    pub action_repeat: usize,
    /// Run or Flip: set by the registry entry, never written (the name says it).
    #[serde(skip)]
    pub task: Task,
}

impl HalfCheetahConfig {
    fn default_episode_steps() -> usize {
        100
    }
    fn default_action_repeat() -> usize {
        2
    }
}

/// Manifest settings of `halfcheetah-v5` (gymnasium's defaults).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HalfCheetahV5Config {
    /// Episode length in raw environment steps (gymnasium's TimeLimit: 1000).
    #[serde(default = "HalfCheetahV5Config::default_episode_steps")]
    pub episode_steps: usize,
    /// Raw steps per agent decision (gymnasium: 1).
    #[serde(default = "HalfCheetahV5Config::default_action_repeat")]
    pub action_repeat: usize,
}

impl HalfCheetahV5Config {
    fn default_episode_steps() -> usize {
        1000
    }
    fn default_action_repeat() -> usize {
        1
    }
}

/// `halfcheetah-run`, `halfcheetah-flip` and `halfcheetah-v5` in the environment registry.
pub static RUN: TaskKind = TaskKind { name: "halfcheetah-run", task: Task::Run };
pub static FLIP: TaskKind = TaskKind { name: "halfcheetah-flip", task: Task::Flip };
pub static V5: Typed<Envs, HalfCheetahV5Config> = Typed::new("halfcheetah-v5");

/// A registry entry for Tschantz's tasks: the same settings, the task from the name.
pub struct TaskKind {
    name: &'static str,
    task: Task,
}

impl Kind<Envs> for TaskKind {
    fn name(&self) -> &'static str {
        self.name
    }
    fn read_table(&self, table: toml::Table) -> Result<Box<dyn EnvSettings>, SettingError> {
        Ok(Box::new(HalfCheetahConfig { task: self.task, ..deserialize_table(table)? }))
    }
    fn read_json(&self, value: serde_json::Value) -> Result<Box<dyn EnvSettings>, serde_json::Error> {
        Ok(Box::new(HalfCheetahConfig { task: self.task, ..serde_json::from_value(value)? }))
    }
    fn clone_settings(&self, settings: &dyn EnvSettings) -> Box<dyn EnvSettings> {
        Box::new(crate::registry::AsAny::as_any(settings).downcast_ref::<HalfCheetahConfig>().expect("settings made by this kind").clone())
    }
}

impl Settings for HalfCheetahConfig {
    fn validate(&self) -> Result<(), SettingError> {
        validate_timing(self.episode_steps, self.action_repeat)
    }
}

impl EnvSettings for HalfCheetahConfig {
    fn episode_steps(&self) -> usize {
        self.episode_steps
    }
    fn action_repeat(&self) -> usize {
        self.action_repeat
    }
    fn build(&self) -> Box<dyn Env> {
        Box::new(HalfCheetah::new(self.task))
    }
    fn true_reward(&self) -> TrueReward {
        // The reward's observation index: x velocity (Run), pitch rate (Flip).
        let index = if self.task == Task::Flip { 12 } else { 0 };
        TrueReward::HalfCheetah { repeat: self.action_repeat, index }
    }
    fn bench_config(&self) -> &'static str {
        "halfcheetah"
    }
}

impl Settings for HalfCheetahV5Config {
    fn validate(&self) -> Result<(), SettingError> {
        validate_timing(self.episode_steps, self.action_repeat)
    }
}

impl EnvSettings for HalfCheetahV5Config {
    fn episode_steps(&self) -> usize {
        self.episode_steps
    }
    fn action_repeat(&self) -> usize {
        self.action_repeat
    }
    fn build(&self) -> Box<dyn Env> {
        Box::new(HalfCheetah::new(Task::V5))
    }
    fn true_reward(&self) -> TrueReward {
        TrueReward::HalfCheetah { repeat: self.action_repeat, index: 8 }
    }
    fn bench_config(&self) -> &'static str {
        "halfcheetah"
    }
}

/// MuJoCo's default log handler writes `MUJOCO_LOG.TXT` into the working directory and prints
/// every warning, including the deprecation of `settotalmass` that gymnasium's XML triggers on
/// every load. Route warnings and errors to stderr instead, that one dropped. Installed once, by the
/// first `HalfCheetah::new`, before this process makes any other MuJoCo call.
static LOG_HANDLER: std::sync::Once = std::sync::Once::new();

fn log_message(message: &MjLogMessage) {
    let subject = message.subject();
    let level = message.level() as i32;
    if level < MjtLogLevel::mjLOG_WARNING as i32 || subject.contains("'settotalmass' is deprecated") {
        return;
    }
    eprintln!("mujoco: {}", subject.trim());
}

pub struct HalfCheetah {
    task: Task,
    data: MjData<Box<MjModel>>,
    torso: usize,
    /// The initial qpos and qvel of the model (`qpos0`, zeros), around which resets draw.
    init_qpos: Vec<f64>,
    /// MuJoCo timestep × frame skip.
    dt: f64,
    bounds: ActionBounds,
}

impl HalfCheetah {
    pub fn new(task: Task) -> Self {
        // SAFETY: the handler is installed before any MuJoCo call of this process (every one
        // goes through here, and `call_once` makes other threads wait until it is done).
        LOG_HANDLER.call_once(|| unsafe { mujoco_rs::logging::set_log_handler(log_message) });
        let model = MjModel::from_xml_string(HALF_CHEETAH_XML).expect("the embedded half_cheetah.xml loads");
        let dt = model.ffi().opt.timestep * FRAME_SKIP as f64;
        let torso = model.name_to_id(MjtObjBase::mjOBJ_BODY, "torso").expect("half_cheetah.xml has a torso");
        let nu = model.ffi().nu as usize;
        let range = model.actuator_ctrlrange();
        let bounds = ActionBounds { low: range.iter().map(|r| r[0]).collect(), high: range.iter().map(|r| r[1]).collect() };
        assert_eq!(bounds.dim(), nu);
        let init_qpos = model.qpos0().to_vec();
        let mut data = MjData::new(Box::new(model));
        data.forward();
        Self { task, data, torso, init_qpos, dt, bounds }
    }

    fn nq(&self) -> usize {
        self.data.qpos().len()
    }

    /// gymnasium's `set_state`: write qpos and qvel, then `mj_forward`.
    fn set_state(&mut self, qpos: &[f64], qvel: &[f64]) {
        self.data.qpos_mut().copy_from_slice(qpos);
        self.data.qvel_mut().copy_from_slice(qvel);
        self.data.forward();
    }

    /// x of the torso's body frame (`xpos`, gym's `get_body_com`), as of the last kinematics
    /// pass: after `mj_step` that is the start of the last substep (docs/design.md §4).
    fn torso_x(&self) -> f64 {
        self.data.xpos()[self.torso][0]
    }

    fn obs(&self, x_velocity: f64) -> Vec<f64> {
        let qpos = self.data.qpos();
        let qvel = self.data.qvel();
        match self.task {
            Task::Run | Task::Flip => {
                let mut obs = Vec::with_capacity(19);
                obs.push(x_velocity);
                obs.push(qpos[1]);
                obs.push(qpos[2].sin());
                obs.push(qpos[2].cos());
                obs.extend_from_slice(&qpos[3..]);
                obs.extend_from_slice(qvel);
                obs
            }
            Task::V5 => qpos[1..].iter().chain(qvel).copied().collect(),
        }
    }
}

/// `np.square(a).sum()` for a short vector: numpy sums fewer than 8 elements in order.
fn sum_of_squares(a: &[f64]) -> f64 {
    a.iter().fold(0.0, |acc, x| acc + x * x)
}

impl Env for HalfCheetah {
    fn name(&self) -> &'static str {
        match self.task {
            Task::Run => "halfcheetah-run",
            Task::Flip => "halfcheetah-flip",
            Task::V5 => "halfcheetah-v5",
        }
    }

    fn observation_size(&self) -> usize {
        match self.task {
            Task::Run | Task::Flip => 19,
            Task::V5 => 17,
        }
    }

    fn action_bounds(&self) -> &ActionBounds {
        &self.bounds
    }

    fn state_size(&self) -> usize {
        self.nq() + self.data.qvel().len()
    }

    /// qpos = qpos0 + U(−0.1, 0.1), qvel = 0.1·N(0, 1), as Tschantz's and gymnasium's
    /// `reset_model`; uniform draws first, then normals.
    fn reset(&mut self, rng: &mut ChaCha8Rng) -> Vec<f64> {
        let qpos: Vec<f64> = self.init_qpos.iter().map(|q| q + uniform(rng, -RESET_NOISE, RESET_NOISE)).collect();
        let qvel: Vec<f64> = (0..self.data.qvel().len()).map(|_| RESET_NOISE * standard_normal(rng)).collect();
        self.set_state(&qpos, &qvel);
        self.obs(0.0)
    }

    /// `state` is the 9 qpos values then the 9 qvel values.
    fn reset_to(&mut self, state: &[f64]) -> Vec<f64> {
        assert_eq!(state.len(), self.state_size(), "half cheetah state is qpos (9) then qvel (9)");
        let (qpos, qvel) = state.split_at(self.nq());
        self.set_state(qpos, qvel);
        self.obs(0.0)
    }

    fn state(&self) -> Vec<f64> {
        self.data.qpos().iter().chain(self.data.qvel()).copied().collect()
    }

    /// `do_simulation(action, 5)`: ctrl = action (MuJoCo clamps it to ctrlrange; the cost uses
    /// it unclipped), five `mj_step`s; then the task's observation and reward.
    fn step(&mut self, action: &[f64]) -> Step {
        let x_before = match self.task {
            Task::Run | Task::Flip => self.torso_x(),
            Task::V5 => self.data.qpos()[0],
        };
        self.data.ctrl_mut().copy_from_slice(action);
        for _ in 0..FRAME_SKIP {
            self.data.step();
        }
        let x_after = match self.task {
            Task::Run | Task::Flip => self.torso_x(),
            Task::V5 => self.data.qpos()[0],
        };
        let x_velocity = (x_after - x_before) / self.dt;
        let obs = self.obs(x_velocity);
        let ctrl_cost = CTRL_COST * sum_of_squares(action);
        // Tschantz: obs[0] + (−0.1·Σa²); gymnasium: 1.0·v − 0.1·Σa². Bitwise the same as these.
        let reward = match self.task {
            Task::Run | Task::V5 => x_velocity - ctrl_cost,
            Task::Flip => obs[12] - ctrl_cost,
        };
        Step { obs, reward, terminated: false, truncated: false }
    }
}
