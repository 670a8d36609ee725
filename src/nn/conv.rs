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
//!   (a zero-padded channels-last copy when the layer pads or reads
//!   channels-first) through a table of tap offsets and one of position
//!   offsets. Each output is summed as gemm sums it on the unfolded matrix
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

    /// Calls `f(col, pixel, len)` for every run of taps inside the image:
    /// for each output position and kernel row `ky`, the taps `kx0..kx1`
    /// that fall inside the image are `len = (kx1 - kx0) * C` consecutive
    /// values both in the unfolded `(positions, k * k * C)` matrix (from
    /// offset `col`) and in the channels-last image (from offset `pixel`);
    /// taps on the padding are skipped.
    fn for_each_run(&self, mut f: impl FnMut(usize, usize, usize)) {
        let field = self.field();
        for q in 0..self.positions() {
            self.runs_at(q, |col, pixel, len| f(q * field + col, pixel, len));
        }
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
        add_transposed(scratch, gx, self.input.channels);
    }

    /// `act(conv(x) + b)` on plain row-major values: inference with no
    /// tape (the same products and order as the taped op, so the same bits).
    /// Jobs of images run on rayon's threads (`RAYON_NUM_THREADS`), each
    /// output summed the same way whichever thread runs it.
    pub fn forward_values(&self, x: &[f32], batch: usize, act: Activation) -> Result<Vec<f32>> {
        if x.len() != batch * self.in_dim() {
            return Err(NnError::shape(
                "Conv2d input length",
                format!("{batch} * {}", self.in_dim()),
                x.len(),
            ));
        }
        let mut z = vec![0.0f32; batch * self.out_dim()];
        if batch == 0 {
            return Ok(z);
        }
        match self.implicit_isa().zip(self.forward_jobs(batch)) {
            Some((isa, jobs)) => self.forward_implicit(isa, &jobs, x, act, &mut z),
            None => self.forward_unfolded(x, batch, act, &mut z),
        }
        Ok(z)
    }

    /// The forward pass as products of unfolded chunks of images (im2col,
    /// then [`kernel::product`]): the path where the implicit products do
    /// not apply.
    fn forward_unfolded(&self, x: &[f32], batch: usize, act: Activation, z: &mut [f32]) {
        let values = self.p.values();
        let (w, b) = (&values.0, &values.1);
        let (npos, field, c_out) = (self.positions(), self.field(), self.spec.out_channels);
        let in_dim = self.in_dim();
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
    }

    /// The implicit products' instructions for this layer, if they give
    /// the unfolded path's bits here: vectors of 16 (or 8) lanes that the
    /// filters fill, on a CPU whose gemm sums as [`kernel::depth_block`]
    /// says.
    fn implicit_isa(&self) -> Option<Isa> {
        [Isa::Avx512, Isa::Avx2]
            .into_iter()
            .find(|isa| isa.available() && self.spec.out_channels.is_multiple_of(isa.lanes()))
            .filter(|_| kernel::depth_blocks_hold())
    }

    /// Where the implicit products read the input: each image as a
    /// zero-padded channels-last copy, or the image itself when it already
    /// is one (channels-last, or a single channel, and no padding).
    fn gather(&self) -> Gather {
        let (k, s, p) = (self.spec.kernel, self.spec.stride, self.spec.padding);
        let c_in = self.input.channels;
        let (h, w) = (self.input.height + 2 * p, self.input.width + 2 * p);
        let row = w * c_in;
        let taps = (0..k)
            .flat_map(|ky| (0..k * c_in).map(move |t| ky * row + t))
            .collect();
        let corners = (0..self.output.height)
            .flat_map(|oy| (0..self.output.width).map(move |ox| (oy * s * w + ox * s) * c_in))
            .collect();
        Gather {
            copies: p > 0 || self.transposes(),
            image: h * row,
            taps,
            corners,
        }
    }

    /// Writes image `x` into `dst` as [`Gather`] reads it: zero-padded and
    /// channels-last.
    fn pad_image(&self, x: &[f32], dst: &mut [f32]) {
        let (c_in, h, w) = (self.input.channels, self.input.height, self.input.width);
        let p = self.spec.padding;
        let row = (w + 2 * p) * c_in;
        // Zeros on the border only: the top and bottom rows, and the sides.
        dst[..p * row].fill(0.0);
        dst[(h + p) * row..].fill(0.0);
        for y in 0..h {
            let line = &mut dst[(y + p) * row..(y + p + 1) * row];
            line[..p * c_in].fill(0.0);
            line[(w + p) * c_in..].fill(0.0);
            let to = &mut line[p * c_in..(w + p) * c_in];
            if !self.transposes() {
                to.copy_from_slice(&x[y * w * c_in..(y + 1) * w * c_in]);
                continue;
            }
            match c_in {
                2 => interleave::<2>(x, h * w, y * w, to),
                3 => interleave::<3>(x, h * w, y * w, to),
                4 => interleave::<4>(x, h * w, y * w, to),
                _ => {
                    for (c, plane) in x.chunks_exact(h * w).enumerate() {
                        for (i, &v) in plane[y * w..(y + 1) * w].iter().enumerate() {
                            to[i * c_in + c] = v;
                        }
                    }
                }
            }
        }
    }

    /// The implicit forward's jobs: image ranges, each with the depth block
    /// in which the unfolded path's product of those images sums (forward
    /// chunks of a lone image can sum a depth above 512 in other blocks
    /// than larger ones). `None` if a chunk's product is not on gemm's
    /// blocked path. When every chunk has the same block, the jobs are cut
    /// for the threads and the cache instead: a few images each, and at
    /// least as many jobs as threads.
    fn forward_jobs(&self, batch: usize) -> Option<Vec<(Range<usize>, usize)>> {
        let (npos, field, c_out) = (self.positions(), self.field(), self.spec.out_channels);
        let chunk = self.forward_chunk_images(batch);
        let chunks = (0..batch)
            .step_by(chunk)
            .map(|i0| {
                let images = i0..(i0 + chunk).min(batch);
                let shape = (images.len() * npos, field, c_out);
                kernel::depth_block(shape, Layout::Plain, Layout::Plain).map(|b| (images, b))
            })
            .collect::<Option<Vec<_>>>()?;
        let block = chunks[0].1;
        if chunks.iter().any(|c| c.1 != block) {
            return Some(chunks);
        }
        let per_job = (IMPLICIT_JOB / self.in_dim()).clamp(1, batch.div_ceil(threads()));
        Some(
            (0..batch)
                .step_by(per_job)
                .map(|i0| (i0..(i0 + per_job).min(batch), block))
                .collect(),
        )
    }

    /// The forward pass as implicit products: each job pads its images
    /// into a thread's buffer (when [`Gather`] copies), then sums every
    /// output as the unfolded path does (the bias, plus one chain per depth
    /// block) and applies ReLU as it writes it.
    fn forward_implicit(
        &self,
        isa: Isa,
        jobs: &[(Range<usize>, usize)],
        x: &[f32],
        act: Activation,
        z: &mut [f32],
    ) {
        let values = self.p.values();
        let (w, b) = (&values.0, &values.1);
        let gather = self.gather();
        let (in_dim, out_dim, c_out) = (self.in_dim(), self.out_dim(), self.spec.out_channels);
        let mut rest = z;
        let mut work = Vec::with_capacity(jobs.len());
        for (images, block) in jobs {
            let (zs, tail) = rest.split_at_mut(images.len() * out_dim);
            rest = tail;
            work.push((&x[images.start * in_dim..images.end * in_dim], zs, *block));
        }
        run_chunks(work, |(xs, zs, block)| {
            let n = xs.len() / in_dim;
            let len = if gather.copies { n * gather.image } else { 0 };
            with_buffer(&IMAGES, len, |buf| {
                let src = if gather.copies {
                    for (img, dst) in xs
                        .chunks_exact(in_dim)
                        .zip(buf.chunks_exact_mut(gather.image))
                    {
                        self.pad_image(img, dst);
                    }
                    &*buf
                } else {
                    xs
                };
                let rows = gather.positions(0..n);
                let product = Product {
                    a: w,
                    a_stride: c_out,
                    width: c_out,
                    b: src,
                    rows: &rows,
                    cols: &gather.taps,
                    block,
                    sweep: 0,
                    accumulate: false,
                    bias: Some(b),
                    relu: act == Activation::ReLU,
                };
                implicit_gemm::run(isa, &product, zs, c_out);
            });
            if act != Activation::ReLU {
                act.apply_in_place(zs);
            }
        });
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
    /// col2im(g W^T)`. The batch is cut in chunks of [`Conv2d::chunk_images`]
    /// images; each chunk's `col^T g` is its own product, added to `dW` in
    /// chunk order, so the bits do not depend on the number of threads.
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
        let (field, c_out) = (self.field(), self.spec.out_channels);
        let train = weights == Weights::Train;
        let batch = xs.len() / self.in_dim();
        let plan = (batch > 0)
            .then(|| self.implicit_isa())
            .flatten()
            .and_then(|isa| self.backward_plan(isa, batch, train, gx.is_some()));
        let parts = match plan {
            Some(plan) => self.backward_implicit(&plan, xs, z, act, g, gx),
            None => self.backward_unfolded(xs, z, act, g, train, gx),
        };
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

    /// The backward products of [`Conv2d::backward_values`] on unfolded
    /// chunks (im2col, then [`kernel::product`]), chunks on rayon's
    /// threads: `g` becomes `dL/dz * act'(z)`, `gx += col2im(g W^T)`, and
    /// the result is each chunk's `col^T g` (none without `train`).
    fn backward_unfolded(
        &self,
        xs: &[f32],
        z: &[f32],
        act: Activation,
        g: &mut [f32],
        train: bool,
        gx: Option<&mut [f32]>,
    ) -> Vec<f32> {
        let values = self.p.values();
        let (npos, field, c_out) = (self.positions(), self.field(), self.spec.out_channels);
        let in_dim = self.in_dim();
        let chunk = self.chunk_images();
        let n_chunks = xs.len().div_ceil(chunk * in_dim);
        let mut parts = vec![0.0f32; if train { n_chunks * field * c_out } else { 0 }];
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
        parts
    }

    /// The implicit backward's chunks and the depth block of each chunk's
    /// unfolded products (weight gradient with `train`, input gradient with
    /// `input_grad`); `None` if one is not on gemm's blocked path.
    fn backward_plan(
        &self,
        isa: Isa,
        batch: usize,
        train: bool,
        input_grad: bool,
    ) -> Option<BackwardPlan> {
        let (npos, field, c_out) = (self.positions(), self.field(), self.spec.out_channels);
        let chunk = self.chunk_images();
        let chunks: Vec<_> = (0..batch)
            .step_by(chunk)
            .map(|i0| i0..(i0 + chunk).min(batch))
            .collect();
        use Layout::{Plain, Transposed};
        // Each chunk's unfolded products: dW = col^T g, dcol = g W^T.
        let weight_blocks = chunks
            .iter()
            .filter(|_| train)
            .map(|c| kernel::depth_block((field, c.len() * npos, c_out), Transposed, Plain));
        let input_blocks = chunks
            .iter()
            .filter(|_| input_grad)
            .map(|c| kernel::depth_block((c.len() * npos, c_out, field), Plain, Transposed));
        Some(BackwardPlan {
            isa,
            weight_blocks: weight_blocks.collect::<Option<_>>()?,
            input_blocks: input_blocks.collect::<Option<_>>()?,
            chunks,
        })
    }

    /// The backward products of [`Conv2d::backward_values`] as implicit
    /// products, with the unfolded path's bits. First, jobs of a few images
    /// scale `g` by `act'(z)` and pad the images (when [`Gather`] copies
    /// and the weights train); then jobs of two kinds share the threads:
    /// rows (taps) of one chunk's weight gradient, and a few images' input
    /// gradients.
    fn backward_implicit(
        &self,
        plan: &BackwardPlan,
        xs: &[f32],
        z: &[f32],
        act: Activation,
        g: &mut [f32],
        gx: Option<&mut [f32]>,
    ) -> Vec<f32> {
        let (field, c_out, in_dim) = (self.field(), self.spec.out_channels, self.in_dim());
        let batch = xs.len() / in_dim;
        let gather = self.gather();
        let train = !plan.weight_blocks.is_empty();
        let copy = train && gather.copies;
        let mut parts = vec![0.0f32; plan.weight_blocks.len() * field * c_out];
        let per_job = batch.div_ceil(4 * threads());
        let padded_len = if copy { batch * gather.image } else { 0 };
        with_buffer(&BATCH, padded_len, |padded| {
            let pads = copy.then_some(&mut *padded);
            self.scale_and_pad(&gather, act, z, g, xs, pads, per_job);
            let src: &[f32] = if copy { padded } else { xs };
            let g: &[f32] = g;
            let mut jobs = Vec::new();
            if train {
                // Rows of a chunk's weight gradient per job: about four
                // jobs per thread, in whole tiles (24 rows: a multiple of
                // every tile height).
                let pieces = (4 * threads()).div_ceil(plan.chunks.len());
                let rows = field.div_ceil(pieces).next_multiple_of(24).min(field);
                let chunks = plan.chunks.iter().zip(&plan.weight_blocks);
                for ((images, &block), part) in chunks.zip(parts.chunks_mut(field * c_out)) {
                    for (i, out) in part.chunks_mut(rows * c_out).enumerate() {
                        let taps = i * rows..i * rows + out.len() / c_out;
                        let images = images.clone();
                        jobs.push(Job::Weight {
                            images,
                            block,
                            taps,
                            out,
                        });
                    }
                }
            }
            let wt = match gx {
                Some(_) => self.transposed_weight(plan.isa.lanes()),
                None => Vec::new(),
            };
            for (i, gx) in gx
                .into_iter()
                .flat_map(|gx| gx.chunks_mut(per_job * in_dim))
                .enumerate()
            {
                let images = i * per_job..i * per_job + gx.len() / in_dim;
                jobs.push(Job::Input { images, gx });
            }
            run_chunks(jobs, |job| match job {
                Job::Weight {
                    images,
                    block,
                    taps,
                    out,
                } => self.weight_gradient(plan.isa, &gather, src, g, images, block, taps, out),
                Job::Input { images, gx } => self.input_gradient(plan, &wt, g, images, gx),
            });
        });
        parts
    }

    /// The backward pass's first phase, in jobs of `per_job` images: `g *=
    /// act'(z)`, and each image padded into `padded` if given.
    #[allow(clippy::too_many_arguments)]
    fn scale_and_pad(
        &self,
        gather: &Gather,
        act: Activation,
        z: &[f32],
        g: &mut [f32],
        xs: &[f32],
        padded: Option<&mut [f32]>,
        per_job: usize,
    ) {
        let (in_dim, out_dim, image) = (self.in_dim(), self.out_dim(), gather.image);
        let mut pads = padded.map(|p| p.chunks_mut(per_job * image));
        let jobs: Vec<_> = g
            .chunks_mut(per_job * out_dim)
            .zip(z.chunks(per_job * out_dim))
            .zip(xs.chunks(per_job * in_dim))
            .map(|((gc, zc), xc)| (gc, zc, xc, pads.as_mut().and_then(Iterator::next)))
            .collect();
        run_chunks(jobs, |(gc, zc, xc, pad)| {
            act.backprop_in_place(zc, gc);
            if let Some(pad) = pad {
                for (img, dst) in xc.chunks_exact(in_dim).zip(pad.chunks_exact_mut(image)) {
                    self.pad_image(img, dst);
                }
            }
        });
    }

    /// Rows `taps` of the weight gradient `col^T g` of the chunk of images
    /// `images` into `out` (`taps.len()` rows of `out_channels`), gathering
    /// `col` from `src` (the batch as [`Gather`] reads it).
    #[allow(clippy::too_many_arguments)]
    fn weight_gradient(
        &self,
        isa: Isa,
        gather: &Gather,
        src: &[f32],
        g: &[f32],
        images: Range<usize>,
        block: usize,
        taps: Range<usize>,
        out: &mut [f32],
    ) {
        let (npos, c_out) = (self.positions(), self.spec.out_channels);
        let cols = gather.positions(images.clone());
        let product = Product {
            a: &g[images.start * npos * c_out..images.end * npos * c_out],
            a_stride: c_out,
            width: c_out,
            b: src,
            rows: &gather.taps[taps],
            cols: &cols,
            block,
            sweep: WEIGHT_SWEEP,
            accumulate: false,
            bias: None,
            relu: false,
        };
        implicit_gemm::run(isa, &product, out, c_out);
    }

    /// `W^T` `(out_channels, field)`, each row padded with zeros to a
    /// multiple of `lanes` values.
    fn transposed_weight(&self, lanes: usize) -> Vec<f32> {
        let values = self.p.values();
        let (field, c_out) = (self.field(), self.spec.out_channels);
        let stride = field.next_multiple_of(lanes);
        let mut wt = vec![0.0f32; c_out * stride];
        for (d, row) in values.0.chunks_exact(c_out).enumerate() {
            for (o, &v) in row.iter().enumerate() {
                wt[o * stride + d] = v;
            }
        }
        wt
    }

    /// `gx += col2im(g W^T)` for the images `images` (gradients `gx`), a
    /// group of positions at a time: the group's rows of the unfolded
    /// gradient `g W^T` (one product with `wt`, see
    /// [`Conv2d::transposed_weight`]), then each row added onto the image
    /// in position order, as [`Conv2d::col2im_add`] adds them (through a
    /// channels-last copy of a channels-first image's gradient).
    fn input_gradient(
        &self,
        plan: &BackwardPlan,
        wt: &[f32],
        g: &[f32],
        images: Range<usize>,
        gx: &mut [f32],
    ) {
        let (npos, c_out, in_dim) = (self.positions(), self.spec.out_channels, self.in_dim());
        let stride = wt.len() / c_out;
        let depth: Vec<usize> = (0..c_out).collect();
        let rows: Vec<usize> = (0..npos).map(|q| q * c_out).collect();
        let chunk = self.chunk_images();
        let image_len = if self.transposes() { in_dim } else { 0 };
        with_buffer(&IMAGES, image_len + INPUT_GROUP * stride, |buf| {
            let (image, dcol) = buf.split_at_mut(image_len);
            for (i, gimg) in images.zip(gx.chunks_exact_mut(in_dim)) {
                let target = if self.transposes() {
                    image.fill(0.0);
                    &mut *image
                } else {
                    &mut *gimg
                };
                let g_img = &g[i * npos * c_out..(i + 1) * npos * c_out];
                for q0 in (0..npos).step_by(INPUT_GROUP) {
                    let q1 = (q0 + INPUT_GROUP).min(npos);
                    let product = Product {
                        a: wt,
                        a_stride: stride,
                        width: stride,
                        b: g_img,
                        rows: &rows[q0..q1],
                        cols: &depth,
                        block: plan.input_blocks[i / chunk],
                        sweep: 0,
                        accumulate: false,
                        bias: None,
                        relu: false,
                    };
                    implicit_gemm::run(plan.isa, &product, dcol, stride);
                    for (q, d) in (q0..q1).zip(dcol.chunks_exact(stride)) {
                        self.runs_at(q, |col, pixel, len| {
                            let to = &mut target[pixel..pixel + len];
                            to.iter_mut()
                                .zip(&d[col..col + len])
                                .for_each(|(a, &v)| *a += v);
                        });
                    }
                }
                if self.transposes() {
                    add_transposed(image, gimg, self.input.channels);
                }
            }
        });
    }
}

