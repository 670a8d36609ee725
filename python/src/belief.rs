//! The three per-concept beliefs b_t(.|k): action counts (paper eq. 3), a
//! Gaussian per action dimension (eq. 11) and a unit direction (the HI-TD3
//! EMA of the appendix); docs/method.md §3.2, §3.7, §3.8.

use crate::arrays::{self, value_error, Flat};
use crate::state::{self, Reduced, State};
use hirl_core::belief::{
    BeliefError, DirectionalBelief as CoreDirectional, DiscreteBelief as CoreDiscrete,
    DiscreteBeliefParams, GaussianBelief as CoreGaussian, VarianceFix,
};
use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;

/// A concept index checked against K.
fn concept(value: i64, n_concepts: usize) -> PyResult<usize> {
    let k = arrays::index("concept", value)?;
    if k < n_concepts {
        Ok(k)
    } else {
        Err(value_error(BeliefError::IndexOutOfRange {
            name: "concept",
            value: k,
            bound: n_concepts,
        }))
    }
}

/// Every entry of a 1-D index array checked against `bound`.
fn checked_indices(
    ob: &Bound<'_, PyAny>,
    name: &'static str,
    bound: usize,
) -> PyResult<Vec<usize>> {
    let idx = arrays::indices(ob, name)?.ndim(name, 1)?;
    if let Some(&value) = idx.data.iter().find(|&&v| v >= bound) {
        return Err(value_error(BeliefError::IndexOutOfRange {
            name,
            value,
            bound,
        }));
    }
    Ok(idx.data)
}

/// The `new_to_old` argument of `remap`: a 1-D array of old concept indices.
fn remap_map(new_to_old: &Bound<'_, PyAny>) -> PyResult<Vec<usize>> {
    Ok(arrays::indices(new_to_old, "new_to_old")?
        .ndim("new_to_old", 1)?
        .data)
}

/// A (K, width) table of per-concept rows as a 2-D array.
fn table<'py, T: numpy::Element + Copy>(
    py: Python<'py>,
    n_concepts: usize,
    row: impl Fn(usize) -> Vec<T>,
) -> PyResult<Bound<'py, PyArray2<T>>> {
    let rows: Vec<Vec<T>> = (0..n_concepts).map(row).collect();
    PyArray2::from_vec2(py, &rows).map_err(value_error)
}

/// A (n, d) float32 array whose rows belong to `n` concepts.
fn batch_rows(
    ob: &Bound<'_, PyAny>,
    what: &'static str,
    n: usize,
    d: usize,
) -> PyResult<Flat<f32>> {
    let a = arrays::f32s(ob, what)?.ndim(what, 2)?;
    if a.shape != [n, d] {
        return Err(arrays::ArrayError::Shape {
            what,
            got: a.shape,
            expected: vec![n, d],
        }
        .into());
    }
    Ok(a)
}

/// Paper eq. 3: b(a|k) = N(k, a) / sum_a' N(k, a'), the frequency of action a
/// among the actions taken in states of concept k (HI-DQN, HI-PPO). A concept
/// with no counts has the uniform belief 1/A. Options, both off by default as
/// in the paper: a symmetric Dirichlet `pseudo_count` alpha >= 0,
/// b(a|k) = (N(k,a) + alpha) / (N(k) + A alpha); a per-visit `forgetting`
/// factor lambda in (0, 1] that scales concept k's counts before each count
/// added to it (docs/method.md §3.2).
#[pyclass(name = "DiscreteBelief", module = "hirl_core")]
#[derive(Debug, Clone)]
pub(crate) struct DiscreteBelief {
    inner: CoreDiscrete,
}

impl DiscreteBelief {
    /// The belief of a pickled state (see `state.rs`).
    pub(crate) fn restore(json: &str) -> PyResult<Self> {
        let s = State::parse("DiscreteBelief", json)?;
        let k = s.size(&["params", "n_concepts"])?;
        let a = s.size(&["params", "n_actions"])?;
        s.expect_len(&["counts"], k * a)?;
        s.expect_len(&["totals"], k)?;
        let params: DiscreteBeliefParams = s.get(&["params"])?;
        params.build().map_err(value_error)?;
        Ok(Self { inner: s.into()? })
    }
}

