//! Planning speed (`make bench`): seconds per decision of each planner at the Pendulum, Sparse
//! Mountain Car and HalfCheetah configurations of docs/design.md §2 (the tree at its defaults), with
//! the FLOPs of the ensemble and reward-model matmuls on every member evaluation, as a fraction
//! of the best f32 matmul of the same run, and the peak resident memory of each decision.
//! MCTS-CEM is timed in its two parts: the root CEM fit and the tree search on top; both trees
//! also with batched leaf evaluation (`leaf_batch = 10`, off by default).
//! Writes results/bench/plan.json: one row per planner × config (all configs only).

mod common;

use common::{peak_gflops, peak_rss_bytes, randn, reset_peak_rss, write_rows};
use mcts_cem::experiment::flops_per_eval;
use mcts_cem::model::{train, ModelConfig, ReplayBuffer, Transition};
use mcts_cem::plan::{cem_fit, search, DecisionStreams, Dynamics, Marginals, MctsCemConfig, PlannerConfig, SearchSpec, Uniform};
use mcts_cem::rng::stream;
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
    Setting {
        name: "sparse-mountain-car",
        state: 2,
        action: 1,
        members: 25,
        hidden: 200,
        cem: "horizon = 30\niterations = 5\ncandidates = 500\ntop_k = 50\nlambda = 1.0",
    },
    Setting {
        name: "halfcheetah",
        state: 19,
        action: 6,
        members: 15,
        hidden: 400,
        cem: "horizon = 15\niterations = 7\ncandidates = 700\ntop_k = 70\nlambda = 0.01\nuse_mean = true",
    },
];

/// Simulations per model call in the batched rows.
const LEAF_BATCH: usize = 10;

/// Seconds and result of `f`.
fn timed<T>(f: impl FnOnce() -> T) -> (f64, T) {
    let t = Instant::now();
    let out = f();
    (t.elapsed().as_secs_f64(), out)
}

