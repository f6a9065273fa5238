//! `mcts-cem explain` re-runs one decision of a finished trial to the recorded action, bit for
//! bit, and lays it open (CEM iterations, the search tree) as JSON and figures.

use crate::common::*;

#[test]
fn explain_reproduces_a_recorded_decision_and_draws_it_and_a_changed_record_is_caught() {
    let dir = tempfile::tempdir().unwrap();
    let results = dir.path().join("results");
    // A tiny MCTS-CEM trial (the checkpoint fixture's manifest), run to its end.
    let out = run(&repo().join("tests/fixtures/checkpoint/tiny.toml"), &results, &[], &[]);
    assert!(out.status.success(), "{}", stderr(&out));
    let trial = results.join("checkpoint-fixture/pendulum/mcts-cem");
    let report = dir.path().join("report");
    let json = dir.path().join("decision.json");
    let explain = |extra: &[&str]| {
        bin().arg("explain").arg(trial.join("seed-0.json")).args(["--episode", "2", "--step", "3", "--report"]).arg(&report).args(extra).output().unwrap()
    };
    let out = explain(&["--json", json.to_str().unwrap()]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(stdout(&out).contains("reproduced"), "{}", stdout(&out));

    let data: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(data["matches"], true);
    assert_eq!(data["results"], "checkpoint-fixture", "the manifest's results directory");
    assert_eq!(data["cem"]["iterations"].as_array().unwrap().len(), 2, "the manifest's 2 CEM iterations");
    assert_eq!(data["cem"]["iterations"][0]["elite_returns"].as_array().unwrap().len(), 3, "top_k = 3");
    let nodes = data["tree"]["nodes"].as_array().unwrap();
    assert_eq!(nodes[0]["visits"], 6, "6 simulations through the root");
    assert!(data["tree"]["chosen_path"].as_array().unwrap().len() >= 2);
    // The recorded action is the trajectory file's row (episode 2, step 3).
    let trajectory = std::fs::read_to_string(trial.join("trajectory-0.csv")).unwrap();
    let row = trajectory.lines().find(|l| l.starts_with("2,plan,3,")).unwrap();
    let recorded: f64 = row.split(',').nth(6).unwrap().parse().unwrap();
    assert_eq!(data["recorded_action"][0].as_f64().unwrap().to_bits(), recorded.to_bits());
    for figure in ["cem", "tree"] {
        let svg = std::fs::read_to_string(report.join(format!("explain/checkpoint-fixture-pendulum-mcts-cem-seed-0-episode-2-step-3-{figure}.svg"))).unwrap();
        assert!(svg.contains("<circle") || svg.contains("<polyline"), "{figure}: drawn");
        assert!(svg.contains("checkpoint-fixture: pendulum/mcts-cem/seed-0, episode 2"), "{figure}: the title names the manifest's trial");
    }

    // A record the re-run cannot reproduce (the action edited): exit 1 with both actions.
    let edited = trajectory.replace(row, &row.replacen(&format!(",{recorded},"), ",0.123,", 1));
    assert_ne!(edited, trajectory);
    std::fs::write(trial.join("trajectory-0.csv"), edited).unwrap();
    let out = explain(&[]);
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    assert!(stderr(&out).contains("not reproduced") && stderr(&out).contains("0.123"), "{}", stderr(&out));
    // Bad input: a seed episode.
    let out = bin().arg("explain").arg(trial.join("seed-0.json")).args(["--episode", "0", "--step", "0", "--report"]).arg(&report).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("seed episode"), "{}", stderr(&out));
}

#[test]
fn the_committed_decision_figures_are_what_redrawing_their_committed_json_gives() {
    // `report/explain/` holds each decision's JSON (`explain --json`) and its figures: drawing
    // them again from the JSON, without re-running the decision, gives the same files.
    let dir = tempfile::tempdir().unwrap();
    let committed = repo().join("report/explain");
    let mut redrawn = 0;
    for entry in std::fs::read_dir(&committed).unwrap() {
        let json = entry.unwrap().path();
        if json.extension().and_then(|e| e.to_str()) != Some("json") {
            continue;
        }
        let out = bin().arg("explain").arg("--redraw").arg(&json).arg("--report").arg(dir.path()).output().unwrap();
        assert!(out.status.success(), "{}", stderr(&out));
        let stem = json.file_stem().unwrap().to_str().unwrap();
        for figure in ["cem", "tree"] {
            let name = format!("{stem}-{figure}.svg");
            let (ours, theirs) = (std::fs::read(dir.path().join("explain").join(&name)), std::fs::read(committed.join(&name)));
            assert_eq!(ours.is_ok(), theirs.is_ok(), "{name}: drawn again exactly when committed");
            if let (Ok(ours), Ok(theirs)) = (ours, theirs) {
                assert!(ours == theirs, "report/explain/{name} is not what `explain --redraw` draws from its JSON: redraw it");
                redrawn += 1;
            }
        }
    }
    assert!(redrawn >= 4, "the committed decisions: {redrawn} figures");
    // Bad input: a JSON that is not a decision's.
    let other = dir.path().join("other.json");
    std::fs::write(&other, "{\"episode\": 3}").unwrap();
    let out = bin().arg("explain").arg("--redraw").arg(&other).arg("--report").arg(dir.path()).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("not a decision's JSON") && stderr(&out).contains("other.json"), "{}", stderr(&out));
}