#[pymethods]
impl DiscreteBelief {
    #[new]
    #[pyo3(signature = (n_concepts, n_actions, *, pseudo_count = 0.0, forgetting = 1.0))]
    fn new(n_concepts: i64, n_actions: i64, pseudo_count: f64, forgetting: f64) -> PyResult<Self> {
        let inner = DiscreteBeliefParams::new(
            arrays::index("n_concepts", n_concepts)?,
            arrays::index("n_actions", n_actions)?,
        )
        .pseudo_count(pseudo_count)
        .forgetting(forgetting)
        .build()
        .map_err(value_error)?;
        Ok(Self { inner })
    }

    /// Counts `action` taken in a state of concept `concept` (eq. 3).
    fn update(&mut self, concept: i64, action: i64) -> PyResult<()> {
        let k = arrays::index("concept", concept)?;
        let a = arrays::index("action", action)?;
        self.inner.update(k, a).map_err(value_error)
    }

    /// `update` for each pair of the 1-D integer arrays `concepts` and
    /// `actions`, in order. Every index is checked before any count changes.
    fn update_batch(
        &mut self,
        concepts: &Bound<'_, PyAny>,
        actions: &Bound<'_, PyAny>,
    ) -> PyResult<()> {
        let ks = checked_indices(concepts, "concept", self.inner.n_concepts())?;
        let acts = checked_indices(actions, "action", self.inner.n_actions())?;
        self.inner.update_batch(&ks, &acts).map_err(value_error)
    }

    /// b(action | concept).
    fn prob(&self, concept: i64, action: i64) -> PyResult<f64> {
        let k = self::concept(concept, self.inner.n_concepts())?;
        let a = arrays::index("action", action)?;
        if a >= self.inner.n_actions() {
            return Err(value_error(BeliefError::IndexOutOfRange {
                name: "action",
                value: a,
                bound: self.inner.n_actions(),
            }));
        }
        Ok(self.inner.prob(k, a))
    }

    /// b(. | concept), an (A,) float64 probability vector.
    fn probs<'py>(&self, py: Python<'py>, concept: i64) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let k = self::concept(concept, self.inner.n_concepts())?;
        let b = self.inner.belief(k).map_err(value_error)?;
        Ok(PyArray1::from_vec(py, b))
    }

    /// b(. | c) for each concept of the 1-D integer array `concepts`: an
    /// (n, A) float64 array (the belief rows of a replay batch's next states
    /// for the HI-Q target).
    fn probs_batch<'py>(
        &self,
        py: Python<'py>,
        concepts: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let ks = checked_indices(concepts, "concept", self.inner.n_concepts())?;
        let rows = ks
            .iter()
            .map(|&k| self.inner.belief(k))
            .collect::<Result<Vec<_>, _>>()
            .map_err(value_error)?;
        if rows.is_empty() {
            return Ok(PyArray2::zeros(py, [0, self.inner.n_actions()], false));
        }
        PyArray2::from_vec2(py, &rows).map_err(value_error)
    }

    /// The counts N(concept, .), an (A,) float64 array.
    fn counts<'py>(&self, py: Python<'py>, concept: i64) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let k = self::concept(concept, self.inner.n_concepts())?;
        Ok(PyArray1::from_slice(py, self.inner.counts(k)))
    }

    /// The belief carried to a refitted concept map: new concept j takes the
    /// counts of old concept new_to_old[j] (see `KMeansConcepts.refit`).
    fn remap(&self, new_to_old: &Bound<'_, PyAny>) -> PyResult<Self> {
        let inner = self
            .inner
            .remap(&remap_map(new_to_old)?)
            .map_err(value_error)?;
        Ok(Self { inner })
    }

    /// Number of concepts K.
    #[getter]
    fn n_concepts(&self) -> usize {
        self.inner.n_concepts()
    }

    /// Number of actions A.
    #[getter]
    fn n_actions(&self) -> usize {
        self.inner.n_actions()
    }

    /// The Dirichlet pseudo-count alpha.
    #[getter]
    fn pseudo_count(&self) -> f64 {
        self.inner.params().pseudo_count
    }

    /// The per-visit forgetting factor lambda (1 = none).
    #[getter]
    fn forgetting(&self) -> f64 {
        self.inner.params().forgetting
    }

    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Reduced<'py>> {
        state::reduce(py, "DiscreteBelief", &self.inner)
    }

    fn __repr__(&self) -> String {
        let p = self.inner.params();
        format!(
            "DiscreteBelief({}, {}, pseudo_count={:?}, forgetting={:?})",
            p.n_concepts, p.n_actions, p.pseudo_count, p.forgetting
        )
    }
}

