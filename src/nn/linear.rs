//! A runtime-sized affine layer `y = act(x W + b)` on dfdx tensors, as one
//! tape operation on the crate's matrix kernel.

use super::affine::AffineParams;
use super::kernel::{self, Layout};
use super::{Activation, HasParams, Init, NnError, ParamMut, ParamRef, Result, Tp, T1, T2};
use dfdx::prelude::*;
use rand::Rng;

/// Affine layer with weight `(in, out)` (row-major) and bias `(out,)`.
///
/// Forward passes read a plain copy of the parameters, dropped by
/// [`HasParams::params_mut`] (see `AffineParams`).
#[derive(Debug, Clone)]
pub struct Linear {
    p: AffineParams,
}

impl Linear {
    /// Creates a layer initialised with `init`, drawing from `rng`.
    pub fn new<R: Rng + ?Sized>(
        dev: &Cpu,
        in_dim: usize,
        out_dim: usize,
        init: Init,
        rng: &mut R,
    ) -> Result<Self> {
        if in_dim == 0 {
            return Err(NnError::param("in_dim", in_dim, ">= 1"));
        }
        if out_dim == 0 {
            return Err(NnError::param("out_dim", out_dim, ">= 1"));
        }
        init.validate()?;
        let (w, b) = init.sample(in_dim, out_dim, rng);
        Ok(Self {
            p: AffineParams::new(dev, w, b, in_dim, out_dim),
        })
    }

    /// The weight tensor `(in_dim, out_dim)`.
    pub fn weight(&self) -> &T2 {
        self.p.weight()
    }

    /// The bias tensor `(out_dim,)`.
    pub fn bias(&self) -> &T1 {
        self.p.bias()
    }

    /// Number of inputs.
    pub fn in_dim(&self) -> usize {
        self.p.dims().0
    }

    /// Number of outputs.
    pub fn out_dim(&self) -> usize {
        self.p.dims().1
    }

    /// `x W + b` for a batch `x` of shape `(batch, in_dim)`.
    pub fn forward<T: Tp>(&self, x: T2<T>) -> Result<T2<T>> {
        self.forward_with(x, Activation::Identity, Weights::Train)
    }

    /// `act(x W + b)` as one tape operation (see [`dense`]); with
    /// [`Weights::Frozen`] the backward pass computes only the input's
    /// gradient (a critic seen through the actor's action).
    pub fn forward_with<T: Tp>(
        &self,
        x: T2<T>,
        act: Activation,
        weights: Weights,
    ) -> Result<T2<T>> {
        dense(x, self, act, weights)
    }
}

impl Linear {
    /// The plain `(weight, bias)` values the kernel reads.
    pub(crate) fn values(&self) -> std::sync::Arc<(Vec<f32>, Vec<f32>)> {
        self.p.values()
    }

    /// `act(x W + b)` on plain row-major values: inference with no tape and
    /// no tensors (the same kernel and formulas as the taped op, so the
    /// values are the same bits).
    pub fn forward_values(&self, x: &[f32], rows: usize, act: Activation) -> Result<Vec<f32>> {
        let in_dim = self.in_dim();
        if x.len() != rows * in_dim {
            return Err(NnError::shape(
                "Linear input length",
                format!("{rows} * {in_dim}"),
                x.len(),
            ));
        }
        let values = self.p.values();
        let (w, b) = (&values.0, &values.1);
        let out_dim = b.len();
        let mut z = Vec::with_capacity(rows * out_dim);
        for _ in 0..rows {
            z.extend_from_slice(b);
        }
        let shape = (rows, in_dim, out_dim);
        kernel::matmul(shape, x, Layout::Plain, w, Layout::Plain, &mut z, true);
        act.apply_in_place(&mut z);
        Ok(z)
    }
}

/// Multiply-adds of a layer's backward product from which its two products
/// (weight and input gradient) run on two threads: a CNN's dense layer
/// (PPO's 3136 x 512 at batch 256: 4e8), not the MLPs of SAC or TD3 (256 x
/// 256 at batch 256: 1.7e7, where a second thread did not pay).
const PAR_WORK: usize = 1 << 26;

