//! Training the ensemble and the reward model together (Tschantz's protocol, docs/design.md §2):
//! fresh weights, `epochs` passes over the whole buffer, `batch_size` transitions per member per
//! step, each member its own permutation every epoch, one Adam over both models on the summed
//! loss (ensemble NLL summed over members + reward MSE), global gradient-norm clipping
//! (fused into the Adam step, `model::adam`). The fused executor's gradients are hand-written for
//! this architecture (`model::backprop`, checked against candle's autograd); the candle
//! executor's come from candle's autograd. One loop gathers the batches for both.

use rand::RngExt;
use rand_chacha::ChaCha8Rng;

use candle_core::Device;

use super::adam::Adam;
use super::backprop::{reward_loss_and_grad, EnsembleLoss};
use super::candle_executor::{CandleAdam, CandleModel};
use super::dense::Workspace;
use super::{EnsembleShape, ExecutorKind, LearnedModel, ModelConfig, Normalization, Parameters, ReplayBuffer, RewardSource};

/// How training went, for the results row.
#[derive(Debug, Clone, PartialEq)]
pub struct TrainReport {
    /// Mean per-member NLL over the last epoch's batches.
    pub final_nll: f64,
    /// Reward-model MSE over the last epoch's batches (`None` with the true reward).
    pub final_reward_mse: Option<f64>,
}

/// Why training stopped.
#[derive(Debug, thiserror::Error)]
pub enum TrainError {
    #[error("model diverged at epoch {epoch}, {which}: loss is {loss}")]
    Diverged { epoch: usize, which: String, loss: f64 },
    #[error("the replay buffer is empty: nothing to train on")]
    Empty,
    #[error("{}", crate::interrupt::INTERRUPTED)]
    Interrupted,
    #[error("candle: {0}")]
    Candle(#[from] candle_core::Error),
}

/// Fisher–Yates shuffle of 0..n from `rng`.
fn permutation(n: usize, rng: &mut ChaCha8Rng) -> Vec<usize> {
    let mut p: Vec<usize> = (0..n).collect();
    for i in (1..n).rev() {
        let j = rng.random_range(0..=i);
        p.swap(i, j);
    }
    p
}

/// One executor's gradient step on one batch (the shared loop of [`train_on`] gathers it).
trait Step {
    /// `x` [E, B, in] and `y` [E, B, S] for the ensemble (normalised), `rx` [E·B, in] raw and `ry`
    /// [E·B] for the reward model → (each member's NLL, the reward MSE), before the update.
    fn step(&mut self, x: &[f32], y: &[f32], rx: &[f32], ry: &[f32], batch: usize) -> Result<(Vec<f64>, Option<f64>), TrainError>;
    fn into_parameters(self: Box<Self>) -> Result<Parameters, TrainError>;
}

/// The fused CPU executor: hand-written gradients (`model::backprop`), the fused Adam.
struct Fused {
    params: Parameters,
    grads: Vec<f32>,
    adam: Adam,
    loss: EnsembleLoss,
    member_ws: Vec<Workspace>,
    reward_ws: Workspace,
    grad_clip: f64,
    threads: usize,
}

impl Step for Fused {
    fn step(&mut self, x: &[f32], y: &[f32], rx: &[f32], ry: &[f32], batch: usize) -> Result<(Vec<f64>, Option<f64>), TrainError> {
        self.grads.fill(0.0);
        let split = self.params.split();
        let (ensemble_params, reward_params) = self.params.values.split_at(split);
        let (ensemble_grads, reward_grads) = self.grads.split_at_mut(split);
        let member_losses = self.loss.loss_and_grad(ensemble_params, x, y, batch, ensemble_grads, &mut self.member_ws);
        let mse = self.params.reward.as_ref().map(|arch| reward_loss_and_grad(arch, reward_params, rx, ry, reward_grads, &mut self.reward_ws, self.threads));
        if member_losses.iter().chain(&mse).all(|l| l.is_finite()) {
            self.adam.step_clipped(&mut self.params.values, &self.grads, self.grad_clip);
        }
        Ok((member_losses, mse))
    }

    fn into_parameters(self: Box<Self>) -> Result<Parameters, TrainError> {
        Ok(self.params)
    }
}

/// The candle executor: candle's autograd and Adam as tensor operations on its device.
struct Candle {
    model: CandleModel,
    adam: CandleAdam,
    grad_clip: f64,
}

impl Step for Candle {
    fn step(&mut self, x: &[f32], y: &[f32], rx: &[f32], ry: &[f32], batch: usize) -> Result<(Vec<f64>, Option<f64>), TrainError> {
        let (loss, member_losses, mse) = self.model.loss(x, y, rx, ry, batch)?;
        if member_losses.iter().chain(&mse).all(|l| l.is_finite()) {
            let grads = loss.backward()?;
            self.adam.step_clipped(&grads, self.grad_clip)?;
        }
        Ok((member_losses, mse))
    }

