//! The products of a convolution without its unfolded copy (implicit GEMM):
//!
//! `out[i][j] (+)= sum_d a[d][j] * b[rows[i] + cols[d]]`
//!
//! where `a` is a row-major matrix read 16 (AVX-512) or 8 (AVX2) columns at
//! a time and the other operand is gathered from `b` through two offset
//! tables. With `b` a zero-padded channels-last image, `cols` the offsets
//! of a kernel's taps and `rows` those of the output positions' corners,
//! `b[rows[i] + cols[d]]` is the unfolded (im2col) matrix's entry `(i, d)`,
//! which therefore never has to be written (`super::conv` builds the
//! tables for its forward pass, weight gradient and input gradient).
//!
//! Summation order: every output is one chain of fused multiply-adds over
//! `d` in order, starting from zero, cut in blocks of [`Product::block`]
//! depths; each block's chain is added to the output (for the first block:
//! to the bias, or to the output when the product accumulates, or else
//! stored). That is how gemm 0.19 sums on CPUs with FMA, so with its depth
//! block ([`super::kernel::depth_block`]) these products give the bits of
//! [`super::kernel::product`] on the unfolded matrix. Rows and column
//! vectors may be cut and visited in any order without changing a bit.
//!
//! The register tile is `R` rows by up to four vectors of columns (gemm's
//! is 6 by 4 on AVX-512): per depth, the tile's vectors of `a` are loaded
//! once and each row's value of `b` is broadcast to them.

use std::mem::MaybeUninit;

/// Vector instructions the products run on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Isa {
    /// 16 lanes (`avx512f`).
    Avx512,
    /// 8 lanes (`avx2` and `fma`).
    Avx2,
}

impl Isa {
    /// Whether this CPU has the instructions.
    pub(crate) fn available(self) -> bool {
        #[cfg(target_arch = "x86_64")]
        {
            let fma = is_x86_feature_detected!("fma");
            match self {
                Isa::Avx512 => fma && is_x86_feature_detected!("avx512f"),
                Isa::Avx2 => fma && is_x86_feature_detected!("avx2"),
            }
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            false
        }
    }

    /// Values per vector.
    pub(crate) fn lanes(self) -> usize {
        match self {
            Isa::Avx512 => 16,
            Isa::Avx2 => 8,
        }
    }
}

/// `to[i] += from[i]` for every `i` (equal lengths), in vectors of `isa`'s
/// width: each value is one addition, so the bits are those of a scalar
/// loop on any width.
pub(crate) fn add_assign(isa: Isa, to: &mut [f32], from: &[f32]) {
    #[inline(always)]
    fn body(to: &mut [f32], from: &[f32]) {
        to.iter_mut().zip(from).for_each(|(a, &v)| *a += v);
    }
    assert_eq!(to.len(), from.len(), "add_assign lengths");
    #[cfg(target_arch = "x86_64")]
    {
        #[target_feature(enable = "avx512f")]
        unsafe fn avx512(to: &mut [f32], from: &[f32]) {
            body(to, from)
        }
        #[target_feature(enable = "avx2")]
        unsafe fn avx2(to: &mut [f32], from: &[f32]) {
            body(to, from)
        }
        // SAFETY: an `Isa` is only used where `Isa::available` said the
        // CPU has its instructions.
        match isa {
            Isa::Avx512 => unsafe { avx512(to, from) },
            Isa::Avx2 => unsafe { avx2(to, from) },
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        let _ = isa;
        body(to, from)
    }
}

/// One product `out (+)= A B`, with `A (depth, width)` row-major and `B`
/// `(rows, depth)` gathered from `b`.
pub(crate) struct Product<'a> {
    /// `A[d][j] = a[d * a_stride + j]`.
    pub a: &'a [f32],
    /// Distance between rows of `A`.
    pub a_stride: usize,
    /// Columns of `A` and of the output: a multiple of the lanes.
    pub width: usize,
    /// The values `B` is gathered from: `B[i][d] = b[rows[i] + cols[d]]`.
    pub b: &'a [f32],
    /// Offset of each output row in `b`.
    pub rows: &'a [usize],
    /// Offset of each depth in `b` (the depth is `cols.len()`).
    pub cols: &'a [usize],
    /// Depths summed in one chain before it is added to the output.
    pub block: usize,
    /// Depths per sweep over the rows (0: a whole block): a block's chains
    /// are run a sweep at a time over every row, kept in a buffer between
    /// sweeps (exactly: each is an f32 either way), so that a sweep's rows
    /// of `a` stay in the L1 cache while every row tile reads them.
    pub sweep: usize,
    /// Whether the first block is added to the output (else stored).
    pub accumulate: bool,
    /// Added to the first block instead of the output, if given: one value
    /// per column (as a layer's bias, which the unfolded path writes into
    /// the output before an accumulating product: the same bits).
    pub bias: Option<&'a [f32]>,
    /// Whether the outputs go through ReLU (`v < 0` becomes 0; NaN and -0
    /// stay, as in [`super::Activation::apply_in_place`]) after the last
    /// block.
    pub relu: bool,
}

