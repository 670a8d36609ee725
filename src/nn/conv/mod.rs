//! A runtime-sized 2-D convolution `y = act(conv(x, W) + b)` on dfdx
//! tensors, as one tape operation.
//!
//! The convolution is a product of each image's unfolded `(positions,
//! k * k * C)` matrix of receptive fields (im2col) with the `(k * k * C,
//! out_channels)` weight, written channels-last (`(positions,
//! out_channels)`, [`ImageLayout::Hwc`]). Two paths compute it, with the
//! same bits:
//!
//! - the implicit products ([`super::implicit_gemm`]), on CPUs with AVX-512
//!   or AVX2 and FMA and filters that fill their vectors (16 or 8): the
//!   unfolded matrix is never written; its entries are read from the image
//!   (a zero-padded channels-last copy when the layer pads, reads
//!   channels-first or scales its input) through a table of tap offsets
//!   and one of position offsets. Each output is summed as gemm sums it on the unfolded matrix
//!   (`kernel::depth_block`), so the work can be cut for the threads freely:
//!   the CarRacing batch of 32 runs as jobs of a few images or a few weight
//!   rows on both cores.
//! - the unfolded path: images go through in chunks of at most
//!   [`COL_CHUNK`] unfolded values (the unfolded copy of a 256-frame Atari
//!   batch, 105 MB, never exists at once), each chunk one
//!   [`kernel::product`]; the backward pass unfolds again instead of keeping
//!   it. It runs where the implicit products do not apply, and the tests
//!   compare the two bit for bit.
//!
//! Either way the backward pass sums the weight gradient per chunk of
//! [`Conv2d::chunk_images`] images, added in chunk order, so its bits do
//! not depend on the number of threads.
//!
//! Weight rows are ordered `(ky, kx, c)`; PyTorch's `(out, c, ky, kx)`
//! weight is this matrix transposed and permuted (see
//! [`Conv2d::weight_torch_order`]).

use super::affine::AffineParams;
use super::image::{ImageLayout, ImageShape};
use super::implicit_gemm::{self, with_buffer, Isa, Product};
use super::kernel::{self, Layout};
use super::reuse::Reused;
use super::{
    Activation, HasParams, Init, NnError, ParamMut, ParamRef, Result, Tp, Weights, T1, T2,
};
use dfdx::prelude::*;
use rand::Rng;
use std::ops::Range;

/// Most unfolded values (f32) held at once: 4 MiB, which keeps a chunk's
/// product in the cache-friendly sizes the kernel is fast at while covering
/// several images per product.
pub const COL_CHUNK: usize = 1 << 20;

/// Kernel size, stride, padding and output channels of a convolution
/// (square kernels and strides, zero padding on all four sides, as in
/// XuanCe's CNN bases).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Conv2dSpec {
    /// Number of filters (output channels).
    pub out_channels: usize,
    /// Kernel side `k`.
    pub kernel: usize,
    /// Stride `s`.
    pub stride: usize,
    /// Zero padding `p` on each side.
    pub padding: usize,
}

impl Conv2dSpec {
    /// A convolution with `out_channels` filters of side `kernel`, stride
    /// `stride` and no padding.
    #[must_use]
    pub fn new(out_channels: usize, kernel: usize, stride: usize) -> Self {
        Self {
            out_channels,
            kernel,
            stride,
            padding: 0,
        }
    }

    /// Sets the zero padding on each side.
    #[must_use]
    pub fn padding(mut self, padding: usize) -> Self {
        self.padding = padding;
        self
    }

    /// Output side for an input side `n`: `(n + 2p - k) / s + 1`.
    fn out_side(&self, n: usize) -> Option<usize> {
        (n + 2 * self.padding)
            .checked_sub(self.kernel)
            .map(|d| d / self.stride + 1)
    }

    /// The output image for `input`, after checking every size.
    pub fn output_shape(&self, input: &ImageShape) -> Result<ImageShape> {
        for (name, v) in [
            ("conv out_channels", self.out_channels),
            ("conv kernel", self.kernel),
            ("conv stride", self.stride),
        ] {
            if v == 0 {
                return Err(NnError::param(name, v, ">= 1"));
            }
        }
        if self.padding >= self.kernel {
            return Err(NnError::param(
                "conv padding",
                self.padding,
                "< kernel (a window of padding only)",
            ));
        }
        match (self.out_side(input.height), self.out_side(input.width)) {
            (Some(h), Some(w)) => ImageShape::new(self.out_channels, h, w, ImageLayout::Hwc),
            _ => Err(NnError::shape(
                "conv input side (+ 2 * padding)",
                format!(">= kernel {}", self.kernel),
                format!("{}x{}", input.height, input.width),
            )),
        }
    }
}

