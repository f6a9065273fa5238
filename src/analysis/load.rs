//! Reading a results tree into one polars frame.

use anyhow::Context;
use polars::prelude::{Column, CsvReadOptions, DataFrame, DataType, SerReader};
use std::path::{Path, PathBuf};

use sha2::Digest;

use super::provenance::TrialRecord;
use crate::error::InputError;

/// Every finished trial's episodes, with `env`, `planner` and `seed` columns added.
pub struct Results {
    /// Columns of `seed-<k>.csv` plus `env`, `planner`, `seed`; trials in path order.
    pub frame: DataFrame,
    /// Trials left out because they are not complete, with what their provenance says of them
    /// ("interrupted", "running (or killed)", "**failed**: why").
    pub incomplete: Vec<(PathBuf, String)>,
    /// Provenance of every trial in the frame, in the same order.
    pub provenance: Vec<TrialRecord>,
    /// Where each (env, planner)'s trials were read from: `<dir>/<env>/<planner>`, or for a
    /// reading's paired planners their base's directory.
    pub planner_dirs: Vec<((String, String), PathBuf)>,
}

impl Results {
    /// The directory (env, planner)'s trials were read from.
    pub fn planner_dir(&self, env: &str, planner: &str) -> Option<&Path> {
        self.planner_dirs.iter().find(|((e, p), _)| e == env && p == planner).map(|(_, d)| d.as_path())
    }
}

/// Load `results/<manifest>/<env>/<planner>/seed-<k>.csv` for every complete trial.
pub fn load_results(dir: &Path) -> anyhow::Result<Results> {
    load_planners(dir, &|_| true)
}

/// A reading's results (`dir` = `results/<reading>`) and, for every planner label of
/// `paired` ([`crate::experiment::Manifest::paired_labels`]) it does not run itself, the trials
/// of the nearest base that declares it (`results/<base>/`, beside `dir`): the set its claims
/// are tested on, paired per seed.
pub fn load_paired(dir: &Path, manifest: &crate::experiment::Manifest) -> anyhow::Result<Results> {
    let mut results = load_results(dir)?;
    let mut taken: Vec<String> = manifest.planners.iter().map(|p| p.label.clone()).collect();
    for base in manifest.bases() {
        let labels: Vec<String> = base.planners.iter().map(|p| p.label.clone()).filter(|l| !taken.contains(l)).collect();
        let base_dir = dir.parent().unwrap_or(Path::new(".")).join(&base.name);
        if labels.is_empty() || !base_dir.is_dir() {
            continue;
        }
        let more = load_planners(&base_dir, &|planner| labels.iter().any(|l| l == planner || planner.starts_with(&format!("{l}__"))))?;
        if more.frame.height() > 0 {
            if results.frame.height() == 0 {
                results.frame = more.frame;
            } else {
                results.frame.vstack_mut(&more.frame).context("a base's results files have other columns")?;
            }
        }
        results.incomplete.extend(more.incomplete);
        results.provenance.extend(more.provenance);
        results.planner_dirs.extend(more.planner_dirs);
        taken.extend(labels);
    }
    results.frame.rechunk_mut();
    Ok(results)
}

/// Every complete trial under `dir` of the planner directories `keep` accepts.
fn load_planners(dir: &Path, keep: &dyn Fn(&str) -> bool) -> anyhow::Result<Results> {
    let mut frames = Vec::new();
    let mut incomplete = Vec::new();
    let mut provenances = Vec::new();
    let mut planner_dirs = Vec::new();
    for env_dir in sorted_dirs(dir)? {
        let env = file_name(&env_dir);
        for planner_dir in sorted_dirs(&env_dir)? {
            let planner = file_name(&planner_dir);
            if !keep(&planner) {
                continue;
            }
            planner_dirs.push(((env.clone(), planner.clone()), planner_dir.clone()));
            for (seed, csv) in seed_files(&planner_dir, "csv")? {
                let json = planner_dir.join(format!("seed-{seed}.json"));
                let Some(provenance) = complete_provenance(&json)? else {
                    incomplete.push((csv, not_complete(&json)));
                    continue;
                };
                check_results_sha256(&csv, &json, &provenance)?;
                provenances.push(provenance);
                let mut frame = read_csv(&csv)?;
                let n = frame.height();
                frame.with_column(Column::new("env".into(), vec![env.clone(); n]))?;
                frame.with_column(Column::new("planner".into(), vec![planner.clone(); n]))?;
                frame.with_column(Column::new("seed".into(), vec![seed; n]))?;
                frames.push(frame);
            }
        }
    }
    let mut frame = match frames.split_first() {
        None => DataFrame::empty(),
        Some((first, rest)) => {
            let mut all = first.clone();
            for f in rest {
                all.vstack_mut(f).context("results files with different columns")?;
            }
            all
        }
    };
    frame.rechunk_mut();
    Ok(Results { frame, incomplete, provenance: provenances, planner_dirs })
}

