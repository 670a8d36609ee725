//! Fusion of the agent's own distribution with the concept belief: eq. 2 for
//! discrete actions, eq. 12 for HI-SAC's Gaussians, the HI-TD3 directional
//! fusion (docs/method.md §3.3, §3.7, §3.8), and the smoothed backup
//! `sum_a B(a) Q(a)` of the HI-Q target.

use crate::arrays::{self, value_error, Flat};
use crate::rows::{self, Pair, RowReduce};
use hirl_core::fusion::{self as core, directional, gaussian};
use num_traits::Float;
use numpy::Element;
use pyo3::prelude::*;

/// `B = (1 - beta) z + beta b` on the whole buffer (the mixture is elementwise).
fn fuse_flat<'py, F: Float + Element>(
    py: Python<'py>,
    z: &Flat<F>,
    b: &Flat<F>,
    beta: f64,
) -> PyResult<Bound<'py, PyAny>> {
    core::check_beta("beta", beta).map_err(value_error)?;
    let beta = F::from(beta).unwrap_or_else(F::nan);
    let mut out = vec![F::zero(); z.data.len()];
    core::fuse_into(&z.data, &b.data, beta, &mut out).map_err(value_error)?;
    arrays::to_numpy(py, out, &z.shape)
}

/// Paper eq. 2: B(.|s) = (1 - beta) Z(.|s) + beta b(.|c(s)), elementwise over
/// arrays `z` and `b` of the same shape (the last axis holds the actions; any
/// leading axes are a batch). `beta` must be in [0, 1]. If every row of `z`
/// and `b` is a probability vector, so is every row of the result. float32
/// inputs give float32, anything else float64.
#[pyfunction]
fn fuse<'py>(
    z: &Bound<'py, PyAny>,
    b: &Bound<'py, PyAny>,
    beta: f64,
) -> PyResult<Bound<'py, PyAny>> {
    let py = z.py();
    match Pair::load(z, "z", b, "b")? {
        Pair::F32(z, b) => fuse_flat(py, &z, &b, beta),
        Pair::F64(z, b) => fuse_flat(py, &z, &b, beta),
    }
}

struct Expectation;

impl RowReduce for Expectation {
    fn apply<F: Float>(&self, p: &[F], q: &[F]) -> F {
        core::expectation(p, q)
    }
}

/// sum_a p(a) q(a) over the last axis: the smoothed backup of the HI-Q
/// target y = r + gamma sum_a B(a|s') Q(s', a) (docs/method.md §3.5). An
/// action with p(a) = 0 contributes nothing, even where q(a) = -inf. Returns a
/// float for 1-D input, else an array of the leading shape.
#[pyfunction]
fn expectation<'py>(p: &Bound<'py, PyAny>, q: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
    let py = p.py();
    match Pair::load(p, "p", q, "q")? {
        Pair::F32(p, q) => rows::reduce_rows(py, &p, &q, "p", &Expectation),
        Pair::F64(p, q) => rows::reduce_rows(py, &p, &q, "p", &Expectation),
    }
}

/// Loads float32 arrays that must all have the shape of the first.
fn same_shape_f32s<const N: usize>(
    args: [(&Bound<'_, PyAny>, &'static str); N],
) -> PyResult<[Flat<f32>; N]> {
    let mut out = Vec::with_capacity(N);
    for (ob, what) in args {
        let a = arrays::f32s(ob, what)?;
        if let Some(first) = out.first() {
            Flat::same_shape(first, &a, what)?;
        }
        out.push(a);
    }
    out.try_into()
        .map_err(|_| value_error("internal: argument count"))
}

