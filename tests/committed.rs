//! The committed results still belong to this code: every `seed-<k>.json` under `results/` names
//! its manifest, and that manifest, expanded by this code, resolves the trial to a configuration
//! with exactly the hash the trial was run under (a renamed key or a changed default would
//! silently make every committed trial stale); every committed checkpoint of a run in progress
//! loads under this code, for the same configuration; and two committed trials that run the
//! same configuration with the same streams hold the same bytes.

use mcts_cem::experiment::{Manifest, Provenance, TrialConfig, TrialState, TrialStatusTag};
use std::path::{Path, PathBuf};

/// Every `seed-<k><suffix>` under `dir`; without the `mujoco` feature, none of a HalfCheetah
/// environment's (this build cannot read their configurations).
fn files(dir: &Path, suffix: &str, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).into_iter().flatten().flatten() {
        let path = entry.path();
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        if path.is_dir() && !cfg!(feature = "mujoco") && name.starts_with("halfcheetah-") {
            eprintln!("{}: skipped, built without the `mujoco` feature", path.display());
        } else if path.is_dir() && !name.starts_with("stale-") && name != "bench" {
            files(&path, suffix, out);
        } else if name.starts_with("seed-") && name.ends_with(suffix) {
            out.push(path);
        }
    }
}

#[test]
fn every_committed_trial_resolves_to_the_hash_it_ran_under_and_every_checkpoint_loads() {
    let repo = crate::common::repo();
    let mut provenances = Vec::new();
    files(&repo.join("results"), ".json", &mut provenances);
    assert!(provenances.len() >= 15, "the committed Pendulum trials at least: {}", provenances.len());
    let mut skipped = 0;
    for path in &provenances {
        let p: Provenance = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        if !crate::common::runnable_here(&repo.join(&p.manifest_file)) {
            skipped += 1; // its manifest names HalfCheetah too: not parsable without MuJoCo
            continue;
        }
        let manifest = Manifest::load(&repo.join(&p.manifest_file)).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let trials = manifest.trials().unwrap();
        let trial = trials.iter().find(|t| t.id() == p.trial).unwrap_or_else(|| panic!("{}: {} is no trial of {}", path.display(), p.trial, p.manifest_file));
        assert_eq!(trial.hash(), p.config_hash, "{}: the manifest resolves {} to another configuration", path.display(), p.trial);
        let checkpoint = path.with_extension("ckpt");
        if checkpoint.exists() {
            let state = TrialState::load(&checkpoint).unwrap_or_else(|e| panic!("{}: {e}", checkpoint.display()));
            assert_eq!(state.config_hash, p.config_hash, "{}", checkpoint.display());
        }
    }
    if skipped > 0 {
        eprintln!("{skipped} trial(s) of manifests with HalfCheetah skipped: built without the `mujoco` feature");
    }
}

/// A committed trial's configuration with what names it (manifest, label on disk) set aside:
/// what it draws and computes with, given its seed.
fn what_it_runs(p: &Provenance) -> (TrialConfig, String) {
    let mut config = p.config.clone();
    config.planner_label = config.stream_label().to_string();
    config.variant_of = None;
    config.manifest = String::new();
    (config, p.kernels.clone())
}

