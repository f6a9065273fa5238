//! The planners' forward pass: a trained model copied out of candle into plain buffers once
//! per training, then evaluated with `model::dense` — the ensemble member by member in
//! parallel on the current rayon pool (each member one single-threaded gemm per layer), the
//! reward model as one gemm per layer over every particle, normalisation and the
//! log-variance squash fused into the input and output passes.
//!
//! Bit-identical to the candle path it replaces (`LearnedModel::propagate`,
//! `RewardModel::forward`), which tests/model.rs checks; candle stays the training path and
//! the reference.

use std::cell::RefCell;

use candle_core::Result;
use rayon::prelude::*;

use super::dense::{Mlp, Scratch};
use super::elementwise::{exp, sigmoid};
use super::{Ensemble, Normalization, RewardModel};

/// f64 normaliser statistics as the candle path uses them: f32.
fn f32s(values: &[f64]) -> Vec<f32> {
    values.iter().map(|&v| v as f32).collect()
}

thread_local! {
    /// Each worker thread's buffers, reused across calls (no allocation per step once warm).
    static SCRATCH: RefCell<Scratch> = RefCell::new(Scratch::default());
}

/// Run `f` with this thread's scratch buffers, taken out of the thread-local for the call: a
/// gemm that waits on the rayon pool may run another evaluation on this thread meanwhile,
/// which then starts from empty buffers instead of finding these borrowed.
fn with_scratch<T>(f: impl FnOnce(&mut Scratch) -> T) -> T {
    let mut scratch = SCRATCH.take();
    let result = f(&mut scratch);
    SCRATCH.set(scratch);
    result
}

pub struct Inference {
    members: Vec<Mlp>,
    reward: Option<Mlp>,
    state_mean: Vec<f32>,
    state_std: Vec<f32>,
    action_mean: Vec<f32>,
    action_std: Vec<f32>,
    delta_mean: Vec<f32>,
    delta_std: Vec<f32>,
    min_logvar: f32,
    /// max − min, as candle's affine op rounds it.
    logvar_span: f32,
}

impl Inference {
    pub fn new(norm: &Normalization, ensemble: &Ensemble, reward: Option<&RewardModel>) -> Result<Self> {
        let (arch, params) = (ensemble.architecture(), ensemble.member_major()?);
        let members = params.chunks_exact(arch.len()).map(|p| Mlp::from_flat(&arch, p)).collect();
        let reward = match reward {
            None => None,
            Some(r) => Some(Mlp::from_flat(&r.architecture(), &r.flat()?)),
        };
        let (lo, hi) = (ensemble.shape.min_logvar, ensemble.shape.max_logvar);
        Ok(Self {
            members,
            reward,
            state_mean: f32s(norm.state.mean()),
            state_std: f32s(&norm.state.std()),
            action_mean: f32s(norm.action.mean()),
            action_std: f32s(&norm.action.std()),
            delta_mean: f32s(norm.delta.mean()),
            delta_std: f32s(&norm.delta.std()),
            min_logvar: lo as f32,
            logvar_span: (hi - lo) as f32,
        })
    }

    pub fn has_reward(&self) -> bool {
        self.reward.is_some()
    }

    /// Per-member propagation (`Dynamics::step`): `states` [E, N, S], `actions` [N, A] shared by
    /// the members → (delta means, delta variances), [E, N, S] each, raw units.
    pub fn step(&self, states: &[f32], actions: &[f32], n: usize) -> (Vec<f32>, Vec<f32>) {
        let (e, s) = (self.members.len(), self.state_mean.len());
        let a = self.action_mean.len();
        assert_eq!((states.len(), actions.len()), (e * n * s, n * a), "step shapes");
        let (mut delta, mut var) = (vec![0f32; e * n * s], vec![0f32; e * n * s]);
        let block = (n * s).max(1);
        let member = |(m, (delta, var)): (usize, (&mut [f32], &mut [f32]))| {
            with_scratch(|scratch| {
                let states = &states[m * n * s..(m + 1) * n * s];
                scratch.input.clear();
                for (state, action) in states.chunks_exact(s).zip(actions.chunks_exact(a)) {
                    let x = state.iter().zip(&self.state_mean).zip(&self.state_std).map(|((&v, &mu), &sd)| (v - mu) / sd);
                    scratch.input.extend(x);
                    let u = action.iter().zip(&self.action_mean).zip(&self.action_std).map(|((&v, &mu), &sd)| (v - mu) / sd);
                    scratch.input.extend(u);
                }
                let out = self.members[m].forward(n, scratch, 1);
                for (c, row) in out.chunks_exact(2 * s).enumerate() {
                    for k in 0..s {
                        let logvar = sigmoid(row[s + k]) * self.logvar_span + self.min_logvar;
                        let d = self.delta_std[k];
                        delta[c * s + k] = row[k] * d + self.delta_mean[k];
                        var[c * s + k] = exp(logvar) * (d * d);
                    }
                }
            })
        };
        // Members in parallel, even for a tree's single state: each member's weights stay in
        // its core's cache (one thread was 2.3× slower for MCTS at Mountain Car sizes).
        delta.par_chunks_mut(block).zip(var.par_chunks_mut(block)).enumerate().for_each(member);
        (delta, var)
    }

    /// The reward model on every member's particle (`Dynamics::reward`): `states` [E, N, S] raw,
    /// `actions` [N, A] → [E, N]. `None` without a reward model.
    pub fn reward(&self, states: &[f32], actions: &[f32], n: usize) -> Option<Vec<f32>> {
        let mlp = self.reward.as_ref()?;
        let (s, a) = (self.state_mean.len(), self.action_mean.len());
        let rows = states.len() / s;
        with_scratch(|scratch| {
            scratch.input.clear();
            for (i, state) in states.chunks_exact(s).enumerate() {
                scratch.input.extend_from_slice(state);
                let c = i % n;
                scratch.input.extend_from_slice(&actions[c * a..(c + 1) * a]);
            }
            Some(mlp.forward(rows, scratch, rayon::current_num_threads()).to_vec())
        })
    }
}
