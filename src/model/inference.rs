//! The fused CPU executor's planning path: a trained [`Parameters`] evaluated with
//! [`Architecture::forward`] — the ensemble member by member in parallel on the current rayon
//! pool (each member one single-threaded gemm per layer), the reward model as one gemm per layer
//! over every particle, normalisation and the log-variance squash fused into the input and
//! output passes.
//!
//! Within a few f32 ulp of the candle executor (`CandleModel::propagate`, `RewardModel::forward`;
//! only e^x differs, `model::elementwise`), which tests/model.rs checks; the same bits on any
//! thread count.

use std::cell::RefCell;

use rayon::prelude::*;

use super::dense::Workspace;
use super::elementwise::{exp, sigmoid};
use super::widest::{widest, widest_fn};
use super::{EnsembleShape, Normalization, Parameters};

/// f64 normaliser statistics as the candle path uses them: f32.
fn f32s(values: &[f64]) -> Vec<f32> {
    values.iter().map(|&v| v as f32).collect()
}

thread_local! {
    /// Each worker thread's buffers, reused across calls (no allocation per step once warm).
    static SCRATCH: RefCell<Workspace> = RefCell::new(Workspace::default());
}

/// Run `f` with this thread's scratch buffers, taken out of the thread-local for the call: a
/// gemm that waits on the rayon pool may run another evaluation on this thread meanwhile,
/// which then starts from empty buffers instead of finding these borrowed.
fn with_scratch<T>(f: impl FnOnce(&mut Workspace) -> T) -> T {
    let mut scratch = SCRATCH.take();
    let result = f(&mut scratch);
    SCRATCH.set(scratch);
    result
}

/// A trained model's normalisation as the fused forward pass uses it (f32, the log-variance
/// squash's bounds); the parameters themselves stay in the [`Parameters`] every call is given.
pub struct Inference {
    members: usize,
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

widest_fn! {
    /// The network's output rows [N, 2S] (normalised delta means, raw log-variances) → the delta
    /// means and variances [N, S] in raw units: the log-variance squashed into its bounds,
    /// min + span·σ(raw), both un-normalised by the delta statistics.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn delta_and_variance(out: &[f32], delta_mean: &[f32], delta_std: &[f32], min_logvar: f32, span: f32, delta: &mut [f32], var: &mut [f32]) {
        let s = delta_mean.len();
        debug_assert!(delta.len() == out.len() / 2 && var.len() == delta.len(), "output pass shapes");
        for ((row, delta), var) in out.chunks_exact(2 * s).zip(delta.chunks_exact_mut(s)).zip(var.chunks_exact_mut(s)) {
            let (mean, raw) = row.split_at(s);
            for k in 0..s {
                let logvar = sigmoid(raw[k]) * span + min_logvar;
                let d = delta_std[k];
                delta[k] = mean[k] * d + delta_mean[k];
                var[k] = exp(logvar) * (d * d);
            }
        }
    }
}

impl Inference {
    pub fn new(norm: &Normalization, shape: &EnsembleShape) -> Self {
        let (lo, hi) = (shape.min_logvar, shape.max_logvar);
        Self {
            members: shape.members,
            state_mean: f32s(norm.state.mean()),
            state_std: f32s(&norm.state.std()),
            action_mean: f32s(norm.action.mean()),
            action_std: f32s(&norm.action.std()),
            delta_mean: f32s(norm.delta.mean()),
            delta_std: f32s(&norm.delta.std()),
            min_logvar: lo as f32,
            logvar_span: (hi - lo) as f32,
        }
    }

    /// Per-member propagation (`Dynamics::step`): `states` [E, N, S], `actions` [N, A] shared by
    /// the members → (delta means, delta variances), [E, N, S] each, raw units.
    pub fn step(&self, params: &Parameters, states: &[f32], actions: &[f32], n: usize) -> (Vec<f32>, Vec<f32>) {
        let (e, s) = (self.members, self.state_mean.len());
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
                let out = params.member.forward_input(params.member_values(m), n, scratch, 1);
                delta_and_variance(widest(), out, &self.delta_mean, &self.delta_std, self.min_logvar, self.logvar_span, delta, var);
            })
        };
        // Members in parallel, even for a tree's single state: each member's weights stay in
        // its core's cache (one thread was 2.3× slower for MCTS at Mountain Car sizes).
        delta.par_chunks_mut(block).zip(var.par_chunks_mut(block)).enumerate().for_each(member);
        (delta, var)
    }

    /// The reward model on every member's particle (`Dynamics::reward`): `states` [E, N, S] raw,
    /// `actions` [N, A] → [E, N]. `None` without a reward model.
    pub fn reward(&self, params: &Parameters, states: &[f32], actions: &[f32], n: usize) -> Option<Vec<f32>> {
        let (arch, values) = params.reward_model()?;
        let (s, a) = (self.state_mean.len(), self.action_mean.len());
        let rows = states.len() / s;
        with_scratch(|scratch| {
            scratch.input.clear();
            for (i, state) in states.chunks_exact(s).enumerate() {
                scratch.input.extend_from_slice(state);
                let c = i % n;
                scratch.input.extend_from_slice(&actions[c * a..(c + 1) * a]);
            }
            Some(arch.forward_input(values, rows, scratch, rayon::current_num_threads()).to_vec())
        })
    }
}