#[test]
fn committed_trials_that_run_the_same_thing_agree_byte_for_byte_whatever_their_manifest_machine_or_commit() {
    // Common random numbers across manifests: an ablation's reference variant (say λ = 1) that
    // resolves to a paper trial's configuration, with the same streams' label and seed, must
    // have produced the same rows, although it ran from another manifest, often on another CPU
    // and under a later commit (a change that alters results would have made one of them stale).
    let repo = crate::common::repo();
    let mut provenances = Vec::new();
    files(&repo.join("results"), ".json", &mut provenances);
    // Each complete trial with what it runs, worked out once.
    let complete: Vec<(PathBuf, u64, (TrialConfig, String))> = provenances
        .into_iter()
        .filter_map(|path| {
            let p: Provenance = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
            (p.status == TrialStatusTag::Complete).then(|| (path, p.config.seed, what_it_runs(&p)))
        })
        .collect();
    let mut pairs = 0;
    for (i, (a_path, seed, a)) in complete.iter().enumerate() {
        for (b_path, _, b) in &complete[i + 1..] {
            if a != b {
                continue;
            }
            pairs += 1;
            for file in ["seed", "trajectory"] {
                let read = |json: &Path| std::fs::read(json.with_file_name(format!("{file}-{seed}.csv"))).unwrap();
                assert!(read(a_path) == read(b_path), "{} and {}: {file}-{seed}.csv differ", a_path.display(), b_path.display());
            }
        }
    }
    eprintln!("{pairs} pair(s) of committed trials run the same configuration");
    // Today's count (raise it as trials are added): a key that drifted would make it 0 silently.
    // (Without MuJoCo the HalfCheetah trials are skipped: the smoke run's pairs among them too.)
    let at_least = if cfg!(feature = "mujoco") { PAIRS_AT_LEAST } else { PAIRS_AT_LEAST_WITHOUT_MUJOCO };
    assert!(pairs >= at_least, "only {pairs} cross-trial pairs: did a configuration key drift?");
}

#[test]
fn the_pendulum_baselines_copies_of_cem_and_mcts_cem_are_the_paper_runs_trials_byte_for_byte() {
    // experiments/baselines/pendulum.toml runs the paper manifest's CEM and MCTS-CEM again beside
    // the new planners, under the same labels and configurations: every stream is keyed on the
    // seed, the environment and the label, never the manifest, so each copy must be the
    // committed paper trial, row for row, whatever the day, CPU or commit that ran it.
    let repo = crate::common::repo();
    let read =
        |path: &Path| -> Provenance { serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap_or_else(|e| panic!("{}: {e}", path.display())) };
    for planner in ["cem", "mcts-cem"] {
        let copies = repo.join("results/baselines_pendulum/pendulum").join(planner);
        let paper = repo.join("results/pendulum/pendulum").join(planner);
        for seed in 0..5 {
            let copy = read(&copies.join(format!("seed-{seed}.json")));
            let original = read(&paper.join(format!("seed-{seed}.json")));
            assert_eq!(copy.status, TrialStatusTag::Complete, "{planner} seed {seed}: the copy is unfinished");
            assert!(what_it_runs(&copy) == what_it_runs(&original), "{planner} seed {seed}: the copy runs another configuration");
            assert_ne!(copy.manifest_file, original.manifest_file, "{planner} seed {seed}: not a copy from another manifest");
            for file in ["seed", "trajectory"] {
                let bytes = |dir: &Path| std::fs::read(dir.join(format!("{file}-{seed}.csv"))).unwrap();
                assert!(bytes(&copies) == bytes(&paper), "{planner}: {file}-{seed}.csv differs from results/pendulum's");
            }
        }
    }
}

/// The cross-trial pairs the committed results held when this was last raised (2026-12-22: 260
/// with the Pendulum baselines' copies of CEM and MCTS-CEM).
const PAIRS_AT_LEAST: usize = 250;
const PAIRS_AT_LEAST_WITHOUT_MUJOCO: usize = 190;

