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

/// Analyze `results/<manifest>`: one figure per environment and `summary.md`, written to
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
    let curves = episode_curves(&results.frame)?;
    let finals = final_returns(&results.frame)?;
    let mut written = Vec::new();
    let mut envs: Vec<&str> = curves.iter().map(|c| c.env.as_str()).collect();
    envs.dedup();
    for env in envs {
        let path = out.join(format!("{env}.svg"));
        let env_curves: Vec<&Curve> = curves.iter().filter(|c| c.env == env).collect();
        figure::write_figure(&path, manifest, env, &env_curves)?;
        written.push(path);
    }
    let path = out.join("summary.md");
    std::fs::write(&path, summary::summary_markdown(manifest, &finals, &results.incomplete))
        .with_context(|| format!("writing {}", path.display()))?;
    written.push(path);
    Ok(written)
}
