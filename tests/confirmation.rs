//! Confirmations (`kind = "confirmation"`): a base's configuration, unchanged, on fresh seeds,
//! judged by `[[claims]]` registered before the first trial. Each committed confirmation resolves
//! to its base's trials but for the manifest's name and the seed; a malformed one is refused like
//! any bad manifest (exit 2, file and key named); and every trial records the repository's HEAD
//! and the manifest's hash when it starts, which is what says whether its claims were registered
//! before it ran.

use crate::common::*;
use mcts_cem::experiment::{manifest_sha256, not_registered_before, Manifest, ManifestKind, Provenance, TrialConfig};
use std::path::Path;

/// A resolved configuration with what a confirmation may change blanked out.
fn less_name_and_seed(trial: &TrialConfig) -> serde_json::Value {
    let mut value = serde_json::to_value(trial).unwrap();
    value["manifest"] = serde_json::Value::Null;
    value["seed"] = serde_json::Value::Null;
    value
}

#[test]
fn each_committed_confirmation_runs_its_bases_trials_on_fresh_seeds() {
    let repo = repo();
    let mut files: Vec<_> = std::fs::read_dir(repo.join("experiments/confirm"))
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    assert_eq!(files.len(), 3, "{files:?}");
    for path in runnable(files, "confirmations") {
        let confirm = Manifest::load(&path).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(confirm.kind, ManifestKind::Confirmation, "{}", path.display());
        let base = confirm.base.as_deref().expect("a confirmation names its base");
        assert!(confirm.seeds.iter().all(|s| !base.seeds.contains(s)), "{}: fresh seeds only", path.display());
        assert!(!confirm.claims.is_empty());
        // Every planner the base's analysis holds runs again, each as the manifest that defines it
        // resolves it, seed for seed.
        let trials = confirm.trials().unwrap();
        assert_eq!(trials.len(), base.paired_labels().len() * confirm.seeds.len() * confirm.envs.len(), "{}", path.display());
        for trial in &trials {
            let owner = std::iter::once(base).chain(base.bases()).find(|m| m.planners.iter().any(|p| p.label == trial.planner_label)).unwrap();
            let theirs = owner.trials().unwrap().into_iter().find(|t| t.planner_label == trial.planner_label && t.env == trial.env).unwrap();
            assert_eq!(less_name_and_seed(trial), less_name_and_seed(&theirs), "{}: {}", path.display(), trial.id());
            // … and the committed pilot trial ran exactly that configuration.
            let committed = repo.join("results").join(&owner.name).join(trial.env.name()).join(&trial.planner_label).join(format!("seed-{}.json", theirs.seed));
            let p: Provenance = serde_json::from_str(&std::fs::read_to_string(&committed).unwrap()).unwrap();
            assert_eq!(less_name_and_seed(&p.config), less_name_and_seed(trial), "{}", committed.display());
        }
    }
}

const BASE: &str = r#"
name = "base"
seeds = [0, 1]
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
kind = "random"
label = "random"

[[planners]]
kind = "cem"
label = "cem"
horizon = 2
iterations = 2
candidates = 12
top_k = 3
"#;

const CONFIRM: &str = r#"
name = "confirm"
kind = "confirmation"
base = "base.toml"
seeds = [2, 3]

[[planners]]
label = "random"

[[planners]]
label = "cem"

[[claims]]
id = "cem-beats-random"
claim = "CEM ends above random actions"
a = "cem"
b = "random"
metric = "return"
window = "last-20%"
hypothesis = "greater"
alpha = 0.025
registered = "before"
source = "stated here"
"#;

