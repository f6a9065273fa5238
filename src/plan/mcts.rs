//! MCTS over the learned model (seed paper §4.1.2, Algorithm 1; DESIGN.md §3), with two
//! action sources behind one trait: uniform in the bounds (MCTS-Random) and the marginals of the
//! root Gaussian fitted by CEM (MCTS-CEM).
//!
//! Per simulation: *selection* from the root by UCB (Eq. 2) while a node is fully expanded and
//! above `max_depth`; *expansion* of one child, its action drawn from the source for the node's
//! depth, its state the ensemble-mean prediction and its edge reward the reward model on
//! (parent state, action); a *rollout* from the new leaf to the planning horizon along ensemble
//! means, G = Σ_i γ^i r_i; *backup* along the path, each node receiving the return of taking
//! its edge: v = r_edge + γ·v_below (v_below = G at the leaf), Q = mean of what it received.
//! The action taken is the root child with the most visits.

use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::cem::{fit, CemConfig, SequenceGaussian};
use super::dynamics::Dynamics;
use super::info_gain::InfoGain;
use super::tree::{NodeId, Tree, ROOT};
use super::{Decision, DecisionStats, Planner};
use crate::env::ActionBounds;
use crate::rng::{standard_normal, uniform_action};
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
    /// Simulations per decision (DESIGN.md §3: 100).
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

    pub fn validate(&self) -> Result<(), SettingError> {
        at_least("tree.simulations", self.simulations, 1)?;
        at_least("tree.children", self.children, 1)?;
        at_least("tree.max_depth", self.max_depth, 1)?;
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

/// Where child and rollout actions come from, by step from the root (0 = the root's children).
pub trait ActionSource {
    fn sample(&self, step: usize, rng: &mut ChaCha8Rng) -> Vec<f64>;
}

/// MCTS-Random: uniform in the action bounds, whatever the step.
pub struct Uniform(pub ActionBounds);

impl ActionSource for Uniform {
    fn sample(&self, _step: usize, rng: &mut ChaCha8Rng) -> Vec<f64> {
        uniform_action(rng, &self.0)
    }
}

/// MCTS-CEM: step t's marginal N(μ_t, σ_t) of the root Gaussian (the last step's beyond H).
/// Not clipped, like CEM's candidates: the environment clips.
pub struct Marginals(pub SequenceGaussian);

impl ActionSource for Marginals {
    fn sample(&self, step: usize, rng: &mut ChaCha8Rng) -> Vec<f64> {
        let g = &self.0;
        let t = step.min(g.horizon - 1);
        (0..g.action_dim).map(|k| g.mean[t * g.action_dim + k] + g.std[t * g.action_dim + k] * standard_normal(rng)).collect()
    }
}

/// What a search did, for the decision's statistics.
#[derive(Debug, Clone, PartialEq)]
pub struct SearchResult {
    pub tree: Tree,
    /// The most-visited root child.
    pub best: NodeId,
    pub model_evals: u64,
}

/// The ensemble-mean next state and the members' mean reward of (state, action); with
/// `info_gain = Some(λ, config)`, λ·EV is added to the reward.
fn mean_step(
    model: &dyn Dynamics,
    state: &[f64],
    action: &[f64],
    info_gain: Option<(f64, &CemConfig)>,
    rng: &mut ChaCha8Rng,
) -> Result<(Vec<f64>, f64), String> {
    let (e, s) = (model.members(), model.state_dim());
    let states: Vec<f32> = (0..e).flat_map(|_| state.iter().map(|&x| x as f32)).collect();
    let actions: Vec<f32> = action.iter().map(|&x| x as f32).collect();
    let (next, var) = model.step(&states, &actions, 1)?;
    let rewards = model.reward(&states, &actions, &next, 1)?;
    let mut reward = rewards.iter().map(|&r| r as f64).sum::<f64>() / e as f64;
    let mean: Vec<f64> = (0..s).map(|k| (0..e).map(|m| next[m * s + k] as f64).sum::<f64>() / e as f64).collect();
    if let Some((lambda, cem)) = info_gain {
        let scale = model.delta_scale();
        let mut gain = InfoGain::new(cem.estimator, cem.samples_per_member);
        for m in 0..e {
            gain.members.extend((0..s).map(|k| next[m * s + k] as f64 / scale[k]));
            gain.members.extend((0..s).map(|k| var[m * s + k] as f64 / (scale[k] * scale[k])));
        }
        reward += lambda * gain.value(s, rng);
    }
    Ok((mean, reward))
}

/// UCB (Eq. 2): Q_i + C·√(ln N / N_i), Q optionally min-max normalised over the tree.
fn ucb(tree: &Tree, parent: NodeId, child: NodeId, c: f64, bounds: Option<(f64, f64)>) -> f64 {
    let q = tree.q(child);
    let q = match bounds {
        Some((lo, hi)) if hi > lo => (q - lo) / (hi - lo),
        _ => q,
    };
    let (n, ni) = (tree.visits[parent.0 as usize] as f64, tree.visits[child.0 as usize] as f64);
    q + c * (n.ln() / ni).sqrt()
}

/// Run `config.simulations` simulations from `root_state`; rollouts look `horizon` steps ahead
/// from the root (capped by `rollout_horizon`).
pub fn search(
    config: &TreeConfig,
    horizon: usize,
    model: &dyn Dynamics,
    source: &dyn ActionSource,
    root_state: &[f64],
    action_dim: usize,
    tree_info_gain: Option<(f64, &CemConfig)>,
    rng: &mut ChaCha8Rng,
) -> Result<SearchResult, String> {
    let mut tree = Tree::new(root_state, action_dim, config.children);
    let e = model.members() as u64;
    let mut model_evals = 0u64;
    for _ in 0..config.simulations {
        // Selection.
        let mut path = vec![ROOT];
        let mut node = ROOT;
        while tree.num_children(node) == config.children && (tree.depth[node.0 as usize] as usize) < config.max_depth {
            let bounds = (config.q_normalization == QNormalization::Minmax).then(|| {
                let qs = (1..tree.len()).map(|i| tree.q(NodeId(i as u32)));
                qs.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), q| (lo.min(q), hi.max(q)))
            });
            let mut best: Option<(NodeId, f64)> = None;
            for child in tree.children(node) {
                let score = ucb(&tree, node, child, config.c, bounds);
                if best.is_none_or(|(_, s)| score > s) {
                    best = Some((child, score));
                }
            }
            node = best.expect("a fully expanded node has children").0;
            path.push(node);
        }
        // Expansion.
        let depth = tree.depth[node.0 as usize] as usize;
        if depth < config.max_depth {
            let action = source.sample(depth, rng);
            let (state, reward) = mean_step(model, tree.state(node), &action, tree_info_gain, rng)?;
            model_evals += e;
            node = tree.add_child(node, &action, &state, reward);
            path.push(node);
        }
        // Rollout from the leaf to the horizon.
        let leaf_depth = tree.depth[node.0 as usize] as usize;
        let steps = horizon.saturating_sub(leaf_depth).min(config.rollout_horizon.unwrap_or(usize::MAX));
        let mut state = tree.state(node).to_vec();
        let (mut g, mut discount) = (0.0, 1.0);
        for i in 0..steps {
            let action = source.sample(leaf_depth + i, rng);
            let (next, reward) = mean_step(model, &state, &action, None, rng)?;
            model_evals += e;
            g += discount * reward;
            discount *= config.gamma;
            state = next;
        }
        // Backup: each node receives the return of taking its edge.
        let mut value = g;
        for &n in path.iter().rev() {
            let i = n.0 as usize;
            if n != ROOT {
                value = tree.edge_reward[i] + config.gamma * value;
            }
            tree.visits[i] += 1;
            tree.value_sum[i] += value;
        }
    }
    // The most-visited root child; ties to the higher Q, then the first.
    let best = tree
        .children(ROOT)
        .fold(None::<NodeId>, |best, c| match best {
            Some(b) if (tree.visits[b.0 as usize], tree.q(b)) >= (tree.visits[c.0 as usize], tree.q(c)) => Some(b),
            _ => Some(c),
        })
        .expect("one simulation expands a root child");
    Ok(SearchResult { tree, best, model_evals })
}

