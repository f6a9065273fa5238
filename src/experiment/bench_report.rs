//! `report/bench.md` from the benchmark figures in `results/bench/` (`make bench` writes both):
//! planning and model kernels before and after the speed work, the targets next to
//! what this machine reached, and each paper manifest's projected wall time, checked against
//! the measured time of the trials already in `results/`.

use anyhow::Context;
use serde_json::Value;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use super::estimate::{human, project, trial_seconds, wall_seconds};
use super::{Manifest, Rates, TrialPaths};

/// A JSON file of `results/bench/`, if it is there and parses.
pub(super) fn read(path: &Path) -> Option<Value> {
    serde_json::from_str(&std::fs::read_to_string(path).ok()?).ok()
}

fn num(row: &Value, key: &str) -> Option<f64> {
    row.get(key).and_then(Value::as_f64)
}

/// A row's string field, empty when absent.
pub(super) fn text<'a>(row: &'a Value, key: &str) -> &'a str {
    row.get(key).and_then(Value::as_str).unwrap_or("")
}

fn cell(value: Option<f64>, format: impl Fn(f64) -> String) -> String {
    value.map_or("–".to_string(), format)
}

/// The "before" plan row (the first bench run of the speed work, older schema) for a config
/// and planner.
fn before_decision(before: &Option<Value>, config: &str, planner: &str) -> Option<Value> {
    let rows = before.as_ref()?.get("decisions")?.as_array()?;
    rows.iter().find(|r| text(r, "config") == config && text(r, "planner") == planner).cloned()
}

/// The "before" model row whose description contains `what`.
fn before_kernel(before: &Option<Value>, what: &str) -> Option<Value> {
    let rows = before.as_ref()?.get("sections")?.as_array()?;
    rows.iter().find(|r| text(r, "what").contains(what)).cloned()
}

/// Measured and projected seconds of the complete trials of `manifest` in `results`:
/// (trials, measured Σ episode seconds, projected Σ at the threads they ran with).
fn measured_vs_projected(manifest: &Manifest, results: &Path, rates: &Rates) -> Option<(usize, f64, f64)> {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let (mut n, mut measured, mut projected) = (0, 0.0, 0.0);
    for trial in manifest.trials().ok()? {
        let paths = TrialPaths::new(results, &trial);
        let Ok(timing) = std::fs::read_to_string(&paths.timing) else { continue };
        let provenance = read(&paths.provenance)?;
        if text(&provenance, "status") != "complete" {
            continue;
        }
        let threads = provenance.get("threads").and_then(Value::as_u64).unwrap_or(1) as usize;
        let seconds: f64 = timing.lines().skip(1).filter_map(|l| l.split(',').nth(1)?.parse::<f64>().ok()).sum();
        let env = trial.env.build();
        let each = trial_seconds(&trial, 0, env.observation_size(), env.action_bounds().dim(), rates).ok()?;
        n += 1;
        measured += seconds;
        projected += each * threads.clamp(1, cores) as f64;
    }
    (n > 0).then_some((n, measured, projected))
}

