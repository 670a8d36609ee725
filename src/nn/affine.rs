//! The weight and bias of an affine layer (dense or convolution), with the
//! plain copy of their values that the layer ops read.

use super::{HasParams, ParamMut, ParamRef, T1, T2};
use dfdx::prelude::*;
use std::sync::{Arc, OnceLock};

/// A `(rows, cols)` weight and a `(cols,)` bias.
///
/// The values change only through [`HasParams::params_mut`] (optimisers,
/// target updates, loading), which drops the plain copy of them: forward
/// passes read that copy, made once per parameter change, instead of
/// copying the weight out of its tensor at every call (dfdx lends no view
/// of a tensor's storage).
#[derive(Debug, Clone)]
pub(crate) struct AffineParams {
    weight: T2,
    bias: T1,
    /// `(weight, bias)` values, row-major, for the kernel.
    values: OnceLock<Arc<(Vec<f32>, Vec<f32>)>>,
}

impl AffineParams {
    /// Parameters from row-major values `w` `(rows, cols)` and `b` `(cols,)`.
    pub(crate) fn new(dev: &Cpu, w: Vec<f32>, b: Vec<f32>, rows: usize, cols: usize) -> Self {
        Self {
            weight: dev.tensor_from_vec(w, (rows, cols)),
            bias: dev.tensor_from_vec(b, (cols,)),
            values: OnceLock::new(),
        }
    }

    pub(crate) fn weight(&self) -> &T2 {
        &self.weight
    }

    pub(crate) fn bias(&self) -> &T1 {
        &self.bias
    }

    /// `(rows, cols)` of the weight.
    pub(crate) fn dims(&self) -> (usize, usize) {
        *self.weight.shape()
    }

    /// Plain copies of the weight and bias, made at the first call after a
    /// parameter change.
    pub(crate) fn values(&self) -> Arc<(Vec<f32>, Vec<f32>)> {
        self.values
            .get_or_init(|| {
                let (rows, cols) = self.dims();
                // `copy_into` is a memcpy (`as_vec` walks the strides per element).
                let mut w = vec![0.0f32; rows * cols];
                self.weight.copy_into(&mut w);
                let mut b = vec![0.0f32; cols];
                self.bias.copy_into(&mut b);
                Arc::new((w, b))
            })
            .clone()
    }
}

impl HasParams for AffineParams {
    fn params(&self) -> Vec<ParamRef<'_>> {
        vec![ParamRef::Matrix(&self.weight), ParamRef::Vector(&self.bias)]
    }

    fn params_mut(&mut self) -> Vec<ParamMut<'_>> {
        // The caller may change the parameters: drop the plain copy.
        self.values.take();
        vec![
            ParamMut::Matrix(&mut self.weight),
            ParamMut::Vector(&mut self.bias),
        ]
    }
}
