//! What the agent learns from and plans through: the replay buffer of agent-level
//! transitions, and the model — the probabilistic dynamics ensemble and the reward model as
//! architectures plus one flat parameter buffer (`parameters`) — trained deterministically from
//! our own random streams by one of two executors of those same parameters: the fused CPU path
//! (`dense`, `matmul`, `inference`, `backprop`, `adam`; the default) or candle tensors on a device
//! (`candle_executor`, `candle_matmul`, `ensemble`, `reward`; the reference).

mod adam;
mod backprop;
mod buffer;
mod candle_executor;
mod candle_matmul;
mod config;
mod dense;
pub mod elementwise;
mod ensemble;
mod fixed_order;
mod inference;
mod init;
mod learned;
mod matmul;
mod normalizer;
mod parameters;
mod reward;
mod train;
mod widest;

pub use adam::Adam;
pub use backprop::{reward_loss_and_grad, EnsembleLoss};
pub use buffer::{ReplayBuffer, Transition};
pub use candle_executor::{CandleAdam, CandleModel};
pub use config::{ExecutorKind, ModelConfig, Retrain, RewardInput, RewardSource};
pub use dense::{Activation, Architecture, Workspace};
pub use ensemble::Ensemble;
pub use inference::Inference;
pub use learned::{Executor, LearnedModel, Normalization};
pub use matmul::{matmul, Operand, DEPTH_CHUNK};
pub use normalizer::Normalizer;
pub use parameters::{EnsembleShape, Parameters};
pub use reward::RewardModel;
pub use train::{train, train_on, TrainError, TrainReport};