/// The implicit products' view of a layer's input (see [`Conv2d::gather`]).
struct Gather {
    /// Whether images are copied (zero-padded, channels-last) first.
    copies: bool,
    /// Values of one image as the products read it.
    image: usize,
    /// Offset of each tap `(ky, kx, c)` from its position's corner, in the
    /// weight's row order: the unfolded matrix's columns.
    taps: Vec<usize>,
    /// Offset of each output position's corner (its first tap): the
    /// unfolded matrix's rows.
    corners: Vec<usize>,
}

impl Gather {
    /// The corners of every output position of the images `images`, in a
    /// buffer holding the images one after another from image 0.
    fn positions(&self, images: Range<usize>) -> Vec<usize> {
        images
            .flat_map(|i| self.corners.iter().map(move |&c| i * self.image + c))
            .collect()
    }
}

/// What [`Conv2d::backward_implicit`] runs: the backward chunks (image
/// ranges) and the depth block of each one's weight-gradient product
/// (empty: frozen weights) and input-gradient product (empty: no input
/// gradient).
struct BackwardPlan {
    isa: Isa,
    chunks: Vec<Range<usize>>,
    weight_blocks: Vec<usize>,
    input_blocks: Vec<usize>,
}

/// A job of [`Conv2d::backward_implicit`]'s second phase.
enum Job<'a> {
    /// Rows `taps` of the weight gradient of the chunk of images `images`.
    Weight {
        images: Range<usize>,
        block: usize,
        taps: Range<usize>,
        out: &'a mut [f32],
    },
    /// The input gradients of the images `images`.
    Input {
        images: Range<usize>,
        gx: &'a mut [f32],
    },
}

