//! What the agent learns from and plans through: the replay buffer of agent-level
//! transitions, the probabilistic dynamics ensemble and the reward model (candle), trained
//! deterministically from our own random streams.

mod adam;
mod backprop;
mod buffer;
mod config;
mod dense;
pub mod elementwise;
mod ensemble;
mod inference;
mod init;
mod learned;
mod normalizer;
mod reward;
mod train;

pub use adam::Adam;
pub use backprop::{reward_loss_and_grad, EnsembleLoss, Workspace};
pub use buffer::{ReplayBuffer, Transition};
pub use config::{ModelConfig, Retrain, RewardInput, RewardSource};
pub use dense::{matmul, Activation, Architecture, Dense, Mlp, Operand, Scratch};
pub use ensemble::{Ensemble, EnsembleShape};
pub use inference::Inference;
pub use learned::{LearnedModel, Normalization};
pub use normalizer::Normalizer;
pub use reward::RewardModel;
pub use train::{train, TrainError, TrainReport};