/// Write `out` (report/bench.md) from `bench` (results/bench), projecting `manifests` against
/// `results` with `threads` trials at once.
pub fn bench_report(bench: &Path, results: &Path, manifests: &[PathBuf], threads: usize, out: &Path) -> anyhow::Result<PathBuf> {
    let plan = read(&bench.join("plan.json")).with_context(|| format!("{}: run `make bench` first", bench.join("plan.json").display()))?;
    let model = read(&bench.join("model.json")).with_context(|| format!("{}: run `make bench` first", bench.join("model.json").display()))?;
    let (plan_before, model_before) = (read(&bench.join("plan-before.json")), read(&bench.join("model-before.json")));
    let rows = plan.as_array().context("plan.json: expected an array of rows")?;
    let kernels = model.as_array().context("model.json: expected an array of rows")?;
    let peak = rows.iter().filter_map(|r| num(r, "peak_gflops")).fold(0.0, f64::max);
    let physical = kernels.iter().find(|k| text(k, "kernel") == "fma loop");
    let pct = |x: f64| format!("{:.0}%", 100.0 * x);
    // The machine that measured (its rows say; older rows did not, then the one rendering).
    let features = rows
        .first()
        .and_then(|r| r.get("cpu_features"))
        .and_then(Value::as_array)
        .map_or_else(|| crate::experiment::cpu_features().join(", "), |f| f.iter().filter_map(Value::as_str).collect::<Vec<_>>().join(", "));

    let mut md = String::new();
    writeln!(md, "# Benchmarks\n")?;
    writeln!(
        md,
        "Written by `make bench` from `results/bench/*.json`, measured on a machine with {} threads and the features {features}. \
         Peak: the best f32 1024³ matmul of the same run, **{peak:.1} GFLOP/s** (the gemm kernel candle and the planners call){}. \
         FLOPs count the matmuls of the ensemble and the reward model on every member evaluation. \
         \"Before\": the first bench run of the speed work (`results/bench/*-before.json`, candle forward and autograd). \
         Figures are single runs on a shared machine: ±10–20%.\n",
        rows.first().and_then(|r| r.get("threads")).and_then(Value::as_u64).unwrap_or(std::thread::available_parallelism().map_or(1, |n| n.get()) as u64),
        physical.and_then(|k| num(k, "gflops_sustained")).map_or(String::new(), |g| format!(
            "; the machine's physical f32 peak, from an FMA-throughput loop on every thread ({} vectors), **{g:.1} GFLOP/s**",
            text(physical.unwrap(), "vectors")
        )),
    )?;

    writeln!(md, "## Planning: one decision\n")?;
    writeln!(md, "| config | planner | s/decision before | s/decision | GFLOP/decision | GFLOP/s before | GFLOP/s | of peak | root CEM s | tree s | simulations/s | peak RSS |")?;
    writeln!(md, "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")?;
    for r in rows {
        let (config, planner) = (text(r, "config"), text(r, "planner"));
        let before = before_decision(&plan_before, config, planner);
        let b = |k: &str| before.as_ref().and_then(|b| num(b, k));
        let tree = num(r, "tree_seconds");
        writeln!(
            md,
            "| {config} | {planner} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            cell(b("seconds_per_decision"), |x| format!("{x:.3}")),
            cell(num(r, "seconds_per_decision"), |x| format!("{x:.3}")),
            cell(num(r, "flops_per_decision"), |x| format!("{:.1}", x / 1e9)),
            cell(b("gflops_per_s"), |x| format!("{x:.1}")),
            cell(num(r, "gflops_sustained"), |x| format!("{x:.1}")),
            cell(num(r, "fraction_of_peak"), pct),
            cell(num(r, "cem_seconds").filter(|_| planner != "cem"), |x| format!("{x:.3}")),
            cell(tree, |x| format!("{x:.3}")),
            cell(num(r, "simulations_per_second"), |x| format!("{x:.0}")),
            cell(num(r, "peak_rss_bytes"), |x| format!("{:.0} MiB", x / (1u64 << 20) as f64)),
        )?;
    }
    writeln!(
        md,
        "\nPeak RSS: the bench process's high-water mark during the decision (reset before each), model and buffers included. \
         FLOPs are the nominal count (every member evaluation's ensemble and reward-model matmuls); the trees score each \
         shared state's reward once for all members, so their GFLOP/s count work they did not need to do.\n"
    )?;

    writeln!(md, "## Model kernels\n")?;
    writeln!(md, "| kernel | config | seconds | GFLOP/s | of peak | before |")?;
    writeln!(md, "|---|---|---:|---:|---:|---|")?;
    for k in kernels.iter().filter(|k| text(k, "config") != "-" && num(k, "seconds").is_some()) {
        let (kernel, config) = (text(k, "kernel"), text(k, "config"));
        let before = match (kernel, config) {
            ("ensemble step (planners' path)", "sparse-mountain-car") => before_kernel(&model_before, "Mountain Car"),
            ("ensemble step (planners' path)", "halfcheetah") => before_kernel(&model_before, "HalfCheetah sizes"),
            ("training epoch", "halfcheetah") => before_kernel(&model_before, "training epoch"),
            _ => None,
        };
        let before = before.map_or("–".to_string(), |b| {
            format!("{} s, {} GFLOP/s", cell(num(&b, "seconds"), |x| format!("{x:.3}")), cell(num(&b, "gflops_per_s"), |x| format!("{x:.1}")))
        });
        writeln!(
            md,
            "| {kernel} | {config} | {} | {} | {} | {before} |",
            cell(num(k, "seconds"), |x| format!("{x:.4}")),
            cell(num(k, "gflops_sustained"), |x| format!("{x:.1}")),
            cell(num(k, "fraction_of_peak"), pct),
        )?;
    }

    targets(&mut md, rows, kernels, peak)?;
    super::peer_sitting::sitting(&mut md, &bench.join("sitting"))?;

    writeln!(md, "\n## Projected wall time of the paper manifests\n")?;
    let rates = Rates::load(bench)?;
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    writeln!(md, "From these figures (`mcts-cem estimate`, which `make replicate` prints before it starts), {threads} trials at once, from scratch; an upper bound (every rollout to the full horizon, every episode to its time limit). The last column adds up the complete trials' own episode seconds (trial time, not wall time) against what the same figures project for those trials at the threads they ran with.\n")?;
    writeln!(md, "| manifest | trials | projected wall time | measured so far |")?;
    writeln!(md, "|---|---:|---:|---|")?;
    for path in manifests {
        let manifest = Manifest::load(path)?;
        let scratch = project(&manifest, None, &rates)?;
        let check = measured_vs_projected(&manifest, results, &rates).map_or("–".to_string(), |(n, measured, projected)| {
            format!(
                "{n} complete trial(s): {} of trial time measured vs {} projected for them (ratio {:.2})",
                human(measured),
                human(projected),
                measured / projected
            )
        });
        writeln!(md, "| `{}` | {} | {} | {check} |", path.display(), scratch.trials.len(), human(wall_seconds(&scratch.trials, threads, cores)))?;
    }
    writeln!(md)?;
    if let Some(dir) = out.parent() {
        std::fs::create_dir_all(dir)?;
    }
    std::fs::write(out, md).with_context(|| format!("writing {}", out.display()))?;
    Ok(out.to_path_buf())
}