fn main() {
    let peak = peak_gflops();
    println!("best f32 matmul 1024³: {peak:.1} GFLOP/s");
    let mut rows = Vec::new();
    // `BENCH_CONFIGS=pendulum,halfcheetah` benches only those (for profiling); then no JSON.
    let only = std::env::var("BENCH_CONFIGS").ok();
    for s in SETTINGS.iter().filter(|s| only.as_ref().is_none_or(|o| o.split(',').any(|c| c == s.name))) {
        // A model of the configuration's sizes, trained for one epoch on random transitions.
        let mut buffer = ReplayBuffer::default();
        let data = randn(200 * (2 * s.state + s.action + 1), s.name);
        let f = |x: &[f32]| x.iter().map(|&v| v as f64).collect::<Vec<f64>>();
        for r in data.chunks(2 * s.state + s.action + 1) {
            let (st, ac) = (f(&r[..s.state]), f(&r[s.state..s.state + s.action]));
            buffer.push(Transition {
                state: st,
                action: ac,
                reward: r[2 * s.state + s.action] as f64,
                next_state: f(&r[s.state + s.action..2 * s.state + s.action]),
            });
        }
        let model_config =
            ModelConfig::from_table(toml::from_str(&format!("ensemble_size = {}\nhidden = {}\nepochs = 1", s.members, s.hidden)).unwrap()).unwrap();
        let (model, _) = train(&buffer, &model_config, &mut stream(&["i"]), &mut stream(&["b"])).unwrap();
        let model: &dyn Dynamics = &model;
        let per_eval = flops_per_eval(s.state, s.action, s.hidden, true);
        let obs = vec![0.1; s.state];
        let bounds = mcts_cem::env::ActionBounds { low: vec![-1.0; s.action], high: vec![1.0; s.action] };
        let cem_table: toml::Table = toml::from_str(s.cem).unwrap();
        let horizon = cem_table["horizon"].as_integer().unwrap() as usize;
        let config = PlannerConfig::from_table("mcts-cem", toml::from_str(&format!("[cem]\n{}", s.cem)).unwrap()).unwrap();
        let mcts_cem: MctsCemConfig = config.get::<MctsCemConfig>().unwrap().clone();
        let simulations = mcts_cem.tree.simulations as f64;

        let mut row = |planner: &str, parts: &[(&str, f64, u64)], rss: Option<u64>| {
            let seconds: f64 = parts.iter().map(|p| p.1).sum();
            let evals: u64 = parts.iter().map(|p| p.2).sum();
            let flops = evals as f64 * per_eval;
            let gflops = flops / seconds / 1e9;
            let tree = parts.iter().find(|p| p.0 == "tree");
            let sims = tree.map(|t| simulations / t.1);
            println!(
                "{:<20} {planner:<12} {seconds:>8.3} s/decision {:>9.2} GFLOP {gflops:>6.1} GFLOP/s {:>5.1}% of peak{}  peak RSS {:.0} MiB",
                s.name,
                flops / 1e9,
                100.0 * gflops / peak,
                sims.map(|v| format!(", tree {:.3} s = {v:.0} simulations/s", tree.unwrap().1)).unwrap_or_default(),
                rss.unwrap_or(0) as f64 / (1 << 20) as f64
            );
            let mut json = serde_json::json!({"planner": planner, "config": s.name, "seconds_per_decision": seconds,
                "flops_per_decision": flops, "gflops_sustained": gflops, "peak_gflops": peak, "fraction_of_peak": gflops / peak,
                "simulations_per_second": sims, "peak_rss_bytes": rss, "model_evals": evals});
            for (part, secs, evals) in parts {
                json[format!("{part}_seconds")] = serde_json::json!(secs);
                json[format!("{part}_model_evals")] = serde_json::json!(evals);
            }
            rows.push(json);
        };

        let cem = mcts_cem.cem.clone();
        reset_peak_rss();
        let (secs, fit) = timed(|| cem_fit(&cem, model, &obs, &bounds, &mut DecisionStreams::new(&["bench-plan", s.name, "cem"])).unwrap());
        row("cem", &[("cem", secs, fit.model_evals)], peak_rss_bytes());

        reset_peak_rss();
        let uniform = Uniform(bounds.clone());
        let (secs, result) = timed(|| {
            search(
                &SearchSpec { config: &mcts_cem.tree, horizon, model, source: &uniform, tree_info_gain: None, rollout_info_gain: None },
                &obs,
                s.action,
                &mut DecisionStreams::new(&["bench-plan", s.name, "mcts-random"]),
            )
            .unwrap()
        });
        row("mcts-random", &[("tree", secs, result.model_evals)], peak_rss_bytes());

        // MCTS-CEM exactly as its planner runs it, the two parts timed apart.
        reset_peak_rss();
        let rng = &mut DecisionStreams::new(&["bench-plan", s.name, "mcts-cem"]);
        let (cem_secs, root) = timed(|| cem_fit(&cem, model, &obs, &bounds, rng).unwrap());
        let source = Marginals { gaussian: root.gaussian.clone(), clip: cem.action_clip, bounds: bounds.clone() };
        let (tree_secs, result) = timed(|| {
            search(&SearchSpec { config: &mcts_cem.tree, horizon, model, source: &source, tree_info_gain: None, rollout_info_gain: None }, &obs, s.action, rng)
                .unwrap()
        });
        row("mcts-cem", &[("cem", cem_secs, root.model_evals), ("tree", tree_secs, result.model_evals)], peak_rss_bytes());

        // Batched leaf evaluation (`leaf_batch`, off by default): the trees on their own.
        let batched = mcts_cem::plan::TreeConfig { leaf_batch: LEAF_BATCH, ..mcts_cem::plan::TreeConfig::default() };
        reset_peak_rss();
        let (secs, result) = timed(|| {
            search(
                &SearchSpec { config: &batched, horizon, model, source: &uniform, tree_info_gain: None, rollout_info_gain: None },
                &obs,
                s.action,
                &mut DecisionStreams::new(&["bench-plan", s.name, "mcts-random"]),
            )
            .unwrap()
        });
        row(&format!("mcts-random, leaf_batch {LEAF_BATCH}"), &[("tree", secs, result.model_evals)], peak_rss_bytes());
        reset_peak_rss();
        let (secs, result) = timed(|| {
            search(&SearchSpec { config: &batched, horizon, model, source: &source, tree_info_gain: None, rollout_info_gain: None }, &obs, s.action, rng)
                .unwrap()
        });
        row(&format!("mcts-cem tree, leaf_batch {LEAF_BATCH}"), &[("tree", secs, result.model_evals)], peak_rss_bytes());
    }
    if only.is_none() {
        write_rows("plan", rows);
    }
}
