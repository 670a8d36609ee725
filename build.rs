//! Embeds the git commit the crate is built from as `HIRL_GIT_COMMIT`
//! (`hirl --version`, and the results manifest of `hirl reproduce`, which
//! refuses to mix results of different builds). `<sha>-dirty` when the
//! sources differ from that commit; `unknown` outside a git checkout; a
//! `HIRL_GIT_COMMIT` set in the environment wins (builds from a tarball).

use std::path::{Path, PathBuf};
use std::process::Command;

fn git(args: &[&str]) -> Option<String> {
    let out = Command::new("git").args(args).output().ok()?;
    out.status
        .success()
        .then(|| String::from_utf8_lossy(&out.stdout).trim().to_string())
}

fn watch(path: &Path) {
    // A path that does not exist would make Cargo rerun this every build.
    if path.exists() {
        println!("cargo:rerun-if-changed={}", path.display());
    }
}

fn main() {
    println!("cargo:rerun-if-env-changed=HIRL_GIT_COMMIT");
    for p in ["src", "crates", "Cargo.toml", "Cargo.lock", "build.rs"] {
        watch(Path::new(p));
    }
    let commit = match std::env::var("HIRL_GIT_COMMIT") {
        Ok(c) if !c.is_empty() => c,
        _ => match git(&["rev-parse", "HEAD"]) {
            Some(sha) => {
                // HEAD, the branch it names and packed refs move on a commit.
                if let (Some(dir), Some(common)) = (
                    git(&["rev-parse", "--git-dir"]),
                    git(&["rev-parse", "--git-common-dir"]),
                ) {
                    let (dir, common) = (PathBuf::from(dir), PathBuf::from(common));
                    watch(&dir.join("HEAD"));
                    watch(&common.join("packed-refs"));
                    if let Some(r) = git(&["symbolic-ref", "-q", "HEAD"]) {
                        watch(&common.join(r));
                    }
                }
                let dirty = git(&[
                    "status",
                    "--porcelain",
                    "--",
                    "src",
                    "crates",
                    "Cargo.toml",
                    "Cargo.lock",
                    "build.rs",
                ])
                .is_some_and(|s| !s.is_empty());
                if dirty {
                    format!("{sha}-dirty")
                } else {
                    sha
                }
            }
            None => "unknown".to_string(),
        },
    };
    println!("cargo:rustc-env=HIRL_GIT_COMMIT={commit}");
}
