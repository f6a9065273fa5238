//! `experiments/README.md` documents every manifest key the parser accepts. The accepted keys
//! are read from the parser itself (serde lists them when it rejects an unknown key), so a new
//! setting without documentation fails here.

use mcts_cem::env::EnvConfig;
use mcts_cem::experiment::Manifest;
use mcts_cem::plan::PlannerConfig;

/// The field names in serde's "unknown field `x`, expected `a`, `b` or `c`" message.
fn expected_fields(message: &str) -> Vec<String> {
    let Some((_, list)) = message.split_once("expected") else { return Vec::new() };
    list.split('`').skip(1).step_by(2).map(str::to_string).collect()
}

fn bogus_table() -> toml::Table {
    let mut t = toml::Table::new();
    t.insert("zz_not_a_key".into(), toml::Value::Integer(1));
    t
}

#[test]
fn experiments_readme_documents_every_manifest_key() {
    let readme = std::fs::read_to_string(crate::common::repo().join("experiments/README.md")).unwrap();
    let documented = |key: &str| readme.contains(&format!("| `{key}` |"));
    let mut missing = Vec::new();

    let top = Manifest::parse(std::path::Path::new("x.toml"), "zz_not_a_key = 1").unwrap_err().message;
    let top_keys = expected_fields(&top);
    assert!(top_keys.contains(&"planned_episodes".to_string()), "{top}");
    for name in EnvConfig::names() {
        assert!(readme.contains(&format!("`name = \"{name}\"`")), "section for env {name}");
        let err = EnvConfig::from_table(name, bogus_table()).unwrap_err();
        let keys = expected_fields(&err.message);
        assert!(keys.len() >= 2, "env {name}: the rejection lists its keys: {}", err.message);
        missing.extend(keys.into_iter().filter(|k| !documented(k)));
    }
    for kind in mcts_cem::plan::BUILT_IN.iter().map(|k| k.name()) {
        assert!(readme.contains(&format!("`kind = \"{kind}\"`")), "section for planner {kind}");
        let err = PlannerConfig::from_table(kind, bogus_table()).unwrap_err();
        let keys = expected_fields(&err.message);
        // `random` has no settings: serde then lists none.
        assert!(kind == "random" || !keys.is_empty(), "planner {kind}: the rejection lists its keys: {}", err.message);
        missing.extend(keys.into_iter().filter(|k| !documented(k)));
    }
    let model_err = mcts_cem::model::ModelConfig::from_table(bogus_table()).unwrap_err();
    let model_keys = expected_fields(&model_err.message);
    assert!(model_keys.contains(&"epochs".to_string()), "{}", model_err.message);
    missing.extend(model_keys.into_iter().filter(|k| !documented(k)));
    let sweep = "name='x'\nseeds=1\nplanned_episodes=1\n[[envs]]\nname='pendulum'\n[[planners]]\nkind='random'\n[[sweeps]]\nzz_not_a_key=1\n";
    let sweep_err = Manifest::parse(std::path::Path::new("x.toml"), sweep).unwrap_err().message;
    let sweep_keys = expected_fields(&sweep_err);
    assert!(sweep_keys.contains(&"values".to_string()), "{sweep_err}");
    missing.extend(top_keys.into_iter().chain(sweep_keys).filter(|k| !documented(k)));
    missing.extend(["kind", "label"].into_iter().filter(|k| !documented(k)).map(str::to_string));
    let tree_err: Result<mcts_cem::plan::TreeConfig, _> = mcts_cem::settings::deserialize_table(bogus_table());
    let tree_keys = expected_fields(&tree_err.unwrap_err().message);
    assert!(tree_keys.contains(&"simulations".to_string()) && tree_keys.contains(&"rollout_info_gain".to_string()), "{tree_keys:?}");
    missing.extend(tree_keys.into_iter().filter(|k| !documented(k)));
    assert!(missing.is_empty(), "undocumented manifest keys: {missing:?}");
}
