//! MCTS over the learned model (seed paper §4.1.2, Algorithm 1; docs/design.md §3), the search
//! itself, which both tree planners share (`mcts_random`, `mcts_cem`).
//!
//! Per simulation: *selection* from the root by UCB (Eq. 2) while a node is fully expanded and
//! above `max_depth`; *expansion* of one child, its action drawn from the source for the node's
//! depth, its state the ensemble-mean prediction and its edge reward the reward model on
//! (parent state, action); a *rollout* from the new leaf to the planning horizon along ensemble
//! means, G = Σ_i γ^i r_i; *backup* along the path, each node receiving the return of taking
//! its edge: v = r_edge + γ·v_below (v_below = G at the leaf), Q = mean of what it received.
//! The action taken is the root child with the most visits.

use super::error::PlanError;
use rand_chacha::ChaCha8Rng;

use super::action_source::ActionSource;
use super::cem::CemConfig;
use super::dynamics::{next_states, Dynamics};
use super::info_gain::InfoGain;
use super::streams::DecisionStreams;
use super::tree::{NodeId, Tree, ROOT};
use super::tree_config::{QNormalization, TreeConfig};
use super::DecisionStats;
use crate::env::ActionBounds;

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
) -> Result<MeanSteps, PlanError> {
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

/// What a search is asked to do, in one place (as mctx's `search` takes its arguments): the tree
/// settings, the model, where actions come from, how far to look.
pub struct SearchSpec<'a> {
    pub config: &'a TreeConfig,
    /// The planning horizon H: a rollout from a node of depth d runs H − d steps (capped by
    /// `rollout_horizon`), so every simulation looks H steps ahead.
    pub horizon: usize,
    pub model: &'a dyn Dynamics,
    pub source: &'a dyn ActionSource,
    /// λ and the estimator's settings when edges carry λ·EV (`tree_info_gain`).
    pub tree_info_gain: Option<(f64, &'a CemConfig)>,
    /// λ and the estimator's settings when rollout steps carry γ^t·λ·EV_t (`rollout_info_gain`).
    pub rollout_info_gain: Option<(f64, &'a CemConfig)>,
}

/// Run `spec.config.simulations` simulations from `root_state`, `leaf_batch` at a time:
/// `select_batch`, `expand`, `rollout`, `backup`. Child actions come from
/// `streams.expansion`, rollout actions from `streams.rollout`, the edges' information-gain draws
/// from `streams.ev_samples`, the rollouts' from `streams.rollout_ev_samples`.
pub fn search(spec: &SearchSpec, root_state: &[f64], action_dim: usize, streams: &mut DecisionStreams) -> Result<SearchResult, PlanError> {
    let config = spec.config;
    let mut tree = Tree::new(root_state, action_dim, config.children);
    let mut model_evals = 0u64;
    let mut done = 0;
    while done < config.simulations {
        let batch = config.leaf_batch.min(config.simulations - done);
        let (paths, expansions) = select_batch(spec, &mut tree, batch, streams);
        model_evals += expand(spec, &mut tree, &expansions, streams)?;
        let (returns, evals) = rollout(spec, &tree, &paths, streams)?;
        model_evals += evals;
        backup(&mut tree, &paths, &returns, config.gamma, batch > 1);
        done += batch;
    }
    let best = most_visited(&tree);
    Ok(SearchResult { tree, best, model_evals })
}

/// Selection and expansion's action for each of `batch` simulations: each path from the root by
/// UCB ([`select`]), then a new child of its last node (unless at `max_depth`), its action from
/// the source for that depth, its state still unknown. In a batch, later selections see the
/// earlier ones' virtual visits, and a selection that ends on a child added in this batch uses it
/// as its leaf. Returns the paths (root first) and the (parent, new child) pairs.
fn select_batch(spec: &SearchSpec, tree: &mut Tree, batch: usize, streams: &mut DecisionStreams) -> (Vec<Vec<NodeId>>, Vec<(NodeId, NodeId)>) {
    let (config, dim) = (spec.config, tree.state_dim);
    let first_new = tree.len();
    let mut paths: Vec<Vec<NodeId>> = Vec::with_capacity(batch);
    let mut expansions: Vec<(NodeId, NodeId)> = Vec::new();
    for _ in 0..batch {
        let mut path = select(tree, config);
        let node = *path.last().expect("a path has the root");
        let depth = tree.depth[node.0 as usize] as usize;
        if depth < config.max_depth && (node.0 as usize) < first_new {
            let action = spec.source.sample(depth, &mut streams.expansion);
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
    (paths, expansions)
}

/// Expansion: the new children's states (the ensemble-mean prediction from the parent) and edge
/// rewards (the reward model on (parent state, action), + λ·EV with tree information gain), all
/// in one model call. Returns the member evaluations spent.
fn expand(spec: &SearchSpec, tree: &mut Tree, expansions: &[(NodeId, NodeId)], streams: &mut DecisionStreams) -> Result<u64, PlanError> {
    if expansions.is_empty() {
        return Ok(0);
    }
    let dim = tree.state_dim;
    let parents: Vec<f64> = expansions.iter().flat_map(|&(p, _)| tree.state(p).to_vec()).collect();
    let actions: Vec<f64> = expansions.iter().flat_map(|&(_, c)| tree.action(c).to_vec()).collect();
    let step = mean_steps(spec.model, &parents, &actions, expansions.len(), spec.tree_info_gain, &mut streams.ev_samples)?;
    for (i, &(_, child)) in expansions.iter().enumerate() {
        let c = child.0 as usize;
        tree.state[c * dim..(c + 1) * dim].copy_from_slice(&step.next[i * dim..(i + 1) * dim]);
        tree.edge_reward[c] = if spec.tree_info_gain.is_some() { step.rewards[i] + step.evs[i] } else { step.rewards[i] };
        tree.edge_ev[c] = step.evs[i];
    }
    Ok(spec.model.members() as u64 * expansions.len() as u64)
}

/// A rollout's return G = Σ_i γ^i (r_i + λ·EV_i) and its λ·EV part (0 without
/// `rollout_info_gain`).
struct RolloutReturn {
    g: f64,
    ev: f64,
}

/// Rollouts from the paths' leaves to the horizon along ensemble means, stepped together:
/// G = Σ_i γ^i r_i per path (Algorithm 1), + γ^i·λ·EV_i with `rollout_info_gain`, actions from the
/// source for each step's depth. Returns the returns and the member evaluations spent.
fn rollout(spec: &SearchSpec, tree: &Tree, paths: &[Vec<NodeId>], streams: &mut DecisionStreams) -> Result<(Vec<RolloutReturn>, u64), PlanError> {
    let (config, dim, e) = (spec.config, tree.state_dim, spec.model.members() as u64);
    let leaves: Vec<NodeId> = paths.iter().map(|p| *p.last().expect("a path has the root")).collect();
    let depth = |l: NodeId| tree.depth[l.0 as usize] as usize;
    let steps: Vec<usize> = leaves.iter().map(|&l| spec.horizon.saturating_sub(depth(l)).min(config.rollout_horizon.unwrap_or(usize::MAX))).collect();
    let mut states: Vec<f64> = leaves.iter().flat_map(|&l| tree.state(l).to_vec()).collect();
    let mut returns: Vec<RolloutReturn> = leaves.iter().map(|_| RolloutReturn { g: 0.0, ev: 0.0 }).collect();
    let (mut discount, mut evals) = (1.0, 0u64);
    for t in 0..steps.iter().copied().max().unwrap_or(0) {
        let active: Vec<usize> = (0..leaves.len()).filter(|&i| steps[i] > t).collect();
        let from: Vec<f64> = active.iter().flat_map(|&i| states[i * dim..(i + 1) * dim].to_vec()).collect();
        let actions: Vec<f64> = active.iter().flat_map(|&i| spec.source.sample(depth(leaves[i]) + t, &mut streams.rollout)).collect();
        let step = mean_steps(spec.model, &from, &actions, active.len(), spec.rollout_info_gain, &mut streams.rollout_ev_samples)?;
        evals += e * active.len() as u64;
        for (j, &i) in active.iter().enumerate() {
            if spec.rollout_info_gain.is_some() {
                returns[i].g += discount * (step.rewards[j] + step.evs[j]);
                returns[i].ev += discount * step.evs[j];
            } else {
                returns[i].g += discount * step.rewards[j];
            }
            states[i * dim..(i + 1) * dim].copy_from_slice(&step.next[j * dim..(j + 1) * dim]);
        }
        discount *= config.gamma;
    }
    Ok((returns, evals))
}

/// Backup, in simulation order (Algorithm 1's "propagate G up the tree", read for per-step
/// rewards): each node on a path receives the return of taking its edge, v = r_edge + γ·v_below
/// (v_below = G at the leaf), and its λ·EV part apart; a visit is counted unless the selection
/// already counted it (`virtual_visits`, batched leaves).
fn backup(tree: &mut Tree, paths: &[Vec<NodeId>], returns: &[RolloutReturn], gamma: f64, virtual_visits: bool) {
    for (path, g) in paths.iter().zip(returns) {
        // `ev`: the λ·EV part of `value` (the rollout's, with `rollout_info_gain`, then the edges').
        let (mut value, mut ev) = (g.g, g.ev);
        for &n in path.iter().rev() {
            let i = n.0 as usize;
            if n != ROOT {
                value = tree.edge_reward[i] + gamma * value;
                ev = tree.edge_ev[i] + gamma * ev;
            }
            if !virtual_visits {
                tree.visits[i] += 1;
            }
            tree.value_sum[i] += value;
            tree.ev_sum[i] += ev;
        }
    }
}

/// The action taken: the most-visited root child; ties to the higher Q, then the first.
fn most_visited(tree: &Tree) -> NodeId {
    tree.children(ROOT)
        .fold(None::<NodeId>, |best, c| match best {
            Some(b) if (tree.visits[b.0 as usize], tree.q(b)) >= (tree.visits[c.0 as usize], tree.q(c)) => Some(b),
            _ => Some(c),
        })
        .expect("one simulation expands a root child")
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
pub(super) fn tree_stats(result: &SearchResult, cem_evals: u64, bounds: &ActionBounds, tree_info_gain: bool) -> DecisionStats {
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plan::action_source::Uniform;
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
        fn step(&self, states: &[f32], actions: &[f32], n: usize) -> Result<(Vec<f32>, Vec<f32>), PlanError> {
            let _ = states;
            Ok(((0..2 * n).map(|i| actions[i % n]).collect(), vec![1e-4; 2 * n]))
        }
        fn reward(&self, states: &[f32], actions: &[f32], _next: &[f32], n: usize) -> Result<Vec<f32>, PlanError> {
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

    /// Three members that disagree by a fixed amount whatever the state or action: Δ_m = m/4
    /// (exact in f32), variance 0 (so each EV sample is its member's mean and EV one constant);
    /// reward a.
    struct Disagree;

    impl Dynamics for Disagree {
        fn members(&self) -> usize {
            3
        }
        fn state_dim(&self) -> usize {
            1
        }
        fn step(&self, _states: &[f32], _actions: &[f32], n: usize) -> Result<(Vec<f32>, Vec<f32>), PlanError> {
            Ok(((0..3 * n).map(|i| 0.25 * (i / n) as f32).collect(), vec![0.0; 3 * n]))
        }
        fn reward(&self, _states: &[f32], actions: &[f32], _next: &[f32], n: usize) -> Result<Vec<f32>, PlanError> {
            Ok((0..3 * n).map(|i| actions[i % n]).collect())
        }
        fn delta_normalizer(&self) -> DeltaNormalizer {
            DeltaNormalizer::identity(1)
        }
    }

    #[test]
    fn rollout_information_gain_adds_the_discounted_lambda_ev_of_every_rollout_step() {
        // One simulation: the root's one child (depth 1), then a rollout of H − 1 = 3 steps.
        // Q(child) = r_edge + γ·G, and with the setting G gains Σ_{t<3} γ^t·λ·EV, EV the
        // constant the one InfoGain helper measures on the members' changes.
        let cem = CemConfig { samples_per_member: 2, ..CemConfig::default() };
        let (lambda, gamma) = (0.7, 0.9);
        let config = TreeConfig { simulations: 1, children: 1, max_depth: 1, gamma, ..TreeConfig::default() };
        let source = Uniform(ActionBounds { low: vec![-1.0], high: vec![1.0] });
        let go = |rollout_info_gain: Option<(f64, &CemConfig)>| {
            let spec = SearchSpec { config: &config, horizon: 4, model: &Disagree, source: &source, tree_info_gain: None, rollout_info_gain };
            let mut streams = DecisionStreams::new(&["rollout-ev"]);
            let r = search(&spec, &[0.0], 1, &mut streams).unwrap();
            (r, streams.positions())
        };
        let ((off, off_pos), (on, on_pos), (zero, _)) = (go(None), go(Some((lambda, &cem))), go(Some((0.0, &cem))));
        let mut gain = InfoGain::new(cem.estimator, cem.samples_per_member);
        for m in 0..3 {
            gain.push_member(&[0.25 * m as f32], &[0.0], &DeltaNormalizer::identity(1));
        }
        let ev = gain.value(1, &mut crate::rng::stream(&["unused"]));
        assert!(ev.abs() > 0.1, "the members disagree: EV {ev}");
        let child = NodeId(1);
        let expected = gamma * lambda * ev * (1.0 + gamma + gamma * gamma);
        let gained = on.tree.q(child) - off.tree.q(child);
        assert!((gained - expected).abs() < 1e-9, "Q gains γ·Σ_t γ^t·λ·EV = {expected}, got {gained}");
        assert!((on.tree.q_ev(child) - expected).abs() < 1e-9, "and that is Q's λ·EV part");
        assert_eq!(off.tree.q_ev(child), 0.0);
        assert_eq!(zero.tree.q(child).to_bits(), off.tree.q(child).to_bits(), "λ = 0: the same returns, bit for bit");
        let purpose = |name: &str| PURPOSES.iter().position(|p| *p == name).unwrap();
        assert_eq!(off_pos[purpose("rollout-ev-samples")], 0);
        assert!(on_pos[purpose("rollout-ev-samples")] > 0, "its draws come from their own stream");
        for (i, p) in PURPOSES.iter().enumerate().filter(|(_, p)| **p != "rollout-ev-samples") {
            assert_eq!(off_pos[i], on_pos[i], "{p}: no other stream moves");
        }
    }

    #[test]
    fn tree_information_gain_puts_lambda_ev_on_each_expanded_edge() {
        // One simulation, no rollout: Q(child) = r_edge (+ λ·EV with the setting), and the EV
        // part is recorded on the edge and in Q's split.
        let cem = CemConfig { samples_per_member: 2, ..CemConfig::default() };
        let config = TreeConfig { simulations: 1, children: 1, max_depth: 1, rollout_horizon: Some(0), ..TreeConfig::default() };
        let source = Uniform(ActionBounds { low: vec![-1.0], high: vec![1.0] });
        let go = |tree_info_gain: Option<(f64, &CemConfig)>| {
            let spec = SearchSpec { config: &config, horizon: 4, model: &Disagree, source: &source, tree_info_gain, rollout_info_gain: None };
            search(&spec, &[0.0], 1, &mut DecisionStreams::new(&["edge-ev"])).unwrap()
        };
        let (off, on) = (go(None), go(Some((0.7, &cem))));
        let mut gain = InfoGain::new(cem.estimator, cem.samples_per_member);
        for m in 0..3 {
            gain.push_member(&[0.25 * m as f32], &[0.0], &DeltaNormalizer::identity(1));
        }
        let ev = 0.7 * gain.value(1, &mut crate::rng::stream(&["unused"]));
        let child = NodeId(1);
        assert_eq!(off.tree.action(child), on.tree.action(child), "the same expansion draw");
        assert!((on.tree.edge_reward[1] - off.tree.edge_reward[1] - ev).abs() < 1e-12 && on.tree.edge_ev[1] == ev, "edge gains λ·EV = {ev}");
        assert!((on.tree.q(child) - off.tree.q(child) - ev).abs() < 1e-12 && (on.tree.q_ev(child) - ev).abs() < 1e-12);
        assert_eq!(off.tree.edge_ev[1], 0.0);
    }

    #[test]
    fn min_max_normalisation_lets_the_exploration_bonus_weigh_against_q_on_any_scale() {
        // The root's two children: one visited 9 times with Q = 100, one once with Q = 0 (N = 10).
        // UCB on raw Q (C = 1): 100 + √(ln 10 / 9) vs 0 + √(ln 10): the first. Min-max scaled over
        // the tree's Q (to 1 and 0): 1 + 0.506 vs 0 + 1.517: the less-visited second.
        let mut tree = Tree::new(&[0.0], 1, 2);
        let (a, b) = (tree.add_child(ROOT, &[0.5], &[0.5], 0.0), tree.add_child(ROOT, &[-0.5], &[-0.5], 0.0));
        tree.visits = vec![10, 9, 1];
        tree.value_sum = vec![900.0, 900.0, 0.0];
        let pick = |q_normalization: QNormalization| {
            let config = TreeConfig { children: 2, max_depth: 1, c: 1.0, q_normalization, ..TreeConfig::default() };
            select(&tree, &config)[1]
        };
        assert_eq!(pick(QNormalization::None), a);
        assert_eq!(pick(QNormalization::Minmax), b);
    }

    fn tree_config(simulations: usize, children: usize, max_depth: usize) -> TreeConfig {
        TreeConfig { simulations, children, max_depth, c: 1.0, gamma: 0.5, rollout_horizon: Some(0), ..TreeConfig::default() }
    }

    #[test]
    fn a_two_level_tree_backs_up_the_values_worked_by_hand() {
        // r(s, a) = a; γ = 0.5; no rollouts (G = 0); 2 children per node, depth ≤ 2.
        let model = Line { reward: |_, a| a };
        let source = Scripted { actions: vec![0.5, -0.25, 0.125], next: Cell::new(0) };
        let r = search(
            &SearchSpec { config: &tree_config(3, 2, 2), horizon: 2, model: &model, source: &source, tree_info_gain: None, rollout_info_gain: None },
            &[0.0],
            1,
            &mut DecisionStreams::new(&["t"]),
        )
        .unwrap();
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

    /// From s = 0: negative actions pay 0.2 at once (the trap); only s + a > 1.2, two positive
    /// steps away, pays 1.0 a step.
    fn trap() -> Line {
        Line {
            reward: |s, a| {
                if s + a > 1.2 {
                    1.0
                } else if a < 0.0 {
                    0.2
                } else {
                    0.0
                }
            },
        }
    }

    #[test]
    fn mcts_finds_a_narrow_high_reward_branch_behind_a_trap() {
        // From s = 0: negative actions pay 0.2 at once (the trap); only s + a > 1.2, two
        // positive steps away, pays 1.0 a step. Best first action: positive (value 2.0 vs 1.2).
        let model = trap();
        let bounds = ActionBounds { low: vec![-1.0], high: vec![1.0] };
        let config = TreeConfig { simulations: 400, children: 4, max_depth: 3, c: 0.5, gamma: 1.0, ..TreeConfig::default() };
        let mut found = 0;
        for seed in 0..10 {
            let r = search(
                &SearchSpec { config: &config, horizon: 3, model: &model, source: &Uniform(bounds.clone()), tree_info_gain: None, rollout_info_gain: None },
                &[0.0],
                1,
                &mut DecisionStreams::new(&["narrow", &seed.to_string()]),
            )
            .unwrap();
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
        let r = search(
            &SearchSpec { config: &tiny, horizon: 3, model: &model, source: &Uniform(bounds), tree_info_gain: None, rollout_info_gain: None },
            &[0.0],
            1,
            &mut DecisionStreams::new(&["narrow", "tiny"]),
        )
        .unwrap();
        assert_eq!(r.tree.len(), 3);
    }

    #[test]
    fn golden_tree() {
        // A fixed seed gives this tree forever: a change here changes every MCTS result.
        let model = Line { reward: |s, a| -(s + a - 0.3).powi(2) - 0.1 * a * a };
        let bounds = ActionBounds { low: vec![-1.0], high: vec![1.0] };
        let config = TreeConfig { simulations: 50, children: 3, max_depth: 3, ..TreeConfig::default() };
        let r = search(
            &SearchSpec { config: &config, horizon: 5, model: &model, source: &Uniform(bounds), tree_info_gain: None, rollout_info_gain: None },
            &[0.0],
            1,
            &mut DecisionStreams::new(&["golden"]),
        )
        .unwrap();
        let t = &r.tree;
        let root_children: Vec<(u32, String)> = t.children(ROOT).map(|c| (t.visits[c.0 as usize], format!("{:.9}", t.q(c)))).collect();
        eprintln!("nodes {}, depth {}, root children {root_children:?}, best {:?}", t.len(), t.max_depth(), r.best);
        assert_eq!((t.len(), t.max_depth(), t.visits[0]), GOLDEN_SHAPE);
        assert_eq!(root_children, GOLDEN_ROOT.iter().map(|&(v, q)| (v, q.to_string())).collect::<Vec<_>>());
    }

    #[test]
    fn batched_leaves_are_deterministic_count_every_simulation_and_still_avoid_the_trap() {
        let model = trap();
        let bounds = ActionBounds { low: vec![-1.0], high: vec![1.0] };
        let config = TreeConfig { simulations: 400, children: 4, max_depth: 3, c: 0.5, gamma: 1.0, leaf_batch: 8, ..TreeConfig::default() };
        let mut found = 0;
        for seed in 0..10 {
            let go = || {
                search(
                    &SearchSpec { config: &config, horizon: 3, model: &model, source: &Uniform(bounds.clone()), tree_info_gain: None, rollout_info_gain: None },
                    &[0.0],
                    1,
                    &mut DecisionStreams::new(&["narrow-batched", &seed.to_string()]),
                )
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
    fn leaf_batching_changes_the_search_but_counts_every_simulation() {
        // A batch of one is the default, whose tree `golden_tree` pins; five at a time is another
        // search of the same budget.
        let model = Line { reward: |s, a| -(s + a - 0.3).powi(2) - 0.1 * a * a };
        let bounds = ActionBounds { low: vec![-1.0], high: vec![1.0] };
        let config = TreeConfig { simulations: 50, children: 3, max_depth: 3, ..TreeConfig::default() };
        let one = search(
            &SearchSpec { config: &config, horizon: 5, model: &model, source: &Uniform(bounds.clone()), tree_info_gain: None, rollout_info_gain: None },
            &[0.0],
            1,
            &mut DecisionStreams::new(&["golden"]),
        )
        .unwrap();
        assert_eq!((one.tree.len(), one.tree.max_depth(), one.tree.visits[0]), GOLDEN_SHAPE);
        let batched = TreeConfig { leaf_batch: 5, ..config };
        let five = search(
            &SearchSpec { config: &batched, horizon: 5, model: &model, source: &Uniform(bounds), tree_info_gain: None, rollout_info_gain: None },
            &[0.0],
            1,
            &mut DecisionStreams::new(&["golden"]),
        )
        .unwrap();
        assert_ne!(one.tree, five.tree, "batching changes the search (selections see virtual visits)");
        assert_eq!(five.tree.visits[0], 50);
    }

    // Since expansions and rollouts draw from streams of their own (docs/design.md §5).
    const GOLDEN_SHAPE: (usize, u32, u32) = (18, 3, 50);
    const GOLDEN_ROOT: &[(u32, &str)] = &[(1, "-3.960984057"), (7, "-3.203769356"), (42, "-1.838638983")];
}
