//! The ensemble and reward model learn real dynamics, deterministically; divergence is an error.

use mcts_cem::env::{Env, Pendulum};
use mcts_cem::model::{train, LearnedModel, ModelConfig, ReplayBuffer, Transition};
use mcts_cem::rng::stream;

/// `n` transitions of raw Pendulum steps under uniform random actions, resetting every 200.
fn pendulum_data(n: usize, key: &str) -> ReplayBuffer {
    let mut env = Pendulum::new();
    let mut rng = stream(&["model-test", key]);
    let bounds = env.action_bounds().clone();
    let mut buffer = ReplayBuffer::default();
    let mut obs = env.reset(&mut rng);
    for i in 0..n {
        if i % 200 == 0 {
            obs = env.reset(&mut rng);
        }
        let action = bounds.sample(&mut rng);
        let step = env.step(&action);
        buffer.push(Transition { state: obs.clone(), action, reward: step.reward, next_state: step.obs.clone() });
        obs = step.obs;
    }
    buffer
}

fn config(text: &str) -> ModelConfig {
    ModelConfig::from_table(toml::from_str(text).unwrap()).unwrap()
}

const SMALL: &str = "ensemble_size = 5\nhidden = 32\nepochs = 25\nbatch_size = 50";

fn trained(data: &ReplayBuffer, cfg: &ModelConfig, seed: &str) -> LearnedModel {
    train(data, cfg, &mut stream(&["init", seed]), &mut stream(&["batches", seed])).unwrap().0
}

#[test]
fn the_ensemble_learns_pendulum_dynamics_and_is_unsure_off_distribution() {
    let data = pendulum_data(2000, "train");
    let held_out = pendulum_data(500, "held-out");
    let cfg = config(SMALL);
    let (model, report) = train(&data, &cfg, &mut stream(&["init"]), &mut stream(&["batches"])).unwrap();
    // Threshold: an RMSE of 5% of the delta's std (the dynamics are deterministic and smooth,
    // so a fitted model should do far better; the untrained ensemble scores about 1).
    let error = model.one_step_error(held_out.transitions()).unwrap();
    eprintln!("final nll {:.3}, reward mse {:?}, held-out one-step error {error:.5} of the delta variance", report.final_nll, report.final_reward_mse);
    assert!(error < 0.05 * 0.05, "held-out one-step error {error} ≥ (5% of the delta std)²");
    assert!(report.final_reward_mse.unwrap() < 0.1 * data.transitions().iter().map(|t| t.reward.powi(2)).sum::<f64>() / 2000.0);

    // Off-distribution: angular velocities of 20–30 rad/s (the data never exceeds 8).
    let on: Vec<(Vec<f64>, Vec<f64>)> = held_out.transitions().iter().take(100).map(|t| (t.state.clone(), t.action.clone())).collect();
    let off: Vec<(Vec<f64>, Vec<f64>)> = on.iter().map(|(s, a)| (vec![s[0], s[1], 20.0 + s[2].abs() * 1.25], a.clone())).collect();
    let var = |set: &[(Vec<f64>, Vec<f64>)]| -> f64 {
        let pairs: Vec<(&[f64], &[f64])> = set.iter().map(|(s, a)| (s.as_slice(), a.as_slice())).collect();
        let v = model.predictive_variance(&pairs).unwrap();
        v.iter().sum::<f64>() / v.len() as f64
    };
    let (v_on, v_off) = (var(&on), var(&off));
    eprintln!("predictive variance on {v_on:.4}, off {v_off:.4}");
    assert!(v_off > 3.0 * v_on, "off-distribution variance {v_off} vs on {v_on}");
}

#[test]
fn training_is_bit_identical_with_one_and_two_threads_and_differs_across_seeds() {
    let data = pendulum_data(400, "determinism");
    let cfg = config("ensemble_size = 3\nhidden = 16\nepochs = 3\nbatch_size = 25");
    let run = |threads: usize, seed: &str| -> (Vec<u32>, Vec<u64>) {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            let model = trained(&data, &cfg, seed);
            let params = model.params.values.iter().map(|x| x.to_bits()).collect();
            let pairs: Vec<(&[f64], &[f64])> = data.transitions().iter().take(50).map(|t| (t.state.as_slice(), t.action.as_slice())).collect();
            let predictions = model.predict_mean_next_state(&pairs).unwrap().concat().iter().map(|x| x.to_bits()).collect();
            (params, predictions)
        })
    };
    let one = run(1, "a");
    assert_eq!(one, run(2, "a"), "1 vs 2 threads");
    assert_eq!(one, run(2, "a"), "run to run");
    assert_ne!(one.0, run(1, "b").0, "another seed, other weights");
}

