//! Model speed (`make bench`): the ensemble forward at the paper's Sparse Mountain Car and
//! HalfCheetah sizes, through candle (the reference) and through the planners' path
//! (`model::inference`), and one training epoch on 5,000 transitions at each configuration's
//! sizes, each as sustained GFLOP/s next to the best f32 matmul of the same run. FLOPs count
//! the matmuls (2·m·n·k) only; the machine's physical f32 peak from an FMA-throughput loop beside
//! them. Writes results/bench/model.json: one row per kernel × config.

mod common;

use candle_core::{Device, Tensor};
use common::{fma_peak_gflops, median_seconds, peak_gflops, randn, write_rows};
use mcts_cem::experiment::{epoch_flops, flops_per_eval};
use mcts_cem::model::{train, Ensemble, EnsembleShape, LearnedModel, ModelConfig, Parameters, ReplayBuffer, Transition};
use mcts_cem::plan::Dynamics;
use mcts_cem::rng::stream;

/// (config, state, action, members, hidden, inputs per member in a planner's step)
const SIZES: &[(&str, usize, usize, usize, usize, usize)] =
    &[("pendulum", 3, 1, 10, 64, 500), ("sparse-mountain-car", 2, 1, 25, 200, 500), ("halfcheetah", 19, 6, 15, 400, 700)];

fn buffer(n: usize, s: usize, a: usize, key: &str) -> ReplayBuffer {
    let mut buffer = ReplayBuffer::default();
    let data = randn(n * (2 * s + a + 1), key);
    let f = |x: &[f32]| x.iter().map(|&v| v as f64).collect::<Vec<f64>>();
    for row in data.chunks(2 * s + a + 1) {
        buffer.push(Transition { state: f(&row[..s]), action: f(&row[s..s + a]), reward: row[2 * s + a] as f64, next_state: f(&row[s + a..2 * s + a]) });
    }
    buffer
}

fn model_config(members: usize, hidden: usize, epochs: usize) -> ModelConfig {
    ModelConfig::from_table(toml::from_str(&format!("ensemble_size = {members}\nhidden = {hidden}\nepochs = {epochs}\nbatch_size = 50")).unwrap()).unwrap()
}

fn main() {
    let peak = peak_gflops();
    println!("best f32 matmul 1024³: {peak:.1} GFLOP/s");
    let mut rows = vec![serde_json::json!({"kernel": "matmul 1024³", "config": "-", "seconds": 2.0 * 1024f64.powi(3) / peak / 1e9,
        "flops": 2.0 * 1024f64.powi(3), "gflops_sustained": peak, "peak_gflops": peak, "fraction_of_peak": 1.0})];
    if let Some((physical, vectors)) = fma_peak_gflops(rayon::current_num_threads()) {
        println!("FMA-throughput loop ({vectors}): {physical:.1} GFLOP/s");
        rows.push(serde_json::json!({"kernel": "fma loop", "config": "-", "vectors": vectors, "gflops_sustained": physical,
            "peak_gflops": peak, "fraction_of_peak": physical / peak}));
    }
    let mut row = |kernel: &str, config: &str, seconds: f64, flops: f64| {
        let gflops = flops / seconds / 1e9;
        println!("{kernel:<36} {config:<20} {:>10.2} ms {gflops:>7.1} GFLOP/s {:>5.1}% of peak", seconds * 1e3, 100.0 * gflops / peak);
        rows.push(serde_json::json!({"kernel": kernel, "config": config, "seconds": seconds, "flops": flops,
            "gflops_sustained": gflops, "peak_gflops": peak, "fraction_of_peak": gflops / peak}));
    };

    for &(config, s, a, members, hidden, n) in SIZES {
        let ensemble_flops = |n: usize| (members * n) as f64 * flops_per_eval(s, a, hidden, false);
        if config != "pendulum" {
            let shape = EnsembleShape { members, input: s + a, output: s, hidden, min_logvar: -5.0, max_logvar: -1.0 };
            let ensemble = Ensemble::from_parameters(&Parameters::init(shape, false, &mut stream(&["bench-init", config])), &Device::Cpu).unwrap();
            let x = Tensor::from_vec(randn(members * n * (s + a), config), (members, n, s + a), &Device::Cpu).unwrap();
            let seconds = median_seconds(15, || {
                ensemble.forward(&x).unwrap();
            });
            row("ensemble forward (candle reference)", config, seconds, ensemble_flops(n));
        }
        // The planners' step: a trained model's `Inference::step` on N particles per member.
        let (model, _): (LearnedModel, _) =
            train(&buffer(200, s, a, config), &model_config(members, hidden, 1), &mut stream(&["i"]), &mut stream(&["b"])).unwrap();
        let (states, actions) = (randn(members * n * s, "states"), randn(n * a, "actions"));
        let seconds = median_seconds(15, || {
            model.step(&states, &actions, n).unwrap();
        });
        row("ensemble step (planners' path)", config, seconds, ensemble_flops(n));
        let seconds = median_seconds(15, || {
            model.reward(&states, &actions, &states, n).unwrap();
        });
        let reward_flops = (members * n) as f64 * (flops_per_eval(s, a, hidden, true) - flops_per_eval(s, a, hidden, false));
        row("reward model (planners' path)", config, seconds, reward_flops);

        // One epoch on 5,000 transitions, batch 50 per member.
        let data = buffer(5000, s, a, &format!("train-{config}"));
        let cfg = model_config(members, hidden, 1);
        let seconds = median_seconds(3, || {
            train(&data, &cfg, &mut stream(&["i"]), &mut stream(&["b"])).unwrap();
        });
        row("training epoch", config, seconds, epoch_flops(5000, s, a, &cfg));
    }
    write_rows("model", rows);
}
