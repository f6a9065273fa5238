//! The `mcts-cem` planner, the paper's method: the root Gaussian fitted by CEM (reward + λ·EV),
//! kept fixed, and the tree search drawing child and rollout actions from its marginals. With
//! `root_fit = "icem"` the root fit is iCEM's (MCTS-iCEM, a baseline beyond the paper: the
//! warm start carried between decisions, everything else Algorithm 1).

use super::error::PlanError;
use serde::{Deserialize, Serialize};

use super::action_source::Marginals;
use super::cem::{fit, ActionClip, CemConfig};
use super::dynamics::Dynamics;
use super::icem::{fit as icem_fit, IcemConfig, IcemMemory, IcemSettings};
use super::registry::{PlannerSettings, Planners};
use super::search::{search, tree_stats, SearchSpec};
use super::streams::DecisionStreams;
use super::tree_config::TreeConfig;
use super::{Decision, DecisionStats, Explanation, Memory, Planner};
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
    /// Which fit gives the tree its root Gaussian: `"cem"` (the paper's) or `"icem"` (iCEM with
    /// `[planners.cem]`'s sizes and objective and `[planners.icem]`'s settings; its samples and
    /// the tree's actions clipped to the bounds). Left out of the configuration hash at `"cem"`.
    #[serde(default, skip_serializing_if = "RootFit::is_cem")]
    pub root_fit: RootFit,
    /// iCEM's settings, with `root_fit = "icem"` only (its defaults when left out).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub icem: Option<IcemSettings>,
}

/// The optimiser of MCTS-CEM's root Gaussian.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RootFit {
    /// Tschantz's CEM, the paper's.
    #[default]
    Cem,
    /// iCEM (Pinneri et al. 2020; `plan/icem.rs`).
    Icem,
}

impl RootFit {
    fn is_cem(&self) -> bool {
        *self == RootFit::Cem
    }
}

impl MctsCemConfig {
    /// The iCEM fit of the root, where `root_fit = "icem"`.
    fn icem(&self) -> Option<IcemConfig> {
        (self.root_fit == RootFit::Icem).then(|| IcemConfig { cem: self.cem.clone(), icem: self.icem.clone().unwrap_or_default() })
    }
}

impl Settings for MctsCemConfig {
    fn validate(&self) -> Result<(), SettingError> {
        self.cem.validate().map_err(|e| SettingError::new(format!("cem.{}", e.key), e.message))?;
        if self.icem.is_some() && self.root_fit != RootFit::Icem {
            return Err(SettingError::new("icem", "applies only with `root_fit = \"icem\"`".to_string()));
        }
        if let Some(icem) = self.icem() {
            icem.validate()?;
        }
        self.tree.validate()
    }
}

impl PlannerSettings for MctsCemConfig {
    fn validate_with_model(&self, model: &ModelConfig) -> Result<(), SettingError> {
        self.cem.validate_with_model(model)?;
        // The tree measures its information gain at any λ (at λ = 0 it adds exactly 0).
        if self.tree.tree_info_gain || self.tree.rollout_info_gain {
            self.cem.validate_samples(model, "with tree_info_gain or rollout_info_gain")?;
        }
        Ok(())
    }
    fn build(&self, bounds: &ActionBounds) -> Box<dyn Planner> {
        Box::new(MctsCemPlanner::new(self.clone(), bounds.clone()))
    }
    fn decision_flops(&self, members: usize, flops_per_eval: f64) -> Vec<(&'static str, f64)> {
        let root = self.icem().map_or_else(|| self.cem.flops(members, flops_per_eval), |icem| icem.flops(members, flops_per_eval));
        vec![("cem", root), ("tree", self.tree.flops(self.cem.horizon, members, flops_per_eval))]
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
        self.plan_with_memory(obs, model, streams, None).map(|(decision, _)| decision)
    }

    /// With `root_fit = "icem"`, the root fit's warm start.
    fn remembers(&self) -> bool {
        self.config.root_fit == RootFit::Icem
    }

    fn plan_with_memory(
        &self,
        obs: &[f64],
        model: Option<&dyn Dynamics>,
        streams: &mut DecisionStreams,
        memory: Option<Memory>,
    ) -> Result<(Decision, Option<Memory>), PlanError> {
        let model = model.ok_or(PlanError::NeedsModel("mcts-cem"))?;
        let (cem, tree) = (&self.config.cem, &self.config.tree);
        let dim = self.bounds.dim();
        let (root, clip, memory) = match self.config.icem() {
            None => (fit(cem, model, obs, &self.bounds, streams)?, cem.action_clip, None),
            Some(icem) => {
                let previous = memory.and_then(|m| m.downcast::<IcemMemory>().ok());
                let out = icem_fit(&icem, model, obs, &self.bounds, streams, previous.as_deref())?;
                (out.fit, ActionClip::Bounds, Some(Box::new(out.memory) as Memory))
            }
        };
        let tree_ig = tree.tree_info_gain.then_some((cem.lambda, cem));
        let source = Marginals { gaussian: root.gaussian.clone(), clip, bounds: self.bounds.clone() };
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
        Ok((Decision { action, stats, explanation: Explanation { cem: Some(root), search: Some(result) } }, memory))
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
        MctsCemPlanner::new(MctsCemConfig { cem, tree, root_fit: RootFit::Cem, icem: None }, ActionBounds { low: vec![-1.0], high: vec![1.0] })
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

    #[test]
    fn with_an_icem_root_fit_the_tree_draws_from_icems_gaussian_and_the_warm_start_is_carried() {
        let model = FixedDeltas { var: 0.01 };
        let mut planner = mcts_cem(0.0);
        assert!(!planner.remembers());
        let default = serde_json::to_value(&planner.config).unwrap();
        assert!(default.get("root_fit").is_none() && default.get("icem").is_none(), "left out at the paper's root fit: {default}");
        planner.config.root_fit = RootFit::Icem;
        planner.config.cem.top_k = 5;
        assert!(planner.remembers());
        let streams = || DecisionStreams::new(&["mcts-icem"]);
        let (first, memory) = planner.plan_with_memory(&[0.5], Some(&model), &mut streams(), None).unwrap();
        let memory = memory.expect("iCEM's warm start");
        let kept = memory.downcast_ref::<IcemMemory>().unwrap().clone();
        let gaussian = &first.explanation.cem.as_ref().unwrap().gaussian;
        assert_eq!(&kept.mean[..2], &gaussian.mean[1..], "the memory is iCEM's shifted mean");
        let tree = &first.explanation.search.as_ref().unwrap().tree;
        assert!((1..tree.len()).all(|i| tree.action(NodeId(i as u32))[0].abs() <= 1.0), "the tree's actions clipped, as iCEM's samples");
        let (second, _) = planner.plan_with_memory(&[0.5], Some(&model), &mut streams(), Some(memory)).unwrap();
        let cold = planner.plan(&[0.5], Some(&model), &mut streams()).unwrap();
        assert_eq!(cold.action, first.action, "`plan` is the episode's first decision");
        assert_ne!(second.explanation.cem.unwrap().gaussian, first.explanation.cem.unwrap().gaussian, "the warm start changes the fit");
        let json = serde_json::to_value(&planner.config).unwrap();
        assert_eq!(json["root_fit"], "icem");
        planner.config.root_fit = RootFit::Cem;
        planner.config.icem = Some(IcemSettings::default());
        assert_eq!(Settings::validate(&planner.config).unwrap_err().key, "icem", "iCEM's settings without its root fit");
    }
}
