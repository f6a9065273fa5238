//! `summary.md`: the table of final and best returns, per environment and planner.

use std::fmt::Write;
use std::path::PathBuf;

use super::FinalReturn;
use crate::experiment::Provenance;

fn pm(mean: f64, std: f64) -> String {
    if std.is_nan() {
        format!("{mean:.2}")
    } else {
        format!("{mean:.2} ± {std:.2}")
    }
}

/// The 95% confidence interval of a mean of `n` seeds: mean ± t(0.975, n − 1)·std/√n
/// (Student's t; none for a single seed).
fn ci95(mean: f64, std: f64, n: u32) -> String {
    use statrs::distribution::{ContinuousCDF, StudentsT};
    if n < 2 || !std.is_finite() {
        return "–".into();
    }
    let t = StudentsT::new(0.0, 1.0, (n - 1) as f64).expect("n − 1 ≥ 1 degrees of freedom").inverse_cdf(0.975);
    let half = t * std / (n as f64).sqrt();
    format!("[{:.2}, {:.2}]", mean - half, mean + half)
}

/// Distinct values, in first-seen order, joined.
fn distinct(values: impl Iterator<Item = String>) -> String {
    let mut seen: Vec<String> = Vec::new();
    for v in values {
        if !seen.contains(&v) {
            seen.push(v);
        }
    }
    seen.join(", ")
}

pub fn summary_markdown(manifest: &str, finals: &[FinalReturn], incomplete: &[PathBuf], provenance: &[Provenance]) -> String {
    let mut out = String::new();
    writeln!(out, "# {manifest}: returns per environment and planner\n").unwrap();
    writeln!(out, "Produced by {} trial(s) of `{}`: {} episodes per trial ({} seed episodes), seeds {}; code {}.\n",
        provenance.len(),
        distinct(provenance.iter().map(|p| p.manifest_file.clone())),
        distinct(provenance.iter().map(|p| p.config.episodes.to_string())),
        distinct(provenance.iter().map(|p| p.config.seed_episodes.to_string())),
        distinct(provenance.iter().map(|p| p.config.seed.to_string())),
        distinct(provenance.iter().map(|p| format!("{}{}", &p.git.commit[..p.git.commit.len().min(12)], if p.git.dirty { " (dirty)" } else { "" }))),
    ).unwrap();
    writeln!(out, "Mean ± sample standard deviation across seeds (no ± with a single seed), and the 95% \
                   confidence interval of the mean (Student's t). *Final* is the last episode's return, \
                   *best* each seed's best episode.\n").unwrap();
    writeln!(out, "| env | planner | seeds | final return | final 95% CI | best return | best 95% CI |").unwrap();
    writeln!(out, "|---|---|---:|---:|---:|---:|---:|").unwrap();
    for f in finals {
        writeln!(
            out,
            "| {} | {} | {} | {} | {} | {} | {} |",
            f.env,
            f.planner,
            f.seeds,
            pm(f.final_mean, f.final_std),
            ci95(f.final_mean, f.final_std, f.seeds),
            pm(f.best_mean, f.best_std),
            ci95(f.best_mean, f.best_std, f.seeds)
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_confidence_interval_uses_students_t() {
        // t(0.975, 4) = 2.776445; std 1 over 5 seeds: half-width 2.776445 / √5 = 1.2417.
        assert_eq!(ci95(10.0, 1.0, 5), "[8.76, 11.24]");
        assert_eq!(ci95(10.0, f64::NAN, 1), "–");
    }
}