/// One results file, every column but `phase` as Float64: inference would make a column Int64
/// in one file and Float64 in another (`900` vs `576.5`), or String where it is all empty.
fn read_csv(path: &Path) -> anyhow::Result<DataFrame> {
    let mut frame = CsvReadOptions::default()
        .with_has_header(true)
        .try_into_reader_with_file_path(Some(path.to_path_buf()))
        .and_then(|r| r.finish())
        .with_context(|| format!("reading {}", path.display()))?;
    let names: Vec<String> = frame.get_column_names().iter().map(|n| n.to_string()).collect();
    for name in names.iter().filter(|n| n.as_str() != "phase") {
        let column = frame
            .column(name)?
            .strict_cast(&DataType::Float64)
            .map_err(|e| InputError::new(format!("{}: column `{name}` is not numeric throughout ({e}): the file is damaged", path.display())))?;
        frame.with_column(column)?;
    }
    Ok(frame)
}

/// Every trial's provenance under `dir` (`<env>/<planner>/seed-<k>.json`, readable ones), whatever
/// its state: a trial has one from its start, before its first row.
pub fn trial_records(dir: &Path) -> Vec<(PathBuf, TrialRecord)> {
    let planners = sorted_dirs(dir).unwrap_or_default().into_iter().flat_map(|env| sorted_dirs(&env).unwrap_or_default());
    planners
        .flat_map(|planner| seed_files(&planner, "json").unwrap_or_default())
        .filter_map(|(_, json)| Some((json.clone(), TrialRecord::parse(&std::fs::read_to_string(&json).ok()?)?)))
        .collect()
}

/// What an incomplete trial's provenance says of it, in words.
fn not_complete(path: &Path) -> String {
    let record = std::fs::read_to_string(path).ok().and_then(|t| TrialRecord::parse(&t));
    match record {
        None => "no readable provenance".into(),
        Some(r) if r.is_failed() => format!("**failed**: {}", r.failure.unwrap_or_default()),
        Some(r) if r.status == "running" => "running (or killed)".into(),
        Some(r) => r.status,
    }
}

/// A trial's provenance when it says the trial is complete; `None` when the trial has none yet
/// or is not complete. A record is written whole (atomically), so one that exists and does not
/// parse is damage: bad input naming the file, never a trial quietly counted as unfinished.
fn complete_provenance(path: &Path) -> anyhow::Result<Option<TrialRecord>> {
    let Ok(text) = std::fs::read_to_string(path) else { return Ok(None) };
    let record = TrialRecord::parse_checked(&text).map_err(|why| {
        InputError::new(format!("{}: damaged provenance, not a trial's record ({why}); restore it from git or rerun the trial", path.display()))
    })?;
    Ok(Some(record).filter(TrialRecord::is_complete))
}

/// A finished trial's `seed-<k>.csv` must be the bytes its provenance recorded (where it
/// recorded them): an edited, truncated or damaged file is bad input naming both files.
fn check_results_sha256(csv: &Path, json: &Path, record: &TrialRecord) -> anyhow::Result<()> {
    let Some(expected) = &record.results_sha256 else { return Ok(()) };
    let bytes = std::fs::read(csv).with_context(|| format!("reading {}", csv.display()))?;
    if &crate::experiment::hex(&sha2::Sha256::digest(&bytes)) != expected {
        return Err(InputError::new(format!(
            "{}: its bytes are not the ones its trial finished with (the SHA-256 recorded in {} differs): the file was edited or damaged; restore it from git or rerun the trial",
            csv.display(),
            json.display()
        ))
        .into());
    }
    Ok(())
}

fn sorted_dirs(dir: &Path) -> anyhow::Result<Vec<PathBuf>> {
    let mut dirs: Vec<PathBuf> = std::fs::read_dir(dir)
        .with_context(|| format!("reading {}", dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_dir() && !file_name(p).starts_with("stale-") && !file_name(p).starts_with('.'))
        .collect();
    dirs.sort();
    Ok(dirs)
}

/// `(k, path)` of every `seed-<k>.<extension>` in `dir`, by seed value.
fn seed_files(dir: &Path, extension: &str) -> anyhow::Result<Vec<(u64, PathBuf)>> {
    let mut files: Vec<(u64, PathBuf)> = std::fs::read_dir(dir)
        .with_context(|| format!("reading {}", dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter_map(|p| {
            let name = file_name(&p);
            let k = name.strip_prefix("seed-")?.strip_suffix(extension)?.strip_suffix('.')?.parse().ok()?;
            Some((k, p))
        })
        .collect();
    files.sort();
    Ok(files)
}

fn file_name(path: &Path) -> String {
    path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default()
}
