//! The `mcts-cem` planner, the paper's method: the root Gaussian fitted by CEM (reward + λ·EV),
//! kept fixed, and the tree search drawing child and rollout actions from its marginals.

use super::error::PlanError;
use serde::{Deserialize, Serialize};

use super::action_source::Marginals;
use super::cem::{fit, CemConfig};
use super::dynamics::Dynamics;
use super::registry::{PlannerSettings, Planners};
use super::search::{search, tree_stats, SearchSpec};
use super::streams::DecisionStreams;
use super::tree_config::TreeConfig;
use super::{Decision, DecisionStats, Explanation, Planner};
use crate::env::ActionBounds;
use crate::model::ModelConfig;
use crate::registry::{Settings, Typed};
use crate::settings::SettingError;

/// The `mcts-cem` kind in the planner registry.
pub static KIND: Typed<Planners, MctsCemConfig> = Typed::new("mcts-cem");

/// Manifest settings of `mcts-cem`: the root CEM fit (`[planners.cem]`) and the tree.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MctsCemConfig {
    #[serde(default)]
    pub cem: CemConfig,
    #[serde(default)]
    pub tree: TreeConfig,
}

impl Settings for MctsCemConfig {
    fn validate(&self) -> Result<(), SettingError> {
        self.cem.validate().map_err(|e| SettingError::new(format!("cem.{}", e.key), e.message))?;
        self.tree.validate()
    }
}

impl PlannerSettings for MctsCemConfig {
    fn validate_with_model(&self, model: &ModelConfig) -> Result<(), SettingError> {
        self.cem.validate_with_model(model)
    }
    fn build(&self, bounds: &ActionBounds) -> Box<dyn Planner> {
        Box::new(MctsCemPlanner::new(self.clone(), bounds.clone()))
    }
    fn decision_flops(&self, members: usize, flops_per_eval: f64) -> Vec<(&'static str, f64)> {
        vec![("cem", self.cem.flops(members, flops_per_eval)), ("tree", self.tree.flops(self.cem.horizon, members, flops_per_eval))]
    }
}

pub struct MctsCemPlanner {
    config: MctsCemConfig,
    bounds: ActionBounds,
}

impl MctsCemPlanner {
    pub fn new(config: MctsCemConfig, bounds: ActionBounds) -> Self {
        Self { config, bounds }
    }
}

/// A chosen action more than this far from the CEM mean μ₀ (in units of the action range)
/// counts as the tree overruling CEM (`off_mean_fraction`).
pub const OFF_MEAN: f64 = 0.1;

