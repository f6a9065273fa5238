//! The model the planners plan through: normalisation, the dynamics ensemble and the reward
//! model, trained together on the replay buffer (`model::train`).

use candle_core::{Device, Result, Tensor};

use super::{Ensemble, Inference, Normalizer, ReplayBuffer, RewardModel};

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

pub struct LearnedModel {
    pub norm: Normalization,
    pub ensemble: Ensemble,
    /// `None` when the manifest asks for the environment's true reward.
    pub reward: Option<RewardModel>,
    /// The same weights as plain buffers: what the planners evaluate (`model::inference`).
    pub inference: Inference,
}

/// A per-dimension vector as a [1, 1, d] f32 tensor, for broadcasting over [E, N, d].
fn row(values: &[f64]) -> Result<Tensor> {
    Tensor::from_vec(values.iter().map(|&v| v as f32).collect::<Vec<f32>>(), (1, 1, values.len()), &Device::Cpu)
}

impl LearnedModel {
    pub fn new(norm: Normalization, ensemble: Ensemble, reward: Option<RewardModel>) -> Result<Self> {
        let inference = Inference::new(&norm, &ensemble, reward.as_ref())?;
        Ok(Self { norm, ensemble, reward, inference })
    }

    /// One step of per-member propagation, in raw units (the CEM rollout's mode): member m
    /// predicts from its own particle. The candle reference of `Inference::step`. `states` [E, N, S], `actions` [E, N, A] →
    /// (next-state means, delta variances), each [E, N, S].
    pub fn propagate(&self, states: &Tensor, actions: &Tensor) -> Result<(Tensor, Tensor)> {
        let n = &self.norm;
        let s = states.broadcast_sub(&row(n.state.mean())?)?.broadcast_div(&row(&n.state.std())?)?;
        let a = actions.broadcast_sub(&row(n.action.mean())?)?.broadcast_div(&row(&n.action.std())?)?;
        let (mean, logvar) = self.ensemble.forward(&Tensor::cat(&[s, a], 2)?)?;
        let d_std = row(&n.delta.std())?;
        let delta = mean.broadcast_mul(&d_std)?.broadcast_add(&row(n.delta.mean())?)?;
        let var = logvar.exp()?.broadcast_mul(&d_std.sqr()?)?;
        Ok(((states + delta)?, var))
    }

    /// Every member's predicted delta for each (state, action), normalised units:
    /// (means, variances), each `[E][N][S]`.
    pub fn member_predictions(&self, pairs: &[(&[f64], &[f64])]) -> Result<(PerMember, PerMember)> {
        let e = self.ensemble.shape.members;
        let (n, width) = (pairs.len(), self.ensemble.shape.input);
        let one = self.norm.inputs(pairs);
        let mut all = Vec::with_capacity(e * one.len());
        for _ in 0..e {
            all.extend_from_slice(&one);
        }
        let x = Tensor::from_vec(all, (e, n, width), &Device::Cpu)?;
        let (mean, logvar) = self.ensemble.forward(&x)?;
        Ok((mean.to_vec3::<f32>()?, logvar.exp()?.to_vec3::<f32>()?))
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
        let (e, s) = (means.len() as f64, self.ensemble.shape.output);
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