/// The targets (set on a 2-core AVX-512 machine whose best matmul, MKL's, is 297
/// GFLOP/s) as fractions of that machine's peak, next to what this one reached as fractions
/// of its own.
fn targets(md: &mut String, rows: &[Value], kernels: &[Value], peak: f64) -> anyhow::Result<()> {
    const REFERENCE_PEAK: f64 = 297.0;
    let plan = |config: &str, planner: &str| rows.iter().find(|r| text(r, "config") == config && text(r, "planner") == planner);
    let pct = |x: f64| format!("{:.0}%", 100.0 * x);
    writeln!(md, "\n## Targets\n")?;
    writeln!(
        md,
        "The targets were set on a machine with AVX-512 whose best f32 matmul is {REFERENCE_PEAK:.0} GFLOP/s; this one peaks at {peak:.1}. \
         So each target is also given as a fraction of its machine's peak, and compared with the fraction reached here.\n"
    )?;
    writeln!(md, "| target | as a fraction | here | met (as a fraction) |")?;
    writeln!(md, "|---|---:|---|---|")?;
    for (config, gflops) in [("sparse-mountain-car", 150.0), ("halfcheetah", 150.0)] {
        if let Some(r) = plan(config, "cem") {
            let (got, frac) = (num(r, "gflops_sustained").unwrap_or(0.0), num(r, "fraction_of_peak").unwrap_or(0.0));
            let target = gflops / REFERENCE_PEAK;
            writeln!(
                md,
                "| CEM decision, {config}: ≥ {gflops:.0} GFLOP/s | {} of peak | {got:.1} GFLOP/s = {} | {} |",
                pct(target),
                pct(frac),
                if frac >= target { "yes" } else { "no" }
            )?;
        }
    }
    if let Some(k) = kernels.iter().find(|k| text(k, "kernel") == "training epoch" && text(k, "config") == "halfcheetah") {
        let (seconds, flops) = (num(k, "seconds").unwrap_or(f64::NAN), num(k, "flops").unwrap_or(f64::NAN));
        let target = flops / 2.4 / 1e9 / REFERENCE_PEAK;
        let frac = num(k, "fraction_of_peak").unwrap_or(0.0);
        writeln!(
            md,
            "| training epoch, 5,000 transitions, HalfCheetah sizes: ≤ 2.4 s | {} of peak | {seconds:.2} s = {} (≤ {:.2} s here at the target's fraction) | {} |",
            pct(target),
            pct(frac),
            flops / (target * peak * 1e9),
            if frac >= target { "yes" } else { "no" }
        )?;
    }
    if let Some(r) = plan("halfcheetah", "cem") {
        let gflops = num(r, "gflops_sustained").unwrap_or(0.0);
        let physical = kernels.iter().find(|k| text(k, "kernel") == "fma loop").and_then(|k| num(k, "gflops_sustained"));
        for (of, reference) in [("the physical f32 peak (FMA loop)", physical), ("the same run's best matmul", Some(peak))] {
            if let Some(reference) = reference {
                let frac = gflops / reference;
                writeln!(
                    md,
                    "| CEM decision, halfcheetah: ≥ 65% of {of} | 65% | {gflops:.1} of {reference:.1} GFLOP/s = {} | {} |",
                    pct(frac),
                    if frac >= 0.65 { "yes" } else { "no" }
                )?;
            }
        }
    }
    for config in ["pendulum", "sparse-mountain-car", "halfcheetah"] {
        if let (Some(cem), Some(tree)) = (plan(config, "cem"), plan(config, "mcts-cem")) {
            let ratio = num(tree, "tree_seconds").unwrap_or(f64::NAN) / num(cem, "seconds_per_decision").unwrap_or(f64::NAN);
            writeln!(
                md,
                "| MCTS-CEM's tree, {config}: ≤ ½ the CEM decision | – | {:.0}% of it | {} |",
                100.0 * ratio,
                if ratio <= 0.5 { "yes" } else { "no" }
            )?;
        }
    }
    if let Some(r) = plan("pendulum", "cem") {
        let bound = num(r, "flops_per_decision").unwrap_or(f64::NAN) / (peak * 1e9);
        let ratio = num(r, "seconds_per_decision").unwrap_or(f64::NAN) / bound;
        writeln!(
            md,
            "| Pendulum CEM decision within 3× its FLOP bound | – | {ratio:.1}× ({:.3} s vs {:.3} s at peak) | {} |",
            bound * ratio,
            bound,
            if ratio <= 3.0 { "yes" } else { "no" }
        )?;
    }
    Ok(())
}
