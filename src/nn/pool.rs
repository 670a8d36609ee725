//! Adaptive max-pooling of images to a fixed output size, as PyTorch's
//! `nn.AdaptiveMaxPool2d` bins it (XuanCe's CarRacing CNN pools its last
//! feature map to 1x1), as one tape operation.

use super::image::{ImageLayout, ImageShape};
use super::{NnError, Result, Tp, T2};
use dfdx::prelude::*;

/// Max-pool of each channel over `out_h x out_w` bins; output bin `i` of a
/// side `n` covers `[floor(i n / out), ceil((i + 1) n / out))`, so bins
/// overlap when `out` does not divide `n`, exactly as in PyTorch.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct AdaptiveMaxPool2d {
    input: ImageShape,
    output: ImageShape,
}

impl AdaptiveMaxPool2d {
    /// A pool from images of shape `input` to `out_h x out_w` bins per
    /// channel (each at most the input's side).
    pub fn new(input: ImageShape, out_h: usize, out_w: usize) -> Result<Self> {
        if out_h == 0 || out_h > input.height {
            return Err(NnError::param(
                "pool output height",
                out_h,
                "1..=input height",
            ));
        }
        if out_w == 0 || out_w > input.width {
            return Err(NnError::param(
                "pool output width",
                out_w,
                "1..=input width",
            ));
        }
        let output = ImageShape::new(input.channels, out_h, out_w, ImageLayout::Hwc)?;
        Ok(Self { input, output })
    }

    /// Shape of an input image.
    pub fn input_shape(&self) -> ImageShape {
        self.input
    }

    /// Shape of an output image (channels-last).
    pub fn output_shape(&self) -> ImageShape {
        self.output
    }

    /// `[start, end)` of bin `i` of `out` over a side `n`.
    fn bin(i: usize, out: usize, n: usize) -> (usize, usize) {
        (i * n / out, ((i + 1) * n).div_ceil(out))
    }

    /// Pooled values of a batch and, per output value, the input offset
    /// (within its row) of the maximum: the first in row-major scan order
    /// on ties; a NaN wins over numbers, as in PyTorch.
    pub fn forward_values(&self, x: &[f32], batch: usize) -> Result<(Vec<f32>, Vec<u32>)> {
        let (in_dim, out_dim) = (self.input.len(), self.output.len());
        if x.len() != batch * in_dim {
            return Err(NnError::shape(
                "AdaptiveMaxPool2d input length",
                format!("{batch} * {in_dim}"),
                x.len(),
            ));
        }
        let mut out = Vec::with_capacity(batch * out_dim);
        let mut arg = Vec::with_capacity(batch * out_dim);
        let (o, i) = (self.output, self.input);
        for img in x.chunks_exact(in_dim) {
            for oy in 0..o.height {
                let (y0, y1) = Self::bin(oy, o.height, i.height);
                for ox in 0..o.width {
                    let (x0, x1) = Self::bin(ox, o.width, i.width);
                    for c in 0..i.channels {
                        let mut best = i.index(c, y0, x0);
                        for y in y0..y1 {
                            for xx in x0..x1 {
                                let at = i.index(c, y, xx);
                                let (v, b) = (img[at], img[best]);
                                if v > b || (v.is_nan() && !b.is_nan()) {
                                    best = at;
                                }
                            }
                        }
                        out.push(img[best]);
                        arg.push(best as u32);
                    }
                }
            }
        }
        Ok((out, arg))
    }

    /// The pool of a batch `(batch, C * H * W)` as one tape operation: the
    /// backward pass routes each output's gradient to its maximum.
    pub fn forward<T: Tp>(&self, x: T2<T>) -> Result<T2<T>> {
        let (x, mut tape) = x.split_tape();
        let (batch, in_dim) = *x.shape();
        if in_dim != self.input.len() {
            return Err(NnError::shape(
                "AdaptiveMaxPool2d input columns",
                self.input.len(),
                in_dim,
            ));
        }
        let mut xs = vec![0.0f32; batch * in_dim];
        x.copy_into(&mut xs);
        let (z, arg) = self.forward_values(&xs, batch)?;
        let out_dim = self.output.len();
        let z = x.device().tensor_from_vec(z, (batch, out_dim));
        if !T::OWNS_TAPE {
            return Ok(z.put_tape(tape));
        }
        let z_key = z.clone();
        let pool = *self;
        tape.add_backward_op(move |grads| {
            let g: Vec<f32> = std::mem::take(&mut **grads.get_or_alloc_mut(&z_key)?);
            pool.backward_values(&g, &arg, grads.get_or_alloc_mut(&x)?);
            Ok(())
        });
        Ok(z.put_tape(tape))
    }

    /// The backward pass on plain values: adds each output's gradient in
    /// `g` to its maximum's input in `gx`, with `arg` from
    /// [`AdaptiveMaxPool2d::forward_values`].
    pub fn backward_values(&self, g: &[f32], arg: &[u32], gx: &mut [f32]) {
        let (in_dim, out_dim) = (self.input.len(), self.output.len());
        for ((grow, arow), gxr) in g
            .chunks_exact(out_dim)
            .zip(arg.chunks_exact(out_dim))
            .zip(gx.chunks_exact_mut(in_dim))
        {
            grow.iter()
                .zip(arow)
                .for_each(|(&v, &a)| gxr[a as usize] += v);
        }
    }
}
