//! mcts-cem: a benchmark harness and replication suite for "Boosting MCTS with Free Energy
//! Minimization" (Dao & Peter). See `ARCHITECTURE.md` for the layout and the data flow:
//! manifest → trials → episodes → results files → analysis → report.

pub mod analysis;
pub mod cli;
pub mod env;
pub mod error;
pub mod experiment;
pub mod faults;
pub mod interrupt;
pub mod model;
pub mod plan;
pub mod registry;
pub mod rng;
pub mod settings;
