//! Helpers shared by the integration tests: run the real binary, snapshot result trees.

pub mod clock;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

pub fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_mcts-cem"))
}

pub fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Run `mcts-cem run <manifest> --results <results> <extra…>`.
pub fn run(manifest: &Path, results: &Path, extra: &[&str], env: &[(&str, &str)]) -> Output {
    let mut cmd = bin();
    cmd.arg("run").arg(manifest).arg("--results").arg(results).args(extra);
    for (k, v) in env {
        cmd.env(k, v);
    }
    cmd.output().expect("the binary runs")
}

pub fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

pub fn stdout(out: &Output) -> String {
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// Every file under `root` (relative path → bytes).
pub fn tree(root: &Path) -> BTreeMap<String, Vec<u8>> {
    let mut files = BTreeMap::new();
    fn walk(root: &Path, dir: &Path, files: &mut BTreeMap<String, Vec<u8>>) {
        let Ok(entries) = std::fs::read_dir(dir) else { return };
        for entry in entries.flatten() {
            let path = entry.path();
            if path.is_dir() {
                walk(root, &path, files);
            } else {
                let rel = path.strip_prefix(root).unwrap().to_string_lossy().into_owned();
                files.insert(rel, std::fs::read(&path).unwrap());
            }
        }
    }
    walk(root, root, &mut files);
    files
}

/// The deterministic result files only: `seed-<k>.csv`.
pub fn result_csvs(root: &Path) -> BTreeMap<String, Vec<u8>> {
    tree(root)
        .into_iter()
        .filter(|(path, _)| {
            let name = path.rsplit('/').next().unwrap();
            name.starts_with("seed-") && name.ends_with(".csv")
        })
        .collect()
}

/// A results CSV: its header and rows, cells looked up by column name.
pub struct Csv {
    pub header: Vec<String>,
    pub rows: Vec<Vec<String>>,
}

impl Csv {
    pub fn read(path: &Path) -> Self {
        let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let mut lines = text.lines().map(|l| l.split(',').map(str::to_string).collect::<Vec<_>>());
        Self { header: lines.next().unwrap(), rows: lines.collect() }
    }

    pub fn col(&self, name: &str) -> usize {
        self.header.iter().position(|c| c == name).unwrap_or_else(|| panic!("no column {name}"))
    }
}

/// A small manifest written into `dir`.
/// Each (what is wrong, manifest text, text the message must contain) of `cases`, written to
/// `dir/case-<i>.toml` and run: exit code 2, a message naming the file and the needle, nothing
/// written under `dir/results/` (`SHOW_MESSAGES=1` prints each message).
pub fn assert_each_refused(dir: &Path, cases: &[(&str, String, &str)]) {
    let results = dir.join("results");
    for (i, (what, text, needle)) in cases.iter().enumerate() {
        let path = write_manifest(dir, &format!("case-{i}.toml"), text);
        let out = run(&path, &results, &[], &[]);
        let msg = stderr(&out);
        assert_eq!(out.status.code(), Some(2), "{what}: exit code; stderr: {msg}");
        assert!(msg.contains(&format!("case-{i}.toml")), "{what}: the message names the file: {msg}");
        assert!(msg.contains(needle), "{what}: the message names `{needle}`: {msg}");
        assert!(!results.exists(), "{what}: nothing written under results/");
        if std::env::var_os("SHOW_MESSAGES").is_some() {
            eprintln!("{what}:\n  {}", msg.trim());
        }
    }
}

pub fn write_manifest(dir: &Path, name: &str, text: &str) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

/// Two seeds, two planner variants, a seed episode, a tiny model trained before every planned
/// episode: small, but every part of the runner.
pub const SMALL: &str = r#"
name = "small"
seeds = [3, 7]
planned_episodes = 3
seed_episodes = 1

[[envs]]
name = "pendulum"
episode_steps = 60
action_repeat = 3

[[planners]]
kind = "random"
label = "random"

[model]
ensemble_size = 2
hidden = 8
epochs = 2
batch_size = 16

[[sweeps]]
key = "env.action_repeat"
values = [1, 2]
"#;

/// Two seeds of a tiny CEM on Pendulum: a trained model, planned episodes, in well under a
/// second.
pub const TINY_CEM: &str = r#"
name = "tiny"
seeds = [1, 2]
planned_episodes = 2
seed_episodes = 1

[[envs]]
name = "pendulum"
episode_steps = 30
action_repeat = 3

[model]
ensemble_size = 4
hidden = 8
epochs = 2
batch_size = 8

[[planners]]
kind = "cem"
label = "cem"
horizon = 2
iterations = 2
candidates = 12
top_k = 3
"#;

/// [`TINY_CEM`] run as `tiny.toml` in a fresh temp dir: (the dir, its results root).
pub fn ran_tiny() -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let manifest = write_manifest(dir.path(), "tiny.toml", TINY_CEM);
    let results = dir.path().join("results");
    assert!(run(&manifest, &results, &[], &[]).status.success());
    (dir, results)
}

/// Whether this build can run the manifest at `path`: without the `mujoco` feature a manifest
/// that names a HalfCheetah environment (or whose base does) cannot even be parsed.
pub fn runnable_here(path: &Path) -> bool {
    if cfg!(feature = "mujoco") {
        return true;
    }
    let text = std::fs::read_to_string(path).unwrap_or_default();
    !text.lines().map(str::trim_start).any(|l| (l.starts_with("name") || l.starts_with("base")) && l.contains("halfcheetah"))
}

/// `paths` this build can run; says on stderr how many it skipped and why.
pub fn runnable(paths: Vec<PathBuf>, what: &str) -> Vec<PathBuf> {
    let (kept, skipped): (Vec<PathBuf>, Vec<PathBuf>) = paths.into_iter().partition(|p| runnable_here(p));
    if !skipped.is_empty() {
        eprintln!("{what}: {} HalfCheetah manifest(s) skipped: built without the `mujoco` feature", skipped.len());
    }
    kept
}

/// `ours` and `theirs` agree value by value within 1e-9 (relative above 1).
pub fn close(ours: &[f64], theirs: &[f64], what: &str) {
    assert_eq!(ours.len(), theirs.len(), "{what}: lengths");
    for (i, (a, b)) in ours.iter().zip(theirs).enumerate() {
        assert!((a - b).abs() <= 1e-9 * (1.0 + b.abs()), "{what}[{i}]: ours {a}, the reference's {b}");
    }
}

/// The `cases` of a fixture file `{"cases": [...]}`, `path` relative to the repository.
pub fn fixture_cases<T: serde::de::DeserializeOwned>(path: &str) -> Vec<T> {
    #[derive(serde::Deserialize)]
    struct Fixture<T> {
        cases: Vec<T>,
    }
    let text = std::fs::read_to_string(repo().join(path)).unwrap();
    serde_json::from_str::<Fixture<T>>(&text).unwrap().cases
}