#[test]
fn a_diverging_model_is_an_error_naming_epoch_and_member() {
    let data = pendulum_data(400, "nan");
    let cfg = config("ensemble_size = 3\nhidden = 16\nepochs = 50\nbatch_size = 25\nlearning_rate = 1e6\ngrad_clip = 1e30");
    let err = train(&data, &cfg, &mut stream(&["i"]), &mut stream(&["b"])).err().expect("a learning rate of 1e6 diverges");
    let msg = err.to_string();
    assert!(msg.contains("diverged at epoch") && (msg.contains("member") || msg.contains("reward model")), "{msg}");
}

#[test]
fn candle_adamw_without_decay_is_plain_adam() {
    use candle_core::{Device, Tensor, Var};
    use candle_nn::{AdamW, Optimizer, ParamsAdamW};
    // Minimise f(x) = Σ c_i (x_i − t_i)² for 20 steps with candle, and with Adam written out
    // (Kingma & Ba 2015, Algorithm 1) in f64.
    let (c, t, x0) = ([1.0f64, 3.0, 0.5], [2.0f64, -1.0, 0.25], [0.0f64, 0.5, -2.0]);
    let x = Var::from_tensor(&Tensor::new(&[x0[0] as f32, x0[1] as f32, x0[2] as f32], &Device::Cpu).unwrap()).unwrap();
    let (ct, tt) = (Tensor::new(&[1.0f32, 3.0, 0.5], &Device::Cpu).unwrap(), Tensor::new(&[2.0f32, -1.0, 0.25], &Device::Cpu).unwrap());
    let params = ParamsAdamW { lr: 0.1, eps: 1e-8, weight_decay: 0.0, ..Default::default() };
    let mut adam = AdamW::new(vec![x.clone()], params).unwrap();
    let (mut xs, mut m, mut v) = (x0, [0.0; 3], [0.0; 3]);
    for step in 1..=20 {
        let loss = ((x.as_tensor() - &tt).unwrap().sqr().unwrap() * &ct).unwrap().sum_all().unwrap();
        adam.step(&loss.backward().unwrap()).unwrap();
        for i in 0..3 {
            let g = 2.0 * c[i] * (xs[i] - t[i]);
            m[i] = 0.9 * m[i] + 0.1 * g;
            v[i] = 0.999 * v[i] + 0.001 * g * g;
            let (m_hat, v_hat) = (m[i] / (1.0 - 0.9f64.powi(step)), v[i] / (1.0 - 0.999f64.powi(step)));
            xs[i] -= 0.1 * m_hat / (v_hat.sqrt() + 1e-8);
        }
    }
    let got = x.as_tensor().to_vec1::<f32>().unwrap();
    for i in 0..3 {
        assert!((got[i] as f64 - xs[i]).abs() < 1e-5, "component {i}: candle {} vs Adam {}", got[i], xs[i]);
    }
}

#[test]
fn per_member_propagation_agrees_with_the_ensemble_mean_prediction() {
    use candle_core::{Device, Tensor};
    let data = pendulum_data(300, "propagate");
    let model = trained(&data, &config("ensemble_size = 4\nhidden = 16\nepochs = 3\nbatch_size = 25"), "p");
    let t = &data.transitions()[..10];
    let (e, n) = (4, t.len());
    let states: Vec<f32> = (0..e).flat_map(|_| t.iter().flat_map(|x| x.state.iter().map(|&v| v as f32))).collect();
    let actions: Vec<f32> = (0..e).flat_map(|_| t.iter().flat_map(|x| x.action.iter().map(|&v| v as f32))).collect();
    let candle = mcts_cem::model::CandleModel::new(&model.params, &model.norm, &Device::Cpu).unwrap();
    let states = Tensor::from_vec(states, (e, n, 3), &Device::Cpu).unwrap();
    let (delta, var) = candle.propagate(&states, &Tensor::from_vec(actions, (e, n, 1), &Device::Cpu).unwrap()).unwrap();
    let averaged = (states + delta).unwrap().mean(0).unwrap().to_vec2::<f32>().unwrap();
    let pairs: Vec<(&[f64], &[f64])> = t.iter().map(|x| (x.state.as_slice(), x.action.as_slice())).collect();
    let expected = model.predict_mean_next_state(&pairs).unwrap();
    for (a, b) in averaged.iter().flatten().zip(expected.iter().flatten()) {
        assert!((*a as f64 - b).abs() < 1e-4 * b.abs().max(1.0), "{a} vs {b}");
    }
    assert!(var.flatten_all().unwrap().to_vec1::<f32>().unwrap().iter().all(|&v| v > 0.0 && v.is_finite()));
}

