//! Row-wise application of hirl-core's per-distribution functions to arrays
//! whose last axis holds the actions (or action dimensions) and whose leading
//! axes are a batch, in the dtype the caller passed (float32 or float64).

use crate::arrays::{self, value_error, Flat, Real};
use hirl_core::fusion::FusionError;
use num_traits::Float;
use numpy::Element;
use pyo3::prelude::*;

/// A map from one row to a row of the same length, generic over the float type.
pub(crate) trait RowMap {
    fn apply<F: Float>(&self, row: &[F], out: &mut [F]) -> Result<(), FusionError>;
}

/// A map from a pair of rows of the same length to one number.
pub(crate) trait RowReduce {
    fn apply<F: Float>(&self, a: &[F], b: &[F]) -> F;
}

/// Two real arrays of the same shape, float32 if both are, float64 otherwise.
pub(crate) enum Pair {
    F32(Flat<f32>, Flat<f32>),
    F64(Flat<f64>, Flat<f64>),
}

impl Pair {
    /// Loads `a` and `b` (named `what_a`, `what_b` in errors) and checks their shapes agree.
    pub fn load(
        a: &Bound<'_, PyAny>,
        what_a: &'static str,
        b: &Bound<'_, PyAny>,
        what_b: &'static str,
    ) -> PyResult<Self> {
        let pair = match (arrays::real(a, what_a)?, arrays::real(b, what_b)?) {
            (Real::F32(a), Real::F32(b)) => Pair::F32(a, b),
            (a, b) => Pair::F64(a.into_f64(), b.into_f64()),
        };
        match &pair {
            Pair::F32(a, b) => a.same_shape(b, what_b)?,
            Pair::F64(a, b) => a.same_shape(b, what_b)?,
        }
        Ok(pair)
    }
}

/// `op` applied to every row of `x`; the result has `x`'s shape and dtype.
pub(crate) fn map_rows<'py, F: Float + Element>(
    py: Python<'py>,
    x: &Flat<F>,
    what: &'static str,
    op: &impl RowMap,
) -> PyResult<Bound<'py, PyAny>> {
    let width = x.width(what)?;
    let mut out = vec![F::zero(); x.data.len()];
    if width == 0 {
        // No row to map; let the operator say whether an empty action set is an error.
        op.apply::<F>(&[], &mut []).map_err(value_error)?;
    } else {
        for (row, o) in x.data.chunks_exact(width).zip(out.chunks_exact_mut(width)) {
            op.apply(row, o).map_err(value_error)?;
        }
    }
    arrays::to_numpy(py, out, &x.shape)
}

/// [`map_rows`] on a real array argument, in its own dtype.
pub(crate) fn map_real_rows<'py>(
    x: &Bound<'py, PyAny>,
    what: &'static str,
    op: &impl RowMap,
) -> PyResult<Bound<'py, PyAny>> {
    let py = x.py();
    match arrays::real(x, what)? {
        Real::F32(a) => map_rows(py, &a, what, op),
        Real::F64(a) => map_rows(py, &a, what, op),
    }
}

/// One number per row of `a` and `b` (same shape): an array of the leading
/// shape, or a Python float for 1-D input.
pub(crate) fn reduce_rows<'py, F: Float + Element + Into<f64>>(
    py: Python<'py>,
    a: &Flat<F>,
    b: &Flat<F>,
    what: &'static str,
    op: &impl RowReduce,
) -> PyResult<Bound<'py, PyAny>> {
    let width = a.width(what)?;
    let lead = &a.shape[..a.shape.len() - 1];
    let out: Vec<F> = if width == 0 {
        vec![op.apply::<F>(&[], &[]); lead.iter().product()]
    } else {
        a.data
            .chunks_exact(width)
            .zip(b.data.chunks_exact(width))
            .map(|(x, y)| op.apply(x, y))
            .collect()
    };
    scalar_or_array(py, out, lead)
}

/// A Python float when `shape` is empty (one value), else an array of `shape`.
pub(crate) fn scalar_or_array<'py, F: Element + Into<f64> + Copy>(
    py: Python<'py>,
    data: Vec<F>,
    shape: &[usize],
) -> PyResult<Bound<'py, PyAny>> {
    match (shape.is_empty(), data.first()) {
        (true, Some(&v)) => Ok(v.into().into_pyobject(py)?.into_any()),
        _ => arrays::to_numpy(py, data, shape),
    }
}