impl Planner for MctsCemPlanner {
    /// Fit the root Gaussian with CEM (reward + λ·EV), keep it fixed, search with its marginals.
    fn plan(&self, obs: &[f64], model: Option<&dyn Dynamics>, streams: &mut DecisionStreams) -> Result<Decision, PlanError> {
        let model = model.ok_or(PlanError::NeedsModel("mcts-cem"))?;
        let (cem, tree) = (&self.config.cem, &self.config.tree);
        let dim = self.bounds.dim();
        let root = fit(cem, model, obs, &self.bounds, streams)?;
        let tree_ig = tree.tree_info_gain.then_some((cem.lambda, cem));
        let source = Marginals { gaussian: root.gaussian.clone(), clip: cem.action_clip, bounds: self.bounds.clone() };
        let rollout_ig = tree.rollout_info_gain.then_some((cem.lambda, cem));
        let spec = SearchSpec { config: tree, horizon: cem.horizon, model, source: &source, tree_info_gain: tree_ig, rollout_info_gain: rollout_ig };
        let result = search(&spec, obs, dim, streams)?;
        let action = result.tree.action(result.best).to_vec();
        let mu0 = &root.gaussian.mean[..dim];
        let (low, high) = (&self.bounds.low, &self.bounds.high);
        let distance = (0..dim).map(|k| ((action[k] - mu0[k]) / (high[k] - low[k])).powi(2)).sum::<f64>().sqrt();
        let stats = DecisionStats {
            info_gain: (cem.lambda > 0.0).then_some(root.info_gain),
            nan_returns: root.nan_returns,
            sigma0: Some(root.gaussian.first_step_std()),
            mu0_distance: Some(distance),
            off_mean: Some(distance > OFF_MEAN),
            ..tree_stats(&result, root.model_evals, &self.bounds, tree.tree_info_gain || tree.rollout_info_gain)
        };
        Ok(Decision { action, stats, explanation: Explanation { cem: Some(root), search: Some(result) } })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plan::info_gain::DeltaNormalizer;
    use crate::plan::tree::NodeId;
    use crate::plan::{ActionClip, PURPOSES};

    /// Five members whose predicted changes do not depend on the action: Δ_m = 0.1·m − 0.2, with
    /// variance `var` (0: every EV sample is its member's mean, so EV is one constant for every
    /// candidate and step, though its draws are still consumed). Reward −(s + a − 0.3)².
    struct FixedDeltas {
        var: f32,
    }

    impl Dynamics for FixedDeltas {
        fn members(&self) -> usize {
            5
        }
        fn state_dim(&self) -> usize {
            1
        }
        fn step(&self, _states: &[f32], _actions: &[f32], n: usize) -> Result<(Vec<f32>, Vec<f32>), PlanError> {
            Ok(((0..5 * n).map(|i| 0.1 * (i / n) as f32 - 0.2).collect(), vec![self.var; 5 * n]))
        }
        fn reward(&self, states: &[f32], actions: &[f32], _next: &[f32], n: usize) -> Result<Vec<f32>, PlanError> {
            Ok((0..5 * n).map(|i| -(states[i] + actions[i % n] - 0.3).powi(2)).collect())
        }
        fn delta_normalizer(&self) -> DeltaNormalizer {
            DeltaNormalizer::identity(1)
        }
    }

    fn mcts_cem(lambda: f64) -> MctsCemPlanner {
        let cem = CemConfig { horizon: 3, iterations: 3, candidates: 40, top_k: 8, lambda, use_mean: false, ..CemConfig::default() };
        let tree = TreeConfig { simulations: 30, children: 3, max_depth: 2, ..TreeConfig::default() };
        MctsCemPlanner::new(MctsCemConfig { cem, tree }, ActionBounds { low: vec![-1.0], high: vec![1.0] })
    }

    #[test]
    fn lambda_changes_only_the_information_gain_draws() {
        let key = ["crn", "decision", "0", "4", "7"];
        for var in [0.0, 0.01] {
            let model = FixedDeltas { var };
            let run = |lambda: f64| {
                let mut streams = DecisionStreams::new(&key);
                let decision = mcts_cem(lambda).plan(&[0.5], Some(&model), &mut streams).unwrap();
                (decision, streams.positions())
            };
            let ((off, off_pos), (on, on_pos)) = (run(0.0), run(1.0));
            for (i, purpose) in PURPOSES.iter().enumerate().filter(|(_, p)| **p != "ev-samples") {
                assert_eq!(off_pos[i], on_pos[i], "variance {var}: {purpose} draws the same with λ = 0 and λ = 1");
            }
            let ev = PURPOSES.iter().position(|p| *p == "ev-samples").unwrap();
            assert_eq!(off_pos[ev], 0, "λ = 0 draws no information-gain samples");
            assert!(on_pos[ev] > 0);
            if var == 0.0 {
                // EV is one constant: it shifts every candidate's return alike, so the decision
                // is λ = 0's, bit for bit; only the predicted EV tells them apart.
                assert_eq!(off.action, on.action);
                assert_eq!(
                    (off.stats.sigma0, off.stats.mu0_distance, off.stats.predicted_return),
                    (on.stats.sigma0, on.stats.mu0_distance, on.stats.predicted_return)
                );
                assert!(on.stats.info_gain.is_some() && off.stats.info_gain.is_none());
            }
        }
    }

    #[test]
    fn with_action_clip_every_tree_action_and_the_action_taken_are_in_bounds() {
        // Bounds [−0.1, 0.1] around an optimum at a = −0.2 (from s = 0.5): unclipped, the root
        // Gaussian and so the tree's children leave the bounds; clipped, none does.
        let model = FixedDeltas { var: 0.01 };
        let bounds = ActionBounds { low: vec![-0.1], high: vec![0.1] };
        let go = |clip: ActionClip| {
            let mut planner = mcts_cem(0.0);
            planner.config.cem.action_clip = clip;
            planner.bounds = bounds.clone();
            planner.plan(&[0.5], Some(&model), &mut DecisionStreams::new(&["clip"])).unwrap()
        };
        let inside = |a: f64| (-0.1..=0.1).contains(&a);
        let free = go(ActionClip::None);
        let tree = free.explanation.search.as_ref().unwrap();
        assert!((1..tree.tree.len()).any(|i| !inside(tree.tree.action(NodeId(i as u32))[0])), "the case needs draws beyond the bounds");
        let clipped = go(ActionClip::Bounds);
        let tree = &clipped.explanation.search.as_ref().unwrap().tree;
        assert!((1..tree.len()).all(|i| inside(tree.action(NodeId(i as u32))[0])), "every child action in bounds");
        assert!(inside(clipped.action[0]) && clipped.explanation.cem.as_ref().unwrap().gaussian.mean.iter().all(|&m| inside(m)));
    }

    #[test]
    fn mcts_cem_reports_how_far_the_tree_moved_from_the_cem_mean() {
        let model = FixedDeltas { var: 0.01 };
        let d = mcts_cem(0.0).plan(&[0.5], Some(&model), &mut DecisionStreams::new(&["distance"])).unwrap();
        let s = &d.stats;
        let (mu0_distance, off_mean) = (s.mu0_distance.unwrap(), s.off_mean.unwrap());
        // The distance from CEM's mean, in units of the action range ([−1, 1]: 2), worked here.
        let mu0 = d.explanation.cem.as_ref().unwrap().gaussian.mean[0];
        assert!((mu0_distance - ((d.action[0] - mu0) / 2.0).abs()).abs() < 1e-15, "{mu0_distance} vs |{} − {mu0}| / 2", d.action[0]);
        assert!(mu0_distance > 0.0, "the tree's draw is not CEM's mean");
        assert_eq!(off_mean, mu0_distance > OFF_MEAN);
        assert!(s.sigma0.unwrap() > 0.0 && s.child_action_std.unwrap() > 0.0 && s.child_q_std.unwrap() >= 0.0, "{s:?}");
        assert_eq!(s.predicted_reward, s.predicted_return, "no EV in the tree without tree_info_gain");
        assert_eq!(s.predicted_ev, None);
    }
}
