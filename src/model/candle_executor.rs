//! The second executor of the same [`Parameters`]: candle tensors on a `Device` end to end —
//! the forward passes of planning, the losses, autograd and Adam. `[model] executor = "candle"`
//! plans and trains through it; whichever executor a trial uses, it is the independent reference
//! the fused path is tested against (tests/model.rs) and the one that measures the model's
//! one-step error, so that the `model_error` column means the same in every trial. The device
//! is a parameter: candle's CUDA device is the route to a GPU.

use candle_core::backprop::GradStore;
use candle_core::{Device, Result, Tensor, Var};

use super::ensemble::Ensemble;
use super::learned::{Normalization, PerMember};
use super::parameters::Parameters;
use super::reward::RewardModel;

pub struct CandleModel {
    device: Device,
    pub ensemble: Ensemble,
    pub reward: Option<RewardModel>,
    /// Normaliser statistics as [1, 1, d] f32 rows, for broadcasting over [E, N, d].
    state_mean: Tensor,
    state_std: Tensor,
    action_mean: Tensor,
    action_std: Tensor,
    delta_mean: Tensor,
    delta_std: Tensor,
}

impl CandleModel {
    pub fn new(params: &Parameters, norm: &Normalization, device: &Device) -> Result<Self> {
        let row = |values: &[f64]| Tensor::from_vec(values.iter().map(|&v| v as f32).collect::<Vec<f32>>(), (1, 1, values.len()), device);
        Ok(Self {
            device: device.clone(),
            ensemble: Ensemble::from_parameters(params, device)?,
            reward: RewardModel::from_parameters(params, device)?,
            state_mean: row(norm.state.mean())?,
            state_std: row(&norm.state.std())?,
            action_mean: row(norm.action.mean())?,
            action_std: row(&norm.action.std())?,
            delta_mean: row(norm.delta.mean())?,
            delta_std: row(&norm.delta.std())?,
        })
    }

    pub fn device(&self) -> &Device {
        &self.device
    }

    /// The parameters as they are now (after training), in [`Parameters`]' layout.
    pub fn parameters(&self) -> Result<Parameters> {
        let mut values = self.ensemble.member_major()?;
        if let Some(r) = &self.reward {
            values.extend(r.flat()?);
        }
        Ok(Parameters::from_values(self.ensemble.shape, self.reward.is_some(), values))
    }

    /// Every variable, the ensemble's then the reward model's (what training updates).
    pub fn vars(&self) -> Vec<Var> {
        let mut vars = self.ensemble.vars();
        vars.extend(self.reward.iter().flat_map(RewardModel::vars));
        vars
    }

    /// One step of per-member propagation in raw units: member m predicts from its own particle.
    /// `states` [E, N, S], `actions` [E, N, A] → (delta means, delta variances), each [E, N, S].
    pub fn propagate(&self, states: &Tensor, actions: &Tensor) -> Result<(Tensor, Tensor)> {
        let s = states.broadcast_sub(&self.state_mean)?.broadcast_div(&self.state_std)?;
        let a = actions.broadcast_sub(&self.action_mean)?.broadcast_div(&self.action_std)?;
        let (mean, logvar) = self.ensemble.forward(&Tensor::cat(&[s, a], 2)?)?;
        let delta = mean.broadcast_mul(&self.delta_std)?.broadcast_add(&self.delta_mean)?;
        let var = logvar.exp()?.broadcast_mul(&self.delta_std.sqr()?)?;
        Ok((delta, var))
    }

    /// [`CandleModel::propagate`] on flat buffers (`Dynamics::step`): `states` [E, N, S], `actions`
    /// [N, A] shared by the members.
    pub fn step(&self, states: &[f32], actions: &[f32], n: usize) -> Result<(Vec<f32>, Vec<f32>)> {
        let (e, s) = (self.ensemble.shape.members, self.ensemble.shape.output);
        let a = actions.len() / n.max(1);
        let states = Tensor::from_slice(states, (e, n, s), &self.device)?;
        let actions = Tensor::from_slice(actions, (1, n, a), &self.device)?.broadcast_as((e, n, a))?.contiguous()?;
        let (delta, var) = self.propagate(&states, &actions)?;
        Ok((delta.flatten_all()?.to_vec1()?, var.flatten_all()?.to_vec1()?))
    }

    /// The reward model on every member's particle (`Dynamics::reward`): `states` [E, N, S] raw,
    /// `actions` [N, A] → [E, N]. `None` without a reward model.
    pub fn reward(&self, states: &[f32], actions: &[f32], n: usize) -> Result<Option<Vec<f32>>> {
        let Some(reward) = &self.reward else { return Ok(None) };
        let s = self.ensemble.shape.output;
        let (rows, a) = (states.len() / s, actions.len() / n.max(1));
        let states = Tensor::from_slice(states, (rows, s), &self.device)?;
        let actions = Tensor::from_slice(actions, (1, n, a), &self.device)?.broadcast_as((rows / n, n, a))?.reshape((rows, a))?;
        let x = Tensor::cat(&[states, actions], 1)?;
        Ok(Some(reward.forward(&x)?.flatten_all()?.to_vec1()?))
    }

