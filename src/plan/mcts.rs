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
use super::dynamics::{next_states, Dynamics};
use super::info_gain::InfoGain;
use super::streams::DecisionStreams;
use super::tree::{NodeId, Tree, ROOT};
use super::{Decision, DecisionStats, Planner};
use crate::env::ActionBounds;
use crate::rng::standard_normal;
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

/// Where child and rollout actions come from, by step from the root (0 = the root's children).
pub trait ActionSource {
    fn sample(&self, step: usize, rng: &mut ChaCha8Rng) -> Vec<f64>;
}

/// MCTS-Random: uniform in the action bounds, whatever the step.
pub struct Uniform(pub ActionBounds);

impl ActionSource for Uniform {
    fn sample(&self, _step: usize, rng: &mut ChaCha8Rng) -> Vec<f64> {
        self.0.sample(rng)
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

/// One model step of `n` (state, action) pairs that every member starts from in common
/// (`states` [n × S], `actions` [n × A]): the ensemble-mean next states, the members' mean
/// rewards, and, with `info_gain = Some((λ, config))`, λ·EV of each step (Eq. 18, on the
/// members' predicted state changes; else 0), which the caller adds to the reward.
struct MeanSteps {
    next: Vec<f64>,
    rewards: Vec<f64>,
    evs: Vec<f64>,
}

fn mean_steps(
    model: &dyn Dynamics,
    states: &[f64],
    actions: &[f64],
    n: usize,
    info_gain: Option<(f64, &CemConfig)>,
    ev_samples: &mut ChaCha8Rng,
) -> Result<MeanSteps, String> {
    let (e, s) = (model.members(), model.state_dim());
    let shared: Vec<f32> = states.iter().map(|&x| x as f32).collect();
    let particles: Vec<f32> = (0..e).flat_map(|_| shared.iter().copied()).collect();
    let actions: Vec<f32> = actions.iter().map(|&x| x as f32).collect();
    let (delta, var) = model.step(&particles, &actions, n)?;
    let next = next_states(&particles, &delta);
    // Every member starts from the node's state: the reward model scores each state once.
    let rewards = model.shared_reward(&shared, &actions, &next, n)?;
    let mut mean = vec![0.0; n * s];
    let mut evs = vec![0.0; n];
    let mut gain = info_gain.map(|(_, cem)| (InfoGain::new(cem.estimator, cem.samples_per_member), model.delta_normalizer()));
    for c in 0..n {
        for k in 0..s {
            mean[c * s + k] = (0..e).map(|m| next[(m * n + c) * s + k] as f64).sum::<f64>() / e as f64;
        }
        if let (Some((lambda, _)), Some((gain, norm))) = (info_gain, gain.as_mut()) {
            for m in 0..e {
                let at = (m * n + c) * s;
                gain.push_member(&delta[at..at + s], &var[at..at + s], norm);
            }
            evs[c] = lambda * gain.value(s, ev_samples);
        }
    }
    Ok(MeanSteps { next: mean, rewards, evs })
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

/// Selection (Algorithm 1): from the root, the child of highest UCB while the node is fully
/// expanded and above the depth limit. Returns the path, root first.
fn select(tree: &Tree, config: &TreeConfig) -> Vec<NodeId> {
    let mut path = vec![ROOT];
    let mut node = ROOT;
    while tree.num_children(node) == config.children && (tree.depth[node.0 as usize] as usize) < config.max_depth {
        let bounds = (config.q_normalization == QNormalization::Minmax).then(|| {
            let qs = (1..tree.len()).map(|i| tree.q(NodeId(i as u32)));
            qs.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), q| (lo.min(q), hi.max(q)))
        });
        let mut best: Option<(NodeId, f64)> = None;
        for child in tree.children(node) {
            let score = ucb(tree, node, child, config.c, bounds);
            if best.is_none_or(|(_, s)| score > s) {
                best = Some((child, score));
            }
        }
        node = best.expect("a fully expanded node has children").0;
        path.push(node);
    }
    path
}

/// Run `config.simulations` simulations from `root_state`; rollouts look `horizon` steps ahead
/// from the root (capped by `rollout_horizon`). Child actions come from `streams.expansion`,
/// rollout actions from `streams.rollout`, the tree's information-gain draws from
/// `streams.ev_samples`.
#[allow(clippy::too_many_arguments)]
pub fn search(
    config: &TreeConfig,
    horizon: usize,
    model: &dyn Dynamics,
    source: &dyn ActionSource,
    root_state: &[f64],
    action_dim: usize,
    tree_info_gain: Option<(f64, &CemConfig)>,
    streams: &mut DecisionStreams,
) -> Result<SearchResult, String> {
    let mut tree = Tree::new(root_state, action_dim, config.children);
    let (e, dim) = (model.members() as u64, root_state.len());
    let mut model_evals = 0u64;
    let mut done = 0;
    while done < config.simulations {
        let batch = config.leaf_batch.min(config.simulations - done);
        let first_new = tree.len();
        // Selection and expansion's action for each simulation of the batch; later ones see
        // the earlier ones' virtual visits. A selection that ends on a node expanded in this
        // batch (its state not known yet) uses it as its leaf.
        let mut paths: Vec<Vec<NodeId>> = Vec::with_capacity(batch);
        let mut expansions: Vec<(NodeId, NodeId)> = Vec::new(); // (parent, new child)
        for _ in 0..batch {
            let mut path = select(&tree, config);
            let node = *path.last().expect("a path has the root");
            let depth = tree.depth[node.0 as usize] as usize;
            if depth < config.max_depth && (node.0 as usize) < first_new {
                let action = source.sample(depth, &mut streams.expansion);
                let child = tree.add_child(node, &action, &vec![0.0; dim], 0.0);
                expansions.push((node, child));
                path.push(child);
            }
            if batch > 1 {
                for n in &path {
                    tree.visits[n.0 as usize] += 1; // counted now, so later selections see it; the backup adds the value
                }
            }
            paths.push(path);
        }
        // Expansions: one model call for all of them.
        if !expansions.is_empty() {
            let parents: Vec<f64> = expansions.iter().flat_map(|&(p, _)| tree.state(p).to_vec()).collect();
            let actions: Vec<f64> = expansions.iter().flat_map(|&(_, c)| tree.action(c).to_vec()).collect();
            let step = mean_steps(model, &parents, &actions, expansions.len(), tree_info_gain, &mut streams.ev_samples)?;
            model_evals += e * expansions.len() as u64;
            for (i, &(_, child)) in expansions.iter().enumerate() {
                let c = child.0 as usize;
                tree.state[c * dim..(c + 1) * dim].copy_from_slice(&step.next[i * dim..(i + 1) * dim]);
                tree.edge_reward[c] = if tree_info_gain.is_some() { step.rewards[i] + step.evs[i] } else { step.rewards[i] };
                tree.edge_ev[c] = step.evs[i];
            }
        }
        // Rollouts from the leaves to the horizon, stepped together.
        let leaves: Vec<NodeId> = paths.iter().map(|p| *p.last().expect("a path has the root")).collect();
        let steps: Vec<usize> =
            leaves.iter().map(|l| horizon.saturating_sub(tree.depth[l.0 as usize] as usize).min(config.rollout_horizon.unwrap_or(usize::MAX))).collect();
        let mut states: Vec<f64> = leaves.iter().flat_map(|&l| tree.state(l).to_vec()).collect();
        let (mut returns, mut discount) = (vec![0.0; batch], 1.0);
        for t in 0..steps.iter().copied().max().unwrap_or(0) {
            let active: Vec<usize> = (0..batch).filter(|&i| steps[i] > t).collect();
            let from: Vec<f64> = active.iter().flat_map(|&i| states[i * dim..(i + 1) * dim].to_vec()).collect();
            let actions: Vec<f64> = active.iter().flat_map(|&i| source.sample(tree.depth[leaves[i].0 as usize] as usize + t, &mut streams.rollout)).collect();
            let step = mean_steps(model, &from, &actions, active.len(), None, &mut streams.ev_samples)?;
            model_evals += e * active.len() as u64;
            for (j, &i) in active.iter().enumerate() {
                returns[i] += discount * step.rewards[j];
                states[i * dim..(i + 1) * dim].copy_from_slice(&step.next[j * dim..(j + 1) * dim]);
            }
            discount *= config.gamma;
        }
        // Backups, in simulation order: each node receives the return of taking its edge.
        for (path, g) in paths.iter().zip(returns) {
            // `ev`: the λ·EV part of `value` (rollouts carry none).
            let (mut value, mut ev) = (g, 0.0);
            for &n in path.iter().rev() {
                let i = n.0 as usize;
                if n != ROOT {
                    value = tree.edge_reward[i] + config.gamma * value;
                    ev = tree.edge_ev[i] + config.gamma * ev;
                }
                if batch == 1 {
                    tree.visits[i] += 1;
                }
                tree.value_sum[i] += value;
                tree.ev_sum[i] += ev;
            }
        }
        done += batch;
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

/// Population standard deviation.
fn std_dev(values: impl Iterator<Item = f64> + Clone) -> f64 {
    let n = values.clone().count() as f64;
    let mean = values.clone().sum::<f64>() / n;
    (values.map(|v| (v - mean).powi(2)).sum::<f64>() / n).sqrt()
}

/// A tree planner's statistics: the chosen child's Q split into reward and λ·EV (its EV part
/// is 0 without tree information gain), the tree's size, and the spread of the root's children
/// (actions in units of the action range, mean over dimensions; Q).
fn tree_stats(result: &SearchResult, cem_evals: u64, bounds: &ActionBounds, tree_info_gain: bool) -> DecisionStats {
    let t = &result.tree;
    let children: Vec<NodeId> = t.children(ROOT).collect();
    let a = t.action_dim;
    let child_action_std = (0..a).map(|k| std_dev(children.iter().map(|&c| t.action(c)[k] / (bounds.high[k] - bounds.low[k])))).sum::<f64>() / a as f64;
    let q = t.q(result.best);
    let q_ev = tree_info_gain.then(|| t.q_ev(result.best));
    DecisionStats {
        predicted_return: Some(q),
        predicted_reward: Some(q - q_ev.unwrap_or(0.0)),
        predicted_ev: q_ev,
        model_evals: result.model_evals + cem_evals,
        tree_nodes: Some(t.len() as f64),
        tree_depth: Some(t.max_depth() as f64),
        child_action_std: Some(child_action_std),
        child_q_std: Some(std_dev(children.iter().map(|&c| t.q(c)))),
        ..DecisionStats::default()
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
    fn plan(&self, obs: &[f64], model: Option<&dyn Dynamics>, streams: &mut DecisionStreams) -> Result<Decision, String> {
        let model = model.ok_or("the mcts-random planner needs a trained model")?;
        let bounds = &self.source.0;
        let result = search(&self.config.tree, self.config.horizon, model, &self.source, obs, bounds.dim(), None, streams)?;
        Ok(Decision { action: result.tree.action(result.best).to_vec(), stats: tree_stats(&result, 0, bounds, false) })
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
    fn plan(&self, obs: &[f64], model: Option<&dyn Dynamics>, streams: &mut DecisionStreams) -> Result<Decision, String> {
        let model = model.ok_or("the mcts-cem planner needs a trained model")?;
        let (cem, tree) = (&self.config.cem, &self.config.tree);
        let dim = self.bounds.dim();
        let root = fit(cem, model, obs, dim, streams)?;
        let tree_ig = tree.tree_info_gain.then_some((cem.lambda, cem));
        let source = Marginals(root.gaussian.clone());
        let result = search(tree, cem.horizon, model, &source, obs, dim, tree_ig, streams)?;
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
            ..tree_stats(&result, root.model_evals, &self.bounds, tree.tree_info_gain)
        };
        Ok(Decision { action, stats })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plan::info_gain::DeltaNormalizer;
    use crate::plan::PURPOSES;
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
            let _ = states;
            Ok(((0..2 * n).map(|i| actions[i % n]).collect(), vec![1e-4; 2 * n]))
        }
        fn reward(&self, states: &[f32], actions: &[f32], _next: &[f32], n: usize) -> Result<Vec<f32>, String> {
            Ok((0..2 * n).map(|i| (self.reward)(states[i] as f64, actions[i % n] as f64) as f32).collect())
        }
        fn delta_normalizer(&self) -> DeltaNormalizer {
            DeltaNormalizer::identity(1)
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
        let r = search(&tree_config(3, 2, 2), 2, &model, &source, &[0.0], 1, None, &mut DecisionStreams::new(&["t"])).unwrap();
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
        let model = Line {
            reward: |s, a| {
                if s + a > 1.2 {
                    1.0
                } else if a < 0.0 {
                    0.2
                } else {
                    0.0
                }
            },
        };
        let bounds = ActionBounds { low: vec![-1.0], high: vec![1.0] };
        let config = TreeConfig { simulations: 400, children: 4, max_depth: 3, c: 0.5, gamma: 1.0, ..TreeConfig::default() };
        let mut found = 0;
        for seed in 0..10 {
            let r = search(&config, 3, &model, &Uniform(bounds.clone()), &[0.0], 1, None, &mut DecisionStreams::new(&["narrow", &seed.to_string()])).unwrap();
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
        let r = search(&tiny, 3, &model, &Uniform(bounds), &[0.0], 1, None, &mut DecisionStreams::new(&["narrow", "tiny"])).unwrap();
        assert_eq!(r.tree.len(), 3);
    }

    #[test]
    fn golden_tree() {
        // A fixed seed gives this tree forever: a change here changes every MCTS result.
        let model = Line { reward: |s, a| -(s + a - 0.3).powi(2) - 0.1 * a * a };
        let bounds = ActionBounds { low: vec![-1.0], high: vec![1.0] };
        let config = TreeConfig { simulations: 50, children: 3, max_depth: 3, ..TreeConfig::default() };
        let r = search(&config, 5, &model, &Uniform(bounds), &[0.0], 1, None, &mut DecisionStreams::new(&["golden"])).unwrap();
        let t = &r.tree;
        let root_children: Vec<(u32, String)> = t.children(ROOT).map(|c| (t.visits[c.0 as usize], format!("{:.9}", t.q(c)))).collect();
        eprintln!("nodes {}, depth {}, root children {root_children:?}, best {:?}", t.len(), t.max_depth(), r.best);
        assert_eq!((t.len(), t.max_depth(), t.visits[0]), GOLDEN_SHAPE);
        assert_eq!(root_children, GOLDEN_ROOT.iter().map(|&(v, q)| (v, q.to_string())).collect::<Vec<_>>());
    }

    #[test]
    fn batched_leaves_are_deterministic_count_every_simulation_and_still_avoid_the_trap() {
        let model = Line {
            reward: |s, a| {
                if s + a > 1.2 {
                    1.0
                } else if a < 0.0 {
                    0.2
                } else {
                    0.0
                }
            },
        };
        let bounds = ActionBounds { low: vec![-1.0], high: vec![1.0] };
        let config = TreeConfig { simulations: 400, children: 4, max_depth: 3, c: 0.5, gamma: 1.0, leaf_batch: 8, ..TreeConfig::default() };
        let mut found = 0;
        for seed in 0..10 {
            let go = || {
                search(&config, 3, &model, &Uniform(bounds.clone()), &[0.0], 1, None, &mut DecisionStreams::new(&["narrow-batched", &seed.to_string()]))
                    .unwrap()
            };
            let (r, again) = (go(), go());
            assert_eq!(r.tree, again.tree, "seed {seed}: the same tree twice");
            let t = &r.tree;
            assert_eq!(t.visits[0], 400, "every simulation is backed up once");
            let child_visits: u32 = t.children(ROOT).map(|c| t.visits[c.0 as usize]).sum();
            assert_eq!(child_visits, 400, "and passes through one root child");
            let best_available = t.children(ROOT).map(|c| t.action(c)[0]).fold(f64::NEG_INFINITY, f64::max);
            if best_available > 0.6 {
                assert!(t.action(r.best)[0] > 0.0, "seed {seed}: chose {} though {best_available} was there", t.action(r.best)[0]);
                found += 1;
            }
        }
        assert!(found >= 5, "{found}");
    }

    #[test]
    fn a_batch_of_one_is_algorithm_1() {
        let model = Line { reward: |s, a| -(s + a - 0.3).powi(2) - 0.1 * a * a };
        let bounds = ActionBounds { low: vec![-1.0], high: vec![1.0] };
        let config = TreeConfig { simulations: 50, children: 3, max_depth: 3, ..TreeConfig::default() };
        let one = search(&config, 5, &model, &Uniform(bounds.clone()), &[0.0], 1, None, &mut DecisionStreams::new(&["golden"])).unwrap();
        assert_eq!((one.tree.len(), one.tree.max_depth(), one.tree.visits[0]), GOLDEN_SHAPE);
        let batched = TreeConfig { leaf_batch: 5, ..config };
        let five = search(&batched, 5, &model, &Uniform(bounds), &[0.0], 1, None, &mut DecisionStreams::new(&["golden"])).unwrap();
        assert_ne!(one.tree, five.tree, "batching changes the search (selections see virtual visits)");
        assert_eq!(five.tree.visits[0], 50);
    }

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
        fn step(&self, _states: &[f32], _actions: &[f32], n: usize) -> Result<(Vec<f32>, Vec<f32>), String> {
            Ok(((0..5 * n).map(|i| 0.1 * (i / n) as f32 - 0.2).collect(), vec![self.var; 5 * n]))
        }
        fn reward(&self, states: &[f32], actions: &[f32], _next: &[f32], n: usize) -> Result<Vec<f32>, String> {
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
    fn mcts_cem_reports_how_far_the_tree_moved_from_the_cem_mean() {
        let model = FixedDeltas { var: 0.01 };
        let d = mcts_cem(0.0).plan(&[0.5], Some(&model), &mut DecisionStreams::new(&["distance"])).unwrap();
        let s = &d.stats;
        let (mu0_distance, off_mean) = (s.mu0_distance.unwrap(), s.off_mean.unwrap());
        assert_eq!(off_mean, mu0_distance > OFF_MEAN);
        assert!(s.sigma0.unwrap() > 0.0 && s.child_action_std.unwrap() > 0.0 && s.child_q_std.unwrap() >= 0.0, "{s:?}");
        assert_eq!(s.predicted_reward, s.predicted_return, "no EV in the tree without tree_info_gain");
        assert_eq!(s.predicted_ev, None);
    }

    // Since expansions and rollouts draw from streams of their own (DESIGN.md §5).
    const GOLDEN_SHAPE: (usize, u32, u32) = (18, 3, 50);
    const GOLDEN_ROOT: &[(u32, &str)] = &[(1, "-3.960984057"), (7, "-3.203769356"), (42, "-1.838638983")];
}