fn tree_stats(result: &SearchResult, cem_evals: u64) -> DecisionStats {
    DecisionStats {
        predicted_return: Some(result.tree.q(result.best)),
        info_gain: None,
        model_evals: result.model_evals + cem_evals,
        nan_returns: 0,
        tree_nodes: Some(result.tree.len() as f64),
        tree_depth: Some(result.tree.max_depth() as f64),
    }
}

/// Manifest settings of `mcts-random`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MctsRandomConfig {
    /// Planning horizon H: rollouts look this many decisions ahead (set it to CEM's).
    #[serde(default = "MctsRandomConfig::default_horizon")]
    pub horizon: usize,
    #[serde(default)]
    pub tree: TreeConfig,
}

impl MctsRandomConfig {
    fn default_horizon() -> usize {
        15
    }

    pub fn validate(&self) -> Result<(), SettingError> {
        at_least("horizon", self.horizon, 1)?;
        if self.tree.tree_info_gain {
            return Err(SettingError::new("tree.tree_info_gain", "has no free-energy term in mcts-random (use mcts-cem)"));
        }
        self.tree.validate()
    }
}

/// Manifest settings of `mcts-cem`: the root CEM fit (`[planners.cem]`) and the tree.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MctsCemConfig {
    #[serde(default)]
    pub cem: CemConfig,
    #[serde(default)]
    pub tree: TreeConfig,
}

