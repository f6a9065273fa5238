//! When a trial began, what its manifest said: the repository's HEAD and the manifest's SHA-256,
//! recorded at the trial's first episode and kept across resumes, so a test registered in a
//! manifest (its `[[claims]]`) can be shown to have been fixed before the trial ran.
//!
//! A manifest's tests count as registered before its run when the commit that last changed the
//! manifest is an ancestor of (or is) the HEAD its first trial recorded, and the manifest's bytes
//! still hash to what every trial recorded (`experiments/README.md`, "Confirmations").

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use std::path::Path;
use std::process::Command;

use super::trial::hex;

/// What a trial recorded when it started.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Registration {
    /// `git rev-parse HEAD` in the manifest's folder; absent outside a repository.
    pub head: Option<String>,
    /// SHA-256 of the manifest's bytes.
    pub manifest_sha256: String,
}

impl Registration {
    /// The record of a trial of `manifest` starting now.
    pub fn now(manifest: &Path) -> Registration {
        let manifest_sha256 = std::fs::read(manifest).map(|bytes| hex(&Sha256::digest(&bytes))).unwrap_or_default();
        Registration { head: git(manifest, &["rev-parse", "HEAD"]), manifest_sha256 }
    }
}

/// Why the tests of `manifest` do not count as registered before its trials, or `None` when they
/// do. `records`: each trial's registration, `None` for a trial that recorded none (started by a
/// build before this was recorded).
pub fn not_registered_before(manifest: &Path, records: &[Option<&Registration>]) -> Option<String> {
    if records.is_empty() {
        return None;
    }
    if records.iter().any(Option::is_none) {
        return Some("a trial recorded no registration (it started before trials recorded one)".into());
    }
    let records: Vec<&Registration> = records.iter().flatten().copied().collect();
    let now = Registration::now(manifest);
    if let Some(r) = records.iter().find(|r| r.manifest_sha256 != now.manifest_sha256) {
        let short = |s: &str| s.chars().take(12).collect::<String>();
        return Some(format!(
            "the manifest changed after its trials began (a trial started with sha256 {}…, the file now hashes to {}…)",
            short(&r.manifest_sha256),
            short(&now.manifest_sha256)
        ));
    }
    let Some(committed) = git(manifest, &["log", "-1", "--format=%H", "--", &file_name(manifest)]) else {
        return Some("the manifest is not committed: nothing shows its tests were fixed before the run".into());
    };
    // The earliest start: a HEAD that every other recorded HEAD descends from.
    for r in &records {
        let Some(head) = &r.head else {
            return Some("a trial started outside a git repository: nothing shows when its tests were fixed".into());
        };
        if !is_ancestor(manifest, &committed, head) {
            return Some(format!(
                "the manifest's commit {} is not an ancestor of the HEAD {} a trial started at",
                &committed[..12.min(committed.len())],
                &head[..12.min(head.len())]
            ));
        }
    }
    None
}

fn file_name(path: &Path) -> String {
    path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default()
}

/// `git <args>` run in the folder of `path`; its trimmed output, or `None` when git fails.
fn git(path: &Path, args: &[&str]) -> Option<String> {
    let dir = path.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let out = Command::new("git").arg("-C").arg(dir).args(args).output().ok()?;
    let text = String::from_utf8(out.stdout).ok()?.trim().to_string();
    (out.status.success() && !text.is_empty()).then_some(text)
}

fn is_ancestor(path: &Path, ancestor: &str, head: &str) -> bool {
    let dir = path.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
    Command::new("git").arg("-C").arg(dir).args(["merge-base", "--is-ancestor", ancestor, head]).status().is_ok_and(|s| s.success())
}