#[test]
fn the_fused_adam_is_adam_after_pytorch_style_clipping() {
    use mcts_cem::model::Adam;
    // f(x) = Σ c_i (x_i − t_i)², 20 steps, clipped at a norm the early gradients exceed.
    let (c, t, x0, max_norm) = ([1.0f64, 3.0, 0.5], [2.0f64, -1.0, 0.25], [0.0f64, 0.5, -2.0], 4.0);
    let mut x: Vec<f32> = x0.iter().map(|&v| v as f32).collect();
    let mut adam = Adam::new(3, 0.1, 1e-8);
    let (mut xs, mut m, mut v) = (x0, [0.0; 3], [0.0; 3]);
    let mut clipped = 0;
    for step in 1..=20 {
        let grads: Vec<f32> = (0..3).map(|i| 2.0 * c[i] as f32 * (x[i] - t[i] as f32)).collect();
        adam.step_clipped(&mut x, &grads, max_norm);
        let g: Vec<f64> = (0..3).map(|i| 2.0 * c[i] * (xs[i] - t[i])).collect();
        let norm = g.iter().map(|g| g * g).sum::<f64>().sqrt();
        let coef = (max_norm / (norm + 1e-6)).min(1.0);
        clipped += (coef < 1.0) as usize;
        for i in 0..3 {
            let g = g[i] * coef;
            m[i] = 0.9 * m[i] + 0.1 * g;
            v[i] = 0.999 * v[i] + 0.001 * g * g;
            let (m_hat, v_hat) = (m[i] / (1.0 - 0.9f64.powi(step)), v[i] / (1.0 - 0.999f64.powi(step)));
            xs[i] -= 0.1 * m_hat / (v_hat.sqrt() + 1e-8);
        }
    }
    assert!(clipped >= 3, "the test exercises the clipping ({clipped} steps)");
    // f32 parameters against an f64 reference: 20 normalised steps drift by ~1e-5.
    let got = x;
    for i in 0..3 {
        assert!((got[i] as f64 - xs[i]).abs() < 1e-4, "component {i}: fused {} vs Adam {}", got[i], xs[i]);
    }
}

#[test]
fn the_planners_forward_pass_agrees_with_candle_and_not_with_the_thread_count() {
    let data = pendulum_data(300, "inference");
    // Hidden 200 at Mountain Car's width; row counts that are and are not multiples of the
    // microkernel's 16, and 1 (a tree node's step).
    let model = trained(&data, &config("ensemble_size = 5\nhidden = 200\nepochs = 1\nbatch_size = 50"), "inference");
    for n in [1usize, 7, 37, 64] {
        forward_agrees_with_candle(&model, 3, 1, n);
    }
}

