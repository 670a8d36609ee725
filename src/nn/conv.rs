//! A runtime-sized 2-D convolution `y = act(conv(x, W) + b)` on dfdx
//! tensors, as one tape operation on the crate's matrix kernel (im2col).
//!
//! Each image of the batch is unfolded into a `(positions, k * k * C)`
//! matrix of its receptive fields (im2col), so the convolution is one
//! product with the `(k * k * C, out_channels)` weight, written channels-last
//! (`(positions, out_channels)`, [`ImageLayout::Hwc`]). Images go through in
//! chunks of at most [`COL_CHUNK`] unfolded values, so the unfolded copy of
//! a 256-frame Atari batch (105 MB) never exists at once; the backward pass
//! unfolds again instead of keeping it.
//!
//! Weight rows are ordered `(ky, kx, c)`; PyTorch's `(out, c, ky, kx)`
//! weight is this matrix transposed and permuted (see
//! [`Conv2d::weight_torch_order`]).

use super::affine::AffineParams;
use super::image::{ImageLayout, ImageShape};
use super::kernel::{self, Layout};
use super::{
    Activation, HasParams, Init, NnError, ParamMut, ParamRef, Result, Tp, Weights, T1, T2,
};
use dfdx::prelude::*;
use rand::Rng;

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
            p: AffineParams::new(dev, w, b, rows, spec.out_channels),
        })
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
    /// (each output row is its own dot products; `tests/nn_conv.rs`); the
    /// backward pass keeps [`Conv2d::chunk_images`], whose cut the weight
    /// gradient's sum follows.
    fn forward_chunk_images(&self, batch: usize) -> usize {
        let threads = rayon::current_num_threads().max(1);
        let chunks = batch
            .div_ceil(self.chunk_images())
            .next_multiple_of(threads);
        batch.div_ceil(chunks).max(1)
    }

    /// Calls `f(col, pixel, len)` for every run of taps inside the image:
    /// for each output position and kernel row `ky`, the taps `kx0..kx1`
    /// that fall inside the image are `len = (kx1 - kx0) * C` consecutive
    /// values both in the unfolded `(positions, k * k * C)` matrix (from
    /// offset `col`) and in the channels-last image (from offset `pixel`);
    /// taps on the padding are skipped.
    fn for_each_run(&self, mut f: impl FnMut(usize, usize, usize)) {
        let (k, s, p) = (self.spec.kernel, self.spec.stride, self.spec.padding);
        let (c_in, field) = (self.input.channels, self.field());
        let (h, w) = (self.input.height, self.input.width);
        for oy in 0..self.output.height {
            for ox in 0..self.output.width {
                let row = (oy * self.output.width + ox) * field;
                // Padded coordinates: the image spans [p, side + p).
                let x0 = ox * s;
                let kx0 = p.saturating_sub(x0);
                let kx1 = k.min((w + p).saturating_sub(x0));
                if kx0 >= kx1 {
                    continue;
                }
                let len = (kx1 - kx0) * c_in;
                for ky in 0..k {
                    let iy = oy * s + ky;
                    if iy < p || iy >= h + p {
                        continue;
                    }
                    let pixel = ((iy - p) * w + x0 + kx0 - p) * c_in;
                    f(row + (ky * k + kx0) * c_in, pixel, len);
                }
            }
        }
    }

    /// Whether images arrive channels-first with more than one channel (and
    /// are transposed to channels-last before they are unfolded).
    fn transposes(&self) -> bool {
        self.input.layout == ImageLayout::Chw && self.input.channels > 1
    }

    /// Unfolds one image `x` into `col` `(positions, k * k * C)` (zeros
    /// where a tap lies on the padding); `scratch` holds the channels-last
    /// copy of a channels-first image.
    fn im2col(&self, x: &[f32], col: &mut [f32], scratch: &mut Vec<f32>) {
        let x = if self.transposes() {
            let (c_in, plane) = (self.input.channels, self.input.height * self.input.width);
            scratch.resize(x.len(), 0.0);
            for (c, values) in x.chunks_exact(plane).enumerate() {
                for (i, &v) in values.iter().enumerate() {
                    scratch[i * c_in + c] = v;
                }
            }
            &scratch[..]
        } else {
            x
        };
        if self.spec.padding > 0 {
            col.fill(0.0);
        }
        self.for_each_run(|at, pixel, len| {
            copy_run(&mut col[at..at + len], &x[pixel..pixel + len]);
        });
    }

    /// Adds the unfolded gradient `col` of one image back onto its pixels
    /// `gx` (the adjoint of [`Conv2d::im2col`]); `scratch` gathers a
    /// channels-first image's gradient channels-last first.
    fn col2im_add(&self, col: &[f32], gx: &mut [f32], scratch: &mut Vec<f32>) {
        let add = |g: &mut [f32]| {
            self.for_each_run(|at, pixel, len| {
                g[pixel..pixel + len]
                    .iter_mut()
                    .zip(&col[at..at + len])
                    .for_each(|(a, &v)| *a += v);
            });
        };
        if !self.transposes() {
            add(gx);
            return;
        }
        scratch.clear();
        scratch.resize(gx.len(), 0.0);
        add(scratch);
        let (c_in, plane) = (self.input.channels, self.input.height * self.input.width);
        for (c, values) in gx.chunks_exact_mut(plane).enumerate() {
            for (i, v) in values.iter_mut().enumerate() {
                *v += scratch[i * c_in + c];
            }
        }
    }

    /// `act(conv(x) + b)` on plain row-major values: inference with no
    /// tape (the same kernel and order as the taped op, so the same bits).
    /// Chunks of images run on rayon's threads (`RAYON_NUM_THREADS`), each
    /// chunk the same product whichever thread runs it.
    pub fn forward_values(&self, x: &[f32], batch: usize, act: Activation) -> Result<Vec<f32>> {
        if x.len() != batch * self.in_dim() {
            return Err(NnError::shape(
                "Conv2d input length",
                format!("{batch} * {}", self.in_dim()),
                x.len(),
            ));
        }
        let values = self.p.values();
        let (w, b) = (&values.0, &values.1);
        let (npos, field, c_out) = (self.positions(), self.field(), self.spec.out_channels);
        let in_dim = self.in_dim();
        let mut z = vec![0.0f32; batch * npos * c_out];
        let chunk = self.forward_chunk_images(batch);
        let jobs: Vec<_> = x
            .chunks(chunk * in_dim)
            .zip(z.chunks_mut(chunk * npos * c_out))
            .collect();
        run_chunks(jobs, |(xs, zs)| {
            let n = xs.len() / in_dim;
            with_scratch(n * npos * field, |col, image| {
                for (img, c) in xs
                    .chunks_exact(in_dim)
                    .zip(col.chunks_exact_mut(npos * field))
                {
                    self.im2col(img, c, image);
                }
                for row in zs.chunks_exact_mut(c_out) {
                    row.copy_from_slice(b);
                }
                let shape = (n * npos, field, c_out);
                kernel::product(
                    shape,
                    col,
                    Layout::Plain,
                    w,
                    Layout::Plain,
                    zs,
                    true,
                    kernel::Threads::This,
                );
            });
            act.apply_in_place(zs);
        });
        Ok(z)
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
        let mut xs = vec![0.0f32; batch * in_dim];
        x.copy_into(&mut xs);
        let z = self.forward_values(&xs, batch, act)?;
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

    /// The backward pass on plain values, given the layer's input `xs`,
    /// its output `z = act(conv(xs) + b)` and `g = dL/dz`: `g` becomes
    /// `dL/dz * act'(z)` (in place), then `db += sum g`, `dW += col^T g`
    /// (both with [`Weights::Train`]) and, when `gx` is given, `gx +=
    /// col2im(g W^T)`. Chunks of images run on rayon's threads; each
    /// chunk's `col^T g` is its own product, added to `dW` in chunk order,
    /// so the bits do not depend on the number of threads.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn backward_values(
        &self,
        xs: &[f32],
        z: &[f32],
        act: Activation,
        g: &mut [f32],
        grads: &mut super::Grads,
        weights: Weights,
        gx: Option<&mut [f32]>,
    ) -> std::result::Result<(), dfdx::tensor::CpuError> {
        let values = self.p.values();
        let (npos, field, c_out) = (self.positions(), self.field(), self.spec.out_channels);
        let in_dim = self.in_dim();
        let train = weights == Weights::Train;
        let chunk = self.chunk_images();
        let n_chunks = xs.len().div_ceil(chunk * in_dim);
        let mut parts = vec![0.0f32; if train { n_chunks * field * c_out } else { 0 }];
        {
            let mut gw_parts = parts.chunks_mut(field * c_out);
            let mut gx_parts = gx.map(|gx| gx.chunks_mut(chunk * in_dim));
            let jobs: Vec<_> = xs
                .chunks(chunk * in_dim)
                .zip(g.chunks_mut(chunk * npos * c_out))
                .zip(z.chunks(chunk * npos * c_out))
                .map(|((xc, gc), zc)| {
                    let gw = gw_parts.next();
                    let gx = gx_parts.as_mut().and_then(Iterator::next);
                    (xc, gc, zc, gw, gx)
                })
                .collect();
            run_chunks(jobs, |(xc, gc, zc, gw, gx)| {
                act.backprop_in_place(zc, gc);
                let gc = &*gc;
                let n = xc.len() / in_dim;
                with_scratch(n * npos * field, |col, image| {
                    if let Some(gw) = gw {
                        for (img, c) in xc
                            .chunks_exact(in_dim)
                            .zip(col.chunks_exact_mut(npos * field))
                        {
                            self.im2col(img, c, image);
                        }
                        // dW_chunk (field, out) = col^T (field, n * npos) g (n * npos, out)
                        let shape = (field, n * npos, c_out);
                        kernel::product(
                            shape,
                            col,
                            Layout::Transposed,
                            gc,
                            Layout::Plain,
                            gw,
                            false,
                            kernel::Threads::This,
                        );
                    }
                    if let Some(gx) = gx {
                        // dcol (n * npos, field) = g (n * npos, out) W^T (out, field)
                        let shape = (n * npos, c_out, field);
                        kernel::product(
                            shape,
                            gc,
                            Layout::Plain,
                            &values.0,
                            Layout::Transposed,
                            col,
                            false,
                            kernel::Threads::This,
                        );
                        for (c, gimg) in col
                            .chunks_exact(npos * field)
                            .zip(gx.chunks_exact_mut(in_dim))
                        {
                            self.col2im_add(c, gimg, image);
                        }
                    }
                });
            });
        }
        if train {
            let gb = grads.get_or_alloc_mut(self.p.bias())?;
            for row in g.chunks_exact(c_out) {
                gb.iter_mut().zip(row).for_each(|(a, &v)| *a += v);
            }
            let gw = grads.get_or_alloc_mut(self.p.weight())?;
            for part in parts.chunks_exact(field * c_out) {
                gw.iter_mut().zip(part).for_each(|(a, &v)| *a += v);
            }
        }
        Ok(())
    }
}

