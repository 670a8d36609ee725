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
        let (batch, cols) = *x.shape();
        if cols != self.in_dim() {
            return Err(NnError::shape("Linear input columns", self.in_dim(), cols));
        }
        let out_dim = self.out_dim();
        let y = x.matmul(self.weight.retaped::<T>());
        // Bias as the rank-1 product ones(batch, 1) . b(1, out): both the add
        // and its backward then run on contiguous tensors (dfdx's broadcast
        // path is several times slower), and grad_b is a gemm column sum.
        let ones = y.device().ones_like(&(batch, 1)).retaped::<T>();
        let b_row = self.bias.retaped::<T>().reshape_like(&(1, out_dim));
        Ok(y + ones.matmul(b_row))
    }
}
