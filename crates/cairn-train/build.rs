//! Records the git commit of the source tree (and whether its tracked files had changes) for the provenance every
//! run directory keeps (`cairn_run_dir::Provenance`). Without git or outside a repository, neither is set.

use std::path::{Path, PathBuf};
use std::process::Command;

fn git(dir: &Path, args: &[&str]) -> Option<String> {
    let output = Command::new("git").args(args).current_dir(dir).output().ok()?;
    output.status.success().then(|| String::from_utf8_lossy(&output.stdout).trim().to_string())
}

fn main() {
    let manifest = PathBuf::from(std::env::var_os("CARGO_MANIFEST_DIR").expect("cargo sets CARGO_MANIFEST_DIR"));
    println!("cargo:rerun-if-changed=build.rs");
    let Some(top) = git(&manifest, &["rev-parse", "--show-toplevel"]) else { return };
    let Some(commit) = git(&manifest, &["rev-parse", "HEAD"]) else { return };
    println!("cargo:rustc-env=CAIRN_GIT_COMMIT={commit}");
    if let Some(status) = git(&manifest, &["status", "--porcelain", "--untracked-files=no"]) {
        println!("cargo:rustc-env=CAIRN_GIT_DIRTY={}", !status.is_empty());
    }
    // Rerun when the commit moves (HEAD, the branch it names, packed refs) or a source file of the workspace
    // changes (the dirty flag); not on every touch of git's index.
    if let Some(git_dir) = git(&manifest, &["rev-parse", "--absolute-git-dir"]) {
        let git_dir = PathBuf::from(git_dir);
        let branch = git(&manifest, &["symbolic-ref", "-q", "HEAD"]);
        let watched = [Some("HEAD".to_string()), Some("packed-refs".to_string()), branch];
        // A path that does not exist would rerun the script on every build.
        for path in watched.into_iter().flatten().map(|name| git_dir.join(name)).filter(|path| path.exists()) {
            println!("cargo:rerun-if-changed={}", path.display());
        }
    }
    let top = PathBuf::from(top);
    for source in ["crates", "xtask/src", "profiles", "Cargo.toml", "Cargo.lock"] {
        let path = top.join(source);
        if path.exists() {
            println!("cargo:rerun-if-changed={}", path.display());
        }
    }
}
