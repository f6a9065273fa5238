//! `summary.md`: the table of final and best returns, per environment and planner.

use std::fmt::Write;
use std::path::PathBuf;

use super::FinalReturn;

fn pm(mean: f64, std: f64) -> String {
    if std.is_nan() {
        format!("{mean:.2}")
    } else {
        format!("{mean:.2} ± {std:.2}")
    }
}

pub fn summary_markdown(manifest: &str, finals: &[FinalReturn], incomplete: &[PathBuf]) -> String {
    let mut out = String::new();
    writeln!(out, "# {manifest}: returns per environment and planner\n").unwrap();
    writeln!(out, "Mean ± sample standard deviation across seeds (no ± with a single seed). \
                   *Final* is the last episode's return, *best* each seed's best episode.\n").unwrap();
    writeln!(out, "| env | planner | seeds | final return | best return |").unwrap();
    writeln!(out, "|---|---|---:|---:|---:|").unwrap();
    for f in finals {
        writeln!(
            out,
            "| {} | {} | {} | {} | {} |",
            f.env,
            f.planner,
            f.seeds,
            pm(f.final_mean, f.final_std),
            pm(f.best_mean, f.best_std)
        )
        .unwrap();
    }
    if !incomplete.is_empty() {
        writeln!(out, "\nLeft out, not complete ({}):\n", incomplete.len()).unwrap();
        for path in incomplete {
            writeln!(out, "- `{}`", path.display()).unwrap();
        }
    }
    out
}