/// Paper eq. 11 (HI-SAC): a Gaussian N(mu_e, var_e) per concept and action
/// dimension, combined with the actor's N(mu_c, var_c) by the product of
/// Gaussians, mu <- (var_c mu_e + var_e mu_c) / (var_c + var_e),
/// var <- 1 / (1/var_c + 1/var_e); initially N(0, 1). Eq. 11 as written lets
/// the variance collapse to 0; `precision_decay` rho in (0, 1) (the precision
/// is multiplied by rho before each update) or `variance_floor` > 0 (the
/// variance is raised to at least it after each update) are the two remedies
/// of docs/method.md §3.7; at most one may be given.
#[pyclass(name = "GaussianBelief", module = "hirl_core")]
#[derive(Debug, Clone)]
pub(crate) struct GaussianBelief {
    inner: CoreGaussian,
    fix: VarianceFix,
}

impl GaussianBelief {
    /// The belief of a pickled state (see `state.rs`).
    pub(crate) fn restore(json: &str) -> PyResult<Self> {
        let s = State::parse("GaussianBelief", json)?;
        let (k, d) = (s.size(&["n_concepts"])?, s.size(&["dim"])?);
        s.expect_len(&["mean"], k * d)?;
        s.expect_len(&["var"], k * d)?;
        let fix: VarianceFix = s.get(&["fix"])?;
        CoreGaussian::new(k, d, fix).map_err(value_error)?;
        Ok(Self {
            inner: s.into()?,
            fix,
        })
    }
}

#[pymethods]
impl GaussianBelief {
    #[new]
    #[pyo3(signature = (n_concepts, action_dim, *, precision_decay = None, variance_floor = None))]
    fn new(
        n_concepts: i64,
        action_dim: i64,
        precision_decay: Option<f64>,
        variance_floor: Option<f64>,
    ) -> PyResult<Self> {
        let fix = match (precision_decay, variance_floor) {
            (None, None) => VarianceFix::None,
            (Some(rho), None) => VarianceFix::PrecisionDecay { rho },
            (None, Some(min_var)) => VarianceFix::Floor { min_var },
            (Some(_), Some(_)) => {
                return Err(value_error(
                    "precision_decay and variance_floor are two remedies of one defect: give at most one",
                ))
            }
        };
        let inner = CoreGaussian::new(
            arrays::index("n_concepts", n_concepts)?,
            arrays::index("action_dim", action_dim)?,
            fix,
        )
        .map_err(value_error)?;
        Ok(Self { inner, fix })
    }

    /// Eq. 11 for concept `concept` with the actor's mean `mu_c` and variance
    /// `var_c`, (d,) arrays (float64); every var_c must be > 0 and finite.
    fn update(
        &mut self,
        concept: i64,
        mu_c: &Bound<'_, PyAny>,
        var_c: &Bound<'_, PyAny>,
    ) -> PyResult<()> {
        let k = arrays::index("concept", concept)?;
        let mu = arrays::f64s(mu_c, "mu_c")?.ndim("mu_c", 1)?;
        let var = arrays::f64s(var_c, "var_c")?.ndim("var_c", 1)?;
        self.inner
            .update(k, &mu.data, &var.data)
            .map_err(value_error)
    }

