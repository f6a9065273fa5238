//! From results files to the report: reads files only (never the runner's memory), so a
//! report can be regenerated from a results tree copied from anywhere.

mod ablation;
mod ablations_figure;
mod claims;
mod claims_figure;
mod compute_figure;
mod confirmation;
mod confirmation_section;
mod cross_task;
mod curves;
mod explain_figure;
mod figure;
mod forest;
mod index;
mod load;
mod metrics;
mod paired_figure;
pub mod provenance;
mod reading_of;
pub mod stats;
mod success;
mod success_figure;
mod summary;
mod text;
mod trajectory_figure;
mod verdicts;

pub use curves::{episode_curves, Curve};
pub use explain_figure::write_explain_figures;
pub use load::{load_results, Results};
pub use metrics::{comparisons, planner_rows, seed_compute, seed_metrics, Comparison, PlannerRow, SeedMetrics, COMPUTE};

use anyhow::Context;
use std::path::{Path, PathBuf};

use crate::error::InputError;

pub use load::trial_records;

/// The readings under `root` (a results root) that have no report in `report` yet — no trial of
/// theirs finished — which the front page counts as under way.
fn readings_without_report(root: &Path, report: &Path) -> usize {
    let Ok(entries) = std::fs::read_dir(root) else { return 0 };
    entries
        .flatten()
        .map(|e| e.path())
        .filter(|dir| dir.is_dir() && dir.file_name().is_some_and(|n| !report.join(n).join("summary.md").is_file()))
        .filter(|dir| load::trial_records(dir).first().is_some_and(|(_, r)| index::ManifestKind::of(&r.manifest_file) == index::ManifestKind::Reading))
        .count()
}

