//! What the agent learns from: the replay buffer of agent-level transitions (and, with the
//! model issue, the probabilistic ensemble trained on it).

mod buffer;

pub use buffer::{ReplayBuffer, Transition};
