//! A runtime-sized affine layer `y = x W + b` on dfdx tensors.

use super::{Init, NnError, Result, Tp, T1, T2};
use dfdx::prelude::*;
use rand::Rng;

/// Affine layer with weight `(in, out)` (row-major) and bias `(out,)`.
#[derive(Debug, Clone)]
pub struct Linear {
    /// Weight, shape `(in_dim, out_dim)`.
    pub weight: T2,
    /// Bias, shape `(out_dim,)`.
    pub bias: T1,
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
            weight: dev.tensor_from_vec(w, (in_dim, out_dim)),
            bias: dev.tensor_from_vec(b, (out_dim,)),
        })
    }

    /// Number of inputs.
    pub fn in_dim(&self) -> usize {
        self.weight.shape().0
    }

    /// Number of outputs.
    pub fn out_dim(&self) -> usize {
        self.weight.shape().1
    }

    /// `x W + b` for a batch `x` of shape `(batch, in_dim)`.
    pub fn forward<T: Tp>(&self, x: T2<T>) -> Result<T2<T>> {
        let cols = x.shape().1;
        if cols != self.in_dim() {
            return Err(NnError::shape("Linear input columns", self.in_dim(), cols));
        }
        let y = x.matmul(self.weight.retaped::<T>());
        Ok(add_bias(y, &self.bias))
    }
}

/// `y + b` broadcast over rows, as one custom tape operation: forward and
/// backward are contiguous row loops (dfdx's broadcast add and its backward
/// go through a generic strided index path that cost more than a quarter of
/// a small MLP's update time).
fn add_bias<T: Tp>(y: T2<T>, bias: &T1) -> T2<T> {
    let (y, mut tape) = y.split_tape();
    let (rows, cols) = *y.shape();
    let mut data = vec![0.0f32; rows * cols];
    y.copy_into(&mut data);
    let mut b = vec![0.0f32; cols];
    bias.copy_into(&mut b);
    for row in data.chunks_exact_mut(cols) {
        for (v, &bj) in row.iter_mut().zip(&b) {
            *v += bj;
        }
    }
    let z = y.device().tensor_from_vec(data, (rows, cols));
    if T::OWNS_TAPE {
        let z_key = z.clone();
        let bias = bias.clone();
        tape.add_backward_op(move |grads| {
            let gz: Vec<f32> = grads.get_or_alloc_mut(&z_key)?.to_vec();
            let gy = grads.get_or_alloc_mut(&y)?;
            for (a, &g) in gy.iter_mut().zip(&gz) {
                *a += g;
            }
            let gb = grads.get_or_alloc_mut(&bias)?;
            for row in gz.chunks_exact(cols) {
                for (a, &g) in gb.iter_mut().zip(row) {
                    *a += g;
                }
            }
            Ok(())
        });
    }
    z.put_tape(tape)
}
