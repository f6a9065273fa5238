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
    let claim_err = mcts_cem::experiment::claim_spec::ClaimSpec::from_table(bogus_table(), 1, &["pendulum"], &[]).unwrap_err();
    let claim_keys = expected_fields(&claim_err.message);
    assert!(claim_keys.contains(&"hypothesis".to_string()), "{}", claim_err.message);
    // `a` and `b` share a row.
    let shared_row = |k: &str| ["a", "b"].contains(&k) && readme.contains("| `a`, `b` |");
    missing.extend(claim_keys.into_iter().filter(|k| !documented(k) && !shared_row(k)));
    assert!(missing.is_empty(), "undocumented manifest keys: {missing:?}");
}

/// Every tracked text file (results aside) outside `target/`, for the citation checks.
fn tracked_text_files() -> Vec<(String, String)> {
    let out = std::process::Command::new("git").args(["ls-files", "-z"]).output().expect("git ls-files");
    String::from_utf8_lossy(&out.stdout)
        .split('\0')
        .filter(|p| !p.is_empty() && !p.starts_with("results/"))
        .filter_map(|p| std::fs::read_to_string(p).ok().map(|text| (p.to_string(), text)))
        .collect()
}

#[test]
fn every_design_citation_names_a_section_of_docs_design_md_and_none_points_outside_the_repository() {
    let design = std::fs::read_to_string("docs/design.md").unwrap();
    let sections: Vec<String> = design.lines().filter_map(|l| l.strip_prefix("## ")).filter_map(|h| h.split('.').next().map(str::to_string)).collect();
    let mut cited = 0;
    for (path, text) in tracked_text_files() {
        // The names of the notes a clone does not have, built here so this file does not cite them.
        for outside in [["DESIGN", ".md"].concat(), ["../", "shared"].concat()] {
            assert!(!text.contains(&outside), "{path} cites `{outside}`, which is not in the repository");
        }
        let citation = ["docs/design.md ", "§"].concat(); // (not written whole, so this file cites nothing)
        for (at, _) in text.match_indices(&citation) {
            let n: String = text[at + citation.len()..].chars().take_while(char::is_ascii_digit).collect();
            assert!(sections.contains(&n), "{path} cites {citation}{n}, which has no such section ({sections:?})");
            cited += 1;
        }
    }
    assert!(cited > 50, "the code cites docs/design.md {cited} times");
}

#[test]
fn the_readme_opens_with_the_generated_headline_of_the_report() {
    let readme = std::fs::read_to_string("README.md").unwrap();
    let report = std::fs::read_to_string("report/README.md").unwrap();
    let (open, close) = ("<!-- headline:", "<!-- /headline -->");
    let start = readme.find(open).expect("README.md has the headline block");
    let block = &readme[start..readme.find(close).expect("the block is closed")];
    let copied = block.split_once("-->\n").map_or("", |(_, rest)| rest).trim();
    let copied = copied.strip_prefix("**What the replication found** (from `report/README.md`, generated):").unwrap_or(copied).trim();
    let heading = "## What the replication found\n";
    let generated = report.split_once(heading).expect("report/README.md has the headline").1;
    let generated = generated[..generated.find("\n## ").unwrap_or(generated.len())].trim();
    assert!(!generated.is_empty());
    assert_eq!(copied, generated, "README.md's headline is not report/README.md's: copy the generated one");
    let first_screen: String = readme.lines().take(40).collect::<Vec<_>>().join("\n");
    assert!(first_screen.contains(generated.lines().next().unwrap()), "the headline is on the README's first screen");
}

#[test]
fn the_readme_is_short_and_its_first_ablation_is_a_manifest_that_loads() {
    let repo = crate::common::repo();
    let readme = std::fs::read_to_string(repo.join("README.md")).unwrap();
    assert!(readme.lines().count() <= 120, "README.md has {} lines; the rest belongs in docs/usage.md", readme.lines().count());
    assert!(readme.contains("make smoke") && readme.contains("make test"), "the two commands");
    let usage = std::fs::read_to_string(repo.join("docs/usage.md")).unwrap();
    for section in ["## Environments", "## Running experiments", "## Benchmarks", "## Layout"] {
        assert!(usage.contains(section), "docs/usage.md: {section}");
    }
    // The "first ablation" manifest, as printed, loads where the README says to save it.
    let block = readme.split("```toml\n").nth(1).and_then(|rest| rest.split("\n```").next()).expect("a toml block");
    let path = repo.join("experiments/ablations/my_lambda.toml");
    let manifest = mcts_cem::experiment::Manifest::parse(&path, block).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(manifest.trials().unwrap().len(), 10, "two λ values × five seeds, as the README says");
}

#[test]
fn the_analysis_modules_import_each_other_without_a_circle() {
    // Read from their code (before any test module): every `super::<module>` and
    // `crate::analysis::<module>` a file names is an edge; a depth-first search finds any cycle.
    let dir = crate::common::repo().join("src/analysis");
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .flatten()
        .filter_map(|e| e.file_name().to_str()?.strip_suffix(".rs").map(String::from))
        .filter(|n| n != "mod")
        .collect();
    names.sort();
    let edges: Vec<Vec<usize>> = names
        .iter()
        .map(|name| {
            let text = std::fs::read_to_string(dir.join(format!("{name}.rs"))).unwrap();
            let code = text.split("#[cfg(test)]").next().unwrap();
            let named = |prefix: &str| -> Vec<String> {
                code.match_indices(prefix)
                    .map(|(i, _)| code[i + prefix.len()..].chars().take_while(|c| c.is_ascii_lowercase() || *c == '_').collect())
                    .collect()
            };
            let mut to: Vec<usize> = named("super::")
                .into_iter()
                .chain(named("crate::analysis::"))
                .filter_map(|n| names.iter().position(|m| *m == n))
                .filter(|&k| names[k] != *name)
                .collect();
            to.sort();
            to.dedup();
            to
        })
        .collect();
    // 0 unvisited, 1 on the current path, 2 done.
    fn visit(v: usize, edges: &[Vec<usize>], state: &mut [u8], path: &mut Vec<usize>) -> Option<Vec<usize>> {
        state[v] = 1;
        path.push(v);
        for &w in &edges[v] {
            if state[w] == 1 {
                let from = path.iter().position(|&p| p == w).unwrap();
                return Some(path[from..].iter().copied().chain([w]).collect());
            }
            if state[w] == 0 {
                if let Some(cycle) = visit(w, edges, state, path) {
                    return Some(cycle);
                }
            }
        }
        path.pop();
        state[v] = 2;
        None
    }
    let mut state = vec![0u8; names.len()];
    for v in 0..names.len() {
        if state[v] == 0 {
            if let Some(cycle) = visit(v, &edges, &mut state, &mut Vec::new()) {
                let words: Vec<&str> = cycle.iter().map(|&k| names[k].as_str()).collect();
                panic!("analysis/ imports in a circle: {}", words.join(" → "));
            }
        }
    }
    assert!(names.len() > 20 && edges.iter().any(|e| !e.is_empty()), "the modules were read: {names:?}");
}
