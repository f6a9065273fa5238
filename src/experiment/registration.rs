//! When a trial began, what its manifest said: the repository's HEAD, the commit that last changed
//! the manifest (when the file was committed and unmodified at that moment) and the manifest's
//! SHA-256, recorded at the trial's first episode and kept across resumes, so a test registered
//! in a manifest (its `[[claims]]`) can be shown to have been fixed before the trial ran.
//!
//! The check reads only these records and the manifest's bytes, never git, so a results tree
//! judges the same from anywhere: a manifest's tests count as registered before its run when
//! every trial recorded a manifest commit (which, being the file's last commit at HEAD, is an
//! ancestor of or equal to that HEAD) and the manifest still hashes to what every trial recorded
//! (`experiments/README.md`, "Confirmations").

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
    /// The commit that last changed the manifest, when the file was tracked and unmodified at
    /// HEAD; absent when it was new, edited since, or outside a repository.
    #[serde(default)]
    pub manifest_commit: Option<String>,
    /// SHA-256 of the manifest's bytes.
    pub manifest_sha256: String,
}

impl Registration {
    /// The record of a trial of `manifest` starting now.
    pub fn now(manifest: &Path) -> Registration {
        let head = git(manifest, &["rev-parse", "HEAD"]);
        let file = manifest.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        let tracked = git(manifest, &["ls-files", "--", &file]).is_some();
        let unmodified = git_ok(manifest, &["diff", "--quiet", "HEAD", "--", &file]);
        let manifest_commit = (head.is_some() && tracked && unmodified).then(|| git(manifest, &["log", "-1", "--format=%H", "--", &file])).flatten();
        Registration { head, manifest_commit, manifest_sha256: manifest_sha256(manifest) }
    }
}

/// SHA-256 of the file's bytes, hex; empty when it cannot be read.
pub fn manifest_sha256(path: &Path) -> String {
    std::fs::read(path).map(|bytes| hex(&Sha256::digest(&bytes))).unwrap_or_default()
}

/// Why a manifest's tests do not count as registered before its trials, or `None` when they do.
/// `sha256_now`: the manifest's hash as it is now ([`manifest_sha256`]); `records`: each trial's
/// registration, `None` for a trial that recorded none (started by a build before trials did).
pub fn not_registered_before(sha256_now: &str, records: &[Option<&Registration>]) -> Option<String> {
    if records.iter().any(Option::is_none) {
        return Some("a trial recorded no registration (it started before trials recorded one)".into());
    }
    let records: Vec<&Registration> = records.iter().flatten().copied().collect();
    let short = |s: &str| s.chars().take(12).collect::<String>();
    if let Some(r) = records.iter().find(|r| r.manifest_commit.is_none()) {
        let at = r.head.as_deref().map_or("outside a git repository".to_string(), |h| format!("at HEAD {}", short(h)));
        return Some(format!("a trial started {at} with the manifest not committed (new or edited): nothing shows its tests were fixed before"));
    }
    if let Some(r) = records.iter().find(|r| r.manifest_sha256 != sha256_now) {
        return Some(format!(
            "the manifest changed after its trials began (a trial started with sha256 {}…, the file now hashes to {}…)",
            short(&r.manifest_sha256),
            short(sha256_now)
        ));
    }
    None
}

/// `git <args>` run in the folder of `path`; its trimmed output, or `None` when git fails or says
/// nothing.
fn git(path: &Path, args: &[&str]) -> Option<String> {
    let out = Command::new("git").arg("-C").arg(folder(path)).args(args).output().ok()?;
    let text = String::from_utf8(out.stdout).ok()?.trim().to_string();
    (out.status.success() && !text.is_empty()).then_some(text)
}

/// Whether `git <args>` in the folder of `path` exits 0.
fn git_ok(path: &Path, args: &[&str]) -> bool {
    Command::new("git").arg("-C").arg(folder(path)).args(args).output().is_ok_and(|o| o.status.success())
}

fn folder(path: &Path) -> &Path {
    path.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn record(commit: Option<&str>, sha: &str) -> Registration {
        Registration { head: Some("h".repeat(40)), manifest_commit: commit.map(str::to_string), manifest_sha256: sha.into() }
    }

    #[test]
    fn registered_before_needs_every_trial_to_have_started_on_the_committed_unchanged_manifest() {
        let (ok, other) = (record(Some("c"), "aaa"), record(Some("c"), "bbb"));
        assert_eq!(not_registered_before("aaa", &[Some(&ok), Some(&ok)]), None);
        assert!(not_registered_before("aaa", &[Some(&ok), None]).unwrap().contains("recorded no registration"));
        assert!(not_registered_before("aaa", &[Some(&ok), Some(&record(None, "aaa"))]).unwrap().contains("not committed"));
        assert!(not_registered_before("aaa", &[Some(&other)]).unwrap().contains("changed after its trials began"));
    }
}
