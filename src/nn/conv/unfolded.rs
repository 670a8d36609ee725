//! The unfolded path of [`Conv2d`]: images unfolded (im2col) in chunks,
//! each chunk one [`kernel::product`]; where the implicit products do not
//! apply, and their reference in the tests.

use super::*;

impl Conv2d {
    /// Calls `f(col, pixel, len)` for every run of taps inside the image:
    /// for each output position and kernel row `ky`, the taps `kx0..kx1`
    /// that fall inside the image are `len = (kx1 - kx0) * C` consecutive
    /// values both in the unfolded `(positions, k * k * C)` matrix (from
    /// offset `col`) and in the channels-last image (from offset `pixel`);
    /// taps on the padding are skipped.
    pub(super) fn for_each_run(&self, mut f: impl FnMut(usize, usize, usize)) {
        let field = self.field();
        for q in 0..self.positions() {
            self.runs_at(q, |col, pixel, len| f(q * field + col, pixel, len));
        }
    }

    /// Unfolds one image `x` into `col` `(positions, k * k * C)` (zeros
    /// where a tap lies on the padding), each value times the input scale;
    /// `scratch` holds the channels-last (and scaled) copy of a
    /// channels-first (or scaled) image.
    pub(super) fn im2col(&self, x: &[f32], col: &mut [f32], scratch: &mut Vec<f32>) {
        let s = self.input_scale;
        let x = if self.transposes() {
            let (c_in, plane) = (self.input.channels, self.input.height * self.input.width);
            scratch.resize(x.len(), 0.0);
            for (c, values) in x.chunks_exact(plane).enumerate() {
                for (i, &v) in values.iter().enumerate() {
                    scratch[i * c_in + c] = v * s;
                }
            }
            &scratch[..]
        } else if s != 1.0 {
            scratch.clear();
            scratch.extend(x.iter().map(|&v| v * s));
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
    pub(super) fn col2im_add(&self, col: &[f32], gx: &mut [f32], scratch: &mut Vec<f32>) {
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

    /// The forward pass as products of unfolded chunks of images (im2col,
    /// then [`kernel::product`]): the path where the implicit products do
    /// not apply.
    pub(super) fn forward_unfolded(&self, x: &[f32], batch: usize, act: Activation, z: &mut [f32]) {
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

    /// The backward products of [`Conv2d::backward_values`] on unfolded
    /// chunks (im2col, then [`kernel::product`]), chunks on rayon's
    /// threads: `g` becomes `dL/dz * act'(z)`, `gx += col2im(g W^T)`, and
    /// the result is each chunk's `col^T g` (none without `train`).
    pub(super) fn backward_unfolded(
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