/// Every tree, HalfCheetah's included (a reading's analysis loads its manifest): MuJoCo builds only.
#[cfg(feature = "mujoco")]
#[test]
fn the_committed_report_is_what_analysing_the_committed_results_gives() {
    // Every results tree re-analysed into a scratch report: its verdicts, summary table and
    // markdown must be the committed ones, so a change to the analysis that moves a verdict fails
    // here until the report is regenerated (and the change said), and a commit that adds trials
    // regenerates that tree's report with them.
    let repo = crate::common::repo();
    let dir = tempfile::tempdir().unwrap();
    // The front page includes experiments/explanations.md from beside the report directory.
    std::fs::create_dir_all(dir.path().join("experiments")).unwrap();
    std::fs::copy(repo.join("experiments/explanations.md"), dir.path().join("experiments/explanations.md")).unwrap();
    let scratch = dir.path().join("report");
    let out = crate::common::bin().current_dir(&repo).arg("analyze").arg("results").arg("--report").arg(&scratch).output().unwrap();
    assert!(out.status.success(), "{}", crate::common::stderr(&out));
    let mut checked = 0;
    for entry in std::fs::read_dir(repo.join("results")).unwrap().flatten() {
        let name = entry.file_name().to_string_lossy().into_owned();
        if !entry.path().is_dir() || name == "bench" {
            continue;
        }
        // A tree whose first trial is still running is skipped (and said): no report of it.
        if !scratch.join(&name).exists() {
            let said = format!("skipped results/{name}: no trial finished yet");
            assert!(crate::common::stdout(&out).contains(&said), "results/{name}: not analysed and not said");
            assert!(!repo.join("report").join(&name).exists(), "report/{name}: a report of a tree with no finished trial");
            continue;
        }
        for file in ["verdicts.json", "summary.csv", "summary.md"] {
            let fresh = std::fs::read_to_string(scratch.join(&name).join(file)).unwrap_or_else(|e| panic!("{name}/{file}: not written: {e}"));
            let committed = std::fs::read_to_string(repo.join("report").join(&name).join(file)).unwrap_or_else(|e| panic!("report/{name}/{file}: {e}"));
            assert!(fresh == committed, "report/{name}/{file} is not what `mcts-cem analyze results/{name}` gives: regenerate the report");
            checked += 1;
        }
    }
    assert!(checked >= 3 * 15, "every committed tree's tables: {checked}");
    let front = |dir: &Path, file: &str| std::fs::read_to_string(dir.join(file)).unwrap_or_else(|e| panic!("{file}: {e}"));
    for file in ["README.md", "claims.svg"] {
        assert!(front(&scratch, file) == front(&repo.join("report"), file), "report/{file} is not what analysing results/ gives: regenerate it");
    }
}

#[test]
fn every_committed_figure_prints_its_text_at_eight_points_or_more_at_six_and_a_half_inches() {
    // A figure printed 6.5 in (468 pt) wide: a text of `font-size` s px in a W-px-wide SVG
    // prints at s · 468 / W pt. Every text of every figure in report/ must reach 8 pt.
    let mut svgs = Vec::new();
    fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
        for entry in std::fs::read_dir(dir).into_iter().flatten().flatten() {
            let path = entry.path();
            if path.is_dir() {
                walk(&path, out);
            } else if path.extension().is_some_and(|e| e == "svg") {
                out.push(path);
            }
        }
    }
    walk(&crate::common::repo().join("report"), &mut svgs);
    assert!(svgs.len() > 50, "the report's figures: {}", svgs.len());
    let attribute = |tag: &str, name: &str| -> Option<f64> {
        let at = tag.find(&format!(" {name}=\""))? + name.len() + 3;
        tag[at..].split('"').next()?.trim_end_matches("px").parse().ok()
    };
    for svg in &svgs {
        let text = std::fs::read_to_string(svg).unwrap();
        let head = &text[text.find("<svg").unwrap()..];
        let width = attribute(&head[..head.find('>').unwrap()], "width").unwrap_or_else(|| panic!("{}: no width", svg.display()));
        let mut texts = 0;
        for tag in text.split("<text").skip(1).map(|t| &t[..t.find('>').unwrap_or(t.len())]) {
            let size = attribute(tag, "font-size").unwrap_or_else(|| panic!("{}: a text without a font-size", svg.display()));
            let points = size * 468.0 / width;
            assert!(points >= 8.0 - 1e-9, "{}: a {size} px text in a {width} px figure prints at {points:.1} pt", svg.display());
            texts += 1;
        }
        assert!(texts > 0, "{}: no text", svg.display());
    }
}