/// Analyze `results/<manifest>`: two figures per environment (`<env>.svg`, the return per
/// episode, and `<env>-running-max.svg`), one more per column of `columns` (`<env>-<column>.svg`,
/// any per-episode column of `seed-<k>.csv` drawn the same way), the ablation figures of a
/// manifest with sweeps, and `summary.md`, written to `<report>/<manifest>/`. Returns the files
/// written.
///
/// A directory with no finished trial of its own is bad input (`trial_records` tells callers
/// that skip such directories beforehand).
pub fn analyze(results_dir: &Path, report: &Path, columns: &[String]) -> anyhow::Result<Vec<PathBuf>> {
    if !results_dir.is_dir() {
        return Err(InputError::new(format!("{}: not a results directory (expected results/<manifest>)", results_dir.display())).into());
    }
    let manifest =
        results_dir.file_name().and_then(|n| n.to_str()).ok_or_else(|| InputError::new(format!("{}: cannot tell the manifest name", results_dir.display())))?;
    let own = load_results(results_dir)?;
    // A reading (or a baselines manifest with a base) is analysed with its base's trials of the
    // planners it does not run.
    let reading_file = own.provenance.first().map(|p| p.manifest_file.clone()).filter(|f| index::ManifestKind::of(f).pairs_with_base());
    let reading = match &reading_file {
        Some(file) => Some(crate::experiment::Manifest::load(Path::new(file)).map_err(|e| {
            InputError::new(format!(
                "{}: a reading's or a baselines manifest's analysis pairs it with the base it names, so its manifest must load: {}",
                results_dir.display(),
                e.message
            ))
        })?),
        None => None,
    };
    let results = match &reading {
        Some(manifest) => load::load_paired(results_dir, manifest)?,
        None => own,
    };
    if results.frame.height() == 0 {
        return Err(InputError::new(format!("{}: no finished trials to analyze", results_dir.display())).into());
    }
    let numeric: Vec<String> =
        results.frame.columns().iter().filter(|c| c.dtype().is_primitive_numeric()).map(|c| c.name().to_string()).filter(|n| n != "seed").collect();
    if let Some(bad) = columns.iter().find(|c| !numeric.contains(c)) {
        let known: Vec<&str> = numeric.iter().map(String::as_str).collect();
        return Err(InputError::new(format!(
            "--metric {bad}: no such per-episode column in {}; the columns are {}",
            results_dir.display(),
            crate::settings::quoted_list(&known)
        ))
        .into());
    }
    let out = report.join(manifest);
    std::fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;
    let curves = episode_curves(&results.frame, "return")?;
    // The running max counts planned episodes only (seed episodes have none).
    let best_so_far = episode_curves(&curves::planned_only(&results.frame)?, "running_max")?;
    let metrics = seed_metrics(&results.frame)?;
    let compute = metrics::seed_compute(&results.frame)?;
    // The manifest the trials ran from, read once (tolerantly: the report needs it for a
    // reading's pairing above, its claims below, and the pairs it compares).
    let manifest_file = results.provenance.first().map_or("", |p| p.manifest_file.as_str());
    let manifest_text = results.provenance.first().and_then(|p| std::fs::read_to_string(&p.manifest_file).ok());
    let loaded = match &reading {
        Some(m) => Ok(m.clone()),
        None => crate::experiment::Manifest::load(Path::new(manifest_file)),
    };
    // The pairs it compares (its `compare`, or the default), as the trials label them.
    let labels: Vec<&str> = {
        let mut l: Vec<&str> = metrics.iter().map(|m| m.planner.as_str()).collect();
        l.sort();
        l.dedup();
        l
    };
    let pairs = loaded.as_ref().map_or_else(|_| Vec::new(), |m| metrics::pairs_in(&m.comparisons(), &labels));
    let (rows, mut comparisons) = (planner_rows(&metrics, &compute), comparisons(&metrics, &pairs));
    let seed_success = success::seed_success(&results.frame)?;
    comparisons.extend(success::success_comparisons(&seed_success, &pairs));
    let success = success::success_rows(&results.frame)?;
    let manifest_table: Option<toml::Table> = manifest_text.as_deref().and_then(|t| toml::from_str(t).ok());
    let groups = ablation::groups(&metrics, manifest_table.as_ref());
    // A reading inherits its seeds from its base.
    let expected = manifest_table.as_ref().and_then(expected_seeds).or(reading.as_ref().map(|m| m.seeds.len()));
    let ablations: Vec<ablation::VariantComparison> = groups.iter().flat_map(|g| g.comparisons(&metrics)).collect();
    let mut written = Vec::new();
    // Reduced budgets say so in every figure's title, not only in its notes.
    let kind = index::ManifestKind::of(manifest_file);
    let reduced = if kind == index::ManifestKind::Reduced { " (reduced budget)" } else { "" };
    let pairs_are = if kind == index::ManifestKind::Baseline { paired_figure::Pairs::Baselines } else { paired_figure::Pairs::Claims };
    let paired = paired_figure::paired_curves(&results.frame, &pairs)?;
    // An ablation without sweeps (the compute-matched CEM) is read against the paper run's
    // MCTS-CEM on the same environment: its return figure draws that run's curve beside it.
    let comparators = if kind == index::ManifestKind::Ablation && groups.is_empty() { paper_method_curves(results_dir)? } else { Vec::new() };
    let mut envs: Vec<&str> = curves.iter().map(|c| c.env.as_str()).collect();
    envs.dedup();
    // Per environment the paper's figure (return per episode) and the running-max view
    // PETS-style papers plot.
    for env in envs {
        let seed_lines = curves::seed_lines(&results.frame, env, "return")?;
        let references = ablation::references(&groups, env);
        for (suffix, mut quantity, set) in [("", figure::Quantity::ret(), &curves), ("-running-max", figure::Quantity::running_max(), &best_so_far)] {
            let path = out.join(format!("{env}{suffix}.svg"));
            let mut env_curves = ablation::in_manifest_order(set.iter().filter(|c| c.env == env).collect(), &groups, env);
            let notes = figure_notes(env, &results, &env_curves, expected);
            if suffix.is_empty() {
                env_curves.extend(comparators.iter().filter(|c| c.env == env));
            }
            quantity.title.push_str(reduced);
            // The return figure draws every seed's planned episodes under the means.
            let seeds: &[curves::SeedLine] = if suffix.is_empty() { &seed_lines } else { &[] };
            figure::Figure { env, quantity, curves: &env_curves, notes, seed_lines: seeds, references: &references, zoom: suffix.is_empty() }.write(&path)?;
            written.push(path);
        }
        if env == success::ENV {
            let path = out.join(format!("{env}-success.svg"));
            if success_figure::write_success_figure(&path, &results.frame, reduced, &[summary::budget_line(&results.provenance)])? {
                written.push(path);
            }
        }
        let env_paired: Vec<&paired_figure::PairedCurve> = paired.iter().filter(|c| c.env == env).collect();
        if !env_paired.is_empty() {
            let path = out.join(format!("{env}-paired.svg"));
            paired_figure::write_paired_figure(&path, env, &env_paired, pairs_are, reduced, &[summary::budget_line(&results.provenance)])?;
            written.push(path);
        }
        // Return against compute, where two planners or more have both.
        let points = compute_figure::compute_points(&metrics, &compute, env);
        if points.len() >= 2 {
            let path = out.join(format!("{env}-compute.svg"));
            compute_figure::write_compute_figure(&path, env, &points, reduced, &[summary::budget_line(&results.provenance)])?;
            written.push(path);
        }
        let mut planners: Vec<(String, PathBuf, Vec<u64>)> = Vec::new();
        for m in metrics.iter().filter(|m| m.env == env) {
            match planners.iter_mut().find(|p| p.0 == m.planner) {
                Some(p) => p.2.push(m.seed as u64),
                None => {
                    let dir = results.planner_dir(env, &m.planner).map_or_else(|| results_dir.join(env).join(&m.planner), Path::to_path_buf);
                    planners.push((m.planner.clone(), dir, vec![m.seed as u64]))
                }
            }
        }
        let budget = summary::budget_line(&results.provenance);
        // The median seed by its planners' mean last-20% return (Sparse Mountain Car's by their late
        // mean steps to the goal).
        let (scores, how) = if env == success::ENV { (&seed_success, (2, "late mean steps")) } else { (&metrics, (1, "last-20% return")) };
        let score = |seed: u64| {
            let v: Vec<f64> = scores.iter().filter(|m| m.env == env && m.seed == seed as i64).map(|m| m.values[how.0]).collect();
            v.iter().sum::<f64>() / v.len().max(1) as f64
        };
        written.extend(trajectory_figure::write_trajectory_figure(&out, env, &planners, &score, how.1, &budget)?);
        for column in columns {
            let set = episode_curves(&results.frame, column)?;
            let env_curves = ablation::in_manifest_order(set.iter().filter(|c| c.env == env).collect(), &groups, env);
            let path = out.join(format!("{env}-{column}.svg"));
            let quantity = figure::Quantity::new(&format!("{column} per episode"), &format!("{column} (mean ± std across seeds)"));
            figure::Figure {
                env,
                quantity,
                curves: &env_curves,
                notes: figure_notes(env, &results, &env_curves, expected),
                seed_lines: &[],
                references: &references,
                zoom: false,
            }
            .write(&path)?;
            written.push(path);
        }
    }
    for group in &groups {
        let path = out.join(format!("ablation-{}-{}.svg", group.env, group.planner));
        ablations_figure::write_group_figure(&path, group, &ablations)?;
        written.push(path);
    }
    // The claims are the manifest's data (and its bases'): a manifest that tests claims must load.
    let claims = if kind.tests_claims() {
        let manifest = loaded.as_ref().map_err(|e| {
            InputError::new(format!("{}: its claims are read from the manifest its trials ran from, which must load: {}", results_dir.display(), e.message))
        })?;
        claims::tested_claims(&claims::claims_of(manifest), &results.frame)?
    } else {
        Vec::new()
    };
    let reading = reading.as_ref().filter(|m| m.base.is_some()).map(|m| reading_of::ReadingOf::new(m, manifest_text.as_deref().unwrap_or("")));
    let mut verdicts = verdicts::Verdicts::new(manifest, manifest_file, manifest_text.as_deref(), expected, claims, &ablations, &metrics, reading);
    verdicts.seed_episode_mean = curves::seed_episode_means(&curves);
    verdicts.left_out = results.incomplete.len();
    verdicts.comparisons = pairs.clone();
    if kind == index::ManifestKind::Confirmation {
        (verdicts.confirmations, verdicts.budget) = confirmation::analyse(manifest_file, results_dir, &results)?;
    }
    let summary = summary::Summary {
        manifest,
        claims: &verdicts.claims,
        expected_seeds: expected,
        groups: &groups,
        ablations: &ablations,
        rows: &rows,
        comparisons: &comparisons,
        beyond_the_paper: kind == index::ManifestKind::Baseline,
        no_pairs: loaded.as_ref().err().filter(|_| labels.len() >= 2).map(|e| {
            format!(
                "the manifest its trials ran from, which names the pairs to compare (its `compare`, or by default its order), does not load here: {}",
                e.message
            )
        }),
        success: &success,
        incomplete: &results.incomplete,
        provenance: &results.provenance,
    };
    let verdicts = serde_json::to_string_pretty(&verdicts).context("writing the verdicts")? + "\n";
    for (name, text) in [("summary.md", summary.markdown()), ("summary.csv", summary.csv()), (verdicts::VERDICTS, verdicts)] {
        let path = out.join(name);
        std::fs::write(&path, text).with_context(|| format!("writing {}", path.display()))?;
        written.push(path);
    }
    let path = out.join("summary.svg");
    summary.write_svg(&path)?;
    written.push(path);
    let claims_figure = report.join(index::CLAIMS_FIGURE);
    // Every analysed directory's verdicts, read once for both summary figures and the front page.
    let analysed = verdicts::analysed_dirs(report)?;
    if claims_figure::write_claims_figure(&claims_figure, &analysed)? {
        written.push(claims_figure);
    }
    let ablations_figure = report.join(index::ABLATIONS_FIGURE);
    if ablations_figure::write_ablations_figure(&ablations_figure, &analysed)? {
        written.push(ablations_figure);
    }
    let front = report.join("README.md");
    let no_report = results_dir.parent().map_or(0, |root| readings_without_report(root, report));
    std::fs::write(&front, index::report_index(report, &analysed, no_report)?).with_context(|| format!("writing {}", front.display()))?;
    written.push(front);
    Ok(written)
}