/// 2-D convolution layer with weight `(k * k * C, out_channels)` (rows in
/// `(ky, kx, c)` order) and bias `(out_channels,)`.
///
/// Like [`super::Linear`], it keeps a plain copy of its parameters for the
/// kernel, dropped by [`HasParams::params_mut`].
#[derive(Debug, Clone)]
pub struct Conv2d {
    spec: Conv2dSpec,
    input: ImageShape,
    output: ImageShape,
    /// Factor applied to every input value as the layer reads it (1: none).
    input_scale: f32,
    p: AffineParams,
}

/// Whether a layer's backward pass computes its input's gradient.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum InputGrad {
    /// The input comes from another layer: propagate its gradient.
    Needed,
    /// The input is data (the observation): skip the input-gradient
    /// product and the scatter back to pixels (a third of the first
    /// layer's backward work).
    Skipped,
}

impl Conv2d {
    /// Creates a layer reading images of shape `input`, initialised with
    /// `init` (fan-in `k * k * C`, as PyTorch counts it for a convolution).
    pub fn new<R: Rng + ?Sized>(
        dev: &Cpu,
        input: ImageShape,
        spec: Conv2dSpec,
        init: Init,
        rng: &mut R,
    ) -> Result<Self> {
        let output = spec.output_shape(&input)?;
        init.validate()?;
        let rows = spec.kernel * spec.kernel * input.channels;
        let (w, b) = init.sample(rows, spec.out_channels, rng);
        Ok(Self {
            spec,
            input,
            output,
            input_scale: 1.0,
            p: AffineParams::new(dev, w, b, rows, spec.out_channels),
        })
    }

    /// The layer on `scale * x` instead of `x`: every input value is
    /// multiplied by `scale` (finite, > 0) where the layer copies or unfolds
    /// its input, as [`super::Cnn`]'s first layer reads raw pixels. Each
    /// value gets the one product `x * scale`, so the outputs are those of
    /// the unscaled layer on a scaled copy, bit for bit, without that copy.
    pub fn with_input_scale(mut self, scale: f32) -> Result<Self> {
        if !(scale.is_finite() && scale > 0.0) {
            return Err(NnError::param("conv input_scale", scale, "finite and > 0"));
        }
        self.input_scale = scale;
        Ok(self)
    }

    /// The factor applied to the input as the layer reads it.
    pub fn input_scale(&self) -> f32 {
        self.input_scale
    }

    /// The layer's kernel, stride, padding and filters.
    pub fn spec(&self) -> Conv2dSpec {
        self.spec
    }

    /// Shape of an input image.
    pub fn input_shape(&self) -> ImageShape {
        self.input
    }

    /// Shape of an output image (channels-last).
    pub fn output_shape(&self) -> ImageShape {
        self.output
    }

    /// The weight tensor `(k * k * C, out_channels)`.
    pub fn weight(&self) -> &T2 {
        self.p.weight()
    }

    /// The bias tensor `(out_channels,)`.
    pub fn bias(&self) -> &T1 {
        self.p.bias()
    }

    /// The weight in PyTorch's `(out, c, ky, kx)` order, row-major (what
    /// `nn.Conv2d.weight` holds).
    pub fn weight_torch_order(&self) -> Vec<f32> {
        let values = self.p.values();
        conv_weight_to_torch(
            &values.0,
            self.spec.kernel,
            self.input.channels,
            self.spec.out_channels,
        )
    }

    /// Values per input row.
    pub fn in_dim(&self) -> usize {
        self.input.len()
    }

    /// Values per output row.
    pub fn out_dim(&self) -> usize {
        self.output.len()
    }

    /// Output positions per image.
    fn positions(&self) -> usize {
        self.output.height * self.output.width
    }

    /// Length of one unfolded receptive field.
    fn field(&self) -> usize {
        self.p.dims().0
    }

    /// Images per chunk of the unfolded batch.
    fn chunk_images(&self) -> usize {
        (COL_CHUNK / (self.positions() * self.field())).max(1)
    }