/// The fused planning path against candle on `n` random (state, action) rows of a model with
/// `s`-dimensional states and `a`-dimensional actions: next states, variances and rewards agree
/// to 2e-6 relative (the fused e^x is within 2 ulp of libm's, `model::elementwise`), and the
/// fused outputs are the same bits on 1 thread and 2.
fn forward_agrees_with_candle(model: &LearnedModel, s: usize, a: usize, n: usize) {
    use candle_core::{Device, Tensor};
    use mcts_cem::plan::Dynamics;
    let e = model.members();
    let mut rng = stream(&["inference-inputs", &n.to_string(), &s.to_string()]);
    let states: Vec<f32> = (0..e * n * s).map(|_| 2.0 * mcts_cem::rng::standard_normal(&mut rng) as f32).collect();
    let actions: Vec<f32> = (0..n * a).map(|_| 2.0 * mcts_cem::rng::standard_normal(&mut rng) as f32).collect();
    let broadcast: Vec<f32> = (0..e).flat_map(|_| actions.iter().copied()).collect();
    let candle = mcts_cem::model::CandleModel::new(&model.params, &model.norm, &Device::Cpu).unwrap();
    let states_t = Tensor::from_vec(states.clone(), (e, n, s), &Device::Cpu).unwrap();
    let (delta, var) = candle.propagate(&states_t, &Tensor::from_vec(broadcast, (e, n, a), &Device::Cpu).unwrap()).unwrap();
    let next = (states_t + delta).unwrap();
    let values = |t: Tensor| t.flatten_all().unwrap().to_vec1::<f32>().unwrap();
    let (next, var) = (values(next), values(var));
    let mut x = Vec::new();
    for m in 0..e {
        for c in 0..n {
            x.extend_from_slice(&states[(m * n + c) * s..(m * n + c + 1) * s]);
            x.extend_from_slice(&actions[c * a..(c + 1) * a]);
        }
    }
    let reward = values(candle.reward.as_ref().unwrap().forward(&Tensor::from_vec(x, (e * n, s + a), &Device::Cpu).unwrap()).unwrap());
    let shape = format!("E {e}, S {s}, A {a}, n = {n}");
    let close = |fast: &[f32], reference: &[f32], what: &str| {
        for (i, (f, r)) in fast.iter().zip(reference).enumerate() {
            assert!((f - r).abs() <= 2e-6 * r.abs().max(1.0), "{what}, {shape}, entry {i}: fused {f}, candle {r}");
        }
    };
    let mut by_threads = Vec::new();
    for threads in [1, 2] {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        let (fast_next, fast_var, fast_reward) = pool.install(|| {
            let (delta, v) = model.step(&states, &actions, n).unwrap();
            let nx = mcts_cem::plan::next_states(&states, &delta);
            let r = model.reward(&states, &actions, &nx, n).unwrap();
            (nx, v, r)
        });
        close(&fast_next, &next, "next states");
        close(&fast_var, &var, "variances");
        close(&fast_reward, &reward, "rewards");
        let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<u32>>();
        by_threads.push((bits(&fast_next), bits(&fast_var), bits(&fast_reward)));
    }
    assert_eq!(by_threads[0], by_threads[1], "{shape}: 1 and 2 threads, the same bits");
}

#[test]
fn hand_written_gradients_match_candle_autograd() {
    gradients_agree_with_candle_autograd(3, 7, 3, 2, 8);
}