/// Runs `p` into `out`, whose row `i` starts at `i * out_stride`.
///
/// # Panics
/// If the CPU lacks the instructions, an offset or length reaches outside
/// its slice, or the width is not a multiple of the lanes (a caller's bug).
pub(crate) fn run(isa: Isa, p: &Product, out: &mut [f32], out_stride: usize) {
    // SAFETY: initialised values, and `run_raw` writes only f32 values.
    let out = unsafe { &mut *(out as *mut [f32] as *mut [MaybeUninit<f32>]) };
    run_raw(isa, p, out, out_stride)
}

/// [`run`] into values not yet written, for a product that does not
/// accumulate: the first depth block stores every output (the bias plus
/// its chain, or the chain) before a later block or ReLU reads it, so
/// afterwards the first `width` values of every row are written.
///
/// # Panics
/// As [`run`], and if `p` accumulates.
pub(crate) fn run_uninit(isa: Isa, p: &Product, out: &mut [MaybeUninit<f32>], out_stride: usize) {
    assert!(
        !p.accumulate,
        "implicit gemm: accumulating into unwritten values"
    );
    run_raw(isa, p, out, out_stride)
}

/// `s` as the values it holds, once every one is written.
///
/// # Safety
/// Every value of `s` is initialised.
pub(crate) unsafe fn assume_init(s: &mut [MaybeUninit<f32>]) -> &mut [f32] {
    &mut *(s as *mut [MaybeUninit<f32>] as *mut [f32])
}

fn run_raw(isa: Isa, p: &Product, out: &mut [MaybeUninit<f32>], out_stride: usize) {
    let (n_rows, depth) = (p.rows.len(), p.cols.len());
    if n_rows == 0 || p.width == 0 {
        return;
    }
    assert!(isa.available(), "implicit gemm: {isa:?} on this CPU");
    assert!(p.width.is_multiple_of(isa.lanes()), "implicit gemm: width");
    assert!(p.block > 0 && depth > 0, "implicit gemm: depth");
    let reach = p.rows.iter().max().unwrap() + p.cols.iter().max().unwrap();
    assert!(reach < p.b.len(), "implicit gemm: gathered operand");
    assert!(
        (depth - 1) * p.a_stride + p.width <= p.a.len(),
        "implicit gemm: lhs"
    );
    assert!(
        (n_rows - 1) * out_stride + p.width <= out.len(),
        "implicit gemm: output"
    );
    assert!(
        p.bias.is_none_or(|b| b.len() >= p.width),
        "implicit gemm: bias"
    );
    let sweeps = p.sweep > 0 && p.sweep < p.block.min(depth);
    // A chain per output, and room for the repeated rows of a last tile.
    let kept = if sweeps {
        (n_rows + MAX_TILE) * p.width
    } else {
        0
    };
    with_buffer(&PARTIAL, kept, |partial| {
        // SAFETY: the CPU has the instructions, and the checks above keep
        // every read and write inside the slices (`partial` holds a chain
        // per output, and a tile's rows past the last).
        unsafe {
            match isa {
                #[cfg(target_arch = "x86_64")]
                Isa::Avx512 => x86::run_avx512(p, out.as_mut_ptr().cast(), out_stride, partial),
                #[cfg(target_arch = "x86_64")]
                Isa::Avx2 => x86::run_avx2(p, out.as_mut_ptr().cast(), out_stride, partial),
                #[cfg(not(target_arch = "x86_64"))]
                _ => unreachable!("no vector instructions detected"),
            }
        }
    });
}

/// Most rows of a register tile.
const MAX_TILE: usize = 16;

thread_local! {
    /// A thread's buffer for the chains of a product run in sweeps.
    static PARTIAL: std::cell::Cell<Vec<f32>> = const { std::cell::Cell::new(Vec::new()) };
}

