//! Shared helpers of the bridge tests: the skip rule for a missing venv.
#![allow(dead_code)]

use hirl::env::gym::python::{python_available, python_path};

/// `true` if the bridge's Python exists. Otherwise prints a one-line skip
/// message and returns `false`, or panics when `HIRL_REQUIRE_SETUP=1`.
pub fn need_python(test: &str) -> bool {
    if python_available() {
        return true;
    }
    let msg = format!(
        "{test}: no Python at {} (run scripts/setup-python-envs.sh or set HIRL_PYTHON)",
        python_path().display()
    );
    if std::env::var("HIRL_REQUIRE_SETUP").as_deref() == Ok("1") {
        panic!("HIRL_REQUIRE_SETUP=1 but {msg}");
    }
    eprintln!("skipped: {msg}");
    false
}
