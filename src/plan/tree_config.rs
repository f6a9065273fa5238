//! The tree settings MCTS-CEM and MCTS-Random share (`[planners.tree]`; docs/design.md §3).

use serde::{Deserialize, Serialize};

use crate::settings::{at_least, SettingError};

/// How UCB sees Q.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum QNormalization {
    /// Q as backed up (Eq. 2).
    None,
    /// Q rescaled to [0, 1] by the smallest and largest Q in the tree (MuZero's; an ablation).
    Minmax,
}

/// The tree settings MCTS-CEM and MCTS-Random share (`[planners.tree]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TreeConfig {
    /// Simulations per decision (docs/design.md §3: 100).
    #[serde(default = "TreeConfig::default_simulations")]
    pub simulations: usize,
    /// UCB exploration constant C (Eq. 2; default 1.0).
    #[serde(default = "TreeConfig::default_c")]
    pub c: f64,
    /// Discount γ of edge rewards and rollouts (0.99).
    #[serde(default = "TreeConfig::default_gamma")]
    pub gamma: f64,
    /// Children per node when fully expanded (5).
    #[serde(default = "TreeConfig::default_children")]
    pub children: usize,
    /// Deepest node depth (the root is 0; 5): "constraining the tree size".
    #[serde(default = "TreeConfig::default_max_depth")]
    pub max_depth: usize,
    /// Cap on rollout steps; by default a rollout runs to the planning horizon.
    #[serde(default)]
    pub rollout_horizon: Option<usize>,
    /// `"none"` (Eq. 2) or `"minmax"`.
    #[serde(default = "TreeConfig::default_q_normalization")]
    pub q_normalization: QNormalization,
    /// Add λ·EV of the expansion to the edge reward (MCTS-CEM only; off by default).
    #[serde(default)]
    pub tree_info_gain: bool,
    /// Add γ^t·λ·EV_t to the rollout return G = Σ_t γ^t r_t (MCTS-CEM only; off by default; λ
    /// and the estimator the root fit's). With `tree_info_gain` every step of a simulation
    /// carries the epistemic value: the reading of the paper's prose (abstract, §4), where
    /// Algorithm 1 backs up rewards only. The estimator and normaliser are CEM's, on other
    /// inputs: every member steps from the node's ensemble-mean state and EV_t is discounted,
    /// where CEM's members propagate their own particles and its Σ EV_t is not. Left out of the
    /// configuration hash when off.
    #[serde(default, skip_serializing_if = "TreeConfig::is_off")]
    pub rollout_info_gain: bool,
    /// Simulations whose expansions and rollouts are evaluated together, in one model call per
    /// step (1: Algorithm 1 exactly, one simulation at a time). Within a batch each selection
    /// sees the earlier ones' visits (a virtual visit of value 0), backups come after.
    #[serde(default = "TreeConfig::default_leaf_batch", skip_serializing_if = "TreeConfig::is_one")]
    pub leaf_batch: usize,
}

impl TreeConfig {
    fn default_simulations() -> usize {
        100
    }
    fn default_c() -> f64 {
        1.0
    }
    fn default_gamma() -> f64 {
        0.99
    }
    fn default_children() -> usize {
        5
    }
    fn default_max_depth() -> usize {
        5
    }
    fn default_q_normalization() -> QNormalization {
        QNormalization::None
    }
    fn default_leaf_batch() -> usize {
        1
    }
    /// The default batch is left out of the configuration hash, so results from before the
    /// option existed keep theirs.
    fn is_one(n: &usize) -> bool {
        *n == 1
    }
    fn is_off(b: &bool) -> bool {
        !*b
    }

    /// Matmul FLOPs of one search: every simulation's rollout of `horizon` steps through every member.
    pub fn flops(&self, horizon: usize, members: usize, flops_per_eval: f64) -> f64 {
        (self.simulations * horizon * members) as f64 * flops_per_eval
    }

    pub fn validate(&self) -> Result<(), SettingError> {
        at_least("tree.simulations", self.simulations, 1)?;
        at_least("tree.children", self.children, 1)?;
        at_least("tree.max_depth", self.max_depth, 1)?;
        at_least("tree.leaf_batch", self.leaf_batch, 1)?;
        if !(self.c.is_finite() && self.c >= 0.0) {
            return Err(SettingError::new("tree.c", format!("= {} must be a finite number ≥ 0", self.c)));
        }
        if !(self.gamma > 0.0 && self.gamma <= 1.0) {
            return Err(SettingError::new("tree.gamma", format!("= {} must be in (0, 1]", self.gamma)));
        }
        Ok(())
    }
}

impl Default for TreeConfig {
    fn default() -> Self {
        crate::settings::deserialize_table(toml::Table::new()).expect("every tree setting has a default")
    }
}