/// Whether a layer's backward pass computes its weight and bias gradients.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Weights {
    /// Weight, bias and input gradients (a network being trained).
    Train,
    /// Input gradient only: the layer's parameters get no gradient entry,
    /// and the weight-gradient product (a third of the backward work) is
    /// not done.
    Frozen,
}

/// `z = act(x W + b)` with a hand-written backward pass, on the crate's
/// matrix kernel ([`kernel::matmul`]):
///
/// - forward: `z = b` broadcast, `z += x W`, then `act` in place;
/// - backward, with `g = dL/dz * act'(z)`: `db += colsum(g)`,
///   `dW += x^T g` (skipped when [`Weights::Frozen`]), `dx += g W^T`.
///
/// One tape entry replaces dfdx's matmul, broadcast add and activation
/// (three tape entries, each allocating, and dfdx's broadcast backward
/// walks a generic strided index). dfdx keeps its role as the tensor and
/// autodiff layer: the op reads and writes gradients through its tape.
fn dense<T: Tp>(x: T2<T>, layer: &Linear, act: Activation, weights: Weights) -> Result<T2<T>> {
    let (x, mut tape) = x.split_tape();
    let (rows, in_dim) = *x.shape();
    if in_dim != layer.in_dim() {
        return Err(NnError::shape(
            "Linear input columns",
            layer.in_dim(),
            in_dim,
        ));
    }
    // dfdx's `copy_into` copies the storage as it lies: the crate's layer
    // inputs are contiguous row-major batches (data, concatenations and
    // other layers' outputs; no permuted or broadcast tensor reaches a layer).
    let out_dim = layer.out_dim();
    let mut xs = vec![0.0f32; rows * in_dim];
    x.copy_into(&mut xs);
    let z = layer.forward_values(&xs, rows, act)?;
    if !T::OWNS_TAPE {
        return Ok(x
            .device()
            .tensor_from_vec(z, (rows, out_dim))
            .put_tape(tape));
    }
    let values = layer.p.values();
    let z_values = z.clone();
    let z = x.device().tensor_from_vec(z, (rows, out_dim));
    let z_key = z.clone();
    let layer = layer.clone();
    tape.add_backward_op(move |grads| {
        // z is this op's own output: every op that used it has run its
        // backward already, so its gradient is complete and no longer needed
        // in the store (take it instead of copying it).
        let mut g: Vec<f32> = std::mem::take(&mut **grads.get_or_alloc_mut(&z_key)?);
        let mut gx = take_grad(grads, &x)?;
        let mut params = layer.take_grads(grads, weights)?;
        let sums = DenseGrads::new(&mut params, Some(&mut gx));
        dense_backward(&values, &xs, &z_values, act, &mut g, sums);
        put_grad(grads, &x, gx)?;
        layer.put_grads(grads, params)
    });
    Ok(z.put_tape(tape))
}

/// Takes a tensor's gradient out of the store (allocated as zeros when it
/// has none yet), to be summed into and put back by [`put_grad`].
pub(crate) fn take_grad<S: Shape>(
    grads: &mut Gradients<f32, Cpu>,
    t: &Tensor<S, f32, Cpu>,
) -> std::result::Result<Vec<f32>, dfdx::tensor::CpuError> {
    Ok(std::mem::take(&mut **grads.get_or_alloc_mut(t)?))
}

/// Puts back a gradient taken by [`take_grad`].
pub(crate) fn put_grad<S: Shape>(
    grads: &mut Gradients<f32, Cpu>,
    t: &Tensor<S, f32, Cpu>,
    g: Vec<f32>,
) -> std::result::Result<(), dfdx::tensor::CpuError> {
    **grads.get_or_alloc_mut(t)? = g;
    Ok(())
}

/// A trained layer's `(weight, bias)` gradients, out of the store while
/// [`dense_backward`] sums into them (`None` for a layer held fixed).
pub(crate) type ParamGrads = Option<(Vec<f32>, Vec<f32>)>;