/// Calls `f` with `len` values of the thread's buffer `key`, kept between
/// calls (fresh pages cost their faults again); stale values, which `f`
/// overwrites before reading. The buffer is taken out meanwhile, so a
/// nested call on the same thread (a job run while this thread waits)
/// gets one of its own.
pub(crate) fn with_buffer<R>(
    key: &'static std::thread::LocalKey<std::cell::Cell<Vec<f32>>>,
    len: usize,
    f: impl FnOnce(&mut [f32]) -> R,
) -> R {
    let mut buf = key.take();
    if buf.len() < len {
        buf.resize(len, 0.0);
    }
    let r = f(&mut buf[..len]);
    key.set(buf);
    r
}

/// A vector of f32 lanes and the operations the products need.
trait Lanes: Copy {
    /// Values per vector.
    const N: usize;
    unsafe fn zero() -> Self;
    unsafe fn splat(p: *const f32) -> Self;
    unsafe fn load(p: *const f32) -> Self;
    unsafe fn store(self, p: *mut f32);
    /// `a * b + c`, rounded once.
    unsafe fn fma(a: Self, b: Self, c: Self) -> Self;
    unsafe fn add(a: Self, b: Self) -> Self;
    /// `v < 0 ? 0 : v` in every lane.
    unsafe fn relu(v: Self) -> Self;
    /// Runs the `j`-vector-wide column block starting at vector `j0` over
    /// every row, in tiles of as many rows as the registers hold.
    unsafe fn column_block(
        p: &Product,
        at: Sweep,
        j0: usize,
        j: usize,
        out: *mut f32,
        out_stride: usize,
    );
}

/// The depths one pass over the rows covers, within the depth block that
/// starts at `block`: from `d0` to `d1`.
#[derive(Clone, Copy)]
struct Sweep {
    block: usize,
    d0: usize,
    d1: usize,
    /// Each row's chains (`width` values) between sweeps of a block.
    partial: *mut f32,
}

/// What a depth block's chains are added to, and what follows.
#[derive(Clone, Copy)]
struct Epilogue {
    /// The bias (already at the block's first column), for a first block.
    bias: Option<*const f32>,
    /// Whether the chains are added to the output (else stored, or added to the bias).
    add: bool,
    /// Whether ReLU follows (the last block).
    relu: bool,
    /// Whether the chains continue from an earlier sweep (else from zero).
    resume: bool,
    /// Whether the chains end in this sweep (else they are kept).
    finish: bool,
}

/// Every depth block, a sweep at a time, then every column block of at
/// most four vectors.
#[inline(always)]
unsafe fn run_lanes<V: Lanes>(p: &Product, out: *mut f32, out_stride: usize, partial: &mut [f32]) {
    let (depth, vectors) = (p.cols.len(), p.width / V::N);
    let sweep = if p.sweep == 0 { p.block } else { p.sweep };
    let mut block = 0;
    while block < depth {
        let end = (block + p.block).min(depth);
        let mut d0 = block;
        while d0 < end {
            let d1 = (d0 + sweep).min(end);
            let at = Sweep {
                block,
                d0,
                d1,
                partial: partial.as_mut_ptr(),
            };
            let mut j0 = 0;
            while j0 < vectors {
                let j = (vectors - j0).min(4);
                V::column_block(p, at, j0, j, out, out_stride);
                j0 += j;
            }
            d0 = d1;
        }
        block = end;
    }
}

