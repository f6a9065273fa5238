//! `mcts-cem merge OUT DIR...`: combine results trees copied back from separate machines into
//! one, refusing anything ambiguous. Every check runs before a file is written.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use super::atomic::write_atomic;
use super::manifest::Manifest;
use super::provenance::{Provenance, TrialStatusTag};
use super::store::TrialPaths;
use crate::error::InputError;

/// One trial found in a tree: its directory relative to the tree's root, its seed value, the
/// tree it came from, and its provenance.
struct Found {
    rel_dir: PathBuf,
    seed: String,
    root: PathBuf,
    provenance: Provenance,
}

impl Found {
    fn files(&self) -> Vec<String> {
        let k = &self.seed;
        vec![format!("seed-{k}.csv"), format!("timing-{k}.csv"), format!("trajectory-{k}.csv"), format!("seed-{k}.json"), format!("seed-{k}.ckpt")]
    }

    fn id(&self) -> String {
        format!("{}/seed-{}", self.rel_dir.display(), self.seed)
    }
}

fn walk(root: &Path, dir: &Path, out: &mut Vec<Found>) -> Result<(), InputError> {
    let entries = std::fs::read_dir(dir).map_err(|e| InputError::new(format!("{}: {e}", dir.display())))?;
    let mut entries: Vec<PathBuf> = entries.flatten().map(|e| e.path()).collect();
    entries.sort();
    for path in entries {
        let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("").to_string();
        if path.is_dir() {
            if !name.starts_with("stale-") && !name.starts_with('.') {
                walk(root, &path, out)?;
            }
            continue;
        }
        let Some(seed) = name.strip_prefix("seed-").and_then(|n| n.strip_suffix(".json")) else { continue };
        let text = std::fs::read_to_string(&path).map_err(|e| InputError::new(format!("{}: {e}", path.display())))?;
        let provenance: Provenance = serde_json::from_str(&text).map_err(|e| InputError::new(format!("{}: not a trial's provenance: {e}", path.display())))?;
        let rel_dir = path.parent().unwrap().strip_prefix(root).unwrap().to_path_buf();
        out.push(Found { rel_dir, seed: seed.to_string(), root: root.to_path_buf(), provenance });
    }
    Ok(())
}

fn read(path: &Path) -> Option<Vec<u8>> {
    std::fs::read(path).ok()
}

/// Merge `dirs` (results roots, each holding `<manifest>/<env>/<planner>/…`) into `out`. With
/// `manifest`, every one of its trials must be there, complete, under the same configuration
/// hash, and nothing else. Returns the number of trials merged.
pub fn merge(out: &Path, dirs: &[PathBuf], manifest: Option<&Manifest>) -> Result<usize, InputError> {
    let mut found = Vec::new();
    for dir in dirs {
        if !dir.is_dir() {
            return Err(InputError::new(format!("{}: not a results directory", dir.display())));
        }
        walk(dir, dir, &mut found)?;
    }
    // The same trial in two trees: fine only if it is the same result.
    let mut trials: BTreeMap<String, &Found> = BTreeMap::new();
    for f in &found {
        match trials.get(&f.id()) {
            None => {
                trials.insert(f.id(), f);
            }
            Some(first) => {
                let csv = format!("seed-{}.csv", f.seed);
                let same = first.provenance.config_hash == f.provenance.config_hash
                    && read(&first.root.join(&first.rel_dir).join(&csv)) == read(&f.root.join(&f.rel_dir).join(&csv));
                if !same {
                    return Err(InputError::new(format!(
                        "trial {} is in both {} and {} with different results or configurations; \
                         remove one copy and merge again",
                        f.id(),
                        first.root.display(),
                        f.root.display()
                    )));
                }
            }
        }
    }
    if let Some(manifest) = manifest {
        let mut expected = BTreeMap::new();
        for t in manifest.trials()? {
            let paths = TrialPaths::new(Path::new(""), &t);
            expected.insert(format!("{}/seed-{}", paths.dir.display(), t.seed), t.hash());
        }
        let missing: Vec<&String> = expected.keys().filter(|id| !trials.contains_key(*id)).collect();
        let unfinished: Vec<&String> =
            trials.iter().filter(|(id, f)| expected.contains_key(*id) && f.provenance.status != TrialStatusTag::Complete).map(|(id, _)| id).collect();
        let other_config: Vec<&String> =
            trials.iter().filter(|(id, f)| expected.get(*id).is_some_and(|h| *h != f.provenance.config_hash)).map(|(id, _)| id).collect();
        let extra: Vec<&String> = trials.keys().filter(|id| !expected.contains_key(*id)).collect();
        for (what, list) in [("missing", missing), ("not complete", unfinished), ("under another configuration", other_config), ("not in the manifest", extra)]
        {
            if !list.is_empty() {
                let shown: Vec<String> = list.iter().take(5).map(|s| s.to_string()).collect();
                return Err(InputError::new(format!(
                    "{}: {} trial(s) {what}: {}{}",
                    manifest.path.display(),
                    list.len(),
                    shown.join(", "),
                    if list.len() > 5 { ", …" } else { "" }
                )));
            }
        }
    }
    // Never overwrite a different file already in `out`.
    let mut copies = Vec::new();
    for f in trials.values() {
        for name in f.files() {
            let from = f.root.join(&f.rel_dir).join(&name);
            let Some(bytes) = read(&from) else { continue };
            let to = out.join(&f.rel_dir).join(&name);
            match read(&to) {
                Some(existing) if existing == bytes => continue,
                Some(_) => return Err(InputError::new(format!("{}: exists with other contents; merge into an empty directory", to.display()))),
                None => copies.push((to, bytes)),
            }
        }
    }
    for (to, bytes) in copies {
        std::fs::create_dir_all(to.parent().unwrap()).map_err(|e| InputError::new(format!("{}: {e}", to.display())))?;
        write_atomic(&to, &bytes).map_err(|e| InputError::new(format!("{}: {e}", to.display())))?;
    }
    Ok(trials.len())
}
