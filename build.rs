//! Embeds the git commit the crate is built from as `HIRL_GIT_COMMIT`
//! (`hirl --version`, and the results manifest of `hirl reproduce`, which
//! refuses to mix results of different builds). `<sha>-dirty` when the
//! sources differ from that commit; `unknown` outside a git checkout; a
//! `HIRL_GIT_COMMIT` set in the environment wins (builds from a tarball).
//!
//! Also sets `cfg(hirl_python)` and `cfg(hirl_mujoco)` when the optional
//! set-ups are there (`scripts/setup-python-envs.sh`,
//! `scripts/setup-mujoco.sh`), found where `hirl` looks for them at run
//! time: the tests that need one carry
//! `#[cfg_attr(not(hirl_python), ignore = "needs scripts/setup-python-envs.sh")]`,
//! so that `cargo test` lists them as ignored with the reason.
//! `HIRL_REQUIRE_SETUP=1` (CI) sets both whatever is installed: the tests
//! run, and a missing set-up fails them. The set-up scripts touch this
//! file, so the next build looks again.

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

/// The `cfg`s of the optional set-ups found (see the module doc).
fn setups() {
    for var in ["HIRL_PYTHON", "HIRL_MUJOCO_DIR", "HIRL_REQUIRE_SETUP"] {
        println!("cargo:rerun-if-env-changed={var}");
    }
    let root = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").unwrap_or_default());
    let var = |v: &str| {
        std::env::var_os(v)
            .filter(|p| !p.is_empty())
            .map(PathBuf::from)
    };
    // `hirl::env::backends::gym::python::python_path` and
    // `hirl::env::backends::mujoco::library_path` (layout::VERSION_STRING).
    let python = var("HIRL_PYTHON").unwrap_or_else(|| root.join(".venv-envs/bin/python"));
    let mujoco = var("HIRL_MUJOCO_DIR")
        .unwrap_or_else(|| root.join(".mujoco"))
        .join("lib/libmujoco.so.3.17.0");
    let require = std::env::var("HIRL_REQUIRE_SETUP").is_ok_and(|v| v == "1");
    for (cfg, path) in [("hirl_python", python), ("hirl_mujoco", mujoco)] {
        println!("cargo:rustc-check-cfg=cfg({cfg})");
        watch(&path);
        if require || path.exists() {
            println!("cargo:rustc-cfg={cfg}");
        }
    }
}

fn main() {
    setups();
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
