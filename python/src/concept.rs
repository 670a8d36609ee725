//! `KMeansConcepts`: the concept map of paper section 4.1 ("Concept Formation
//! in State Space"), K-means on standardised features, nearest centroid in L2
//! (docs/method.md §3.1).

use crate::arrays::{self, value_error, Flat};
use crate::state::{self, Reduced, State, StateError};
use hirl_core::concept::{ConceptMap, FitPrecision, KMeansConceptParams, KMeansConcepts as Core};
use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;

/// A 1-D int64 array of concept indices.
type Indices<'py> = Bound<'py, PyArray1<i64>>;

/// A partition of the state space into K concepts c(s) in {0..K-1}: K-means
/// (linfa, k-means++ initialisation) on features standardised with the
/// fitting sample's mean and std, and the nearest centroid in that metric
/// (paper section 4.1; docs/method.md §3.1). Build one with
/// `KMeansConcepts.fit`. States are float32 (other dtypes are cast).
#[pyclass(name = "KMeansConcepts", module = "hirl_core", frozen)]
#[derive(Debug, Clone)]
pub(crate) struct KMeansConcepts {
    inner: Core,
}

impl KMeansConcepts {
    /// The map of a pickled state (see `state.rs`).
    pub(crate) fn restore(json: &str) -> Result<Self, StateError> {
        let s = State::parse("KMeansConcepts", json)?;
        let (k, dim) = (s.size(&["n_concepts"])?, s.size(&["dim"])?);
        s.expect_len(&["centroids"], k * dim)?;
        s.expect_len(&["weights"], dim)?;
        Ok(Self { inner: s.into()? })
    }
}

fn params(
    n_concepts: i64,
    seed: u64,
    max_iter: i64,
    tolerance: f64,
    n_runs: i64,
    standardise: bool,
    precision: &str,
) -> PyResult<KMeansConceptParams> {
    let precision = match precision {
        "f64" => FitPrecision::F64,
        "f32" => FitPrecision::F32,
        other => {
            return Err(pyo3::exceptions::PyValueError::new_err(format!(
                "precision must be \"f64\" or \"f32\", got {other:?}"
            )))
        }
    };
    let mut p = KMeansConceptParams::new(arrays::index("n_concepts", n_concepts)?)
        .seed(seed)
        .max_iter(arrays::index("max_iter", max_iter)? as u64)
        .n_runs(arrays::index("n_runs", n_runs)?)
        .standardise(standardise)
        .precision(precision);
    p.tolerance = tolerance;
    Ok(p)
}

fn states_2d(states: &Bound<'_, PyAny>) -> PyResult<(Flat<f32>, usize)> {
    let s = arrays::f32s(states, "states")?.ndim("states", 2)?;
    let dim = s.shape[1];
    Ok((s, dim))
}

#[pymethods]
impl KMeansConcepts {
    /// Fits `n_concepts` concepts to the states of `states`, an (n, dim) array
    /// (the agent's own warm-up states by default in hirl). Defaults are
    /// scikit-learn's KMeans ones: at most 300 Lloyd iterations, tolerance
    /// 1e-4, one k-means++ run. `precision="f32"` runs the fit in f32 on the
    /// states in place (no f64 copy: half the memory, several times faster on
    /// image-sized states; centroids differ from the f64 fit's in their last
    /// bits). A ValueError names the problem: K = 0, K larger than the number
    /// of (distinct) states, a NaN or infinite state, a zero dimension, an
    /// unknown precision.
    #[staticmethod]
    #[pyo3(signature = (states, n_concepts, *, seed = 0, max_iter = 300, tolerance = 1e-4, n_runs = 1, standardise = true, precision = "f64"))]
    #[allow(clippy::too_many_arguments)] // Python keyword arguments
    fn fit(
        py: Python<'_>,
        states: &Bound<'_, PyAny>,
        n_concepts: i64,
        seed: u64,
        max_iter: i64,
        tolerance: f64,
        n_runs: i64,
        standardise: bool,
        precision: &str,
    ) -> PyResult<Self> {
        let p = params(
            n_concepts,
            seed,
            max_iter,
            tolerance,
            n_runs,
            standardise,
            precision,
        )?;
        let (s, dim) = states_2d(states)?;
        // K-means does not touch Python objects: other threads may run meanwhile.
        let inner = py.detach(|| p.fit(&s.data, dim)).map_err(value_error)?;
        Ok(Self { inner })
    }