    /// Images per chunk of a forward pass over `batch` images: at most
    /// [`Conv2d::chunk_images`], and a number of chunks that is a multiple
    /// of rayon's threads (a rollout's 8 frames on both cores; no thread
    /// idle for the last chunk). Forward values do not depend on the cut
    /// for a depth `k * k * C` of at most 512 (each output row is its own
    /// dot products; `tests/nn_conv.rs`); above, gemm sums a chunk of one
    /// image with at most 64 positions in blocks of 512 and the rest, and
    /// larger chunks in equal blocks ([`kernel::depth_block`]), which the
    /// implicit path follows. The backward pass keeps
    /// [`Conv2d::chunk_images`], whose cut the weight gradient's sum
    /// follows.
    fn forward_chunk_images(&self, batch: usize) -> usize {
        let threads = rayon::current_num_threads().max(1);
        let chunks = batch
            .div_ceil(self.chunk_images())
            .next_multiple_of(threads);
        batch.div_ceil(chunks).max(1)
    }

    /// [`Conv2d::for_each_run`] for the output position `q` alone, `col`
    /// counted from the start of its unfolded row.
    fn runs_at(&self, q: usize, mut f: impl FnMut(usize, usize, usize)) {
        let (k, s, p) = (self.spec.kernel, self.spec.stride, self.spec.padding);
        let c_in = self.input.channels;
        let (h, w) = (self.input.height, self.input.width);
        let (oy, ox) = (q / self.output.width, q % self.output.width);
        // Padded coordinates: the image spans [p, side + p).
        let x0 = ox * s;
        let kx0 = p.saturating_sub(x0);
        let kx1 = k.min((w + p).saturating_sub(x0));
        if kx0 >= kx1 {
            return;
        }
        let len = (kx1 - kx0) * c_in;
        for ky in 0..k {
            let iy = oy * s + ky;
            if iy < p || iy >= h + p {
                continue;
            }
            let pixel = ((iy - p) * w + x0 + kx0 - p) * c_in;
            f((ky * k + kx0) * c_in, pixel, len);
        }
    }

    /// Whether images arrive channels-first with more than one channel (and
    /// are transposed to channels-last before they are unfolded).
    fn transposes(&self) -> bool {
        self.input.layout == ImageLayout::Chw && self.input.channels > 1
    }

    /// `act(conv(x) + b)` on plain row-major values: inference with no
    /// tape (the same products and order as the taped op, so the same bits).
    /// Jobs of images run on rayon's threads (`RAYON_NUM_THREADS`), each
    /// output summed the same way whichever thread runs it.
    pub fn forward_values(&self, x: &[f32], batch: usize, act: Activation) -> Result<Vec<f32>> {
        self.forward_kept(x, batch, act, false).map(|(z, _)| z)
    }

    /// [`Conv2d::forward_values`], and with `keep` the zero-padded
    /// channels-last copy of the batch that the implicit products read
    /// (when they copy the input), which [`Conv2d::backward_values`] then
    /// reads instead of making it again. With `backward_values`, the
    /// layer's pass as [`super::Cnn`]'s one tape op runs it.
    pub fn forward_kept(
        &self,
        x: &[f32],
        batch: usize,
        act: Activation,
        keep: bool,
    ) -> Result<(Vec<f32>, Option<Reused>)> {
        if x.len() != batch * self.in_dim() {
            return Err(NnError::shape(
                "Conv2d input length",
                format!("{batch} * {}", self.in_dim()),
                x.len(),
            ));
        }
        let n = batch * self.out_dim();
        if batch == 0 {
            return Ok((Vec::new(), None));
        }
        match self.implicit_isa().zip(self.forward_jobs(batch)) {
            Some((isa, jobs)) => {
                let len = if keep {
                    self.gather().batch_len(batch)
                } else {
                    0
                };
                // Every value is written: each padded image in full, and
                // each output (so the output gets no zeroing pass either).
                let mut kept = (len > 0).then(|| Reused::stale(len));
                let mut z = Vec::with_capacity(n);
                let to = &mut z.spare_capacity_mut()[..n];
                self.forward_implicit(isa, &jobs, x, act, to, kept.as_deref_mut());
                // SAFETY: `forward_implicit` wrote all `n` values.
                unsafe { z.set_len(n) };
                Ok((z, kept))
            }
            None => {
                let mut z = vec![0.0f32; n];
                self.forward_unfolded(x, batch, act, &mut z);
                Ok((z, None))
            }
        }
    }