/// The hand-written ensemble NLL and reward MSE gradients against candle's autograd on random
/// data, E members × b rows of s-dimensional states and a-dimensional actions, hidden width
/// `hidden`: losses within 1e-5 relative, every gradient within 1e-5 of the largest.
fn gradients_agree_with_candle_autograd(e: usize, b: usize, s: usize, a: usize, hidden: usize) {
    use candle_core::{Device, Tensor};
    use mcts_cem::model::{reward_loss_and_grad, Ensemble, EnsembleLoss, EnsembleShape, Parameters, RewardModel, Workspace};
    let shape = EnsembleShape { members: e, input: s + a, output: s, hidden, min_logvar: -5.0, max_logvar: -1.0 };
    let model = Parameters::init(shape, true, &mut stream(&["grad-init"]));
    let ensemble = Ensemble::from_parameters(&model, &Device::Cpu).unwrap();
    let reward = RewardModel::from_parameters(&model, &Device::Cpu).unwrap().unwrap();
    let mut rng = stream(&["grad-data"]);
    let mut randn = |n: usize| -> Vec<f32> { (0..n).map(|_| mcts_cem::rng::standard_normal(&mut rng) as f32).collect() };
    let (x, y, ry) = (randn(e * b * (s + a)), randn(e * b * s), randn(e * b));

    // candle: the summed loss of training, through autograd.
    let xt = Tensor::from_vec(x.clone(), (e, b, s + a), &Device::Cpu).unwrap();
    let per_member = ensemble.nll_per_member(&xt, &Tensor::from_vec(y.clone(), (e, b, s), &Device::Cpu).unwrap()).unwrap();
    let rx = Tensor::from_vec(x.clone(), (e * b, s + a), &Device::Cpu).unwrap();
    let mse = reward.mse(&rx, &Tensor::from_vec(ry.clone(), (e * b, 1), &Device::Cpu).unwrap()).unwrap();
    let loss = (per_member.sum_all().unwrap() + &mse).unwrap();
    let grads = loss.backward().unwrap();
    // The autograd gradients in the flat layout, through a model of the same shapes.
    let holders = Parameters::init(shape, true, &mut stream(&["holder"]));
    let holder = Ensemble::from_parameters(&holders, &Device::Cpu).unwrap();
    for (var, slot) in ensemble.vars().iter().zip(holder.vars()) {
        slot.set(grads.get(var).unwrap()).unwrap();
    }
    let reward_holder = RewardModel::from_parameters(&holders, &Device::Cpu).unwrap().unwrap();
    for (var, slot) in reward.vars().iter().zip(reward_holder.vars()) {
        slot.set(grads.get(var).unwrap()).unwrap();
    }
    let expected_ensemble = holder.member_major().unwrap();
    let expected_reward = reward_holder.flat().unwrap();

    let ours = EnsembleLoss { arch: model.member.clone(), members: e, state: s, min_logvar: -5.0, max_logvar: -1.0 };
    let params = model.ensemble().to_vec();
    let mut got_ensemble = vec![0f32; params.len()];
    let mut ws: Vec<Workspace> = (0..e).map(|_| Workspace::default()).collect();
    let losses = ours.loss_and_grad(&params, &x, &y, b, &mut got_ensemble, &mut ws);
    let mut got_reward = vec![0f32; expected_reward.len()];
    let (reward_arch, reward_values) = model.reward_model().unwrap();
    let got_mse = reward_loss_and_grad(reward_arch, reward_values, &x, &ry, &mut got_reward, &mut Workspace::default(), 2);

    for (m, (ours, theirs)) in losses.iter().zip(per_member.to_vec1::<f32>().unwrap()).enumerate() {
        assert!((ours - theirs as f64).abs() < 1e-5 * (theirs as f64).abs().max(1.0), "E {e} h {hidden}: member {m} loss: {ours} vs candle {theirs}");
    }
    let theirs = mse.to_scalar::<f32>().unwrap() as f64;
    assert!((got_mse - theirs).abs() < 1e-5 * theirs.max(1.0), "E {e} h {hidden}: reward MSE {got_mse} vs candle {theirs}");
    for (what, got, expected) in [("ensemble", &got_ensemble, &expected_ensemble), ("reward model", &got_reward, &expected_reward)] {
        let scale = expected.iter().fold(0f32, |m, g| m.max(g.abs()));
        let worst = got.iter().zip(expected.iter()).map(|(g, x)| (g - x).abs()).fold(0f32, f32::max);
        assert!(scale > 0.0 && worst <= 1e-5 * scale, "E {e} h {hidden} S {s} A {a}: {what}: worst gradient difference {worst} (largest gradient {scale})");
    }
}

/// Every model architecture a manifest in experiments/ trains: (members, hidden, state and
/// action sizes, batch size), each once.
fn manifest_architectures() -> Vec<(usize, usize, usize, usize, usize)> {
    fn walk(dir: &std::path::Path, out: &mut Vec<std::path::PathBuf>) {
        for entry in std::fs::read_dir(dir).unwrap().flatten() {
            let path = entry.path();
            if path.is_dir() {
                walk(&path, out);
            } else if path.extension().is_some_and(|x| x == "toml") {
                out.push(path);
            }
        }
    }
    let mut files = Vec::new();
    walk(&std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("experiments"), &mut files);
    let mut out = Vec::new();
    for file in crate::common::runnable(files, "the manifests' architectures") {
        for trial in mcts_cem::experiment::Manifest::load(&file).unwrap().trials().unwrap() {
            let Some(model) = &trial.model else { continue };
            let env = trial.env.build_agent_env();
            let arch = (model.ensemble_size, model.hidden, env.observation_size(), env.action_bounds().dim(), model.batch_size);
            if !out.contains(&arch) {
                out.push(arch);
            }
        }
    }
    out
}