#[test]
fn malformed_confirmations_and_claims_exit_2_naming_the_key() {
    let dir = tempfile::tempdir().unwrap();
    write_manifest(dir.path(), "base.toml", BASE);
    let replace = |from: &str, to: &str| {
        assert!(CONFIRM.contains(from), "case setup: {from}");
        CONFIRM.replace(from, to)
    };
    let claims_at = CONFIRM.find("[[claims]]").unwrap();
    let cases: Vec<(&str, String, &str)> = vec![
        ("unknown kind", replace("kind = \"confirmation\"", "kind = \"confirmatory\""), "confirmatory"),
        ("no base", replace("base = \"base.toml\"\n", ""), "needs a `base`"),
        ("a pilot seed", replace("seeds = [2, 3]", "seeds = [1, 2]"), "1 also is the base's"),
        ("a seed count", replace("seeds = [2, 3]", "seeds = 2"), "explicitly"),
        ("no seeds", replace("seeds = [2, 3]\n", ""), "seeds"),
        ("its own episodes", replace("seeds = [2, 3]", "seeds = [2, 3]\nplanned_episodes = 3"), "planned_episodes"),
        ("its own model", format!("{}\n[model]\nensemble_size = 5\nhidden = 8\nepochs = 2\nbatch_size = 8\n", &CONFIRM[..claims_at]), "model"),
        ("a planner with settings", replace("label = \"cem\"", "label = \"cem\"\nkind = \"cem\""), "by `label` alone"),
        ("a planner the base lacks", replace("label = \"cem\"", "label = \"mppi\""), "names no planner of the base"),
        ("no claims", CONFIRM[..claims_at].to_string(), "claims"),
        ("registered after", replace("registered = \"before\"", "registered = \"after\""), "registered"),
        ("registered misspelt", replace("registered = \"before\"", "registered = \"befor\""), "registered"),
        ("unknown claim key", replace("alpha = 0.025", "alpha = 0.025\nmargn = 3.0"), "margn"),
        ("a claim's planner unknown", replace("b = \"random\"", "b = \"mcts-random\""), "mcts-random"),
        ("alpha out of range", replace("alpha = 0.025", "alpha = 0.9"), "alpha"),
        ("another alpha than the family's", replace("alpha = 0.025", "alpha = 0.05"), "must be 0.025"),
        ("one fresh seed", replace("seeds = [2, 3]", "seeds = [2]"), "two at least"),
        ("an equivalence without a margin", replace("hypothesis = \"greater\"", "hypothesis = \"equivalent\""), "margin"),
        ("a margin on a one-sided claim", replace("alpha = 0.025", "alpha = 0.025\nmargin = 2.0"), "margin"),
        ("an unknown metric", replace("metric = \"return\"", "metric = \"regret\""), "regret"),
        ("an unknown window", replace("window = \"last-20%\"", "window = \"last-10%\""), "last-10%"),
        ("two claims, one id", format!("{CONFIRM}{}", &CONFIRM[claims_at..]), "id"),
    ];
    assert_each_refused(dir.path(), &cases);
    // A manifest in a `confirm/` folder is a confirmation by its folder: without a base, refused too.
    let folder = dir.path().join("confirm");
    std::fs::create_dir_all(&folder).unwrap();
    let out = run(&write_manifest(&folder, "no-base.toml", BASE), &dir.path().join("results"), &[], &[]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(stderr(&out).contains("no-base.toml") && stderr(&out).contains("needs a `base`"), "{}", stderr(&out));
    // The well-formed one loads, its planners the base's.
    let ok = Manifest::load(&write_manifest(dir.path(), "ok.toml", CONFIRM)).unwrap();
    assert_eq!(ok.kind, ManifestKind::Confirmation);
    assert_eq!(
        ok.planners.iter().map(|p| p.config.clone()).collect::<Vec<_>>(),
        ok.base.as_ref().unwrap().planners.iter().map(|p| p.config.clone()).collect::<Vec<_>>()
    );
}

fn git(dir: &Path, args: &[&str]) {
    let out = std::process::Command::new("git").arg("-C").arg(dir).args(args).output().expect("git runs (the registration check needs it)");
    assert!(out.status.success(), "git {args:?}: {}", String::from_utf8_lossy(&out.stderr));
}

fn commit_all(dir: &Path, message: &str) {
    git(dir, &["add", "-A"]);
    git(dir, &["-c", "user.name=t", "-c", "user.email=t@t", "commit", "-q", "-m", message]);
}

/// A scratch git repository holding the base and the confirmation, both committed (the
/// confirmation registered before any trial): (the repository, the base's path, the confirmation's).
fn registered_repository() -> (tempfile::TempDir, std::path::PathBuf, std::path::PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    git(dir.path(), &["init", "-q"]);
    let base = write_manifest(dir.path(), "base.toml", BASE);
    let manifest = write_manifest(dir.path(), "confirm.toml", CONFIRM);
    commit_all(dir.path(), "register the confirmation");
    (dir, base, manifest)
}

fn registrations(results: &Path) -> Vec<Provenance> {
    ["random", "cem"]
        .iter()
        .flat_map(|p| [2, 3].map(|s| results.join("confirm/pendulum").join(p).join(format!("seed-{s}.json"))))
        .map(|f| serde_json::from_str(&std::fs::read_to_string(&f).unwrap_or_else(|e| panic!("{}: {e}", f.display()))).unwrap())
        .collect()
}

#[test]
fn a_trial_records_head_and_manifest_hash_at_its_start_and_the_check_reads_them() {
    let (dir, _, manifest) = registered_repository();
    let repo = dir.path();
    let results = repo.join("results");
    let out = run(&manifest, &results, &["--threads", "2"], &[]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let trials = registrations(&results);
    let head = String::from_utf8(std::process::Command::new("git").arg("-C").arg(repo).args(["rev-parse", "HEAD"]).output().unwrap().stdout).unwrap();
    let commit = String::from_utf8(
        std::process::Command::new("git").arg("-C").arg(repo).args(["log", "-1", "--format=%H", "--", "confirm.toml"]).output().unwrap().stdout,
    )
    .unwrap();
    for p in &trials {
        let r = p.registration.as_ref().expect("every new trial records its registration");
        assert_eq!(r.head.as_deref(), Some(head.trim()));
        assert_eq!(r.manifest_commit.as_deref(), Some(commit.trim()), "the manifest was committed and unmodified at the start");
        assert_eq!(r.manifest_sha256, manifest_sha256(&manifest));
    }
    let records: Vec<_> = trials.iter().map(|p| p.registration.as_ref()).collect();
    assert_eq!(not_registered_before(&manifest_sha256(&manifest), &records), None, "committed, then run: registered before");

    // Changed after the trials began: not registered before.
    std::fs::write(&manifest, CONFIRM.replace("alpha = 0.025", "alpha = 0.05")).unwrap();
    let why = not_registered_before(&manifest_sha256(&manifest), &records).expect("an edited manifest is caught");
    assert!(why.contains("changed after its trials began"), "{why}");
    std::fs::write(&manifest, CONFIRM).unwrap();
    // Run before it was committed (and committed, unchanged, only afterwards): not registered.
    let late = tempfile::tempdir().unwrap();
    git(late.path(), &["init", "-q"]);
    write_manifest(late.path(), "base.toml", BASE);
    commit_all(late.path(), "before the manifest");
    let late_manifest = write_manifest(late.path(), "confirm.toml", CONFIRM);
    let late_results = late.path().join("results");
    let out = run(&late_manifest, &late_results, &["--threads", "2"], &[]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    commit_all(late.path(), "the manifest, after its run");
    let late_trials = registrations(&late_results);
    assert!(late_trials.iter().all(|p| p.registration.as_ref().is_some_and(|r| r.manifest_commit.is_none())));
    let records: Vec<_> = late_trials.iter().map(|p| p.registration.as_ref()).collect();
    let why = not_registered_before(&manifest_sha256(&late_manifest), &records).expect("a manifest committed after its run is caught");
    assert!(why.contains("not committed"), "{why}");
    // Same trials, same bytes: the record is part of the provenance but never of the results.
    assert_eq!(result_csvs(&results.join("confirm")), result_csvs(&late_results.join("confirm")));
}

/// The last planned episode's return of each seed's trial (the last-20% window of 2 planned
/// episodes), from `seed-<k>.csv`.
fn last_returns(dir: &Path, seeds: &[u64]) -> Vec<f64> {
    seeds
        .iter()
        .map(|s| {
            let csv = Csv::read(&dir.join(format!("seed-{s}.csv")));
            let col = csv.col("return");
            csv.rows.last().unwrap()[col].parse().unwrap()
        })
        .collect()
}

#[test]
fn a_confirmation_is_judged_on_its_fresh_seeds_with_its_pilot_beside_it_and_its_trials_are_its_bases() {
    let (dir, base, manifest) = registered_repository();
    let repo = dir.path();
    let results = repo.join("results");
    for m in [&base, &manifest] {
        let out = run(m, &results, &["--threads", "2"], &[]);
        assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    }
    // Seed 2 of the confirmation is seed 2 of its base, byte for byte (no stream names the manifest).
    let same = write_manifest(repo, "base-seed-2.toml", &BASE.replace("name = \"base\"", "name = \"base-seed-2\"").replace("seeds = [0, 1]", "seeds = [2]"));
    let out = run(&same, &results, &[], &[]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    for planner in ["random", "cem"] {
        let file = format!("pendulum/{planner}/seed-2.csv");
        assert_eq!(std::fs::read(results.join("confirm").join(&file)).unwrap(), std::fs::read(results.join("base-seed-2").join(&file)).unwrap(), "{file}");
    }

    let report = repo.join("report");
    let analyze = |name: &str| {
        let out = bin().arg("analyze").arg(results.join(name)).arg("--report").arg(&report).output().unwrap();
        assert_eq!(out.status.code(), Some(0), "analyze {name}: {}", stderr(&out));
    };
    analyze("base");
    analyze("confirm");
    let verdicts: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(report.join("confirm/verdicts.json")).unwrap()).unwrap();
    let row = &verdicts["confirmations"][0];
    assert_eq!(row["id"], "cem-beats-random");
    assert_eq!(row["fresh"]["seeds"], serde_json::json!([2, 3]), "judged on the fresh seeds");
    assert_eq!(row["pilot"]["seeds"], serde_json::json!([0, 1]), "the pilot, the base's seeds");
    assert!(row.get("not_registered").is_none(), "{row}");
    // The per-seed differences are the CSVs' last-20% returns, CEM − random.
    for (set, seeds, from) in [("fresh", [2, 3], "confirm"), ("pilot", [0, 1], "base")] {
        let (a, b) = (last_returns(&results.join(from).join("pendulum/cem"), &seeds), last_returns(&results.join(from).join("pendulum/random"), &seeds));
        let want: Vec<f64> = a.iter().zip(&b).map(|(a, b)| a - b).collect();
        let got: Vec<f64> = row[set]["per_seed"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
        close(&got, &want, set);
        // Its p is the one-sided t test of the registered hypothesis on exactly these.
        let p = mcts_cem::analysis::stats::one_sided_t(&want, 0.0, mcts_cem::analysis::stats::Side::Greater).p;
        close(&[row[set]["p"].as_f64().unwrap()], &[p], &format!("{set} p"));
    }
    let front = std::fs::read_to_string(report.join("README.md")).unwrap();
    assert!(front.contains("## Confirmation\n"), "{front}");
    assert!(front.contains("| `cem-beats-random` ([confirm](confirm/summary.md)) | cem − random > 0"), "{front}");
    assert!(front.contains("Confirmations on fresh seeds"), "the headline names it");
    // The family is this folder's one registered test, all its seeds in: a final verdict, its
    // word the Holm-adjusted p's (here m = 1, so the fresh p itself) against α.
    let p = row["fresh"]["p"].as_f64();
    let want = match p {
        Some(p) if p <= 0.025 => "| **confirmed** |",
        Some(_) => "| **not confirmed** |",
        None => "| **not testable (fewer than two seeds, or no spread)** |",
    };
    assert!(front.contains(want), "fresh p {p:?}: {want}: {front}");

    // Edited after its trials began: the report says it was not registered before, and judges nothing.
    std::fs::write(&manifest, CONFIRM.replace("CEM ends above random actions", "CEM ends above random actions (edited)")).unwrap();
    analyze("confirm");
    let front = std::fs::read_to_string(report.join("README.md")).unwrap();
    assert!(front.contains("no verdict: not registered before its run (the manifest changed after its trials began"), "{front}");
}