impl MctsCemConfig {
    pub fn validate(&self) -> Result<(), SettingError> {
        self.cem.validate().map_err(|e| SettingError::new(format!("cem.{}", e.key), e.message))?;
        self.tree.validate()
    }
}

pub struct MctsRandomPlanner {
    config: MctsRandomConfig,
    source: Uniform,
}

impl MctsRandomPlanner {
    pub fn new(config: MctsRandomConfig, bounds: ActionBounds) -> Self {
        Self { config, source: Uniform(bounds) }
    }
}

impl Planner for MctsRandomPlanner {
    fn plan(&mut self, obs: &[f64], model: Option<&dyn Dynamics>, rng: &mut ChaCha8Rng) -> Result<Decision, String> {
        let model = model.ok_or("the mcts-random planner needs a trained model")?;
        let dim = self.source.0.dim();
        let result = search(&self.config.tree, self.config.horizon, model, &self.source, obs, dim, None, rng)?;
        Ok(Decision { action: result.tree.action(result.best).to_vec(), stats: tree_stats(&result, 0) })
    }
}

pub struct MctsCemPlanner {
    config: MctsCemConfig,
    action_dim: usize,
}

impl MctsCemPlanner {
    pub fn new(config: MctsCemConfig, action_dim: usize) -> Self {
        Self { config, action_dim }
    }
}

