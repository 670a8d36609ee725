//! Shared helpers of the tests that check hirl's files with Python
//! packages (`tests/python/*.py`, run with the Python-envs venv's Python):
//! the skip rule and running a checker.
#![allow(dead_code)]

use hirl::env::gym::python::python_path;
use std::path::Path;
use std::process::Command;

/// `true` if the venv's Python exists and imports `modules`. Otherwise
/// prints a one-line skip message and returns `false`, or panics when
/// `HIRL_REQUIRE_SETUP=1`.
pub fn need_modules(test: &str, modules: &[&str]) -> bool {
    let python = python_path();
    let imports = format!("import {}", modules.join(", "));
    let ok = python.exists()
        && Command::new(&python)
            .args(["-c", &imports])
            .output()
            .is_ok_and(|o| o.status.success());
    if ok {
        return true;
    }
    let msg = format!(
        "{test}: {} cannot `{imports}` (run scripts/setup-python-envs.sh or set HIRL_PYTHON)",
        python.display()
    );
    if std::env::var("HIRL_REQUIRE_SETUP").as_deref() == Ok("1") {
        panic!("HIRL_REQUIRE_SETUP=1 but {msg}");
    }
    eprintln!("skipped: {msg}");
    false
}

/// Runs `tests/python/<script>` with `args`; panics with its output unless
/// it succeeds, returns its stdout.
pub fn run_checker(script: &str, args: &[&Path]) -> String {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/python")
        .join(script);
    let out = Command::new(python_path())
        .arg(&path)
        .args(args)
        .output()
        .expect("run python");
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(
        out.status.success(),
        "{script} failed:\n{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    stdout
}
