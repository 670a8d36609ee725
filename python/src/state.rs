//! Pickling: an object's state is its JSON form (the serde layout hirl-core's
//! types derive), and `_restore(kind, state)` rebuilds it, checking that the
//! per-concept tables have the lengths their sizes imply so that a damaged
//! state is a `ValueError`, not a panic later (`_restore` itself is in
//! `restore.rs`, beside the classes it builds). `copy.deepcopy`, `pickle` and
//! Stable-Baselines3's `model.save` go through `__reduce__`.

use crate::arrays::value_error;
use pyo3::prelude::*;
use serde::{de::DeserializeOwned, Serialize};
use serde_json::Value;

/// Errors of restoring a pickled state.
#[derive(Debug, thiserror::Error)]
pub(crate) enum StateError {
    /// Not JSON, or not the layout of the type.
    #[error("{kind} state does not parse: {message}")]
    Parse { kind: &'static str, message: String },
    /// A field missing or not a non-negative integer / array.
    #[error("{kind} state lacks the field {field}")]
    Missing { kind: &'static str, field: String },
    /// A table whose length disagrees with the sizes.
    #[error("{kind} state: {field} has length {got}, expected {expected}")]
    Length {
        kind: &'static str,
        field: String,
        got: usize,
        expected: usize,
    },
    /// A size of zero.
    #[error("{kind} state: {field} = 0, must be >= 1")]
    Zero { kind: &'static str, field: String },
    /// A kind `_restore` does not know.
    #[error("unknown state kind {0:?}")]
    Kind(String),
}

/// A parsed state and the type it belongs to, with typed field checks.
pub(crate) struct State {
    kind: &'static str,
    value: Value,
}

impl State {
    /// Parses `json` as the state of a `kind`.
    pub fn parse(kind: &'static str, json: &str) -> Result<Self, StateError> {
        let value = serde_json::from_str(json).map_err(|e| StateError::Parse {
            kind,
            message: e.to_string(),
        })?;
        Ok(Self { kind, value })
    }

    fn field(&self, path: &[&str]) -> Result<&Value, StateError> {
        path.iter()
            .try_fold(&self.value, |v, key| v.get(key))
            .ok_or_else(|| StateError::Missing {
                kind: self.kind,
                field: path.join("."),
            })
    }

    /// The size (an integer >= 1) at `path`.
    pub fn size(&self, path: &[&str]) -> Result<usize, StateError> {
        match self.get::<usize>(path)? {
            0 => Err(StateError::Zero {
                kind: self.kind,
                field: path.join("."),
            }),
            n => Ok(n),
        }
    }

    /// The field at `path` as a `T`.
    pub fn get<T: DeserializeOwned>(&self, path: &[&str]) -> Result<T, StateError> {
        T::deserialize(self.field(path)?).map_err(|e| StateError::Parse {
            kind: self.kind,
            message: format!("{}: {e}", path.join(".")),
        })
    }

    /// Checks that the array at `path` has `expected` entries.
    pub fn expect_len(&self, path: &[&str], expected: usize) -> Result<(), StateError> {
        let got =
            self.field(path)?
                .as_array()
                .map(Vec::len)
                .ok_or_else(|| StateError::Missing {
                    kind: self.kind,
                    field: path.join("."),
                })?;
        if got == expected {
            Ok(())
        } else {
            Err(StateError::Length {
                kind: self.kind,
                field: path.join("."),
                got,
                expected,
            })
        }
    }

    /// The state as a `T`.
    pub fn into<T: DeserializeOwned>(self) -> Result<T, StateError> {
        let kind = self.kind;
        serde_json::from_value(self.value).map_err(|e| StateError::Parse {
            kind,
            message: e.to_string(),
        })
    }
}

impl From<StateError> for PyErr {
    fn from(e: StateError) -> PyErr {
        value_error(e)
    }
}

/// The `(callable, args)` pair of `__reduce__`: `_restore(kind, json)`.
pub(crate) type Reduced<'py> = (Bound<'py, PyAny>, (&'static str, String));

/// `__reduce__` for a value whose serde form is its whole state.
pub(crate) fn reduce<'py, T: Serialize>(
    py: Python<'py>,
    kind: &'static str,
    value: &T,
) -> PyResult<Reduced<'py>> {
    let restore = py.import("hirl_core._native")?.getattr("_restore")?;
    let json = serde_json::to_string(value).map_err(value_error)?;
    Ok((restore, (kind, json)))
}