/// Rows `R` at a time of a `J`-vector column block over one sweep (the
/// last tile repeats its last row and writes only the real ones).
#[inline(always)]
unsafe fn tiles<V: Lanes, const R: usize, const J: usize>(
    p: &Product,
    at: Sweep,
    j0: usize,
    out: *mut f32,
    out_stride: usize,
) {
    debug_assert!(
        R <= MAX_TILE,
        "the kept chains' buffer has room for a tile's rows"
    );
    let n_rows = p.rows.len();
    let first = at.block == 0;
    let block_end = (at.block + p.block).min(p.cols.len());
    let end = Epilogue {
        bias: p.bias.filter(|_| first).map(|b| b.as_ptr().add(j0 * V::N)),
        add: !first || (p.accumulate && p.bias.is_none()),
        relu: p.relu && block_end == p.cols.len(),
        resume: at.d0 > at.block,
        finish: at.d1 == block_end,
    };
    let a = p.a.as_ptr().add(at.d0 * p.a_stride + j0 * V::N);
    let cols = &p.cols[at.d0..at.d1];
    let mut i0 = 0;
    while i0 < n_rows {
        let live = (n_rows - i0).min(R);
        let o = out.add(i0 * out_stride + j0 * V::N);
        let kept = at.partial.add(i0 * p.width + j0 * V::N);
        let to = Rows {
            out: o,
            out_stride,
            kept,
            kept_stride: p.width,
            live,
        };
        let first = p.b.as_ptr().add(p.rows[i0]);
        // A tile of more rows than the registers hold pointers for
        // (AVX-512's one-vector tile of 12 rows: 12 pointers and the
        // loop's own spill, each broadcast then waiting for a load of its
        // pointer) reads evenly spaced rows from one pointer instead.
        let spaced = if R > 8 && live == R {
            even_step(&p.rows[i0..i0 + R])
        } else {
            None
        };
        match spaced {
            Some(1) => tile::<V, R, J, _>(a, p.a_stride, &Spaced::<1>(first), cols, to, end),
            Some(12) => tile::<V, R, J, _>(a, p.a_stride, &Spaced::<12>(first), cols, to, end),
            Some(32) => tile::<V, R, J, _>(a, p.a_stride, &Spaced::<32>(first), cols, to, end),
            _ => {
                let rows: [*const f32; R] =
                    std::array::from_fn(|i| p.b.as_ptr().add(p.rows[(i0 + i).min(n_rows - 1)]));
                tile::<V, R, J, _>(a, p.a_stride, &rows, cols, to, end);
            }
        }
        i0 += R;
    }
}

/// The distance between neighbouring offsets if it is the same for all.
fn even_step(rows: &[usize]) -> Option<usize> {
    let step = rows.get(1)?.checked_sub(rows[0])?;
    rows.windows(2)
        .all(|w| w[1].checked_sub(w[0]) == Some(step))
        .then_some(step)
}

/// Where a tile's rows of the gathered operand start.
trait RowStarts<const R: usize> {
    /// Row `i`'s value at offset `c`.
    unsafe fn at(&self, i: usize, c: usize) -> *const f32;
}

/// A pointer per row.
impl<const R: usize> RowStarts<R> for [*const f32; R] {
    #[inline(always)]
    unsafe fn at(&self, i: usize, c: usize) -> *const f32 {
        self[i].add(c)
    }
}

/// Rows `STEP` values apart from the first: one pointer, and offsets the
/// instructions hold as constants. The steps are those of the
/// one-vector layers (16 filters): the weight gradient's taps (1) and
/// CarRacing's output positions (12: stride 4 on 3 channels; 32: stride
/// 2 on 16).
struct Spaced<const STEP: usize>(*const f32);

impl<const R: usize, const STEP: usize> RowStarts<R> for Spaced<STEP> {
    #[inline(always)]
    unsafe fn at(&self, i: usize, c: usize) -> *const f32 {
        self.0.add(c + i * STEP)
    }
}

/// Where a tile's rows go: the first `live` rows of `out`, and all its
/// rows of `kept` for chains that continue in the next sweep.
#[derive(Clone, Copy)]
struct Rows {
    out: *mut f32,
    out_stride: usize,
    kept: *mut f32,
    kept_stride: usize,
    live: usize,
}

/// The register tile: `R` rows by `J` vectors, summed over `cols` in one
/// chain each (or continuing the kept chains), then written as `end` says.
#[inline(always)]
unsafe fn tile<V: Lanes, const R: usize, const J: usize, S: RowStarts<R>>(
    mut a: *const f32,
    a_stride: usize,
    rows: &S,
    cols: &[usize],
    to: Rows,
    end: Epilogue,
) {
    // Kept chains of all R rows (the buffer has room for a last tile's
    // repeated rows).
    let mut acc: [[V; J]; R] = if end.resume {
        std::array::from_fn(|i| {
            std::array::from_fn(|j| V::load(to.kept.add(i * to.kept_stride + j * V::N)))
        })
    } else {
        [[V::zero(); J]; R]
    };
    for &c in cols {
        let mut av = [V::zero(); J];
        for (j, v) in av.iter_mut().enumerate() {
            *v = V::load(a.add(j * V::N));
        }
        for (i, row) in acc.iter_mut().enumerate() {
            let bv = V::splat(rows.at(i, c));
            for (s, &v) in row.iter_mut().zip(&av) {
                *s = V::fma(v, bv, *s);
            }
        }
        a = a.add(a_stride);
    }
    if !end.finish {
        for (i, row) in acc.iter().enumerate() {
            for (j, &s) in row.iter().enumerate() {
                s.store(to.kept.add(i * to.kept_stride + j * V::N));
            }
        }
        return;
    }
    for (i, row) in acc.iter().enumerate() {
        if i < to.live {
            for (j, &s) in row.iter().enumerate() {
                let o = to.out.add(i * to.out_stride + j * V::N);
                let mut v = match end.bias {
                    Some(b) => V::add(V::load(b.add(j * V::N)), s),
                    None if end.add => V::add(V::load(o), s),
                    None => s,
                };
                if end.relu {
                    v = V::relu(v);
                }
                v.store(o);
            }
        }
    }
}

