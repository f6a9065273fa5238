//! Per-step cost of each environment (`make bench`): raw `Env::step` calls with uniform random
//! actions, resetting at the episode's end; the median of 7 runs. Writes results/bench/envs.json.

use mcts_cem::env::EnvConfig;
use mcts_cem::rng::stream;
use std::time::Instant;

fn main() {
    let out_dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("results/bench");
    std::fs::create_dir_all(&out_dir).unwrap();
    let mut rows = Vec::new();
    println!("{:<22} {:>10} {:>12}", "env", "steps/run", "µs per step");
    for name in EnvConfig::names() {
        let config = EnvConfig::from_table(name, toml::Table::new()).unwrap();
        let mut env = config.build();
        let bounds = env.action_bounds().clone();
        let mut rng = stream(&["bench", name]);
        let steps = if name.starts_with("halfcheetah") { 20_000 } else { 2_000_000 };
        let actions: Vec<Vec<f64>> = (0..1024).map(|_| bounds.sample(&mut rng)).collect();
        let mut runs = Vec::new();
        let mut checksum = 0.0;
        for _ in 0..7 {
            env.reset(&mut rng);
            let mut t = 0;
            let started = Instant::now();
            for i in 0..steps {
                let step = env.step(&actions[i % actions.len()]);
                checksum += step.reward;
                t += 1;
                if step.terminated || t == config.episode_steps() {
                    env.reset(&mut rng);
                    t = 0;
                }
            }
            runs.push(started.elapsed().as_secs_f64() * 1e6 / steps as f64);
        }
        runs.sort_by(f64::total_cmp);
        let median = runs[runs.len() / 2];
        println!("{name:<22} {steps:>10} {median:>12.3}");
        rows.push(serde_json::json!({
            "env": name, "steps_per_run": steps, "runs": runs.len(),
            "median_us_per_step": median, "min_us_per_step": runs[0], "max_us_per_step": runs[runs.len() - 1],
            "reward_checksum": checksum,
        }));
    }
    let report = serde_json::json!({
        "what": "raw Env::step cost with uniform random actions, episode resets included in the loop",
        "cpu_features": mcts_cem::experiment::cpu_features(),
        "envs": rows,
    });
    let path = out_dir.join("envs.json");
    std::fs::write(&path, serde_json::to_string_pretty(&report).unwrap() + "\n").unwrap();
    println!("wrote {}", path.display());
}