impl Planner for MctsCemPlanner {
    /// Fit the root Gaussian with CEM (reward + λ·EV), keep it fixed, search with its marginals.
    fn plan(&mut self, obs: &[f64], model: Option<&dyn Dynamics>, rng: &mut ChaCha8Rng) -> Result<Decision, String> {
        let model = model.ok_or("the mcts-cem planner needs a trained model")?;
        let cem = &self.config.cem;
        let root = fit(cem, model, obs, self.action_dim, rng)?;
        let tree_ig = self.config.tree.tree_info_gain.then_some((cem.lambda, cem));
        let source = Marginals(root.gaussian.clone());
        let result = search(&self.config.tree, cem.horizon, model, &source, obs, self.action_dim, tree_ig, rng)?;
        let mut stats = tree_stats(&result, root.model_evals);
        stats.info_gain = (cem.lambda > 0.0).then_some(root.info_gain);
        stats.nan_returns = root.nan_returns;
        Ok(Decision { action: result.tree.action(result.best).to_vec(), stats })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::stream;
    use std::cell::Cell;

    /// A deterministic 1-D world: s' = s + a; every member agrees; reward r(s, a).
    struct Line {
        reward: fn(f64, f64) -> f64,
    }

    impl Dynamics for Line {
        fn members(&self) -> usize {
            2
        }
        fn state_dim(&self) -> usize {
            1
        }
        fn step(&self, states: &[f32], actions: &[f32], n: usize) -> Result<(Vec<f32>, Vec<f32>), String> {
            Ok(((0..2 * n).map(|i| states[i] + actions[i % n]).collect(), vec![1e-4; 2 * n]))
        }
        fn reward(&self, states: &[f32], actions: &[f32], _next: &[f32], n: usize) -> Result<Vec<f32>, String> {
            Ok((0..2 * n).map(|i| (self.reward)(states[i] as f64, actions[i % n] as f64) as f32).collect())
        }
        fn delta_scale(&self) -> Vec<f64> {
            vec![1.0]
        }
    }

    /// Hands out the given actions in order, whatever the step.
    struct Scripted {
        actions: Vec<f64>,
        next: Cell<usize>,
    }

    impl ActionSource for Scripted {
        fn sample(&self, _step: usize, _rng: &mut ChaCha8Rng) -> Vec<f64> {
            let i = self.next.get();
            self.next.set(i + 1);
            vec![self.actions[i]]
        }
    }

    fn tree_config(simulations: usize, children: usize, max_depth: usize) -> TreeConfig {
        TreeConfig { simulations, children, max_depth, c: 1.0, gamma: 0.5, rollout_horizon: Some(0), ..TreeConfig::default() }
    }

    #[test]
    fn a_two_level_tree_backs_up_the_values_worked_by_hand() {
        // r(s, a) = a; γ = 0.5; no rollouts (G = 0); 2 children per node, depth ≤ 2.
        let model = Line { reward: |_, a| a };
        let source = Scripted { actions: vec![0.5, -0.25, 0.125], next: Cell::new(0) };
        let r = search(&tree_config(3, 2, 2), 2, &model, &source, &[0.0], 1, None, &mut stream(&["t"])).unwrap();
        let t = &r.tree;
        // Simulation 1 expands child 1 (a = 0.5), 2 expands child 2 (a = −0.25); simulation 3
        // selects child 1 by UCB (Q 0.5 vs −0.25, equal bonus) and expands its child (0.125).
        assert_eq!(t.len(), 4);
        let (c1, c2, g1) = (NodeId(1), NodeId(2), NodeId(3));
        assert_eq!(t.children(ROOT).collect::<Vec<_>>(), [c1, c2]);
        assert_eq!(t.children(c1).collect::<Vec<_>>(), [g1]);
        assert_eq!((t.visits[0], t.visits[1], t.visits[2], t.visits[3]), (3, 2, 1, 1));
        assert_eq!(t.state(g1), [0.625]);
        // v(g1) = 0.125; c1 received 0.5 then 0.5 + 0.5·0.125; c2 received −0.25.
        assert_eq!(t.q(g1), 0.125);
        assert_eq!(t.q(c1), (0.5 + (0.5 + 0.5 * 0.125)) / 2.0);
        assert_eq!(t.q(c2), -0.25);
        assert_eq!(t.value_sum[0], 0.5 - 0.25 + 0.5625);
        assert_eq!(r.best, c1, "the most visited root child");
        assert_eq!(r.model_evals, 3 * 2, "3 expansions × 2 members, no rollouts");
    }

    #[test]
    fn mcts_finds_a_narrow_high_reward_branch_behind_a_trap() {
        // From s = 0: negative actions pay 0.2 at once (the trap); only s + a > 1.2, two
        // positive steps away, pays 1.0 a step. Best first action: positive (value 2.0 vs 1.2).
        let model = Line { reward: |s, a| if s + a > 1.2 { 1.0 } else if a < 0.0 { 0.2 } else { 0.0 } };
        let bounds = ActionBounds { low: vec![-1.0], high: vec![1.0] };
        let config = TreeConfig { simulations: 400, children: 4, max_depth: 3, c: 0.5, gamma: 1.0, ..TreeConfig::default() };
        let mut found = 0;
        for seed in 0..10 {
            let r = search(&config, 3, &model, &Uniform(bounds.clone()), &[0.0], 1, None, &mut stream(&["narrow", &seed.to_string()])).unwrap();
            // A root child above 0.6 leaves the goal a likely second step away (a > 0.6: 20% a
            // draw); whenever one was sampled, the search must not fall for the trap.
            let best_available = r.tree.children(ROOT).map(|c| r.tree.action(c)[0]).fold(f64::NEG_INFINITY, f64::max);
            if best_available > 0.6 {
                assert!(r.tree.action(r.best)[0] > 0.0, "seed {seed}: chose {} though {best_available} was there", r.tree.action(r.best)[0]);
                found += 1;
            }
        }
        assert!(found >= 5, "most seeds sample a good root child: {found}");
        // With two simulations the choice is the first child, good or not.
        let tiny = TreeConfig { simulations: 2, ..config };
        let r = search(&tiny, 3, &model, &Uniform(bounds), &[0.0], 1, None, &mut stream(&["narrow", "tiny"])).unwrap();
        assert_eq!(r.tree.len(), 3);
    }

    #[test]
    fn golden_tree() {
        // A fixed seed gives this tree forever: a change here changes every MCTS result.
        let model = Line { reward: |s, a| -(s + a - 0.3).powi(2) - 0.1 * a * a };
        let bounds = ActionBounds { low: vec![-1.0], high: vec![1.0] };
        let config = TreeConfig { simulations: 50, children: 3, max_depth: 3, ..TreeConfig::default() };
        let r = search(&config, 5, &model, &Uniform(bounds), &[0.0], 1, None, &mut stream(&["golden"])).unwrap();
        let t = &r.tree;
        let root_children: Vec<(u32, String)> = t.children(ROOT).map(|c| (t.visits[c.0 as usize], format!("{:.9}", t.q(c)))).collect();
        eprintln!("nodes {}, depth {}, root children {root_children:?}, best {:?}", t.len(), t.max_depth(), r.best);
        assert_eq!((t.len(), t.max_depth(), t.visits[0]), GOLDEN_SHAPE);
        assert_eq!(root_children, GOLDEN_ROOT.iter().map(|&(v, q)| (v, q.to_string())).collect::<Vec<_>>());
    }

    const GOLDEN_SHAPE: (usize, u32, u32) = (13, 3, 50);
    const GOLDEN_ROOT: &[(u32, &str)] = &[(47, "-2.223134262"), (1, "-14.875686992"), (2, "-12.656886629")];
}