#[cfg(target_arch = "x86_64")]
mod x86 {
    use super::{run_lanes, tiles, Lanes, Product, Sweep};
    use std::arch::x86_64::*;

    #[derive(Clone, Copy)]
    pub(super) struct Z(__m512);
    #[derive(Clone, Copy)]
    pub(super) struct Y(__m256);

    /// Picks the tile height for `j` vectors: as many rows as leave the
    /// accumulators and `a`'s vectors in the 32 (AVX-512) or 16 (AVX2)
    /// registers.
    macro_rules! column_block {
        ($r1:literal, $r2:literal, $r3:literal, $r4:literal) => {
            #[inline(always)]
            unsafe fn column_block(
                p: &Product,
                at: Sweep,
                j0: usize,
                j: usize,
                out: *mut f32,
                out_stride: usize,
            ) {
                match j {
                    1 => tiles::<Self, $r1, 1>(p, at, j0, out, out_stride),
                    2 => tiles::<Self, $r2, 2>(p, at, j0, out, out_stride),
                    3 => tiles::<Self, $r3, 3>(p, at, j0, out, out_stride),
                    _ => tiles::<Self, $r4, 4>(p, at, j0, out, out_stride),
                }
            }
        };
    }

    impl Lanes for Z {
        const N: usize = 16;
        #[inline(always)]
        unsafe fn zero() -> Self {
            Z(_mm512_setzero_ps())
        }
        #[inline(always)]
        unsafe fn splat(p: *const f32) -> Self {
            Z(_mm512_set1_ps(*p))
        }
        #[inline(always)]
        unsafe fn load(p: *const f32) -> Self {
            Z(_mm512_loadu_ps(p))
        }
        #[inline(always)]
        unsafe fn store(self, p: *mut f32) {
            _mm512_storeu_ps(p, self.0)
        }
        #[inline(always)]
        unsafe fn fma(a: Self, b: Self, c: Self) -> Self {
            Z(_mm512_fmadd_ps(a.0, b.0, c.0))
        }
        #[inline(always)]
        unsafe fn add(a: Self, b: Self) -> Self {
            Z(_mm512_add_ps(a.0, b.0))
        }
        #[inline(always)]
        unsafe fn relu(v: Self) -> Self {
            let zero = _mm512_setzero_ps();
            let negative = _mm512_cmp_ps_mask::<_CMP_LT_OQ>(v.0, zero);
            Z(_mm512_mask_mov_ps(v.0, negative, zero))
        }
        column_block!(12, 8, 8, 6);
    }

    impl Lanes for Y {
        const N: usize = 8;
        #[inline(always)]
        unsafe fn zero() -> Self {
            Y(_mm256_setzero_ps())
        }
        #[inline(always)]
        unsafe fn splat(p: *const f32) -> Self {
            Y(_mm256_set1_ps(*p))
        }
        #[inline(always)]
        unsafe fn load(p: *const f32) -> Self {
            Y(_mm256_loadu_ps(p))
        }
        #[inline(always)]
        unsafe fn store(self, p: *mut f32) {
            _mm256_storeu_ps(p, self.0)
        }
        #[inline(always)]
        unsafe fn fma(a: Self, b: Self, c: Self) -> Self {
            Y(_mm256_fmadd_ps(a.0, b.0, c.0))
        }
        #[inline(always)]
        unsafe fn add(a: Self, b: Self) -> Self {
            Y(_mm256_add_ps(a.0, b.0))
        }
        #[inline(always)]
        unsafe fn relu(v: Self) -> Self {
            let zero = _mm256_setzero_ps();
            let negative = _mm256_cmp_ps::<_CMP_LT_OQ>(v.0, zero);
            Y(_mm256_blendv_ps(v.0, zero, negative))
        }
        column_block!(8, 5, 3, 2);
    }

    #[target_feature(enable = "avx512f,fma")]
    pub(super) unsafe fn run_avx512(p: &Product, out: *mut f32, stride: usize, kept: &mut [f32]) {
        run_lanes::<Z>(p, out, stride, kept)
    }

