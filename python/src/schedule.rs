//! `BetaSchedule`: how the fusion weight beta_t of paper eq. 2 moves with t
//! (docs/method.md §3.3).

use crate::arrays::{self, value_error};
use crate::state::{self, Reduced, State};
use hirl_core::fusion::BetaSchedule as Core;
use pyo3::prelude::*;

/// A monotone schedule for beta_t in [0, 1] with limit beta_star (paper eq. 2:
/// B = (1 - beta_t) Z + beta_t b). Build one with `BetaSchedule.constant`,
/// `BetaSchedule.linear` or `BetaSchedule.exponential`; the unit of t is the
/// caller's (learner updates for HI-DQN, minibatch updates for HI-PPO, as in
/// the authors' code). The authors' HI-DQN schedule min(t / 199000, 0.25) is
/// `BetaSchedule.linear(0.0, 0.25, 49_750)`.
#[pyclass(name = "BetaSchedule", module = "hirl_core", frozen, eq)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct BetaSchedule {
    inner: Core,
}

impl BetaSchedule {
    /// The schedule of a pickled state (see `state.rs`).
    pub(crate) fn restore(json: &str) -> PyResult<Self> {
        let inner: Core = State::parse("BetaSchedule", json)?.into::<Core>()?;
        inner.validate().map_err(value_error)?;
        Ok(Self { inner })
    }
}

#[pymethods]
impl BetaSchedule {
    /// beta_t = beta for every t; `beta` in [0, 1].
    #[staticmethod]
    fn constant(beta: f64) -> PyResult<Self> {
        let inner = Core::constant(beta).map_err(value_error)?;
        Ok(Self { inner })
    }

    /// beta_t = start + (end - start) * min(t / steps, 1): a ramp up
    /// (end > start) or down (end < start), then constant at end. `start`
    /// and `end` in [0, 1], `steps` >= 1.
    #[staticmethod]
    fn linear(start: f64, end: f64, steps: i64) -> PyResult<Self> {
        let steps = arrays::index("beta_steps", steps)? as u64;
        let inner = Core::linear(start, end, steps).map_err(value_error)?;
        Ok(Self { inner })
    }

    /// beta_t = end + (start - end) * exp(-t / timescale): an exponential
    /// approach to `end` from either side. `start` and `end` in [0, 1],
    /// `timescale` > 0.
    #[staticmethod]
    fn exponential(start: f64, end: f64, timescale: f64) -> PyResult<Self> {
        let inner = Core::exponential(start, end, timescale).map_err(value_error)?;
        Ok(Self { inner })
    }

    /// beta_t at step `t` (a non-negative int: a float is returned), or at
    /// every step of an integer array (a float64 array of its shape is returned).
    fn value<'py>(&self, t: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        let py = t.py();
        if let Ok(step) = t.extract::<i64>() {
            let step = arrays::index("t", step)? as u64;
            return Ok(self.inner.value(step).into_pyobject(py)?.into_any());
        }
        let steps = arrays::indices(t, "t")?;
        let values = steps
            .data
            .iter()
            .map(|&s| self.inner.value(s as u64))
            .collect();
        arrays::to_numpy(py, values, &steps.shape)
    }

    /// The limit beta_star = lim_{t -> inf} beta_t.
    #[getter]
    fn limit(&self) -> f64 {
        self.inner.limit()
    }

    /// True when beta_t = 0 for every t (the HI agent reduces to its baseline's
    /// update with the smoothed target).
    #[getter]
    fn is_zero(&self) -> bool {
        self.inner.is_zero()
    }

    /// "constant", "linear" or "exponential".
    #[getter]
    fn kind(&self) -> &'static str {
        match self.inner {
            Core::Constant { .. } => "constant",
            Core::Linear { .. } => "linear",
            Core::Exponential { .. } => "exponential",
        }
    }

    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Reduced<'py>> {
        state::reduce(py, "BetaSchedule", &self.inner)
    }

    fn __repr__(&self) -> String {
        match self.inner {
            Core::Constant { beta } => format!("BetaSchedule.constant({beta:?})"),
            Core::Linear { start, end, steps } => {
                format!("BetaSchedule.linear({start:?}, {end:?}, {steps})")
            }
            Core::Exponential {
                start,
                end,
                timescale,
            } => format!("BetaSchedule.exponential({start:?}, {end:?}, {timescale:?})"),
        }
    }
}