    /// The concept c(s) of one state, a (dim,) array.
    fn assign(&self, state: &Bound<'_, PyAny>) -> PyResult<usize> {
        let s = arrays::f32s(state, "state")?.ndim("state", 1)?;
        self.inner.assign(&s.data).map_err(value_error)
    }

    /// The concepts of a batch of states, an (n, dim) array; returns an (n,)
    /// int64 array.
    fn assign_batch<'py>(
        &self,
        py: Python<'py>,
        states: &Bound<'py, PyAny>,
    ) -> PyResult<Indices<'py>> {
        let (s, _) = states_2d(states)?;
        let mut out = vec![0usize; s.shape[0]];
        self.inner
            .assign_batch(&s.data, &mut out)
            .map_err(value_error)?;
        Ok(PyArray1::from_iter(py, out.into_iter().map(|k| k as i64)))
    }

    /// Fits a new map on `states` with the given parameters and relates its
    /// concepts to this map's by nearest centroid (docs/method.md §3.1,
    /// "Refits"). Returns (new_map, new_to_old, old_to_new); carry a belief
    /// over with `belief.remap(new_to_old)`.
    #[pyo3(signature = (states, n_concepts, *, seed = 0, max_iter = 300, tolerance = 1e-4, n_runs = 1, standardise = true, precision = "f64"))]
    #[allow(clippy::too_many_arguments)] // Python keyword arguments
    fn refit<'py>(
        &self,
        py: Python<'py>,
        states: &Bound<'py, PyAny>,
        n_concepts: i64,
        seed: u64,
        max_iter: i64,
        tolerance: f64,
        n_runs: i64,
        standardise: bool,
        precision: &str,
    ) -> PyResult<(Self, Indices<'py>, Indices<'py>)> {
        let p = params(
            n_concepts,
            seed,
            max_iter,
            tolerance,
            n_runs,
            standardise,
            precision,
        )?;
        let (s, _) = states_2d(states)?;
        let (inner, remap) = py
            .detach(|| self.inner.refit(&s.data, &p))
            .map_err(value_error)?;
        let to_i64 = |v: Vec<usize>| PyArray1::from_iter(py, v.into_iter().map(|k| k as i64));
        Ok((
            Self { inner },
            to_i64(remap.new_to_old),
            to_i64(remap.old_to_new),
        ))
    }

    /// Number of concepts K.
    #[getter]
    fn n_concepts(&self) -> usize {
        self.inner.n_concepts()
    }

    /// State dimension.
    #[getter]
    fn dim(&self) -> usize {
        self.inner.dim()
    }

    /// The centroids in raw state coordinates, a (K, dim) float32 array.
    #[getter]
    fn centroids<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f32>>> {
        let rows: Vec<Vec<f32>> = (0..self.inner.n_concepts())
            .map(|k| self.inner.centroid(k).to_vec())
            .collect();
        PyArray2::from_vec2(py, &rows).map_err(value_error)
    }

    /// The per-feature weights 1 / std_j^2 of the assignment metric, (dim,) float32.
    #[getter]
    fn weights<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f32>> {
        PyArray1::from_slice(py, self.inner.weights())
    }

    /// The K-means inertia at fit time: the mean over the fitting states of the
    /// squared standardised distance to the nearest centroid (linfa's definition).
    #[getter]
    fn inertia(&self) -> f64 {
        self.inner.inertia()
    }

    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Reduced<'py>> {
        state::reduce(py, "KMeansConcepts", &self.inner)
    }

    fn __repr__(&self) -> String {
        format!(
            "KMeansConcepts(n_concepts={}, dim={}, inertia={:?})",
            self.inner.n_concepts(),
            self.inner.dim(),
            self.inner.inertia()
        )
    }
}