/// Values of input images per forward job of the implicit path (256 KiB:
/// the job's padded copies stay in the core's L2 cache).
const IMPLICIT_JOB: usize = 1 << 16;

/// Positions per product of an input-gradient job: their rows of the
/// unfolded gradient (at most 55 KiB) are added onto the image while in
/// the cache.
const INPUT_GROUP: usize = 24;

/// Positions per sweep of a weight-gradient product: a sweep's rows of `g`
/// (32 KiB for 64 filters) stay in the L1 cache while every tile of weight
/// rows reads them.
const WEIGHT_SWEEP: usize = 128;

/// Threads of rayon's pool.
fn threads() -> usize {
    rayon::current_num_threads().max(1)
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

/// Writes the pixels `start..start + to.len() / C` of the `C` planes (of
/// `plane` values each) of a channels-first image channels-last into `to`
/// (a constant `C`, so that the loop vectorises).
fn interleave<const C: usize>(planes: &[f32], plane: usize, start: usize, to: &mut [f32]) {
    let (pixels, _) = to.as_chunks_mut::<C>();
    let rows: [&[f32]; C] = std::array::from_fn(|c| &planes[c * plane + start..][..pixels.len()]);
    for (i, px) in pixels.iter_mut().enumerate() {
        for (v, row) in px.iter_mut().zip(&rows) {
            *v = row[i];
        }
    }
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

thread_local! {
    /// Each thread's unfold buffer and channels-last image, kept between
    /// calls (a fresh 4 MB buffer per call costs its page faults again).
    static SCRATCH: std::cell::RefCell<(Vec<f32>, Vec<f32>)> =
        const { std::cell::RefCell::new((Vec::new(), Vec::new())) };
}

thread_local! {
    /// A thread's buffer for the padded images of an implicit forward job
    /// or the padded gradient of an input-gradient job.
    static IMAGES: std::cell::Cell<Vec<f32>> = const { std::cell::Cell::new(Vec::new()) };
    /// The calling thread's buffer for a backward pass's padded batch.
    static BATCH: std::cell::Cell<Vec<f32>> = const { std::cell::Cell::new(Vec::new()) };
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

#[cfg(test)]
mod tests {
    use super::*;

    fn values(n: usize, seed: u64) -> Vec<f32> {
        use rand::Rng;
        let mut rng = super::super::seeded_rng(seed);
        (0..n).map(|_| rng.gen_range(-1.0f32..1.0)).collect()
    }

    fn same_bits(a: &[f32], b: &[f32]) -> bool {
        a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
    }

    /// The forward and backward products of both paths on one layer, on
    /// a pool of `threads` threads: the implicit ones must give the
    /// unfolded ones' bits (outputs, `g * act'(z)`, every chunk's weight
    /// gradient, and the input gradient added to a non-zero start).
    fn check_paths(layer: &Conv2d, batch: usize, threads: usize) {
        let what = format!(
            "{:?} {:?} batch {batch}, {threads} threads",
            layer.input, layer.spec
        );
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let isa = layer.implicit_isa().expect("the implicit path applies");
            let x = values(batch * layer.in_dim(), 1);
            let jobs = layer.forward_jobs(batch).expect("forward jobs");
            let forward = |act| {
                let mut z0 = vec![0.0f32; batch * layer.out_dim()];
                let mut z1 = z0.clone();
                layer.forward_unfolded(&x, batch, act, &mut z0);
                layer.forward_implicit(isa, &jobs, &x, act, &mut z1);
                assert!(same_bits(&z0, &z1), "forward, {act:?}: {what}");
                z0
            };
            forward(Activation::Tanh);
            forward(Activation::Identity);
            let act = Activation::ReLU;
            let z0 = forward(act);
            assert!(z0.iter().any(|&v| v > 0.0) && z0.contains(&0.0));
            let g = values(z0.len(), 2);
            let gx = values(x.len(), 3);
            for (train, input_grad) in [(true, true), (true, false), (false, true)] {
                let plan = layer
                    .backward_plan(isa, batch, train, input_grad)
                    .unwrap_or_else(|| panic!("no backward plan: {what}"));
                let (mut g0, mut g1) = (g.clone(), g.clone());
                let (mut gx0, mut gx1) = (gx.clone(), gx.clone());
                let p0 = layer.backward_unfolded(
                    &x,
                    &z0,
                    act,
                    &mut g0,
                    train,
                    input_grad.then_some(&mut gx0[..]),
                );
                let p1 = layer.backward_implicit(
                    &plan,
                    &x,
                    &z0,
                    act,
                    &mut g1,
                    input_grad.then_some(&mut gx1[..]),
                );
                assert!(same_bits(&g0, &g1), "act': {what}");
                assert!(same_bits(&p0, &p1), "weight gradient: {what}");
                assert!(same_bits(&gx0, &gx1), "input gradient: {what}");
                assert_eq!(p0.is_empty(), !train);
                assert_eq!(gx0 != gx, input_grad);
            }
        });
    }

    fn layer(c: usize, h: usize, w: usize, layout: ImageLayout, spec: Conv2dSpec) -> Conv2d {
        let input = ImageShape::new(c, h, w, layout).unwrap();
        let dev = Cpu::default();
        let mut rng = super::super::seeded_rng(7);
        Conv2d::new(&dev, input, spec, Init::default(), &mut rng).unwrap()
    }

    /// The agents' layers (XuanCe's CarRacing encoder at batch 32, the
    /// Atari encoders of SB3 and XuanCe at a batch of several chunks) and
    /// small and odd batches, on 1, 2 and 3 threads.
    #[test]
    fn implicit_products_give_the_unfolded_bits_on_the_agents_layers() {
        if Isa::Avx2.available() && !kernel::depth_blocks_hold() {
            eprintln!("gemm does not sum in the expected blocks on this CPU: nothing to compare");
            return;
        }
        use ImageLayout::{Chw, Hwc};
        let s = Conv2dSpec::new;
        let cases = [
            (
                layer(3, 96, 96, Hwc, s(16, 8, 4).padding(2)),
                vec![32, 1, 3],
            ),
            (layer(16, 24, 24, Hwc, s(16, 4, 2).padding(1)), vec![32, 1]),
            (layer(16, 12, 12, Hwc, s(32, 3, 1).padding(1)), vec![32, 5]),
            (layer(4, 84, 84, Chw, s(32, 8, 4)), vec![23, 1, 2]),
            (layer(32, 20, 20, Hwc, s(64, 4, 2)), vec![27, 1]),
            (layer(64, 9, 9, Hwc, s(64, 3, 1)), vec![40, 1, 2, 3]),
            (layer(4, 84, 84, Chw, s(32, 8, 4).padding(2)), vec![11]),
            (layer(32, 21, 21, Hwc, s(64, 4, 2).padding(1)), vec![26]),
            (layer(64, 10, 10, Hwc, s(64, 3, 1).padding(1)), vec![38, 1]),
        ];
        for (layer, batches) in &cases {
            for &batch in batches {
                for threads in [1, 2, 3] {
                    check_paths(layer, batch, threads);
                }
            }
        }
    }

    /// Odd geometries: channels-first inputs with and without padding, a
    /// single channel, filters of 3 and 5 vectors, an output of a few
    /// positions, a depth above 512 with a lone image per chunk.
    #[test]
    fn implicit_products_give_the_unfolded_bits_on_odd_layers() {
        if Isa::Avx2.available() && !kernel::depth_blocks_hold() {
            return;
        }
        use ImageLayout::{Chw, Hwc};
        let s = Conv2dSpec::new;
        let cases = [
            (layer(5, 13, 9, Chw, s(16, 3, 2).padding(1)), 3),
            (layer(1, 7, 8, Chw, s(32, 2, 1).padding(1)), 1),
            (layer(3, 11, 6, Hwc, s(48, 5, 3).padding(2)), 2),
            (layer(2, 8, 8, Hwc, s(80, 3, 1)), 1),
            (layer(3, 10, 10, Hwc, s(8, 3, 1)), 2),
            (layer(70, 6, 5, Chw, s(16, 3, 1).padding(2)), 3),
        ];
        for (layer, batch) in &cases {
            for threads in [1, 2] {
                check_paths(layer, *batch, threads);
            }
        }
    }
}
