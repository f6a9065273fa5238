//! Stamps the binary with the git commit it was built from and whether its code was dirty,
//! for every trial's provenance (DESIGN.md §5).

use std::path::Path;
use std::process::Command;

fn git(args: &[&str]) -> Option<String> {
    let out = Command::new("git").args(args).output().ok()?;
    out.status.success().then(|| String::from_utf8_lossy(&out.stdout).trim().to_string())
}

fn main() {
    let commit = git(&["rev-parse", "HEAD"]).unwrap_or_else(|| "unknown".into());
    let code = ["src", "build.rs", "Cargo.toml", "Cargo.lock"];
    let mut status_args = vec!["status", "--porcelain", "--untracked-files=no", "--"];
    status_args.extend(code);
    let dirty = git(&status_args).is_some_and(|s| !s.is_empty());
    println!("cargo:rustc-env=MCTS_CEM_BUILD_COMMIT={commit}");
    println!("cargo:rustc-env=MCTS_CEM_BUILD_DIRTY={dirty}");
    for path in code {
        println!("cargo:rerun-if-changed={path}");
    }
    // A new commit moves HEAD or the branch it points to.
    if let Some(git_dir) = git(&["rev-parse", "--git-dir"]) {
        let git_dir = Path::new(&git_dir);
        let mut watch = vec![git_dir.join("HEAD"), git_dir.join("packed-refs")];
        if let Some(head_ref) = git(&["symbolic-ref", "-q", "HEAD"]) {
            watch.push(git_dir.join(head_ref));
        }
        for path in watch.iter().filter(|p| p.exists()) {
            println!("cargo:rerun-if-changed={}", path.display());
        }
    }
}
