//! Stamps the binary with the last git commit that touched its code (`src/`, `build.rs`,
//! `Cargo.*`, `benches/`; not HEAD, so committing a finished trial is no "code change" for the
//! next resume) and whether that code was dirty, for every trial's provenance (docs/design.md §5); with the `mujoco` feature (the default), finds MuJoCo 3.17.0 in `.cache/mujoco` (put
//! there by `make mujoco`), sets the rpath so the binary runs with no extra environment, and
//! points the build at `half_cheetah.xml`, which is embedded in the binary.

use std::path::{Path, PathBuf};
use std::process::Command;

fn git(args: &[&str]) -> Option<String> {
    let out = Command::new("git").args(args).output().ok()?;
    out.status.success().then(|| String::from_utf8_lossy(&out.stdout).trim().to_string())
}

fn mujoco() {
    let root = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").expect("cargo sets it")).join(".cache/mujoco");
    let lib = root.join("lib");
    let xml = root.join("assets/half_cheetah.xml");
    for path in [lib.join("libmujoco.so"), xml.clone()] {
        println!("cargo:rerun-if-changed={}", path.display());
        if !path.exists() {
            panic!(
                "\n\nMuJoCo 3.17.0 is not installed: {} is missing.\n\
                 Run `make build` (or `make mujoco`): it installs the PyPI wheel mujoco==3.17.0 and\n\
                 gymnasium==1.4.0 into .venv and unpacks libmujoco.so, its headers and half_cheetah.xml\n\
                 into .cache/mujoco. Then `cargo build --release` works as well.\n",
                path.display()
            );
        }
    }
    println!("cargo:rustc-link-arg=-Wl,-rpath,{}", lib.display());
    println!("cargo:rustc-env=MCTS_CEM_HALF_CHEETAH_XML={}", xml.display());
}

fn main() {
    // The `mujoco` feature (on by default) links MuJoCo; without it nothing here needs it.
    if std::env::var_os("CARGO_FEATURE_MUJOCO").is_some() {
        mujoco();
    }
    let code = ["src", "build.rs", "Cargo.toml", "Cargo.lock", "benches"];
    let mut log_args = vec!["log", "-1", "--format=%H", "--"];
    log_args.extend(code);
    let commit = git(&log_args).filter(|c| !c.is_empty()).or_else(|| git(&["rev-parse", "HEAD"])).unwrap_or_else(|| "unknown".into());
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
