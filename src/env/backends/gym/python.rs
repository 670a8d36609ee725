//! Finding the bridge's Python: `HIRL_PYTHON`, else the project venv
//! `<CARGO_MANIFEST_DIR>/.venv-envs/bin/python` made by
//! `scripts/setup-python-envs.sh`.

use std::path::PathBuf;

use crate::env::EnvError;

/// Environment variable naming the Python interpreter for the bridge.
pub const PYTHON_ENV_VAR: &str = "HIRL_PYTHON";

/// The project venv's interpreter (what the set-up script creates).
#[must_use]
pub fn venv_python() -> PathBuf {
    PathBuf::from(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/.venv-envs/bin/python"
    ))
}

/// The interpreter the bridge will run: `HIRL_PYTHON` if set and non-empty,
/// else [`venv_python`].
#[must_use]
pub fn python_path() -> PathBuf {
    match std::env::var_os(PYTHON_ENV_VAR) {
        Some(p) if !p.is_empty() => PathBuf::from(p),
        _ => venv_python(),
    }
}

/// [`python_path`] if it exists, else [`EnvError::PythonNotFound`].
pub fn find_python() -> Result<PathBuf, EnvError> {
    let p = python_path();
    if p.exists() {
        Ok(p)
    } else {
        Err(EnvError::PythonNotFound {
            python: p.display().to_string(),
            reason: "no such file".into(),
        })
    }
}

/// Whether the bridge's Python exists (tests use this to decide whether to skip).
#[must_use]
pub fn python_available() -> bool {
    python_path().exists()
}