    /// The batch form used by HI-SAC (docs/method.md §3.7): for each concept
    /// present in the 1-D integer array `concepts`, the actor's means `mu` and
    /// variances `var` ((n, d) float32 arrays) are averaged over the rows of
    /// that concept and eq. 11 is applied once.
    fn update_batch(
        &mut self,
        concepts: &Bound<'_, PyAny>,
        mu: &Bound<'_, PyAny>,
        var: &Bound<'_, PyAny>,
    ) -> PyResult<()> {
        let ks = checked_indices(concepts, "concept", self.inner.n_concepts())?;
        let d = self.inner.dim();
        let mu = batch_rows(mu, "mu", ks.len(), d)?;
        let var = batch_rows(var, "var", ks.len(), d)?;
        self.inner
            .update_from_batch(&ks, &mu.data, &var.data)
            .map_err(value_error)
    }

    /// The belief mean of `concept`, a (d,) float64 array.
    fn mean<'py>(&self, py: Python<'py>, concept: i64) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let k = self::concept(concept, self.inner.n_concepts())?;
        Ok(PyArray1::from_slice(py, self.inner.mean(k)))
    }

    /// The belief variance of `concept`, a (d,) float64 array.
    fn var<'py>(&self, py: Python<'py>, concept: i64) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let k = self::concept(concept, self.inner.n_concepts())?;
        Ok(PyArray1::from_slice(py, self.inner.var(k)))
    }

    /// Every concept's mean, a (K, d) float64 array (index it with a batch's
    /// concepts to get the belief means of eq. 12).
    #[getter]
    fn means<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        table(py, self.inner.n_concepts(), |k| self.inner.mean(k).to_vec())
    }

    /// Every concept's variance, a (K, d) float64 array.
    #[getter]
    fn variances<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        table(py, self.inner.n_concepts(), |k| self.inner.var(k).to_vec())
    }

    /// The belief carried to a refitted concept map (see `KMeansConcepts.refit`).
    fn remap(&self, new_to_old: &Bound<'_, PyAny>) -> PyResult<Self> {
        let inner = self
            .inner
            .remap(&remap_map(new_to_old)?)
            .map_err(value_error)?;
        Ok(Self {
            inner,
            fix: self.fix,
        })
    }

    /// Number of concepts K.
    #[getter]
    fn n_concepts(&self) -> usize {
        self.inner.n_concepts()
    }

    /// Action dimension d.
    #[getter]
    fn action_dim(&self) -> usize {
        self.inner.dim()
    }

    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Reduced<'py>> {
        state::reduce(py, "GaussianBelief", &self.inner)
    }

    fn __repr__(&self) -> String {
        let fix = match self.fix {
            VarianceFix::None => String::new(),
            VarianceFix::PrecisionDecay { rho } => format!(", precision_decay={rho:?}"),
            VarianceFix::Floor { min_var } => format!(", variance_floor={min_var:?}"),
        };
        format!(
            "GaussianBelief({}, {}{fix})",
            self.inner.n_concepts(),
            self.inner.dim()
        )
    }
}

/// The HI-TD3 directional belief (appendix, eq. `td3_update`): per concept a
/// unit direction b_k <- normalise((1 - eta) b_k + eta g_hat), the EMA of the
/// normalised action-gradients g_hat = grad_a min(Q1, Q2) / |.| of its states
/// (docs/method.md §3.8; `raw_gradient=True` uses the raw gradient, as the
/// paper's equation). b_k starts at 0; the first update sets it to g_hat; a
/// zero gradient leaves it unchanged.
#[pyclass(name = "DirectionalBelief", module = "hirl_core")]
#[derive(Debug, Clone)]
pub(crate) struct DirectionalBelief {
    inner: CoreDirectional,
    raw_gradient: bool,
    eta: f32,
}

