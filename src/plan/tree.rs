//! The search tree as data (mctx): nodes in flat vectors indexed by `NodeId`, no pointers.

/// Index of a node in its [`Tree`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct NodeId(pub u32);

pub const ROOT: NodeId = NodeId(0);

/// Struct of arrays: node `i`'s fields are entry `i` of each vector.
#[derive(Debug, Clone, PartialEq)]
pub struct Tree {
    pub state_dim: usize,
    pub action_dim: usize,
    /// Children per node when fully expanded.
    pub branching: usize,
    pub parent: Vec<Option<NodeId>>,
    pub depth: Vec<u32>,
    /// The action on the edge into the node, [nodes × A] (the root's is unused zeros).
    pub action: Vec<f64>,
    /// The node's state: the ensemble-mean prediction from its parent, [nodes × S].
    pub state: Vec<f64>,
    /// Reward of the edge into the node: r(parent state, action) (+ λ·EV with tree information gain).
    pub edge_reward: Vec<f64>,
    /// The λ·EV part of `edge_reward` (0 without tree information gain).
    pub edge_ev: Vec<f64>,
    pub visits: Vec<u32>,
    /// Sum of the values backed up into the node (its Q is the mean).
    pub value_sum: Vec<f64>,
    /// The λ·EV part of `value_sum`: the discounted edge EVs below the node.
    pub ev_sum: Vec<f64>,
    /// [nodes × branching], `None` until expanded.
    pub children: Vec<Option<NodeId>>,
}

impl Tree {
    pub fn new(root_state: &[f64], action_dim: usize, branching: usize) -> Self {
        Self {
            state_dim: root_state.len(),
            action_dim,
            branching,
            parent: vec![None],
            depth: vec![0],
            action: vec![0.0; action_dim],
            state: root_state.to_vec(),
            edge_reward: vec![0.0],
            edge_ev: vec![0.0],
            visits: vec![0],
            value_sum: vec![0.0],
            ev_sum: vec![0.0],
            children: vec![None; branching],
        }
    }

    pub fn len(&self) -> usize {
        self.depth.len()
    }

    pub fn is_empty(&self) -> bool {
        self.depth.is_empty()
    }

    pub fn state(&self, n: NodeId) -> &[f64] {
        &self.state[n.0 as usize * self.state_dim..(n.0 as usize + 1) * self.state_dim]
    }

    pub fn action(&self, n: NodeId) -> &[f64] {
        &self.action[n.0 as usize * self.action_dim..(n.0 as usize + 1) * self.action_dim]
    }

    pub fn children(&self, n: NodeId) -> impl Iterator<Item = NodeId> + '_ {
        self.children[n.0 as usize * self.branching..(n.0 as usize + 1) * self.branching].iter().filter_map(|c| *c)
    }

    pub fn num_children(&self, n: NodeId) -> usize {
        self.children(n).count()
    }

    /// Mean backed-up value; 0 for an unvisited node.
    pub fn q(&self, n: NodeId) -> f64 {
        self.per_visit(&self.value_sum, n)
    }

    /// The λ·EV part of Q: mean of the EV parts backed up; 0 for an unvisited node.
    pub fn q_ev(&self, n: NodeId) -> f64 {
        self.per_visit(&self.ev_sum, n)
    }

    fn per_visit(&self, sums: &[f64], n: NodeId) -> f64 {
        let i = n.0 as usize;
        if self.visits[i] == 0 {
            0.0
        } else {
            sums[i] / self.visits[i] as f64
        }
    }

    /// Add a child of `parent` reached by `action`, with its predicted state and edge reward.
    pub fn add_child(&mut self, parent: NodeId, action: &[f64], state: &[f64], edge_reward: f64) -> NodeId {
        let id = NodeId(self.len() as u32);
        let slot = self.num_children(parent);
        assert!(slot < self.branching, "node {parent:?} is fully expanded");
        self.children[parent.0 as usize * self.branching + slot] = Some(id);
        self.parent.push(Some(parent));
        self.depth.push(self.depth[parent.0 as usize] + 1);
        self.action.extend_from_slice(action);
        self.state.extend_from_slice(state);
        self.edge_reward.push(edge_reward);
        self.edge_ev.push(0.0);
        self.visits.push(0);
        self.value_sum.push(0.0);
        self.ev_sum.push(0.0);
        self.children.extend(std::iter::repeat_n(None, self.branching));
        id
    }

    pub fn max_depth(&self) -> u32 {
        self.depth.iter().copied().max().unwrap_or(0)
    }
}