    fn into_parameters(self: Box<Self>) -> Result<Parameters, TrainError> {
        Ok(self.model.parameters()?)
    }
}

/// Train a fresh model on `buffer` on the CPU. `init` draws the weights, `batches` the permutations.
pub fn train(buffer: &ReplayBuffer, config: &ModelConfig, init: &mut ChaCha8Rng, batches: &mut ChaCha8Rng) -> Result<(LearnedModel, TrainReport), TrainError> {
    train_on(buffer, config, init, batches, &Device::Cpu)
}

/// [`train`] with the candle executor (`config.executor = "candle"`) on `device`; the fused
/// executor always runs on the CPU.
pub fn train_on(
    buffer: &ReplayBuffer,
    config: &ModelConfig,
    init: &mut ChaCha8Rng,
    batches: &mut ChaCha8Rng,
    device: &Device,
) -> Result<(LearnedModel, TrainReport), TrainError> {
    if buffer.is_empty() {
        return Err(TrainError::Empty);
    }
    let norm = Normalization::of(buffer);
    let transitions = buffer.transitions();
    let (n, s, a) = (transitions.len(), transitions[0].state.len(), transitions[0].action.len());
    let e = config.ensemble_size;
    let shape = EnsembleShape { members: e, input: s + a, output: s, hidden: config.hidden, min_logvar: config.min_logvar, max_logvar: config.max_logvar };
    let params = Parameters::init(shape, config.reward == RewardSource::Learned, init);

    // Everything the batches are gathered from, prepared once.
    let pairs: Vec<(&[f64], &[f64])> = transitions.iter().map(|t| (t.state.as_slice(), t.action.as_slice())).collect();
    let inputs = norm.inputs(&pairs);
    let d_std = norm.delta.std();
    let mut targets = Vec::with_capacity(n * s);
    for t in transitions {
        let delta: Vec<f64> = t.next_state.iter().zip(&t.state).map(|(x, y)| x - y).collect();
        norm.delta.normalize_into(&delta, &d_std, &mut targets);
    }
    let raw_inputs: Vec<f32> = transitions.iter().flat_map(|t| t.state.iter().chain(&t.action).map(|&x| x as f32)).collect();
    let rewards: Vec<f32> = transitions.iter().map(|t| t.reward as f32).collect();

    // One optimiser over both models, on their summed loss.
    let mut executor: Box<dyn Step> = match config.executor {
        ExecutorKind::Fused => Box::new(Fused {
            grads: vec![0f32; params.values.len()],
            adam: Adam::new(params.values.len(), config.learning_rate, config.adam_eps),
            loss: EnsembleLoss {
                arch: params.member.clone(),
                members: e,
                state: s,
                min_logvar: config.min_logvar as f32,
                max_logvar: config.max_logvar as f32,
            },
            member_ws: (0..e).map(|_| Workspace::default()).collect(),
            reward_ws: Workspace::default(),
            grad_clip: config.grad_clip,
            threads: rayon::current_num_threads(),
            params,
        }),
        ExecutorKind::Candle => {
            let model = CandleModel::new(&params, &norm, device)?;
            let adam = CandleAdam::new(model.vars(), config.learning_rate, config.adam_eps)?;
            Box::new(Candle { model, adam, grad_clip: config.grad_clip })
        }
    };

    let width = s + a;
    let mut report = TrainReport { final_nll: f64::NAN, final_reward_mse: None };
    let (mut x, mut y, mut rx, mut ry) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for epoch in 0..config.epochs {
        crate::faults::stall(crate::faults::Point::Train);
        if crate::interrupt::requested() {
            return Err(TrainError::Interrupted);
        }
        let perms: Vec<Vec<usize>> = (0..e).map(|_| permutation(n, batches)).collect();
        let (mut nll_sum, mut mse_sum, mut steps) = (0.0, 0.0, 0);
        let mut start = 0;
        while start < n {
            let end = (start + config.batch_size).min(n);
            // Tschantz drops a last, short batch (unless it is the only one).
            if end - start < config.batch_size && start != 0 {
                break;
            }
            let b = end - start;
            x.clear();
            y.clear();
            rx.clear();
            ry.clear();
            for perm in &perms {
                for &i in &perm[start..end] {
                    x.extend_from_slice(&inputs[i * width..(i + 1) * width]);
                    y.extend_from_slice(&targets[i * s..(i + 1) * s]);
                    rx.extend_from_slice(&raw_inputs[i * width..(i + 1) * width]);
                    ry.push(rewards[i]);
                }
            }
            let (member_losses, mse) = executor.step(&x, &y, &rx, &ry, b)?;
            if let Some((m, &loss)) = member_losses.iter().enumerate().find(|(_, l)| !l.is_finite()) {
                return Err(TrainError::Diverged { epoch, which: format!("ensemble member {m}"), loss });
            }
            if let Some(mse) = mse {
                if !mse.is_finite() {
                    return Err(TrainError::Diverged { epoch, which: "the reward model".into(), loss: mse });
                }
                mse_sum += mse;
            }
            nll_sum += member_losses.iter().sum::<f64>() / e as f64;
            steps += 1;
            start = end;
        }
        report.final_nll = nll_sum / steps as f64;
        report.final_reward_mse = config.reward.eq(&RewardSource::Learned).then(|| mse_sum / steps as f64);
    }
    let params = executor.into_parameters()?;
    Ok((LearnedModel::new(norm, params, config.executor, device)?, report))
}
