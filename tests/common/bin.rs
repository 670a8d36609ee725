//! Running the `hirl` binary from a test: one thread for rayon (the runs'
//! numbers do not depend on it; the tests run side by side), the output
//! captured.

use std::ffi::OsStr;
use std::path::Path;
use std::process::{Command, Output};

/// `hirl args` with `RAYON_NUM_THREADS=1`, not started yet.
pub fn hirl_command<S: AsRef<OsStr>>(args: &[S]) -> Command {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_hirl"));
    cmd.args(args).env("RAYON_NUM_THREADS", "1");
    cmd
}

/// `hirl args`, run to the end.
pub fn hirl<S: AsRef<OsStr>>(args: &[S]) -> Output {
    hirl_command(args).output().expect("run hirl")
}

/// `hirl args` with `env` set.
pub fn hirl_env<S: AsRef<OsStr>>(args: &[S], env: &[(&str, &str)]) -> Output {
    hirl_command(args)
        .envs(env.iter().copied())
        .output()
        .expect("run hirl")
}

/// `hirl args` in folder `cwd`, with `env` set and no progress-interval override.
pub fn hirl_in<S: AsRef<OsStr>>(cwd: &Path, args: &[S], env: &[(&str, &str)]) -> Output {
    hirl_command(args)
        .current_dir(cwd)
        .env_remove("HIRL_PROGRESS_SECS")
        .envs(env.iter().copied())
        .output()
        .expect("run hirl")
}

/// The process's stderr as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Owned copies of `args`.
pub fn strings(args: &[&str]) -> Vec<String> {
    args.iter().map(|s| s.to_string()).collect()
}
