#![allow(dead_code)] // each benchmark uses part of this module
//! What the benchmarks share: timing, the machine's best f32 matmul rate, peak resident memory,
//! and writing `results/bench/<name>.json`.

use std::time::Instant;

mod fma_peak;
#[allow(unused_imports)] // the model bench uses it, the others do not
pub use fma_peak::fma_peak_gflops;

use mcts_cem::model::{matmul, Operand};
use mcts_cem::rng::{standard_normal, stream};

/// Median seconds of `runs` calls of `f` (after one warm-up call).
pub fn median_seconds(runs: usize, mut f: impl FnMut()) -> f64 {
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

pub fn randn(n: usize, key: &str) -> Vec<f32> {
    let mut rng = stream(&["bench", key]);
    (0..n).map(|_| standard_normal(&mut rng) as f32).collect()
}

/// The best of 7 f32 1024³ matmuls (the gemm kernel candle and the planners call, on every
/// thread of the pool), GFLOP/s: the peak the other figures are a fraction of.
pub fn peak_gflops() -> f64 {
    println!(
        "matmul summation order: {} (gemm's widest kernels for the CPU: {})",
        mcts_cem::experiment::kernels(),
        mcts_cem::experiment::cpu_features().join(", ")
    );
    let n = 1024;
    let (a, b) = (randn(n * n, "peak-a"), randn(n * n, "peak-b"));
    let mut c = vec![0f32; n * n];
    let threads = rayon::current_num_threads();
    let mut best = f64::INFINITY;
    for _ in 0..7 {
        let t = Instant::now();
        matmul(&mut c, n, n, n, Operand::plain(&a), Operand::plain(&b), false, threads);
        best = best.min(t.elapsed().as_secs_f64());
    }
    2.0 * (n as f64).powi(3) / best / 1e9
}

/// Reset the process's peak resident memory (Linux: `clear_refs` 5), so that
/// [`peak_rss_bytes`] measures what comes after.
pub fn reset_peak_rss() {
    let _ = std::fs::write("/proc/self/clear_refs", "5");
}

/// Peak resident memory since the last reset (`VmHWM`), bytes; `None` off Linux.
pub fn peak_rss_bytes() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024)
}

/// Write `rows` (a JSON array) to results/bench/`name`.json, each with the CPU's features and
/// the threads of the pool.
pub fn write_rows(name: &str, mut rows: Vec<serde_json::Value>) {
    // Every row says on which CPU and how many threads it ran, so the report never names the
    // machine that renders it instead of the one that measured.
    for row in &mut rows {
        row["cpu_features"] = serde_json::json!(mcts_cem::experiment::cpu_features());
        row["threads"] = serde_json::json!(rayon::current_num_threads());
    }
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("results/bench");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(format!("{name}.json"));
    std::fs::write(&path, serde_json::to_string_pretty(&serde_json::Value::Array(rows)).unwrap() + "\n").unwrap();
    println!("wrote {}", path.display());
}