    /// `act(conv(x) + b)` for a batch `x` of shape `(batch, C * H * W)` as
    /// one tape operation; [`Weights::Frozen`] skips the weight gradients,
    /// [`InputGrad::Skipped`] the input's.
    pub fn forward_with<T: Tp>(
        &self,
        x: T2<T>,
        act: Activation,
        weights: Weights,
        input_grad: InputGrad,
    ) -> Result<T2<T>> {
        let (x, mut tape) = x.split_tape();
        let (batch, in_dim) = *x.shape();
        if in_dim != self.in_dim() {
            return Err(NnError::shape(
                "Conv2d input columns",
                self.in_dim(),
                in_dim,
            ));
        }
        let mut xs = Reused::stale(batch * in_dim);
        x.copy_into(&mut xs);
        let train = weights == Weights::Train;
        let (z, kept) = self.forward_kept(&xs, batch, act, T::OWNS_TAPE && train)?;
        let out_dim = self.out_dim();
        if !T::OWNS_TAPE {
            return Ok(x
                .device()
                .tensor_from_vec(z, (batch, out_dim))
                .put_tape(tape));
        }
        let layer = self.clone();
        let z_values = z.clone();
        let z = x.device().tensor_from_vec(z, (batch, out_dim));
        let z_key = z.clone();
        tape.add_backward_op(move |grads| {
            let mut g: Vec<f32> = std::mem::take(&mut **grads.get_or_alloc_mut(&z_key)?);
            let mut gx = (input_grad == InputGrad::Needed).then(|| vec![0.0f32; xs.len()]);
            layer.backward_values(
                &xs,
                kept.as_deref(),
                &z_values,
                act,
                &mut g,
                grads,
                weights,
                gx.as_deref_mut(),
            )?;
            if let Some(gx) = gx {
                let to = grads.get_or_alloc_mut(&x)?;
                to.iter_mut().zip(&gx).for_each(|(a, &v)| *a += v);
            }
            Ok(())
        });
        Ok(z.put_tape(tape))
    }

    /// The backward pass on plain values, given the layer's input `xs`
    /// (and the padded copy [`Conv2d::forward_kept`] kept of it, if any;
    /// `xs` may then be empty where [`Conv2d::backward_reads_input`] says
    /// it is not read), its output `z = act(conv(s xs) + b)` (`s` the input
    /// scale) and `g = dL/dz`: `g` becomes `dL/dz * act'(z)` (in place),
    /// then `db += sum g`, `dW += col^T g` (both with [`Weights::Train`])
    /// and, when `gx` is given, `gx += s col2im(g W^T)`. The batch is cut
    /// in chunks of [`Conv2d::chunk_images`]
    /// images; each chunk's `col^T g` is its own product, added to `dW` in
    /// chunk order, so the bits do not depend on the number of threads.
    #[allow(clippy::too_many_arguments)]
    pub fn backward_values(
        &self,
        xs: &[f32],
        kept: Option<&[f32]>,
        z: &[f32],
        act: Activation,
        g: &mut [f32],
        grads: &mut super::Grads,
        weights: Weights,
        gx: Option<&mut [f32]>,
    ) -> std::result::Result<(), dfdx::tensor::CpuError> {
        let (field, c_out) = (self.field(), self.spec.out_channels);
        let train = weights == Weights::Train;
        let batch = z.len() / self.out_dim();
        // With an input scale, d/dx conv(s x) = s conv^T: the products add
        // onto a zeroed buffer, scaled onto `gx` after.
        let (mut gx, mut unscaled) = (gx, None);
        if self.input_scale != 1.0 {
            if let Some(to) = gx.take() {
                unscaled = Some((to, vec![0.0f32; batch * self.in_dim()]));
            }
        }
        let gx_inner = match &mut unscaled {
            Some((_, tmp)) => Some(&mut tmp[..]),
            None => gx,
        };
        let plan = (batch > 0)
            .then(|| self.implicit_isa())
            .flatten()
            .and_then(|isa| self.backward_plan(isa, batch, train, gx_inner.is_some()));
        // The input is read where no kept copy stands in for it
        // ([`Conv2d::backward_reads_input`]).
        assert!(
            xs.len() == batch * self.in_dim() || kept.is_some() && plan.is_some(),
            "Conv2d backward: no input for this batch (and no kept copy)"
        );
        let parts = match plan {
            Some(plan) => {
                // The bias gradient is one of the implicit backward's jobs
                // (on a copy: the same sums, in the same order).
                let mut gb = match train {
                    true => Some(grads.get_or_alloc_mut(self.p.bias())?.to_vec()),
                    false => None,
                };
                let parts =
                    self.backward_implicit(&plan, xs, kept, z, act, g, gx_inner, gb.as_deref_mut());
                if let Some(gb) = gb {
                    grads.get_or_alloc_mut(self.p.bias())?.copy_from_slice(&gb);
                }
                parts
            }
            None => {
                let parts = self.backward_unfolded(xs, z, act, g, train, gx_inner);
                if train {
                    add_rows(g, grads.get_or_alloc_mut(self.p.bias())?);
                }
                parts
            }
        };
        if let Some((to, tmp)) = unscaled {
            let s = self.input_scale;
            to.iter_mut().zip(&tmp).for_each(|(a, &v)| *a += s * v);
        }
        if train {
            let gw = grads.get_or_alloc_mut(self.p.weight())?;
            for part in parts.chunks_exact(field * c_out) {
                gw.iter_mut().zip(part).for_each(|(a, &v)| *a += v);
            }
        }
        Ok(())
    }

