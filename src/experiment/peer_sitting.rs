//! The same-sitting comparison with rl-inference (Tschantz et al. 2020) in `report/bench.md`,
//! from `results/bench/sitting/` as `contrib/peer/sitting.sh` writes it: this build's benchmarks
//! and the peer's timing script run interleaved on one machine (ours, theirs, ours, theirs), so
//! that each leg pair gives a speed-up free of the machine's drift between sittings.

use serde_json::Value;
use std::fmt::Write as _;
use std::path::Path;

use super::bench_report::{read, text};

/// The speed-up the comparison is held to: this build ≥ 1.5× faster than the peer.
const TARGET_SPEEDUP: f64 = 1.5;

fn rows(value: &Option<Value>) -> &[Value] {
    value.as_ref().and_then(Value::as_array).map_or(&[], Vec::as_slice)
}

/// One leg pair: this build's plan and model rows and the peer's rows.
struct Pair {
    plan: Option<Value>,
    model: Option<Value>,
    peer: Option<Value>,
}

impl Pair {
    fn load(dir: &Path, leg: usize) -> Self {
        let file = |name: String| read(&dir.join(name));
        Pair { plan: file(format!("ours-{leg}-plan.json")), model: file(format!("ours-{leg}-model.json")), peer: file(format!("peer-{leg}.json")) }
    }

    /// Seconds of this build's CEM decision at `config`.
    fn our_decision(&self, config: &str) -> Option<f64> {
        let row = rows(&self.plan).iter().find(|r| text(r, "config") == config && text(r, "planner") == "cem")?;
        row.get("seconds_per_decision")?.as_f64()
    }

    /// Seconds of this build's training epoch at `config`'s sizes.
    fn our_epoch(&self, config: &str) -> Option<f64> {
        let row = rows(&self.model).iter().find(|r| text(r, "config") == config && text(r, "kernel") == "training epoch")?;
        row.get("seconds")?.as_f64()
    }

    /// GFLOP/s of the model bench's row `kernel` (the FMA loop, the best matmul): the machine's
    /// speed during the leg.
    fn control(&self, kernel: &str) -> Option<f64> {
        rows(&self.model).iter().find(|r| text(r, "kernel") == kernel)?.get("gflops_sustained")?.as_f64()
    }

    /// The peer's median seconds `key` (`median_s`: a planning call; `train_epoch_s_median`: an
    /// epoch) at its configuration `config`.
    fn peer(&self, config: &str, key: &str) -> Option<f64> {
        rows(&self.peer).iter().find(|r| text(r, "config") == config)?.get(key)?.as_f64()
    }
}

/// Append the "Same sitting with rl-inference" section when `dir` holds a sitting.
pub(super) fn sitting(md: &mut String, dir: &Path) -> anyhow::Result<()> {
    let pairs: Vec<Pair> = (1..).map(|leg| Pair::load(dir, leg)).take_while(|p| p.plan.is_some() && p.peer.is_some()).collect();
    if pairs.is_empty() {
        return Ok(());
    }
    let legs = std::fs::read_to_string(dir.join("legs.csv")).unwrap_or_default();
    let busy: Vec<String> = legs.lines().skip(1).filter_map(|l| l.split(',').nth(2).map(str::to_string)).collect();
    let started = legs.lines().nth(1).and_then(|l| l.split(',').nth(1)).unwrap_or("?");
    let torch = std::fs::read_to_string(dir.join("peer-torch.txt")).unwrap_or_default();
    let torch_version = torch.lines().next().unwrap_or("torch ?");
    let blas = torch.lines().find_map(|l| l.split_once("BLAS_INFO=").map(|(_, rest)| rest.split(',').next().unwrap_or(rest).trim())).unwrap_or("?");
    let features = rows(&pairs[0].plan)
        .first()
        .and_then(|r| r.get("cpu_features"))
        .and_then(Value::as_array)
        .map_or("?".to_string(), |f| f.iter().filter_map(Value::as_str).collect::<Vec<_>>().join(", "));

    writeln!(md, "\n## Same sitting with rl-inference\n")?;
    writeln!(
        md,
        "`contrib/peer/sitting.sh` on one machine (features: {features}), started {started}: this build's `make bench` and \
         rl-inference's planning call and training epoch (PyTorch, {torch_version}, BLAS {blas}, 2 threads; the peer built as its \
         `scripts/train.py` builds it, random weights) interleaved — ours, theirs, ours, theirs; background runs stopped, \
         the machine's busy cores before each leg: {}. Seconds per call (leg pair 1 / 2 / …); the speed-up is the peer's time over \
         ours within each pair of legs. The peer's figure is the median of its timed calls, ours one decision (the training \
         epoch a median of three). The machine's own speed in each of our legs, as a control: the FMA-throughput loop at {} \
         GFLOP/s, the best matmul at {} GFLOP/s; the tables above are from {}.\n",
        busy.join(", "),
        pairs.iter().map(|p| p.control("fma loop").map_or("–".into(), |g| format!("{g:.1}"))).collect::<Vec<_>>().join(" / "),
        pairs.iter().map(|p| p.control("matmul 1024³").map_or("–".into(), |g| format!("{g:.1}"))).collect::<Vec<_>>().join(" / "),
        std::fs::read_to_string(dir.join("tables-from.txt"))
            .ok()
            .and_then(|t| t
                .trim()
                .strip_prefix("bench tables from ")
                .map(|leg| format!("leg {leg}, the one with the highest matmul rate (the machine least disturbed)")))
            .unwrap_or_else(|| "the last `make bench`".to_string()),
    )?;
    writeln!(md, "| what | configuration | rl-inference | this build | speed-up | ≥ {TARGET_SPEEDUP}× |")?;
    writeln!(md, "|---|---|---:|---:|---:|---|")?;
    let measures: [(&str, &str, &str, &str); 4] = [
        ("CEM decision", "sparse-mountain-car", "mountain_car", "median_s"),
        ("CEM decision", "halfcheetah", "half_cheetah_run", "median_s"),
        ("training epoch, 5,000 transitions", "sparse-mountain-car", "mountain_car", "train_epoch_s_median"),
        ("training epoch, 5,000 transitions", "halfcheetah", "half_cheetah_run", "train_epoch_s_median"),
    ];
    for (what, config, peer_config, key) in measures {
        let ours: Vec<Option<f64>> = pairs.iter().map(|p| if key == "median_s" { p.our_decision(config) } else { p.our_epoch(config) }).collect();
        let theirs: Vec<Option<f64>> = pairs.iter().map(|p| p.peer(peer_config, key)).collect();
        let speedups: Vec<Option<f64>> = ours.iter().zip(&theirs).map(|(o, t)| Some(t.as_ref()? / o.as_ref()?)).collect();
        let join = |v: &[Option<f64>], digits: usize, suffix: &str| {
            v.iter().map(|x| x.map_or("–".to_string(), |x| format!("{x:.digits$}{suffix}"))).collect::<Vec<_>>().join(" / ")
        };
        let met = speedups.iter().all(|s| s.is_some_and(|s| s >= TARGET_SPEEDUP));
        writeln!(
            md,
            "| {what} | {config} | {} | {} | {} | {} |",
            join(&theirs, 2, ""),
            join(&ours, 2, ""),
            join(&speedups, 2, "×"),
            if met { "yes" } else { "no" }
        )?;
    }
    Ok(())
}
