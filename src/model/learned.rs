//! The model the planners plan through: normalisation and the parameters of the dynamics
//! ensemble and the reward model, trained together on the replay buffer (`model::train`), held
//! by the executor the manifest chose.

use candle_core::{Device, Result};

use super::candle_executor::CandleModel;
use super::{ExecutorKind, Inference, Normalizer, Parameters, ReplayBuffer};

/// Normalisers of the training data, fixed for one trained model.
pub struct Normalization {
    pub state: Normalizer,
    pub action: Normalizer,
    pub delta: Normalizer,
}

impl Normalization {
    /// Welford over the buffer, in the order the transitions were collected.
    pub fn of(buffer: &ReplayBuffer) -> Self {
        let t = &buffer.transitions()[0];
        let (s, a) = (t.state.len(), t.action.len());
        let mut norm = Self { state: Normalizer::new(s), action: Normalizer::new(a), delta: Normalizer::new(s) };
        for t in buffer.transitions() {
            norm.state.update(&t.state);
            norm.action.update(&t.action);
            let delta: Vec<f64> = t.next_state.iter().zip(&t.state).map(|(n, s)| n - s).collect();
            norm.delta.update(&delta);
        }
        norm
    }

    /// The ensemble's input: normalised state ++ normalised action, one row per pair.
    pub fn inputs(&self, pairs: &[(&[f64], &[f64])]) -> Vec<f32> {
        let (s_std, a_std) = (self.state.std(), self.action.std());
        let mut out = Vec::with_capacity(pairs.len() * (s_std.len() + a_std.len()));
        for (state, action) in pairs {
            self.state.normalize_into(state, &s_std, &mut out);
            self.action.normalize_into(action, &a_std, &mut out);
        }
        out
    }
}

/// One value per member, pair and state dimension: [E][N][S].
pub type PerMember = Vec<Vec<Vec<f32>>>;

/// Where a trained model runs: the executor the manifest chose, holding the same parameters.
pub enum Executor {
    /// The fused CPU executor (`model::inference`): the default.
    Fused(Inference),
    /// candle tensors on a device (`[model] executor = "candle"`).
    Candle(CandleModel),
}

pub struct LearnedModel {
    pub norm: Normalization,
    /// The model itself: architectures and one flat parameter buffer.
    pub params: Parameters,
    /// What the planners evaluate it with.
    pub executor: Executor,
}

impl LearnedModel {
    /// The trained `params` on the executor `kind` (a candle one on `device`).
    pub fn new(norm: Normalization, params: Parameters, kind: ExecutorKind, device: &Device) -> Result<Self> {
        let executor = match kind {
            ExecutorKind::Fused => Executor::Fused(Inference::new(&norm, &params.shape)),
            ExecutorKind::Candle => Executor::Candle(CandleModel::new(&params, &norm, device)?),
        };
        Ok(Self { norm, params, executor })
    }

    pub fn members(&self) -> usize {
        self.params.shape.members
    }

    pub fn state_dim(&self) -> usize {
        self.params.shape.output
    }

    pub fn has_reward(&self) -> bool {
        self.params.reward.is_some()
    }

    /// `f` on the candle executor of this model: its own, or (for a fused one) one built on the
    /// CPU from the same parameters — the reference that measures the model's error, whichever
    /// executor plans.
    fn with_reference<T>(&self, f: impl FnOnce(&CandleModel) -> Result<T>) -> Result<T> {
        match &self.executor {
            Executor::Candle(model) => f(model),
            Executor::Fused(_) => f(&CandleModel::new(&self.params, &self.norm, &Device::Cpu)?),
        }
    }

    /// Every member's predicted delta for each (state, action), normalised units, by the
    /// reference executor: (means, variances), each `[E][N][S]`.
    pub fn member_predictions(&self, pairs: &[(&[f64], &[f64])]) -> Result<(PerMember, PerMember)> {
        self.with_reference(|model| model.member_predictions(&self.norm, pairs))
    }

    /// The ensemble-mean prediction of the next state (raw units) for each (state, action):
    /// the members' mean deltas, averaged and denormalised.
    pub fn predict_mean_next_state(&self, pairs: &[(&[f64], &[f64])]) -> Result<Vec<Vec<f64>>> {
        let (means, _) = self.member_predictions(pairs)?;
        let (d_mean, d_std) = (self.norm.delta.mean(), self.norm.delta.std());
        let e = means.len() as f64;
        Ok(pairs
            .iter()
            .enumerate()
            .map(|(i, (state, _))| {
                state
                    .iter()
                    .enumerate()
                    .map(|(k, s)| {
                        let delta = means.iter().map(|m| m[i][k] as f64).sum::<f64>() / e;
                        s + delta * d_std[k] + d_mean[k]
                    })
                    .collect()
            })
            .collect())
    }

    /// Total predictive variance of the mixture of members (aleatoric: the mean of the
    /// members' variances; epistemic: the variance of their means), averaged over dimensions,
    /// normalised units; one value per (state, action).
    pub fn predictive_variance(&self, pairs: &[(&[f64], &[f64])]) -> Result<Vec<f64>> {
        let (means, vars) = self.member_predictions(pairs)?;
        let (e, s) = (means.len() as f64, self.state_dim());
        Ok((0..pairs.len())
            .map(|i| {
                (0..s)
                    .map(|k| {
                        let mu = means.iter().map(|m| m[i][k] as f64).sum::<f64>() / e;
                        let aleatoric = vars.iter().map(|v| v[i][k] as f64).sum::<f64>() / e;
                        let epistemic = means.iter().map(|m| (m[i][k] as f64 - mu).powi(2)).sum::<f64>() / e;
                        aleatoric + epistemic
                    })
                    .sum::<f64>()
                    / s as f64
            })
            .collect())
    }

    /// One-step error on `transitions`, in units of the delta variance: the mean over
    /// transitions and dimensions of (predicted next state − actual)² / var(delta). 1.0 is as
    /// good as predicting the average delta, 0.0 is perfect.
    pub fn one_step_error(&self, transitions: &[super::Transition]) -> Result<f64> {
        let pairs: Vec<(&[f64], &[f64])> = transitions.iter().map(|t| (t.state.as_slice(), t.action.as_slice())).collect();
        let predicted = self.predict_mean_next_state(&pairs)?;
        let std = self.norm.delta.std();
        let mut sum = 0.0;
        for (p, t) in predicted.iter().zip(transitions) {
            for k in 0..std.len() {
                sum += ((p[k] - t.next_state[k]) / std[k]).powi(2);
            }
        }
        Ok(sum / (transitions.len() * std.len()) as f64)
    }
}
