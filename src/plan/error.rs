//! Why a decision could not be made.

/// A planner's or a model's failure during one decision.
#[derive(Debug, thiserror::Error)]
pub enum PlanError {
    #[error("the {0} planner needs a trained model")]
    NeedsModel(&'static str),
    #[error("the model has no reward model (reward = \"true\"): plan with WithTrueReward")]
    NoRewardModel,
    #[error("candle: {0}")]
    Candle(#[from] candle_core::Error),
}