#[test]
fn the_fused_executor_agrees_with_candle_at_every_manifests_architecture() {
    // The manifests' own sizes (Pendulum E 10 h 64, Sparse Mountain Car E 25 h 200 and E 10,
    // HalfCheetah E 15 / 5 h 400, the smoke run's small ones): the planning forward pass on a
    // tree node's single row and on 37 rows, and training's gradients on one batch per member.
    let archs = manifest_architectures();
    let halfcheetah = !cfg!(feature = "mujoco") || archs.iter().any(|&(e, h, s, ..)| (e, h, s) == (15, 400, 19));
    assert!(halfcheetah && archs.iter().any(|&(e, h, ..)| (e, h) == (25, 200)), "{archs:?}");
    for (e, hidden, s, a, batch) in archs {
        let shape = mcts_cem::model::EnsembleShape { members: e, input: s + a, output: s, hidden, min_logvar: -5.0, max_logvar: -1.0 };
        let params = mcts_cem::model::Parameters::init(shape, true, &mut stream(&["arch-init", &format!("{e}-{hidden}-{s}")]));
        let mut rng = stream(&["arch-data", &format!("{e}-{hidden}-{s}")]);
        let mut buffer = ReplayBuffer::default();
        for _ in 0..64 {
            let mut v = |n: usize| -> Vec<f64> { (0..n).map(|_| mcts_cem::rng::standard_normal(&mut rng)).collect() };
            let (state, action, next) = (v(s), v(a), v(s));
            buffer.push(Transition { state, action, reward: v(1)[0], next_state: next });
        }
        let norm = mcts_cem::model::Normalization::of(&buffer);
        let model = LearnedModel::new(norm, params, mcts_cem::model::ExecutorKind::Fused, &candle_core::Device::Cpu).unwrap();
        for n in [1, 37] {
            forward_agrees_with_candle(&model, s, a, n);
        }
        gradients_agree_with_candle_autograd(e, batch, s, a, hidden);
    }
}

#[test]
fn a_shared_state_is_scored_once_with_the_same_bits_as_every_members_mean() {
    use mcts_cem::plan::Dynamics;
    let data = pendulum_data(300, "shared");
    let model = trained(&data, &config("ensemble_size = 5\nhidden = 32\nepochs = 2\nbatch_size = 25"), "shared");
    let (e, n) = (5, 9);
    let mut rng = stream(&["shared-inputs"]);
    let states: Vec<f32> = (0..n * 3).map(|_| mcts_cem::rng::standard_normal(&mut rng) as f32).collect();
    let actions: Vec<f32> = (0..n).map(|_| mcts_cem::rng::standard_normal(&mut rng) as f32).collect();
    let particles: Vec<f32> = (0..e).flat_map(|_| states.iter().copied()).collect();
    let (delta, _) = model.step(&particles, &actions, n).unwrap();
    let next = mcts_cem::plan::next_states(&particles, &delta);
    let per_member = model.reward(&particles, &actions, &next, n).unwrap();
    let mean: Vec<f64> = (0..n).map(|c| (0..e).map(|m| per_member[m * n + c] as f64).sum::<f64>() / e as f64).collect();
    let once = model.shared_reward(&states, &actions, &next, n).unwrap();
    assert_eq!(once.iter().map(|x| x.to_bits()).collect::<Vec<_>>(), mean.iter().map(|x| x.to_bits()).collect::<Vec<_>>());
}