    #[target_feature(enable = "avx2,fma")]
    pub(super) unsafe fn run_avx2(p: &Product, out: *mut f32, stride: usize, kept: &mut [f32]) {
        run_lanes::<Y>(p, out, stride, kept)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The product summed as the module doc says, one value at a time.
    fn chains(p: &Product, out: &mut [f32], out_stride: usize) {
        for (i, &r) in p.rows.iter().enumerate() {
            for j in 0..p.width {
                let o = &mut out[i * out_stride + j];
                for (d0, block) in p.cols.chunks(p.block).enumerate() {
                    let d0 = d0 * p.block;
                    let mut s = 0.0f32;
                    for (d, &c) in block.iter().enumerate() {
                        s = p.a[(d0 + d) * p.a_stride + j].mul_add(p.b[r + c], s);
                    }
                    *o = match p.bias {
                        Some(b) if d0 == 0 => b[j] + s,
                        _ if p.accumulate || d0 > 0 => *o + s,
                        _ => s,
                    };
                }
                if p.relu && *o < 0.0 {
                    *o = 0.0;
                }
            }
        }
    }

    fn values(n: usize, seed: u32) -> Vec<f32> {
        (0..n)
            .map(|i| (((i as u32).wrapping_mul(2654435761) ^ seed) % 2001) as f32 / 1000.0 - 1.0)
            .collect()
    }

    #[test]
    fn vector_adds_give_a_scalar_loops_bits() {
        for isa in [Isa::Avx512, Isa::Avx2]
            .into_iter()
            .filter(|i| i.available())
        {
            for len in [0, 1, 7, 8, 15, 16, 17, 192, 577] {
                let (from, start) = (values(len, 3), values(len, 9));
                let mut got: Vec<f32> = start.iter().map(|v| v * 1e3).collect();
                let mut want = got.clone();
                for (a, &v) in want.iter_mut().zip(&from) {
                    *a += v;
                }
                add_assign(isa, &mut got, &from);
                let bits = |x: &[f32]| x.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(&got), bits(&want), "{isa:?}, {len} values");
            }
        }
    }

    #[test]
    fn every_tile_shape_gives_the_bits_of_one_chain_per_output() {
        for isa in [Isa::Avx512, Isa::Avx2]
            .into_iter()
            .filter(|i| i.available())
        {
            check_tiles(isa);
        }
    }

    fn check_tiles(isa: Isa) {
        let lanes = isa.lanes();
        let b = values(5000, 3);
        let bias = values(20 * lanes, 4);
        for &(n_rows, vectors, depth, block, sweep, accumulate, with_bias, relu) in &[
            (1, 1, 1, 1, 0, false, false, false),
            (13, 1, 40, 7, 3, true, false, true),
            (25, 2, 33, 33, 0, false, true, true),
            (7, 3, 100, 64, 10, true, false, false),
            (30, 4, 17, 5, 0, false, false, true),
            (9, 5, 20, 20, 7, true, true, false),
            (50, 9, 12, 4, 1, false, true, true),
            (31, 2, 300, 120, 32, false, false, false),
        ] {
            // Scattered rows, and evenly spaced ones (the steps with a tile
            // of their own, and one without).
            for step in [None, Some(1), Some(12), Some(32), Some(7)] {
                let width = vectors * lanes;
                let a_stride = width + 3;
                let a = values(depth * a_stride, 5);
                let rows: Vec<usize> = (0..n_rows)
                    .map(|i| step.map_or((i * 37) % 2000, |s| 3 + i * s))
                    .collect();
                let cols: Vec<usize> = (0..depth).map(|d| (d * 11) % 2900).collect();
                let p = Product {
                    a: &a,
                    a_stride,
                    width,
                    b: &b,
                    rows: &rows,
                    cols: &cols,
                    block,
                    sweep,
                    accumulate,
                    bias: with_bias.then_some(&bias[..]),
                    relu,
                };
                let out_stride = width + 1;
                let start = values(n_rows * out_stride, 9);
                let (mut got, mut want) = (start.clone(), start);
                run(isa, &p, &mut got, out_stride);
                chains(&p, &mut want, out_stride);
                let same = got
                    .iter()
                    .zip(&want)
                    .all(|(x, y)| x.to_bits() == y.to_bits());
                assert!(
                    same,
                    "{n_rows} rows (step {step:?}), {vectors} vectors, depth {depth} block {block}"
                );
            }
        }
    }
}