    /// Whether [`Conv2d::backward_values`] on `batch` images reads its
    /// input `xs`: it does unless the forward pass kept its copy (`kept`)
    /// and the implicit products run the backward pass (weights trained
    /// with `train`, the input's gradient with `input_grad`).
    pub fn backward_reads_input(
        &self,
        batch: usize,
        kept: bool,
        train: bool,
        input_grad: bool,
    ) -> bool {
        let implicit = || {
            self.implicit_isa()
                .and_then(|isa| self.backward_plan(isa, batch, train, input_grad))
                .is_some()
        };
        !(kept && implicit())
    }
}

/// `gb += row` for every row of `g` (rows of `gb.len()` values), in row
/// order: the bias gradient.
fn add_rows(g: &[f32], gb: &mut [f32]) {
    for row in g.chunks_exact(gb.len()) {
        gb.iter_mut().zip(row).for_each(|(a, &v)| *a += v);
    }
}

/// Threads of rayon's pool.
fn threads() -> usize {
    rayon::current_num_threads().max(1)
}

/// Adds the channels-last image `hwc` (`channels` values per pixel) to
/// the channels-first one `chw`.
fn add_transposed(hwc: &[f32], chw: &mut [f32], channels: usize) {
    let plane = chw.len() / channels;
    for (c, values) in chw.chunks_exact_mut(plane).enumerate() {
        for (i, v) in values.iter_mut().enumerate() {
            *v += hwc[i * channels + c];
        }
    }
}

/// Runs `f` on every job, on rayon's threads when there is more than one
/// job (each job writes only its own outputs).
fn run_chunks<J: Send>(jobs: Vec<J>, f: impl Fn(J) + Sync + Send) {
    use rayon::prelude::*;
    if jobs.len() <= 1 || rayon::current_num_threads() <= 1 {
        jobs.into_iter().for_each(f);
    } else {
        jobs.into_par_iter().with_max_len(1).for_each(f);
    }
}

/// Index in hirl's `(k * k * c_in, c_out)` weight (rows `(ky, kx, c)`) of
/// the value PyTorch's `(c_out, c_in, k, k)` weight holds at position `i`.
fn torch_to_hirl_index(i: usize, kernel: usize, c_in: usize, c_out: usize) -> usize {
    let kx = i % kernel;
    let ky = (i / kernel) % kernel;
    let c = (i / (kernel * kernel)) % c_in;
    let o = i / (kernel * kernel * c_in);
    ((ky * kernel + kx) * c_in + c) * c_out + o
}

/// A conv weight from hirl's `(k * k * c_in, c_out)` matrix (rows ordered
/// `(ky, kx, c)`) to PyTorch's `(c_out, c_in, k, k)`, both row-major.
pub fn conv_weight_to_torch(values: &[f32], kernel: usize, c_in: usize, c_out: usize) -> Vec<f32> {
    (0..values.len())
        .map(|i| values[torch_to_hirl_index(i, kernel, c_in, c_out)])
        .collect()
}

/// The inverse of [`conv_weight_to_torch`].
pub fn conv_weight_from_torch(
    values: &[f32],
    kernel: usize,
    c_in: usize,
    c_out: usize,
) -> Vec<f32> {
    let mut out = vec![0.0; values.len()];
    for (i, &v) in values.iter().enumerate() {
        out[torch_to_hirl_index(i, kernel, c_in, c_out)] = v;
    }
    out
}

impl HasParams for Conv2d {
    fn params(&self) -> Vec<ParamRef<'_>> {
        self.p.params()
    }

    fn params_mut(&mut self) -> Vec<ParamMut<'_>> {
        self.p.params_mut()
    }
}

mod implicit;
#[cfg(test)]
mod tests;
mod unfolded;