/// Copies one run of taps (`k * C` values: 32 for Atari's first layer)
/// in 16-value blocks: a call to `memcpy` per run costs more than the copy.
#[inline(always)]
fn copy_run(dst: &mut [f32], src: &[f32]) {
    let mut d = dst.chunks_exact_mut(16);
    let mut s = src.chunks_exact(16);
    for (d, s) in (&mut d).zip(&mut s) {
        let d: &mut [f32; 16] = d.try_into().expect("16 values");
        let s: &[f32; 16] = s.try_into().expect("16 values");
        *d = *s;
    }
    for (d, &s) in d.into_remainder().iter_mut().zip(s.remainder()) {
        *d = s;
    }
}

/// Runs `f` on every job, on rayon's threads when there is more than one
/// job (each job writes only its own outputs).
fn run_chunks<J: Send>(jobs: Vec<J>, f: impl Fn(J) + Sync + Send) {
    use rayon::prelude::*;
    if jobs.len() <= 1 || rayon::current_num_threads() <= 1 {
        jobs.into_iter().for_each(f);
    } else {
        jobs.into_par_iter().for_each(f);
    }
}

thread_local! {
    /// Each thread's unfold buffer and channels-last image, kept between
    /// calls (a fresh 4 MB buffer per call costs its page faults again).
    static SCRATCH: std::cell::RefCell<(Vec<f32>, Vec<f32>)> =
        const { std::cell::RefCell::new((Vec::new(), Vec::new())) };
}

/// Calls `f` with this thread's unfold buffer (`len` values) and image scratch.
fn with_scratch<R>(len: usize, f: impl FnOnce(&mut [f32], &mut Vec<f32>) -> R) -> R {
    SCRATCH.with(|s| {
        let mut s = s.borrow_mut();
        let (col, image) = &mut *s;
        if col.len() < len {
            col.resize(len, 0.0);
        }
        f(&mut col[..len], image)
    })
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