#[test]
fn the_candle_executor_trains_and_plans_the_fused_executors_model_within_rounding() {
    use mcts_cem::model::Executor;
    use mcts_cem::plan::Dynamics;
    let data = pendulum_data(300, "executors");
    let text = "ensemble_size = 3\nhidden = 16\nepochs = 4\nbatch_size = 25";
    let (fused, candle) = (config(text), config(&format!("{text}\nexecutor = \"candle\"")));
    let a = trained(&data, &fused, "executors");
    let b = trained(&data, &candle, "executors");
    assert!(matches!(a.executor, Executor::Fused(_)) && matches!(b.executor, Executor::Candle(_)));
    // The same initial parameters (one definition, one init), then 4 epochs of Adam through two
    // implementations whose e^x differ by ≤ 2 ulp: the weights agree to rounding, not to the bit.
    let scale = a.params.values.iter().fold(0f32, |m, v| m.max(v.abs()));
    let worst = a.params.values.iter().zip(&b.params.values).map(|(x, y)| (x - y).abs()).fold(0f32, f32::max);
    eprintln!("largest parameter {scale}, worst difference fused vs candle {worst:e}");
    assert!(worst > 0.0 && worst < 1e-4 * scale, "fused vs candle parameters: worst difference {worst} (largest {scale})");
    // Planning through each executor: the same step and rewards up to that rounding.
    let (e, n) = (3, 5);
    let particles: Vec<f32> = (0..e).flat_map(|_| data.transitions()[..n].iter().flat_map(|t| t.state.iter().map(|&v| v as f32))).collect();
    let actions: Vec<f32> = data.transitions()[..n].iter().map(|t| t.action[0] as f32).collect();
    let ((da, va), (db, vb)) = (a.step(&particles, &actions, n).unwrap(), b.step(&particles, &actions, n).unwrap());
    let (ra, rb) = (a.reward(&particles, &actions, &particles, n).unwrap(), b.reward(&particles, &actions, &particles, n).unwrap());
    for (what, x, y) in [("deltas", &da, &db), ("variances", &va, &vb), ("rewards", &ra, &rb)] {
        assert_eq!(x.len(), y.len(), "{what}");
        for (p, q) in x.iter().zip(y) {
            assert!((p - q).abs() <= 1e-2 * q.abs().max(1e-2), "{what}: fused {p} vs candle {q}");
        }
    }
    // The candle executor is deterministic too, and the key enters the configuration hash only
    // when it is not the default.
    let again = trained(&data, &candle, "executors");
    assert_eq!(again.params.values.iter().map(|x| x.to_bits()).collect::<Vec<_>>(), b.params.values.iter().map(|x| x.to_bits()).collect::<Vec<_>>());
    assert!(!toml::to_string(&fused).unwrap().contains("executor"));
    assert!(toml::to_string(&candle).unwrap().contains("executor = \"candle\""));
}

#[test]
fn the_candle_reward_loss_over_more_than_512_rows_is_summed_in_512_row_chunks() {
    use candle_core::{Device, Tensor};
    use mcts_cem::model::{EnsembleShape, Parameters, RewardModel};
    // Sparse Mountain Car's reward batch, E·B = 25 × 50 = 1,250 rows (3 inputs, hidden 16 here).
    let shape = EnsembleShape { members: 25, input: 3, output: 2, hidden: 16, min_logvar: -5.0, max_logvar: -1.0 };
    let model = Parameters::init(shape, true, &mut stream(&["chunk-init"]));
    let reward = RewardModel::from_parameters(&model, &Device::Cpu).unwrap().unwrap();
    let mut rng = stream(&["chunk-data"]);
    let mut randn = |n: usize| -> Vec<f32> { (0..n).map(|_| mcts_cem::rng::standard_normal(&mut rng) as f32).collect() };
    let (x, y) = (randn(1250 * 3), randn(1250));
    let scalar = |t: Tensor| t.to_scalar::<f32>().unwrap();
    for rows in [500, 512, 1250] {
        let xt = Tensor::from_slice(&x[..rows * 3], (rows, 3), &Device::Cpu).unwrap();
        let yt = Tensor::from_slice(&y[..rows], (rows, 1), &Device::Cpu).unwrap();
        let (plain, chunked) = (scalar(reward.mse(&xt, &yt).unwrap()), scalar(reward.mse_in_chunks(&xt, &yt).unwrap()));
        if rows <= 512 {
            assert_eq!(plain.to_bits(), chunked.to_bits(), "{rows} rows: one chunk is the plain mean");
        } else {
            assert!((plain - chunked).abs() <= 1e-6 * plain.abs(), "{rows} rows: {plain} vs {chunked}");
            // Autograd through the chunks: the same gradients twice over.
            let grads = |_: ()| {
                let g = reward.mse_in_chunks(&xt, &yt).unwrap().backward().unwrap();
                reward.vars().iter().map(|v| g.get(v).unwrap().flatten_all().unwrap().to_vec1::<f32>().unwrap()).collect::<Vec<_>>()
            };
            assert_eq!(grads(()), grads(()));
        }
    }
}