/// Paper eq. 12 (HI-SAC): the fused mean and variance
/// mu_B = (1 - beta) mu_pi + beta mu_b, var_B = (1 - beta) var_pi + beta var_b,
/// elementwise over float32 arrays of one shape. This is a moment
/// interpolation, not the mixture of the two Gaussians: eq. 13 samples from
/// N(mu_B, var_B). Returns (mu_B, var_B).
#[pyfunction]
fn fuse_gaussian<'py>(
    py: Python<'py>,
    mu_pi: &Bound<'py, PyAny>,
    var_pi: &Bound<'py, PyAny>,
    mu_b: &Bound<'py, PyAny>,
    var_b: &Bound<'py, PyAny>,
    beta: f64,
) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
    let [mu_pi, var_pi, mu_b, var_b] = same_shape_f32s([
        (mu_pi, "mu_pi"),
        (var_pi, "var_pi"),
        (mu_b, "mu_b"),
        (var_b, "var_b"),
    ])?;
    core::check_beta("beta", beta).map_err(value_error)?;
    let n = mu_pi.data.len();
    let (mut mu, mut var) = (vec![0.0f32; n], vec![0.0f32; n]);
    gaussian::fuse_gaussian_into(
        &mu_pi.data,
        &var_pi.data,
        &mu_b.data,
        &var_b.data,
        beta as f32,
        &mut mu,
        &mut var,
    )
    .map_err(value_error)?;
    Ok((
        arrays::to_numpy(py, mu, &mu_pi.shape)?,
        arrays::to_numpy(py, var, &mu_pi.shape)?,
    ))
}

/// HI-TD3 similarity weight (appendix, eq. `td3_beta`): beta =
/// clamp(b . g_hat, 0, 1) per row, with g_hat = g / |g| and `b` the unit
/// belief direction of the state's concept; 0 for a zero gradient. Returns a
/// float for 1-D input, else an array of the leading shape.
#[pyfunction]
fn fusion_coefficient<'py>(
    py: Python<'py>,
    b: &Bound<'py, PyAny>,
    g: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyAny>> {
    let [b, g] = same_shape_f32s([(b, "b"), (g, "g")])?;
    let width = b.width("b")?;
    let lead = &b.shape[..b.shape.len() - 1];
    let betas = if width == 0 {
        vec![0.0f32; lead.iter().product()]
    } else {
        b.data
            .chunks_exact(width)
            .zip(g.data.chunks_exact(width))
            .map(|(br, gr)| directional::fusion_coefficient(br, gr))
            .collect()
    };
    rows::scalar_or_array(py, betas, lead)
}

/// HI-TD3 fused direction (appendix, eq. `td3_belief`): per row,
/// B = c * normalise((1 - beta) g_hat + beta b) with beta from
/// `fusion_coefficient(b, g)`. Returns (B, beta): B with the shape of `g`,
/// beta a float for 1-D input, else an array of the leading shape.
#[pyfunction]
fn directional_step<'py>(
    py: Python<'py>,
    g: &Bound<'py, PyAny>,
    b: &Bound<'py, PyAny>,
    c: f32,
) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
    let [g, b] = same_shape_f32s([(g, "g"), (b, "b")])?;
    let width = g.width("g")?;
    let lead = g.shape[..g.shape.len() - 1].to_vec();
    let mut step = vec![0.0f32; g.data.len()];
    let mut betas = Vec::with_capacity(lead.iter().product());
    if width == 0 {
        betas.resize(lead.iter().product(), 0.0);
    } else {
        for ((gr, br), o) in g
            .data
            .chunks_exact(width)
            .zip(b.data.chunks_exact(width))
            .zip(step.chunks_exact_mut(width))
        {
            betas.push(directional::directional_step(gr, br, c, o));
        }
    }
    Ok((
        arrays::to_numpy(py, step, &g.shape)?,
        rows::scalar_or_array(py, betas, &lead)?,
    ))
}

/// HI-TD3 blended action (appendix, eq. `td3_blend`):
/// a_blend = clamp(a + step, -1, 1), elementwise over float32 arrays of one shape.
#[pyfunction]
fn blend_action<'py>(
    py: Python<'py>,
    a: &Bound<'py, PyAny>,
    step: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyAny>> {
    let [a, step] = same_shape_f32s([(a, "a"), (step, "step")])?;
    let mut out = vec![0.0f32; a.data.len()];
    directional::blend_action(&a.data, &step.data, &mut out);
    arrays::to_numpy(py, out, &a.shape)
}

/// Adds the fusion functions to the module.
pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(fuse, m)?)?;
    m.add_function(wrap_pyfunction!(expectation, m)?)?;
    m.add_function(wrap_pyfunction!(fuse_gaussian, m)?)?;
    m.add_function(wrap_pyfunction!(fusion_coefficient, m)?)?;
    m.add_function(wrap_pyfunction!(directional_step, m)?)?;
    m.add_function(wrap_pyfunction!(blend_action, m)?)?;
    Ok(())
}
