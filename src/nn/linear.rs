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
    let (weight, bias) = (layer.weight().clone(), layer.bias().clone());
    tape.add_backward_op(move |grads| {
        // z is this op's own output: every op that used it has run its
        // backward already, so its gradient is complete and no longer needed
        // in the store (take it instead of copying it).
        let mut g: Vec<f32> = std::mem::take(&mut **grads.get_or_alloc_mut(&z_key)?);
        act.backprop_in_place(&z_values, &mut g);
        let train = weights == Weights::Train;
        if train {
            let gb = grads.get_or_alloc_mut(&bias)?;
            for row in g.chunks_exact(out_dim) {
                gb.iter_mut().zip(row).for_each(|(a, &v)| *a += v);
            }
        }
        // dW (in, out) += x^T (in, rows) g (rows, out)
        let weight_grad = |gw: &mut [f32]| {
            let shape = (in_dim, rows, out_dim);
            kernel::matmul(shape, &xs, Layout::Transposed, &g, Layout::Plain, gw, true);
        };
        // dx (rows, in) += g (rows, out) W^T (out, in)
        let input_grad = |gx: &mut [f32]| {
            let shape = (rows, out_dim, in_dim);
            kernel::matmul(
                shape,
                &g,
                Layout::Plain,
                &values.0,
                Layout::Transposed,
                gx,
                true,
            );
        };
        if train && rows * in_dim * out_dim >= PAR_WORK && rayon::current_num_threads() > 1 {
            // The two products on two threads (each the same product as
            // alone): the weight's gradient leaves the store meanwhile.
            let mut gw: Vec<f32> = std::mem::take(&mut **grads.get_or_alloc_mut(&weight)?);
            let gx = grads.get_or_alloc_mut(&x)?;
            rayon::join(|| weight_grad(&mut gw), || input_grad(gx));
            **grads.get_or_alloc_mut(&weight)? = gw;
        } else {
            if train {
                weight_grad(grads.get_or_alloc_mut(&weight)?);
            }
            input_grad(grads.get_or_alloc_mut(&x)?);
        }
        Ok(())
    });
    Ok(z.put_tape(tape))
}

impl HasParams for Linear {
    fn params(&self) -> Vec<ParamRef<'_>> {
        self.p.params()
    }

    fn params_mut(&mut self) -> Vec<ParamMut<'_>> {
        self.p.params_mut()
    }
}
