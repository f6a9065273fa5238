//! From results files to the report: reads files only (never the runner's memory), so a
//! report can be regenerated from a results tree copied from anywhere.

mod curves;
mod figure;
mod load;
mod summary;

pub use curves::{episode_curves, final_returns, Curve, FinalReturn};
pub use load::{load_results, Results};

use anyhow::Context;
use std::path::{Path, PathBuf};

use crate::error::InputError;

/// Analyze `results/<manifest>`: two figures per environment (`<env>.svg`, the return per
/// episode, and `<env>-running-max.svg`) and `summary.md`, written to
/// `<report>/<manifest>/`. Returns the files written.
pub fn analyze(results_dir: &Path, report: &Path) -> anyhow::Result<Vec<PathBuf>> {
    if !results_dir.is_dir() {
        return Err(InputError::new(format!("{}: not a results directory (expected results/<manifest>)", results_dir.display())).into());
    }
    let manifest = results_dir
        .file_name()
        .and_then(|n| n.to_str())
        .ok_or_else(|| InputError::new(format!("{}: cannot tell the manifest name", results_dir.display())))?;
    let results = load_results(results_dir)?;
    if results.frame.height() == 0 {
        return Err(InputError::new(format!("{}: no finished trials to analyze", results_dir.display())).into());
    }
    let out = report.join(manifest);
    std::fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;
    let curves = episode_curves(&results.frame, "return")?;
    let best_so_far = episode_curves(&results.frame, "running_max")?;
    let finals = final_returns(&results.frame)?;
    let mut written = Vec::new();
    let mut envs: Vec<&str> = curves.iter().map(|c| c.env.as_str()).collect();
    envs.dedup();
    // Per environment the paper's figure (return per episode) and the running-max view
    // PETS-style papers plot.
    for env in envs {
        for (suffix, quantity, set) in [("", &figure::RETURN, &curves), ("-running-max", &figure::RUNNING_MAX, &best_so_far)] {
            let path = out.join(format!("{env}{suffix}.svg"));
            let env_curves: Vec<&Curve> = set.iter().filter(|c| c.env == env).collect();
            figure::write_figure(&path, manifest, env, quantity, &env_curves)?;
            written.push(path);
        }
    }
    let path = out.join("summary.md");
    std::fs::write(&path, summary::summary_markdown(manifest, &finals, &results.incomplete))
        .with_context(|| format!("writing {}", path.display()))?;
    written.push(path);
    Ok(written)
}
