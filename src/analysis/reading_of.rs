//! What a reading's analysis knows of its manifest chain: its bases' names and the budget words
//! of the run at the root, from the settings each manifest's text marks (`# REDUCED`,
//! `# THE READING`).

use crate::experiment::ManifestKind;

/// What a reading's analysis knows of its manifest: its bases' names, nearest first, and the
/// budget words of the run at the root of the chain.
pub struct ReadingOf {
    pub bases: Vec<String>,
    pub budget: String,
}

impl ReadingOf {
    /// The root base's budget words (the paper's, or the reduced values its text marks), less
    /// the values the reading's own text marks `# THE READING`.
    pub fn new(manifest: &crate::experiment::Manifest, reading_text: &str) -> ReadingOf {
        let bases: Vec<String> = manifest.bases().map(|b| b.name.clone()).collect();
        let root = manifest.bases().last().expect("a reading has a base");
        // What this manifest and every reading between it and the root changed (a reading of a
        // reading, or a baselines manifest based on one, keeps none of the root's values they set).
        let mut changed = marked_values(reading_text, "THE READING");
        for base in manifest.bases().take(manifest.bases().count().saturating_sub(1)) {
            changed.extend(marked_values(&std::fs::read_to_string(&base.path).unwrap_or_default(), "THE READING"));
        }
        let budget = match ManifestKind::of(&root.path.to_string_lossy()) {
            ManifestKind::Reduced => {
                let text = std::fs::read_to_string(&root.path).unwrap_or_default();
                let kept: Vec<String> = marked_values(&text, "REDUCED").into_iter().filter(|v| !changed.iter().any(|c| key(c) == key(v))).collect();
                format!("reduced, its base's: {}", kept.join(", "))
            }
            _ => "the paper's".into(),
        };
        ReadingOf { bases, budget }
    }
}

/// The setting's key in "key value".
fn key(value: &str) -> &str {
    value.split(' ').next().unwrap_or("")
}

/// The values a reduced-budget manifest's text marks `# REDUCED` ("planned_episodes 30, epochs
/// 25"), each once, in the file's order.
pub(super) fn reduced_values(text: &str) -> String {
    marked_values(text, "REDUCED").join(", ")
}

/// "key value" of every setting whose comment starts with `marker`, each once, in order.
pub(super) fn marked_values(text: &str, marker: &str) -> Vec<String> {
    let mut values: Vec<String> = Vec::new();
    for line in text.lines() {
        let Some((setting, comment)) = line.split_once('#') else { continue };
        let Some((key, value)) = setting.split_once('=') else { continue };
        if comment.trim_start().starts_with(marker) {
            let v = format!("{} {}", key.trim(), value.trim());
            if !values.contains(&v) {
                values.push(v);
            }
        }
    }
    values
}
