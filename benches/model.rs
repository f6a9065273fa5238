//! Model speed (`make bench`): ensemble forward passes at the paper's Sparse Mountain Car and
//! HalfCheetah sizes and one training epoch on 5,000 transitions at HalfCheetah sizes, each as
//! achieved GFLOP/s next to a 1024³ f32 matmul measured in the same run. FLOPs count the
//! matmuls (2·m·n·k) only. Writes results/bench/model.json.

use candle_core::{Device, Tensor};
use mcts_cem::model::{train, Ensemble, EnsembleShape, ModelConfig, ReplayBuffer, Transition};
use mcts_cem::rng::{standard_normal, stream};
use std::time::Instant;

/// Median seconds of `runs` calls of `f` (after one warm-up call).
fn median_seconds(runs: usize, mut f: impl FnMut()) -> f64 {
    f();
    let mut times: Vec<f64> = (0..runs)
        .map(|_| {
            let t = Instant::now();
            f();
            t.elapsed().as_secs_f64()
        })
        .collect();
    times.sort_by(f64::total_cmp);
    times[times.len() / 2]
}

fn randn(n: usize, key: &str) -> Vec<f32> {
    let mut rng = stream(&["bench", key]);
    (0..n).map(|_| standard_normal(&mut rng) as f32).collect()
}

/// FLOPs of one ensemble forward on `n` inputs per member.
fn forward_flops(shape: &EnsembleShape, n: usize) -> f64 {
    let (i, h, o) = (shape.input as f64, shape.hidden as f64, shape.output as f64);
    2.0 * shape.members as f64 * n as f64 * (i * h + 2.0 * h * h + h * 2.0 * o)
}

fn main() {
    let device = Device::Cpu;
    let mut sections = Vec::new();

    let a = Tensor::from_vec(randn(1024 * 1024, "a"), (1024, 1024), &device).unwrap();
    let b = Tensor::from_vec(randn(1024 * 1024, "b"), (1024, 1024), &device).unwrap();
    let matmul = median_seconds(9, || {
        a.matmul(&b).unwrap();
    });
    let matmul_gflops = 2.0 * 1024f64.powi(3) / matmul / 1e9;
    println!("matmul 1024³: {:.2} ms, {matmul_gflops:.1} GFLOP/s", matmul * 1e3);

    for (name, members, n, hidden, s, a_dim) in
        [("forward, Sparse Mountain Car sizes", 25, 500, 200, 2, 1), ("forward, HalfCheetah sizes", 15, 700, 400, 19, 6)]
    {
        let shape = EnsembleShape { members, input: s + a_dim, output: s, hidden, min_logvar: -5.0, max_logvar: -1.0 };
        let ensemble = Ensemble::new(shape, &mut stream(&["bench-init", name])).unwrap();
        let x = Tensor::from_vec(randn(members * n * (s + a_dim), name), (members, n, s + a_dim), &device).unwrap();
        let seconds = median_seconds(15, || {
            ensemble.forward(&x).unwrap();
        });
        let gflops = forward_flops(&shape, n) / seconds / 1e9;
        println!("{name} (E={members}, N={n}, H={hidden}): {:.2} ms, {gflops:.1} GFLOP/s", seconds * 1e3);
        sections.push(serde_json::json!({"what": name, "members": members, "inputs_per_member": n, "hidden": hidden,
            "seconds": seconds, "gflop": forward_flops(&shape, n) / 1e9, "gflops_per_s": gflops}));
    }

    // One epoch: 5,000 HalfCheetah-sized transitions, E = 15, H = 400, batch 50 per member.
    let (s, a_dim, n) = (19, 6, 5000);
    let mut buffer = ReplayBuffer::default();
    let data = randn(n * (2 * s + a_dim + 1), "train");
    for row in data.chunks(2 * s + a_dim + 1) {
        let f = |x: &[f32]| x.iter().map(|&v| v as f64).collect::<Vec<f64>>();
        buffer.push(Transition { state: f(&row[..s]), action: f(&row[s..s + a_dim]), reward: row[2 * s + a_dim] as f64, next_state: f(&row[s + a_dim..2 * s + a_dim]) });
    }
    let config: ModelConfig = ModelConfig::from_table(toml::from_str("ensemble_size = 15\nhidden = 400\nepochs = 1\nbatch_size = 50").unwrap()).unwrap();
    let seconds = median_seconds(3, || {
        train(&buffer, &config, &mut stream(&["i"]), &mut stream(&["b"])).unwrap();
    });
    let shape = EnsembleShape { members: 15, input: s + a_dim, output: s, hidden: 400, min_logvar: -5.0, max_logvar: -1.0 };
    let steps = n / 50;
    // Forward + backward ≈ 3 × the forward's matmuls; the reward model (on all E·B pairs) too.
    let reward_flops = 2.0 * (15 * 50) as f64 * ((s + a_dim) as f64 * 400.0 + 400.0 * 400.0 + 400.0);
    let flops = 3.0 * steps as f64 * (forward_flops(&shape, 50) + reward_flops);
    let gflops = flops / seconds / 1e9;
    println!("training epoch, 5,000 transitions, HalfCheetah sizes: {seconds:.2} s, {gflops:.1} GFLOP/s");
    sections.push(serde_json::json!({"what": "training epoch, 5000 transitions, E=15, H=400, batch 50", "seconds": seconds,
        "gflop": flops / 1e9, "gflops_per_s": gflops}));

    let report = serde_json::json!({
        "matmul_1024_gflops_per_s": matmul_gflops,
        "threads": rayon::current_num_threads(),
        "cpu_features": mcts_cem::experiment::cpu_features(),
        "sections": sections,
    });
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("results/bench");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("model.json"), serde_json::to_string_pretty(&report).unwrap() + "\n").unwrap();
    println!("wrote {}", dir.join("model.json").display());
}