impl Linear {
    /// Takes the weight's and bias's gradients out of the store when the
    /// layer is trained.
    pub(crate) fn take_grads(
        &self,
        grads: &mut Gradients<f32, Cpu>,
        weights: Weights,
    ) -> std::result::Result<ParamGrads, dfdx::tensor::CpuError> {
        Ok(match weights {
            Weights::Train => Some((
                take_grad(grads, self.weight())?,
                take_grad(grads, self.bias())?,
            )),
            Weights::Frozen => None,
        })
    }

    /// Puts back what [`Linear::take_grads`] took.
    pub(crate) fn put_grads(
        &self,
        grads: &mut Gradients<f32, Cpu>,
        taken: ParamGrads,
    ) -> std::result::Result<(), dfdx::tensor::CpuError> {
        if let Some((w, b)) = taken {
            put_grad(grads, self.weight(), w)?;
            put_grad(grads, self.bias(), b)?;
        }
        Ok(())
    }
}

/// Where [`dense_backward`] sums its gradients: the weight's and bias's
/// (`None` for a layer held fixed) and the input's (`None` when no one
/// needs it).
pub(crate) struct DenseGrads<'a> {
    /// `(dW, db)`, `(in, out)` and `(out,)`, summed into.
    pub weight_bias: Option<(&'a mut [f32], &'a mut [f32])>,
    /// `dx`, `(rows, in)`, summed into.
    pub input: Option<&'a mut [f32]>,
}

impl<'a> DenseGrads<'a> {
    /// Sums into the taken parameter gradients and `input`.
    pub(crate) fn new(params: &'a mut ParamGrads, input: Option<&'a mut [f32]>) -> Self {
        Self {
            weight_bias: params
                .as_mut()
                .map(|(w, b)| (w.as_mut_slice(), b.as_mut_slice())),
            input,
        }
    }
}

/// The backward pass of `z = act(x W + b)` on plain values, for the layer
/// whose `(W, b)` values are `values`, input `xs` `(rows, in)` and output
/// `z` `(rows, out)`. `g` is `dL/dz` and becomes `dL/d(x W + b)`; then
/// `db += colsum(g)`, `dW += x^T g`, `dx += g W^T` into `sums`.
pub(crate) fn dense_backward(
    values: &(Vec<f32>, Vec<f32>),
    xs: &[f32],
    z: &[f32],
    act: Activation,
    g: &mut [f32],
    sums: DenseGrads<'_>,
) {
    let out_dim = values.1.len();
    let in_dim = values.0.len() / out_dim;
    let rows = z.len() / out_dim;
    act.backprop_in_place(z, g);
    let g = &*g;
    let mut weight_grad = None;
    if let Some((gw, gb)) = sums.weight_bias {
        for row in g.chunks_exact(out_dim) {
            gb.iter_mut().zip(row).for_each(|(a, &v)| *a += v);
        }
        weight_grad = Some(gw);
    }
    // dW (in, out) += x^T (in, rows) g (rows, out)
    let weight_grad = weight_grad.map(|gw| {
        move || {
            let shape = (in_dim, rows, out_dim);
            kernel::matmul(shape, xs, Layout::Transposed, g, Layout::Plain, gw, true);
        }
    });
    // dx (rows, in) += g (rows, out) W^T (out, in)
    let input_grad = sums.input.map(|gx| {
        move || {
            let shape = (rows, out_dim, in_dim);
            let w = &values.0;
            kernel::matmul(shape, g, Layout::Plain, w, Layout::Transposed, gx, true);
        }
    });
    match (weight_grad, input_grad) {
        // The two products on two threads (each the same product as alone).
        (Some(w), Some(x))
            if rows * in_dim * out_dim >= PAR_WORK && rayon::current_num_threads() > 1 =>
        {
            rayon::join(w, x);
        }
        (w, x) => {
            if let Some(mut w) = w {
                w();
            }
            if let Some(mut x) = x {
                x();
            }
        }
    }
}

impl HasParams for Linear {
    fn params(&self) -> Vec<ParamRef<'_>> {
        self.p.params()
    }

    fn params_mut(&mut self) -> Vec<ParamMut<'_>> {
        self.p.params_mut()
    }
}
