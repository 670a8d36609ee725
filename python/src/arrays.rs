//! NumPy arrays in, flat row-major buffers out (and back): the one place where
//! the bindings look at dtypes and shapes.
//!
//! Every array argument goes through `numpy.asarray`, so lists, NumPy arrays of
//! any layout and objects with `__array__` (a CPU torch tensor) are accepted.
//! Real-valued inputs keep float32 when they are float32 and are computed in
//! float64 otherwise ([`real`]); functions whose Rust form is f32-only
//! ([`f32s`]) cast. Index arguments must hold integers ([`indices`]). A bad
//! shape or dtype is a [`ArrayError`], raised as `ValueError`.

use numpy::ndarray::ArrayD;
use numpy::{
    Element, IntoPyArray, PyArrayDescrMethods, PyArrayDyn, PyArrayMethods, PyUntypedArray,
    PyUntypedArrayMethods,
};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// Shape, dtype and range errors of array arguments.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub(crate) enum ArrayError {
    /// An array of the wrong number of dimensions.
    #[error("{what} must be a {expected}-D array, got shape {shape:?}")]
    Ndim {
        what: &'static str,
        expected: usize,
        shape: Vec<usize>,
    },
    /// A 0-D array where the last axis must hold actions or features.
    #[error(
        "{what} must have at least one dimension (its last axis is the action or feature axis)"
    )]
    Scalar { what: &'static str },
    /// Two arrays whose shapes must agree do not.
    #[error("{what} has shape {got:?}, expected {expected:?}")]
    Shape {
        what: &'static str,
        got: Vec<usize>,
        expected: Vec<usize>,
    },
    /// A dtype that is not a real number type.
    #[error("{what} must hold real numbers, got dtype {dtype}")]
    NotReal { what: &'static str, dtype: String },
    /// A dtype that is not an integer type.
    #[error("{what} must hold integers, got dtype {dtype}")]
    NotInteger { what: &'static str, dtype: String },
    /// A negative index or step.
    #[error("{what} = {value} is negative")]
    Negative { what: &'static str, value: i64 },
}

impl From<ArrayError> for PyErr {
    fn from(e: ArrayError) -> PyErr {
        value_error(e)
    }
}

/// A Rust error as a Python `ValueError` carrying its message.
pub(crate) fn value_error(e: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// A row-major copy of an array and its shape.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Flat<T> {
    pub data: Vec<T>,
    pub shape: Vec<usize>,
}

impl<T> Flat<T> {
    /// Checks the number of dimensions.
    pub fn ndim(self, what: &'static str, expected: usize) -> Result<Self, ArrayError> {
        if self.shape.len() == expected {
            Ok(self)
        } else {
            Err(ArrayError::Ndim {
                what,
                expected,
                shape: self.shape,
            })
        }
    }

    /// Length of the last axis (actions or features); an error for a 0-D array.
    pub fn width(&self, what: &'static str) -> Result<usize, ArrayError> {
        self.shape
            .last()
            .copied()
            .ok_or(ArrayError::Scalar { what })
    }

    /// Checks that `other` has this array's shape.
    pub fn same_shape<U>(&self, other: &Flat<U>, what: &'static str) -> Result<(), ArrayError> {
        if self.shape == other.shape {
            Ok(())
        } else {
            Err(ArrayError::Shape {
                what,
                got: other.shape.clone(),
                expected: self.shape.clone(),
            })
        }
    }
}

/// A real-valued argument: float32 stays float32, every other real dtype is float64.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Real {
    F32(Flat<f32>),
    F64(Flat<f64>),
}

impl Real {
    /// The values as float64 (exact for float32 input).
    pub fn into_f64(self) -> Flat<f64> {
        match self {
            Real::F32(a) => Flat {
                data: a.data.into_iter().map(f64::from).collect(),
                shape: a.shape,
            },
            Real::F64(a) => a,
        }
    }
}

fn asarray<'py>(ob: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyUntypedArray>> {
    let np = numpy::get_array_module(ob.py())?;
    Ok(np
        .call_method1("asarray", (ob,))?
        .cast_into::<PyUntypedArray>()?)
}

fn dtype_name(arr: &Bound<'_, PyUntypedArray>) -> String {
    arr.dtype().to_string()
}

/// Copies `arr` as dtype `T` (casting with `astype` when it is not already `T`).
fn copy_as<T: Element + Copy>(arr: &Bound<'_, PyUntypedArray>) -> PyResult<Flat<T>> {
    let py = arr.py();
    let typed = if arr.dtype().is_equiv_to(&numpy::dtype::<T>(py)) {
        arr.clone().into_any()
    } else {
        arr.call_method1("astype", (numpy::dtype::<T>(py),))?
    };
    let typed = typed.cast_into::<PyArrayDyn<T>>()?;
    let ro = typed.readonly();
    let view = ro.as_array();
    Ok(Flat {
        data: view.iter().copied().collect(),
        shape: view.shape().to_vec(),
    })
}

fn is_real(kind: u8) -> bool {
    matches!(kind, b'f' | b'i' | b'u' | b'b')
}

/// A real-valued array argument, float32 kept as float32, anything else as float64.
pub(crate) fn real(ob: &Bound<'_, PyAny>, what: &'static str) -> PyResult<Real> {
    let arr = asarray(ob)?;
    let dtype = arr.dtype();
    if !is_real(dtype.kind()) {
        return Err(ArrayError::NotReal {
            what,
            dtype: dtype_name(&arr),
        }
        .into());
    }
    if dtype.is_equiv_to(&numpy::dtype::<f32>(ob.py())) {
        Ok(Real::F32(copy_as(&arr)?))
    } else {
        Ok(Real::F64(copy_as(&arr)?))
    }
}

/// A real-valued array argument as float32 (for the f32-only Rust functions).
pub(crate) fn f32s(ob: &Bound<'_, PyAny>, what: &'static str) -> PyResult<Flat<f32>> {
    let arr = asarray(ob)?;
    if !is_real(arr.dtype().kind()) {
        return Err(ArrayError::NotReal {
            what,
            dtype: dtype_name(&arr),
        }
        .into());
    }
    copy_as(&arr)
}

/// A real-valued array argument as float64.
pub(crate) fn f64s(ob: &Bound<'_, PyAny>, what: &'static str) -> PyResult<Flat<f64>> {
    Ok(real(ob, what)?.into_f64())
}

/// An integer array argument of non-negative indices.
pub(crate) fn indices(ob: &Bound<'_, PyAny>, what: &'static str) -> PyResult<Flat<usize>> {
    let arr = asarray(ob)?;
    if !matches!(arr.dtype().kind(), b'i' | b'u') {
        return Err(ArrayError::NotInteger {
            what,
            dtype: dtype_name(&arr),
        }
        .into());
    }
    let wide = copy_as::<i64>(&arr)?;
    let data = wide
        .data
        .iter()
        .map(|&v| index(what, v))
        .collect::<Result<_, _>>()?;
    Ok(Flat {
        data,
        shape: wide.shape,
    })
}

/// A non-negative Python integer as an index.
pub(crate) fn index(what: &'static str, value: i64) -> Result<usize, ArrayError> {
    usize::try_from(value).map_err(|_| ArrayError::Negative { what, value })
}

/// A new NumPy array of `shape` holding `data` (row-major).
pub(crate) fn to_numpy<'py, T: Element>(
    py: Python<'py>,
    data: Vec<T>,
    shape: &[usize],
) -> PyResult<Bound<'py, PyAny>> {
    let arr = ArrayD::from_shape_vec(shape.to_vec(), data).map_err(value_error)?;
    Ok(arr.into_pyarray(py).into_any())
}
