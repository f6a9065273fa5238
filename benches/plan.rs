//! Planning speed (`make bench`): seconds per decision of each planner at the Pendulum, Sparse
//! Mountain Car and HalfCheetah configurations of DESIGN.md §2 (MCTS at its defaults), with the
//! FLOPs of the ensemble and reward-model matmuls on every particle and the fraction of a 1024³
//! matmul's rate measured in the same run. Writes results/bench/plan.json.

use candle_core::{Device, Tensor};
use mcts_cem::model::{train, ModelConfig, ReplayBuffer, Transition};
use mcts_cem::plan::{Dynamics, PlannerConfig};
use mcts_cem::rng::{standard_normal, stream};
use std::time::Instant;

struct Setting {
    name: &'static str,
    state: usize,
    action: usize,
    members: usize,
    hidden: usize,
    cem: &'static str,
}

const SETTINGS: &[Setting] = &[
    Setting { name: "pendulum", state: 3, action: 1, members: 10, hidden: 64, cem: "horizon = 5\niterations = 5\ncandidates = 500\ntop_k = 50\nlambda = 1.0" },
    Setting { name: "sparse-mountain-car", state: 2, action: 1, members: 25, hidden: 200, cem: "horizon = 30\niterations = 5\ncandidates = 500\ntop_k = 50\nlambda = 1.0" },
    Setting { name: "halfcheetah", state: 19, action: 6, members: 15, hidden: 400, cem: "horizon = 15\niterations = 7\ncandidates = 700\ntop_k = 70\nlambda = 0.01\nuse_mean = true" },
];

fn main() {
    let device = Device::Cpu;
    let mut rng = stream(&["bench-plan"]);
    let mut randn = |n: usize| -> Vec<f32> { (0..n).map(|_| standard_normal(&mut rng) as f32).collect() };
    let a = Tensor::from_vec(randn(1 << 20), (1024, 1024), &device).unwrap();
    let b = Tensor::from_vec(randn(1 << 20), (1024, 1024), &device).unwrap();
    a.matmul(&b).unwrap();
    let t = Instant::now();
    for _ in 0..5 {
        a.matmul(&b).unwrap();
    }
    let peak = 5.0 * 2.0 * 1024f64.powi(3) / t.elapsed().as_secs_f64() / 1e9;
    println!("matmul 1024³: {peak:.1} GFLOP/s");

    let mut rows = Vec::new();
    for s in SETTINGS {
        // A model of the configuration's sizes, trained for one epoch on random transitions.
        let mut buffer = ReplayBuffer::default();
        let mut data_rng = stream(&["bench-plan-data", s.name]);
        let mut draw = |n: usize| -> Vec<f64> { (0..n).map(|_| standard_normal(&mut data_rng)).collect() };
        for _ in 0..200 {
            buffer.push(Transition { state: draw(s.state), action: draw(s.action), reward: draw(1)[0], next_state: draw(s.state) });
        }
        let model_config = ModelConfig::from_table(toml::from_str(&format!("ensemble_size = {}\nhidden = {}\nepochs = 1", s.members, s.hidden)).unwrap()).unwrap();
        let (model, _) = train(&buffer, &model_config, &mut stream(&["i"]), &mut stream(&["b"])).unwrap();
        let (i, h, o) = ((s.state + s.action) as f64, s.hidden as f64, s.state as f64);
        let flops_per_eval = 2.0 * (i * h + 2.0 * h * h + h * 2.0 * o) + 2.0 * (i * h + h * h + h);
        let planners = [
            ("cem", format!("kind = \"cem\"\n{}", s.cem)),
            ("mcts-random", format!("kind = \"mcts-random\"\nhorizon = {}", s.cem.lines().next().unwrap().trim_start_matches("horizon = "))),
            ("mcts-cem", format!("kind = \"mcts-cem\"\n[cem]\n{}", s.cem)),
        ];
        for (kind, text) in planners {
            let mut table: toml::Table = toml::from_str(&text).unwrap();
            let kind_name = table.remove("kind").unwrap();
            let config = PlannerConfig::from_table(kind_name.as_str().unwrap(), table).unwrap();
            let bounds = mcts_cem::env::ActionBounds { low: vec![-1.0; s.action], high: vec![1.0; s.action] };
            let mut planner = config.build(&bounds);
            let obs = vec![0.1; s.state];
            let mut plan_rng = stream(&["bench-plan-decide", s.name, kind]);
            let t = Instant::now();
            let decision = planner.plan(&obs, Some(&model as &dyn Dynamics), &mut plan_rng).unwrap();
            let seconds = t.elapsed().as_secs_f64();
            let gflop = decision.stats.model_evals as f64 * flops_per_eval / 1e9;
            let rate = gflop / seconds;
            println!(
                "{:<20} {:<12} {:>9.3} s/decision  {:>9.2} GFLOP  {:>6.1} GFLOP/s  {:>5.1}% of the matmul rate  ({} member evaluations)",
                s.name, kind, seconds, gflop, rate, 100.0 * rate / peak, decision.stats.model_evals
            );
            rows.push(serde_json::json!({"config": s.name, "planner": kind, "seconds_per_decision": seconds, "gflop": gflop,
                "gflops_per_s": rate, "fraction_of_matmul_rate": rate / peak, "model_evals": decision.stats.model_evals,
                "tree_nodes": decision.stats.tree_nodes}));
        }
    }
    let report = serde_json::json!({"matmul_1024_gflops_per_s": peak, "cpu_features": mcts_cem::experiment::cpu_features(),
        "note": "one decision each (after a model is built); FLOPs count the ensemble and reward-model matmuls of every member evaluation",
        "decisions": rows});
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("results/bench");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("plan.json"), serde_json::to_string_pretty(&report).unwrap() + "\n").unwrap();
    println!("wrote {}", dir.join("plan.json").display());
}