    /// Every member's predicted delta for each (state, action), normalised units:
    /// (means, variances), each `[E][N][S]`.
    pub fn member_predictions(&self, norm: &Normalization, pairs: &[(&[f64], &[f64])]) -> Result<(PerMember, PerMember)> {
        let e = self.ensemble.shape.members;
        let (n, width) = (pairs.len(), self.ensemble.shape.input);
        let one = norm.inputs(pairs);
        let mut all = Vec::with_capacity(e * one.len());
        for _ in 0..e {
            all.extend_from_slice(&one);
        }
        let x = Tensor::from_vec(all, (e, n, width), &self.device)?;
        let (mean, logvar) = self.ensemble.forward(&x)?;
        Ok((mean.to_vec3::<f32>()?, logvar.exp()?.to_vec3::<f32>()?))
    }

    /// Training's summed loss on one batch: `x` [E, B, in] normalised and `y` [E, B, S]
    /// normalised deltas for the ensemble, `rx` [E·B, in] raw and `ry` [E·B] for the reward model
    /// → (the loss to differentiate, the per-member NLLs, the reward MSE).
    pub fn loss(&self, x: &[f32], y: &[f32], rx: &[f32], ry: &[f32], batch: usize) -> Result<(Tensor, Vec<f64>, Option<f64>)> {
        let shape = self.ensemble.shape;
        let e = shape.members;
        let xt = Tensor::from_slice(x, (e, batch, shape.input), &self.device)?;
        let yt = Tensor::from_slice(y, (e, batch, shape.output), &self.device)?;
        let per_member = self.ensemble.nll_per_member(&xt, &yt)?;
        let mut loss = per_member.sum_all()?;
        let member_losses = per_member.to_vec1::<f32>()?.into_iter().map(f64::from).collect();
        let mut mse = None;
        if let Some(reward) = &self.reward {
            let rxt = Tensor::from_slice(rx, (e * batch, shape.input), &self.device)?;
            let ryt = Tensor::from_slice(ry, (e * batch, 1), &self.device)?;
            let m = reward.mse_in_chunks(&rxt, &ryt)?;
            mse = Some(m.to_scalar::<f32>()? as f64);
            loss = (loss + m)?;
        }
        Ok((loss, member_losses, mse))
    }
}

/// Adam with PyTorch-style global gradient-norm clipping (`model::adam`'s algorithm) as candle
/// tensor operations on the device, one moment pair per variable.
pub struct CandleAdam {
    vars: Vec<Var>,
    m: Vec<Tensor>,
    v: Vec<Tensor>,
    t: i32,
    lr: f64,
    eps: f64,
}

impl CandleAdam {
    const BETA1: f64 = 0.9;
    const BETA2: f64 = 0.999;

    pub fn new(vars: Vec<Var>, lr: f64, eps: f64) -> Result<Self> {
        let zeros = |v: &Var| v.as_tensor().zeros_like();
        let m = vars.iter().map(zeros).collect::<Result<_>>()?;
        let v = vars.iter().map(zeros).collect::<Result<_>>()?;
        Ok(Self { vars, m, v, t: 0, lr, eps })
    }

    /// One step: the gradients scaled by max / (‖g‖ + 1e-6) when their global norm ‖g‖ exceeds
    /// `max_norm`, then Adam (Kingma & Ba 2015, Algorithm 1). Returns ‖g‖.
    pub fn step_clipped(&mut self, grads: &GradStore, max_norm: f64) -> Result<f64> {
        let grads: Vec<Tensor> = self.vars.iter().map(|v| grads.get(v).cloned().map_or_else(|| v.as_tensor().zeros_like(), Ok)).collect::<Result<_>>()?;
        let mut squares = Vec::with_capacity(grads.len());
        for g in &grads {
            squares.push(g.sqr()?.sum_all()?.to_dtype(candle_core::DType::F64)?.to_scalar::<f64>()?);
        }
        let norm = squares.iter().sum::<f64>().sqrt();
        let coef = (max_norm / (norm + 1e-6)).min(1.0);
        self.t += 1;
        let bc1 = 1.0 - Self::BETA1.powi(self.t);
        let bc2 = 1.0 - Self::BETA2.powi(self.t);
        for (((var, g), m), v) in self.vars.iter().zip(&grads).zip(&mut self.m).zip(&mut self.v) {
            let g = (g * coef)?;
            *m = ((&*m * Self::BETA1)? + (&g * (1.0 - Self::BETA1))?)?;
            *v = ((&*v * Self::BETA2)? + (g.sqr()? * (1.0 - Self::BETA2))?)?;
            let step = ((&*m / bc1)? / ((&*v / bc2)?.sqrt()? + self.eps)?)?;
            var.set(&(var.as_tensor() - (step * self.lr)?)?)?;
        }
        Ok(norm)
    }
}