impl DirectionalBelief {
    /// The belief of a pickled state (see `state.rs`).
    pub(crate) fn restore(json: &str) -> PyResult<Self> {
        let s = State::parse("DirectionalBelief", json)?;
        let (k, d) = (s.size(&["n_concepts"])?, s.size(&["dim"])?);
        s.expect_len(&["dirs"], k * d)?;
        let eta: f32 = s.get(&["eta"])?;
        let raw_gradient = !s.get::<bool>(&["normalise_gradient"])?;
        CoreDirectional::new(k, d, eta).map_err(value_error)?;
        Ok(Self {
            inner: s.into()?,
            raw_gradient,
            eta,
        })
    }
}

#[pymethods]
impl DirectionalBelief {
    #[new]
    #[pyo3(signature = (n_concepts, action_dim, eta, *, raw_gradient = false))]
    fn new(n_concepts: i64, action_dim: i64, eta: f32, raw_gradient: bool) -> PyResult<Self> {
        let mut inner = CoreDirectional::new(
            arrays::index("n_concepts", n_concepts)?,
            arrays::index("action_dim", action_dim)?,
            eta,
        )
        .map_err(value_error)?;
        if raw_gradient {
            inner = inner.with_raw_gradient();
        }
        Ok(Self {
            inner,
            raw_gradient,
            eta,
        })
    }

    /// One EMA step of concept `concept` towards the gradient `g`, a (d,)
    /// float32 array.
    fn update(&mut self, concept: i64, g: &Bound<'_, PyAny>) -> PyResult<()> {
        let k = arrays::index("concept", concept)?;
        let g = arrays::f32s(g, "g")?.ndim("g", 1)?;
        self.inner.update(k, &g.data).map_err(value_error)
    }

    /// `update` for each row of the (n, d) gradients `g` with the concept of
    /// the same row of the 1-D integer array `concepts`, in order.
    fn update_batch(&mut self, concepts: &Bound<'_, PyAny>, g: &Bound<'_, PyAny>) -> PyResult<()> {
        let ks = checked_indices(concepts, "concept", self.inner.n_concepts())?;
        let d = self.inner.dim();
        let g = batch_rows(g, "g", ks.len(), d)?;
        for (&k, row) in ks.iter().zip(g.data.chunks_exact(d)) {
            self.inner.update(k, row).map_err(value_error)?;
        }
        Ok(())
    }

    /// The direction of `concept`, a (d,) float32 array (zero until its first update).
    fn direction<'py>(&self, py: Python<'py>, concept: i64) -> PyResult<Bound<'py, PyArray1<f32>>> {
        let k = self::concept(concept, self.inner.n_concepts())?;
        Ok(PyArray1::from_slice(py, self.inner.direction(k)))
    }

    /// Every concept's direction, a (K, d) float32 array.
    #[getter]
    fn directions<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f32>>> {
        table(py, self.inner.n_concepts(), |k| {
            self.inner.direction(k).to_vec()
        })
    }

    /// The belief carried to a refitted concept map (see `KMeansConcepts.refit`).
    fn remap(&self, new_to_old: &Bound<'_, PyAny>) -> PyResult<Self> {
        let inner = self
            .inner
            .remap(&remap_map(new_to_old)?)
            .map_err(value_error)?;
        Ok(Self { inner, ..*self })
    }

    /// Number of concepts K.
    #[getter]
    fn n_concepts(&self) -> usize {
        self.inner.n_concepts()
    }

    /// Action dimension d.
    #[getter]
    fn action_dim(&self) -> usize {
        self.inner.dim()
    }

    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Reduced<'py>> {
        state::reduce(py, "DirectionalBelief", &self.inner)
    }

    fn __repr__(&self) -> String {
        format!(
            "DirectionalBelief({}, {}, {:?}, raw_gradient={})",
            self.inner.n_concepts(),
            self.inner.dim(),
            self.eta,
            if self.raw_gradient { "True" } else { "False" }
        )
    }
}