/// The seeds a manifest asks for (its `seeds`: a count or a list).
fn expected_seeds(manifest: &toml::Table) -> Option<usize> {
    match manifest.get("seeds")? {
        toml::Value::Integer(n) => usize::try_from(*n).ok(),
        toml::Value::Array(list) => Some(list.len()),
        _ => None,
    }
}

/// The return curves of the method under study of each paper run beside `results_dir` (its
/// siblings whose trials ran from `experiments/paper/`; the method is the A of the run's first
/// comparison, `Manifest::comparisons`), labelled `<method> (<run>)`.
fn paper_method_curves(results_dir: &Path) -> anyhow::Result<Vec<Curve>> {
    let Some(parent) = results_dir.parent() else { return Ok(Vec::new()) };
    let mut siblings: Vec<PathBuf> =
        std::fs::read_dir(parent).with_context(|| format!("reading {}", parent.display()))?.filter_map(|e| e.ok().map(|e| e.path())).collect();
    siblings.sort();
    let mut out = Vec::new();
    for dir in siblings.iter().filter(|d| d.is_dir() && d.as_path() != results_dir) {
        let Ok(run) = load_results(dir) else { continue };
        let Some(file) = run.provenance.first().map(|p| p.manifest_file.as_str()) else { continue };
        if index::ManifestKind::of(file) != index::ManifestKind::Paper || run.frame.height() == 0 {
            continue;
        }
        let Some((method, _)) = crate::experiment::Manifest::load(Path::new(file)).ok().and_then(|m| m.comparisons().into_iter().next()) else { continue };
        let name = dir.file_name().and_then(|n| n.to_str()).unwrap_or("paper");
        for mut c in episode_curves(&run.frame, "return")?.into_iter().filter(|c| c.planner == method) {
            c.planner = format!("{method} ({name})");
            out.push(c);
        }
    }
    Ok(out)
}

