//! What a manifest is for, which decides how its results are analysed: the paper's runs, a
//! reduced budget, a reading, a confirmation, an ablation, baselines, an extension, the smoke run.
//!
//! A manifest may say so itself (`kind = "confirmation"`); one that does not is classed by the
//! folder it lives in (`experiments/readings/` → a reading), as every manifest was before the
//! key existed.

use serde::{Deserialize, Serialize};
use std::path::Path;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ManifestKind {
    /// `experiments/paper/`: the paper's budget; its claims are tested.
    Paper,
    /// `experiments/paper-2core/`: reduced budgets; its claims are tested, and the budget says so.
    Reduced,
    /// `experiments/ablations/`: one finding line per ablation.
    Ablation,
    /// `experiments/readings/`: the claims tested again under one of the paper's open readings
    /// (or the reduced budget's choices), paired with the base's trials; shown beside the base.
    Reading,
    /// `experiments/confirm/`: fresh seeds of a base manifest, judged alone by the tests its
    /// `[[claims]]` registered before the first trial; the base's seeds are the pilot.
    Confirmation,
    /// `experiments/baselines/`: planners beyond the paper beside its own, paired per seed; no
    /// claim of the paper is judged on them.
    Baseline,
    /// A task beyond the paper's four, with claims of its own.
    Extension,
    /// The end-to-end check (`experiments/smoke.toml` declares it).
    Smoke,
    Other,
}

/// The values of a manifest's `kind` key, with the kind each names.
pub const KIND_NAMES: [(&str, ManifestKind); 8] = [
    ("paper", ManifestKind::Paper),
    ("reduced", ManifestKind::Reduced),
    ("reading", ManifestKind::Reading),
    ("confirmation", ManifestKind::Confirmation),
    ("ablation", ManifestKind::Ablation),
    ("baselines", ManifestKind::Baseline),
    ("extension", ManifestKind::Extension),
    ("smoke", ManifestKind::Smoke),
];

impl ManifestKind {
    /// The kind a manifest's `kind = "…"` names.
    pub fn named(name: &str) -> Option<ManifestKind> {
        KIND_NAMES.iter().find(|(n, _)| *n == name).map(|(_, k)| *k)
    }

    /// The kind of a manifest that declares none, from the folder it lives in.
    pub fn of_folder(manifest_file: &Path) -> ManifestKind {
        match manifest_file.parent().and_then(|d| d.file_name()).and_then(|n| n.to_str()) {
            Some("paper") => ManifestKind::Paper,
            Some("paper-2core") => ManifestKind::Reduced,
            Some("ablations") => ManifestKind::Ablation,
            Some("readings") => ManifestKind::Reading,
            Some("confirm") => ManifestKind::Confirmation,
            Some("baselines") => ManifestKind::Baseline,
            _ => ManifestKind::Other,
        }
    }

    /// The kind of the manifest at `manifest_file`: its `kind` key where it has one (read
    /// tolerantly: an unreadable file falls back to its folder), else its folder's.
    pub fn of(manifest_file: &str) -> ManifestKind {
        let path = Path::new(manifest_file);
        let declared = std::fs::read_to_string(path)
            .ok()
            .and_then(|text| text.parse::<toml::Table>().ok())
            .and_then(|table| table.get("kind").and_then(|k| k.as_str()).and_then(ManifestKind::named));
        declared.unwrap_or_else(|| ManifestKind::of_folder(path))
    }

    pub fn tests_claims(self) -> bool {
        matches!(self, ManifestKind::Paper | ManifestKind::Reduced | ManifestKind::Reading)
    }

    /// A manifest of this kind may name a `base` whose committed trials it is analysed with.
    pub fn pairs_with_base(self) -> bool {
        matches!(self, ManifestKind::Reading | ManifestKind::Baseline)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_declared_kind_wins_over_the_folder_and_the_folder_decides_otherwise() {
        let dir = tempfile::tempdir().unwrap();
        let readings = dir.path().join("readings");
        std::fs::create_dir(&readings).unwrap();
        let declared = readings.join("a.toml");
        std::fs::write(&declared, "kind = \"confirmation\"\nname = \"a\"\n").unwrap();
        let plain = readings.join("b.toml");
        std::fs::write(&plain, "name = \"b\"\n").unwrap();
        assert_eq!(ManifestKind::of(declared.to_str().unwrap()), ManifestKind::Confirmation);
        assert_eq!(ManifestKind::of(plain.to_str().unwrap()), ManifestKind::Reading);
        assert_eq!(ManifestKind::of("/nonexistent/confirm/x.toml"), ManifestKind::Confirmation);
        assert_eq!(ManifestKind::of("/tmp/scratch/x.toml"), ManifestKind::Other);
        for (name, kind) in KIND_NAMES {
            assert_eq!(ManifestKind::named(name), Some(kind));
        }
    }
}
