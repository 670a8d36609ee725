//! `hirl_core._native`: the Python extension module of the `hirl_core`
//! package (pyo3 + NumPy). It exposes hirl-core's HI-RL layer (the concept
//! map, the three beliefs, fusion, the beta schedules and the smoothing
//! operators) on NumPy arrays; every Rust error is raised as a `ValueError`
//! carrying the Rust error's message. The Python side (re-exports, type
//! stubs) is in `python/hirl_core/`; usage is in `python/README.md`.

mod arrays;
mod belief;
mod concept;
mod fusion;
mod restore;
mod rows;
mod schedule;
mod smoothing;
mod state;

use pyo3::prelude::*;

/// The Rust extension of `hirl_core`: hirl-core's HI-RL layer on NumPy arrays
/// (import `hirl_core`, whose docstring lists the contents).
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<concept::KMeansConcepts>()?;
    m.add_class::<belief::DiscreteBelief>()?;
    m.add_class::<belief::GaussianBelief>()?;
    m.add_class::<belief::DirectionalBelief>()?;
    m.add_class::<schedule::BetaSchedule>()?;
    fusion::register(m)?;
    smoothing::register(m)?;
    restore::register(m)?;
    Ok(())
}
