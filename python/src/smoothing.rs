//! The smoothing operators of the HI-DQN target (paper eq. 6 and the appendix
//! table "Smoothing strategies"; docs/method.md §3.4) on arrays of Q-values
//! whose last axis is the action axis.

use crate::rows::{self, RowMap};
use hirl_core::fusion::{smoothing, FusionError, Smoothing};
use num_traits::Float;
use pyo3::prelude::*;

/// One of hirl-core's `Smoothing` operators at temperature (or mass) `tau`.
struct Smooth {
    kind: Smoothing,
    tau: f64,
}

impl RowMap for Smooth {
    fn apply<F: Float>(&self, q: &[F], out: &mut [F]) -> Result<(), FusionError> {
        let tau = F::from(self.tau).unwrap_or_else(F::nan);
        self.kind.apply(q, tau, out)
    }
}

/// Softmax over an index set.
struct ClippedSoftmax {
    tau: f64,
    index_set: Vec<usize>,
}

impl RowMap for ClippedSoftmax {
    fn apply<F: Float>(&self, q: &[F], out: &mut [F]) -> Result<(), FusionError> {
        let tau = F::from(self.tau).unwrap_or_else(F::nan);
        smoothing::clipped_softmax(q, tau, &self.index_set, out)
    }
}

fn smooth<'py>(q: &Bound<'py, PyAny>, kind: Smoothing, tau: f64) -> PyResult<Bound<'py, PyAny>> {
    rows::map_real_rows(q, "q", &Smooth { kind, tau })
}

/// One-hot on the argmax of each row of `q` (DQN's max backup; the first index
/// on ties, as numpy.argmax).
#[pyfunction]
fn greedy<'py>(q: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
    smooth(q, Smoothing::Greedy, 1.0)
}

/// exp(Q(a)/tau) / sum_b exp(Q(b)/tau) over each row of `q` (appendix table
/// "Smoothing strategies"), computed with the maximum subtracted. -inf entries
/// get 0; a row whose maximum is +inf is uniform over its +inf entries; an
/// all -inf row is uniform. `tau` must be finite and > 0.
#[pyfunction]
fn softmax<'py>(q: &Bound<'py, PyAny>, tau: f64) -> PyResult<Bound<'py, PyAny>> {
    smooth(q, Smoothing::Softmax, tau)
}

/// Paper eq. 6: the softmax at temperature `tau` over the `k` largest
/// Q-values of each row, 0 elsewhere (ties at the k-th place go to the lower
/// index). The authors' HI-DQN uses k = 2 on the target network's Q(s', .).
/// `k` must be in 1..=A.
#[pyfunction]
fn top_k_softmax<'py>(q: &Bound<'py, PyAny>, k: i64, tau: f64) -> PyResult<Bound<'py, PyAny>> {
    let k = crate::arrays::index("k", k)?;
    smooth(q, Smoothing::TopKSoftmax { k }, tau)
}

/// 1 - tau on the argmax of each row, tau / (A - 1) on every other action
/// (appendix table "Smoothing strategies"); `tau` in [0, 1]; [1] when A = 1.
#[pyfunction]
fn clipped_max<'py>(q: &Bound<'py, PyAny>, tau: f64) -> PyResult<Bound<'py, PyAny>> {
    smooth(q, Smoothing::ClippedMax, tau)
}

/// The softmax at temperature `tau` over the actions in `index_set`, 0
/// outside (appendix table "Smoothing strategies": the clipped softmax with
/// inverse temperature 1/tau). The same index set is used for every row.
#[pyfunction]
fn clipped_softmax<'py>(
    q: &Bound<'py, PyAny>,
    tau: f64,
    index_set: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyAny>> {
    let index_set = crate::arrays::indices(index_set, "index_set")?
        .ndim("index_set", 1)?
        .data;
    rows::map_real_rows(q, "q", &ClippedSoftmax { tau, index_set })
}

/// Adds the smoothing functions to the module.
pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(greedy, m)?)?;
    m.add_function(wrap_pyfunction!(softmax, m)?)?;
    m.add_function(wrap_pyfunction!(top_k_softmax, m)?)?;
    m.add_function(wrap_pyfunction!(clipped_max, m)?)?;
    m.add_function(wrap_pyfunction!(clipped_softmax, m)?)?;
    Ok(())
}
