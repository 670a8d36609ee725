//! The implicit products of [`Conv2d`]: the unfolded matrix is never
//! written; its entries are read from the image (or a zero-padded
//! channels-last copy) through tables of tap and position offsets, each
//! output summed in the unfolded product's order.

use super::*;
use std::mem::MaybeUninit;

impl Conv2d {
    /// The implicit products' instructions for this layer, if they give
    /// the unfolded path's bits here: vectors of 16 (or 8) lanes that the
    /// filters fill, on a CPU whose gemm sums as [`kernel::depth_block`]
    /// says.
    pub(super) fn implicit_isa(&self) -> Option<Isa> {
        [Isa::Avx512, Isa::Avx2]
            .into_iter()
            .find(|isa| isa.available() && self.spec.out_channels.is_multiple_of(isa.lanes()))
            .filter(|_| kernel::depth_blocks_hold())
    }

    /// Where the implicit products read the input: each image as a
    /// zero-padded, channels-last and scaled copy, or the image itself when
    /// it already is one (channels-last, or a single channel, no padding
    /// and no input scale).
    pub(super) fn gather(&self) -> Gather {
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
            copies: p > 0 || self.transposes() || self.input_scale != 1.0,
            image: h * row,
            taps,
            corners,
        }
    }

    /// Writes image `x` into `dst` as [`Gather`] reads it: zero-padded,
    /// channels-last, each value times the input scale (`x * 1` is `x`
    /// exactly, so an unscaled layer's values are copied).
    pub(super) fn pad_image(&self, x: &[f32], dst: &mut [f32]) {
        let (c_in, h, w) = (self.input.channels, self.input.height, self.input.width);
        let (p, s) = (self.spec.padding, self.input_scale);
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
                let from = &x[y * w * c_in..(y + 1) * w * c_in];
                to.iter_mut().zip(from).for_each(|(d, &v)| *d = v * s);
                continue;
            }
            match c_in {
                2 => interleave::<2>(x, h * w, y * w, s, to),
                3 => interleave::<3>(x, h * w, y * w, s, to),
                4 => interleave::<4>(x, h * w, y * w, s, to),
                _ => {
                    for (c, plane) in x.chunks_exact(h * w).enumerate() {
                        for (i, &v) in plane[y * w..(y + 1) * w].iter().enumerate() {
                            to[i * c_in + c] = v * s;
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
    pub(super) fn forward_jobs(&self, batch: usize) -> Option<Vec<(Range<usize>, usize)>> {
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
    /// (when [`Gather`] copies) into its part of `keep` if given (a
    /// batch of [`Gather`] images, which the backward pass then reads
    /// instead of padding again) or else into a thread's buffer, then sums
    /// every output as the unfolded path does (the bias, plus one chain per
    /// depth block) and applies ReLU as it writes it. Every value of `z`
    /// is written (it may start unwritten: no zeroing pass).
    pub(super) fn forward_implicit(
        &self,
        isa: Isa,
        jobs: &[(Range<usize>, usize)],
        x: &[f32],
        act: Activation,
        z: &mut [MaybeUninit<f32>],
        keep: Option<&mut [f32]>,
    ) {
        let values = self.p.values();
        let (w, b) = (&values.0, &values.1);
        let gather = self.gather();
        let (in_dim, out_dim, c_out) = (self.in_dim(), self.out_dim(), self.spec.out_channels);
        let mut rest = z;
        let mut kept = keep.filter(|_| gather.copies);
        let mut work = Vec::with_capacity(jobs.len());
        for (images, block) in jobs {
            let (zs, tail) = rest.split_at_mut(images.len() * out_dim);
            rest = tail;
            let pads = kept.take().map(|k| {
                let (mine, tail) = k.split_at_mut(images.len() * gather.image);
                kept = Some(tail);
                mine
            });
            work.push((
                &x[images.start * in_dim..images.end * in_dim],
                zs,
                *block,
                pads,
            ));
        }
        run_chunks(work, |(xs, zs, block, pads)| {
            let n = xs.len() / in_dim;
            let len = if gather.copies && pads.is_none() {
                n * gather.image
            } else {
                0
            };
            with_buffer(&IMAGES, len, |buf| {
                let buf = pads.unwrap_or(buf);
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
                implicit_gemm::run_uninit(isa, &product, zs, c_out);
            });
            if act != Activation::ReLU {
                // SAFETY: the product wrote every value (all rows, `c_out`
                // columns each, `c_out` apart).
                act.apply_in_place(unsafe { implicit_gemm::assume_init(zs) });
            }
        });
    }

    /// The implicit backward's chunks and the depth block of each chunk's
    /// unfolded products (weight gradient with `train`, input gradient with
    /// `input_grad`); `None` if one is not on gemm's blocked path.
    pub(super) fn backward_plan(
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
    /// scale `g` by `act'(z)` and pad the images (when [`Gather`] copies,
    /// the weights train and the forward pass kept no padded batch,
    /// `kept`); then jobs of three kinds share the threads: the bias
    /// gradient `gb += sum g` if `gb` is given (one job, first, in row
    /// order), rows (taps) of one chunk's weight gradient, and a few
    /// images' input gradients.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn backward_implicit(
        &self,
        plan: &BackwardPlan,
        xs: &[f32],
        kept: Option<&[f32]>,
        z: &[f32],
        act: Activation,
        g: &mut [f32],
        gx: Option<&mut [f32]>,
        gb: Option<&mut [f32]>,
    ) -> Vec<f32> {
        let (field, c_out, in_dim) = (self.field(), self.spec.out_channels, self.in_dim());
        let batch = z.len() / self.out_dim();
        let gather = self.gather();
        let train = !plan.weight_blocks.is_empty();
        assert!(
            kept.is_none_or(|k| gather.copies && k.len() == batch * gather.image),
            "Conv2d backward: the kept copy is not this batch's padded input"
        );
        let copy = train && gather.copies && kept.is_none();
        let mut parts = vec![0.0f32; plan.weight_blocks.len() * field * c_out];
        let per_job = batch.div_ceil(4 * threads());
        let padded_len = if copy { batch * gather.image } else { 0 };
        with_buffer(&BATCH, padded_len, |padded| {
            let pads = copy.then_some(&mut *padded);
            self.scale_and_pad(&gather, act, z, g, xs, pads, per_job);
            let src: &[f32] = match kept {
                Some(kept) => kept,
                None if copy => padded,
                None => xs,
            };
            let g: &[f32] = g;
            let mut jobs: Vec<_> = gb.into_iter().map(Job::Bias).collect();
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
                Job::Bias(gb) => add_rows(g, gb),
            });
        });
        parts
    }

    /// The backward pass's first phase, in jobs of `per_job` images: `g *=
    /// act'(z)`, and each image padded into `padded` if given.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn scale_and_pad(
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
        // The images are read only to be padded (`xs` may be empty if not).
        let mut pads = padded.map(|p| {
            p.chunks_mut(per_job * image)
                .zip(xs.chunks(per_job * in_dim))
        });
        let jobs: Vec<_> = g
            .chunks_mut(per_job * out_dim)
            .zip(z.chunks(per_job * out_dim))
            .map(|(gc, zc)| (gc, zc, pads.as_mut().and_then(Iterator::next)))
            .collect();
        run_chunks(jobs, |(gc, zc, pad)| {
            act.backprop_in_place(zc, gc);
            if let Some((pad, xc)) = pad {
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
    pub(super) fn weight_gradient(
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
    pub(super) fn transposed_weight(&self, lanes: usize) -> Vec<f32> {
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
    pub(super) fn input_gradient(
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
                            implicit_gemm::add_assign(plan.isa, to, &d[col..col + len]);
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
pub(super) struct Gather {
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
    /// Values of a batch of `batch` images as the products read them,
    /// if they are copies (else the batch is read in place: 0).
    pub(super) fn batch_len(&self, batch: usize) -> usize {
        if self.copies {
            batch * self.image
        } else {
            0
        }
    }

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
pub(super) struct BackwardPlan {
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
    /// The bias gradient.
    Bias(&'a mut [f32]),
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

/// Writes the pixels `start..start + to.len() / C` of the `C` planes (of
/// `plane` values each) of a channels-first image channels-last into `to`,
/// each value times `scale` (a constant `C`, so that the loop vectorises).
fn interleave<const C: usize>(
    planes: &[f32],
    plane: usize,
    start: usize,
    scale: f32,
    to: &mut [f32],
) {
    let (pixels, _) = to.as_chunks_mut::<C>();
    let rows: [&[f32]; C] = std::array::from_fn(|c| &planes[c * plane + start..][..pixels.len()]);
    for (i, px) in pixels.iter_mut().enumerate() {
        for (v, row) in px.iter_mut().zip(&rows) {
            *v = row[i] * scale;
        }
    }
}

thread_local! {
    /// A thread's buffer for the padded images of an implicit forward job
    /// or the padded gradient of an input-gradient job.
    static IMAGES: std::cell::Cell<Vec<f32>> = const { std::cell::Cell::new(Vec::new()) };
    /// The calling thread's buffer for a backward pass's padded batch.
    static BATCH: std::cell::Cell<Vec<f32>> = const { std::cell::Cell::new(Vec::new()) };
}
