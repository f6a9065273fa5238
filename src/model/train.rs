//! Training the ensemble and the reward model together (Tschantz's protocol, DESIGN.md §2):
//! fresh weights, `epochs` passes over the whole buffer, `batch_size` transitions per member per
//! step, each member its own permutation every epoch, one Adam over both models on the summed
//! loss (ensemble NLL summed over members + reward MSE), global gradient-norm clipping
//! (fused into the Adam step, `model::adam`). The gradients are hand-written for this
//! architecture (`model::backprop`, checked against candle's autograd).

use rand::RngExt;
use rand_chacha::ChaCha8Rng;

use super::adam::Adam;
use super::backprop::{reward_loss_and_grad, EnsembleLoss, Workspace};
use super::{Ensemble, EnsembleShape, LearnedModel, ModelConfig, Normalization, ReplayBuffer, RewardModel, RewardSource};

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

/// Train a fresh model on `buffer`. `init` draws the weights, `batches` the permutations.
pub fn train(buffer: &ReplayBuffer, config: &ModelConfig, init: &mut ChaCha8Rng, batches: &mut ChaCha8Rng) -> Result<(LearnedModel, TrainReport), TrainError> {
    if buffer.is_empty() {
        return Err(TrainError::Empty);
    }
    let norm = Normalization::of(buffer);
    let transitions = buffer.transitions();
    let (n, s, a) = (transitions.len(), transitions[0].state.len(), transitions[0].action.len());
    let e = config.ensemble_size;
    let shape = EnsembleShape { members: e, input: s + a, output: s, hidden: config.hidden, min_logvar: config.min_logvar, max_logvar: config.max_logvar };
    let ensemble = Ensemble::new(shape, init)?;
    let reward = match config.reward {
        RewardSource::Learned => Some(RewardModel::new(s + a, config.hidden, init)?),
        RewardSource::True => None,
    };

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

    // One flat buffer for both models (the ensemble member-major, then the reward model),
    // trained with the hand-written gradients of `model::backprop`.
    let ensemble_loss =
        EnsembleLoss { arch: ensemble.architecture(), members: e, state: s, min_logvar: config.min_logvar as f32, max_logvar: config.max_logvar as f32 };
    let mut params = ensemble.member_major()?;
    let split = params.len();
    let reward_arch = reward.as_ref().map(|r| r.architecture());
    if let Some(r) = &reward {
        params.extend(r.flat()?);
    }
    let mut grads = vec![0f32; params.len()];
    let mut adam = Adam::new(params.len(), config.learning_rate, config.adam_eps);
    let mut member_ws: Vec<Workspace> = (0..e).map(|_| Workspace::default()).collect();
    let mut reward_ws = Workspace::default();
    let threads = rayon::current_num_threads();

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
            grads.fill(0.0);
            let (ensemble_params, reward_params) = params.split_at(split);
            let (ensemble_grads, reward_grads) = grads.split_at_mut(split);
            let member_losses = ensemble_loss.loss_and_grad(ensemble_params, &x, &y, b, ensemble_grads, &mut member_ws);
            if let Some((m, &loss)) = member_losses.iter().enumerate().find(|(_, l)| !l.is_finite()) {
                return Err(TrainError::Diverged { epoch, which: format!("ensemble member {m}"), loss });
            }
            if let Some(arch) = &reward_arch {
                let mse = reward_loss_and_grad(arch, reward_params, &rx, &ry, reward_grads, &mut reward_ws, threads);
                if !mse.is_finite() {
                    return Err(TrainError::Diverged { epoch, which: "the reward model".into(), loss: mse });
                }
                mse_sum += mse;
            }
            nll_sum += member_losses.iter().sum::<f64>() / e as f64;
            steps += 1;
            adam.step_clipped(&mut params, &grads, config.grad_clip);
            start = end;
        }
        report.final_nll = nll_sum / steps as f64;
        report.final_reward_mse = reward.as_ref().map(|_| mse_sum / steps as f64);
    }
    ensemble.set_member_major(&params[..split])?;
    if let Some(r) = &reward {
        r.set_flat(&params[split..])?;
    }
    Ok((LearnedModel::new(norm, ensemble, reward)?, report))
}