/// The lines under a figure: the budget and code behind it, and every planner of `env` that is
/// missing (trials there, none complete) or has fewer complete seeds than the manifest asks.
/// `expected`: the seeds the manifest asks for, when known.
fn figure_notes(env: &str, results: &Results, curves: &[&Curve], expected: Option<usize>) -> Vec<String> {
    let mut notes = vec![summary::budget_line(&results.provenance)];
    let mut partial: Vec<String> = Vec::new();
    for (path, _) in &results.incomplete {
        let planner_dir = path.parent();
        let env_of = planner_dir.and_then(Path::parent).and_then(|p| p.file_name()).and_then(|n| n.to_str());
        let planner = planner_dir.and_then(|p| p.file_name()).and_then(|n| n.to_str());
        if let (Some(e), Some(p)) = (env_of, planner) {
            if e == env && !partial.iter().any(|x| x == p) {
                partial.push(p.to_string());
            }
        }
    }
    let mut short = Vec::new();
    for c in curves {
        let seeds = c.seeds.iter().max().copied().unwrap_or(0) as usize;
        if let Some(n) = expected.filter(|&n| seeds < n) {
            short.push(format!("{} {seeds} of {n} seeds", c.planner));
        }
    }
    let missing: Vec<&String> = partial.iter().filter(|p| !curves.iter().any(|c| &c.planner == *p)).collect();
    if !missing.is_empty() {
        let names: Vec<&str> = missing.iter().map(|s| s.as_str()).collect();
        notes.push(format!("Not shown, no complete trial yet: {}.", names.join(", ")));
    }
    if !short.is_empty() {
        notes.push(format!("Fewer seeds than the manifest asks: {} (bands are ±1 std across the seeds shown; none with one seed).", short.join(", ")));
    }
    notes
}
