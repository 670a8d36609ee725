//! `_restore(kind, state)`: rebuilds a pickled object of any class from the
//! `(kind, json)` its `__reduce__` returned (`state.rs`).

use crate::state::StateError;
use crate::{belief, concept, schedule};
use pyo3::prelude::*;

/// Rebuilds a pickled object (the inverse of the classes' `__reduce__`).
#[pyfunction]
fn _restore<'py>(py: Python<'py>, kind: &str, state: &str) -> PyResult<Bound<'py, PyAny>> {
    Ok(match kind {
        "KMeansConcepts" => Bound::new(py, concept::KMeansConcepts::restore(state)?)?.into_any(),
        "DiscreteBelief" => Bound::new(py, belief::DiscreteBelief::restore(state)?)?.into_any(),
        "GaussianBelief" => Bound::new(py, belief::GaussianBelief::restore(state)?)?.into_any(),
        "DirectionalBelief" => {
            Bound::new(py, belief::DirectionalBelief::restore(state)?)?.into_any()
        }
        "BetaSchedule" => Bound::new(py, schedule::BetaSchedule::restore(state)?)?.into_any(),
        other => return Err(StateError::Kind(other.to_string()).into()),
    })
}

/// Adds `_restore` to the module.
pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(_restore, m)?)
}
