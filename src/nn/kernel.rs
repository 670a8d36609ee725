//! The matrix product every layer runs on: gemm 0.19 (stable Rust), whose
//! AVX-512 kernels are compiled in (its `x86-v4` feature) and chosen at run
//! time by CPU feature detection, with its AVX2/FMA and portable kernels as
//! the fallbacks on older CPUs.
//!
//! Measured single-thread on this machine's AVX-512 CPU (GFLOP/s,
//! `RAYON_NUM_THREADS=1 cargo bench --bench nn -- kernel`): at a SAC
//! critic's 256x256x256, dfdx 0.13's own `matmul` (gemm 0.15, whose AVX-512
//! path needs a nightly feature) reaches 93 forward; this kernel reaches 167
//! forward, 149 input gradient and 152 weight gradient. TD3's 256x400x300:
//! 86 against 164 (input and weight gradients 155, 156). The value head's
//! thin 256x256x1 product goes from 6 to 38.
//!
//! Threads. On the machine these figures come from (an AVX-512 CPU with two
//! vCPUs), a second thread did not pay at any shape
//! the agents use: gemm's own rayon split made one bench run of SAC take
//! 10.5 s instead of 7.5 s. On an AMD EPYC (Zen 2, AVX2, 2 cores) measured
//! 2026-12-23, a 256x400x300 product on one thread takes 0.72 ms (86
//! GFLOP/s) and as two halves of rows on two threads 0.39 ms (158 GFLOP/s),
//! where gemm's own split reaches 95. So products of at least
//! [`SPLIT_MACS`] multiply-adds run as two halves (rows, or columns when
//! rows are few) on rayon's threads: a SAC or TD3 step's 256- and 400-wide
//! layers, not the 64-wide ones of DQN and PPO on classic control. The run
//! loop sits on its own pool's thread (`run::train`), so the second half
//! goes to a thread that is awake. Products of at least [`PARALLEL_MACS`]
//! (a pixel network's first fc layer: 256 x 3136 x 512 for SB3's NatureCNN
//! at batch 256) go to gemm's own split. Either way each output element is
//! summed by one thread in the same order, so the bits do not depend on
//! the thread count (the tests below); `RAYON_NUM_THREADS=1` runs all on
//! one thread (`hirl reproduce` gives each run cores / jobs).

/// Storage of an operand: as the row-major matrix itself, or as the
/// row-major matrix of its transpose.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Layout {
    /// The operand `(r, c)` is stored row-major.
    Plain,
    /// The operand `(r, c)` is stored as its transpose `(c, r)`, row-major.
    Transposed,
}

impl Layout {
    /// `(row stride, column stride)` of an `(rows, cols)` operand.
    fn strides(self, rows: usize, cols: usize) -> (isize, isize) {
        match self {
            Layout::Plain => (cols as isize, 1),
            Layout::Transposed => (1, rows as isize),
        }
    }
}

/// Multiply-adds from which gemm splits a product over rayon's threads
/// itself: above every MLP product of the agents and a conv layer's image
/// chunks (a pixel network's first fc layer: 256 x 3136 x 512).
pub const PARALLEL_MACS: usize = 1 << 26;

/// Multiply-adds from which a product whose depth fits one of gemm's depth
/// blocks ([`ONE_DEPTH_BLOCK`]) runs as two halves on two of rayon's
/// threads: the 256- and 400-wide layers of SAC and TD3 (256 x 256 x 256 is
/// 16.8M), not the 64-wide ones of DQN and PPO on classic control (256 x 64
/// x 64 is 1M; their runs were not measured split).
pub const SPLIT_MACS: usize = 1 << 21;

/// gemm sums a product's depth in blocks of at most 512 (`kernel_params`
/// and its small-matrix path agree up to there); below it every element is
/// one block summed in order, whatever the rows and columns of the call, so
/// two halves give the bits of the whole (`a_split_product_has_the_bits_of_one_call`).
pub const ONE_DEPTH_BLOCK: usize = 512;

/// `c = op(a) op(b)` (or `c += op(a) op(b)` with `accumulate`), where op(a)
/// is `(m, k)`, op(b) is `(k, n)` and `c` is `(m, n)` row-major.
///
/// Products of at least [`SPLIT_MACS`] with `k <= ONE_DEPTH_BLOCK` run as
/// two halves (rows, or columns when there are few rows) on two threads
/// when rayon's pool has more than one; products of at least
/// [`PARALLEL_MACS`] go to gemm's own split. Every output element is summed
/// in the same order either way: the bits do not depend on the threads.
///
/// # Panics
/// If a slice's length is not its shape's (a caller's bug: every caller in
/// this crate checks shapes first and returns an `NnError`).
pub fn matmul(
    shape: (usize, usize, usize),
    a: &[f32],
    a_layout: Layout,
    b: &[f32],
    b_layout: Layout,
    c: &mut [f32],
    accumulate: bool,
) {
    product(
        shape,
        a,
        a_layout,
        b,
        b_layout,
        c,
        accumulate,
        Threads::Pool,
    );
}

/// Which threads a product may use ([`matmul`] uses the pool).
#[derive(Clone, Copy, PartialEq, Eq)]
pub(crate) enum Threads {
    /// Rayon's pool: two halves from [`SPLIT_MACS`], gemm's split from [`PARALLEL_MACS`].
    Pool,
    /// The calling thread only, never waiting on rayon's: for callers that
    /// are themselves one of several parallel jobs and hold a thread-local
    /// buffer meanwhile (the conv layers' image chunks), where a wait could
    /// run another job of theirs on this thread. The same bits.
    This,
}

/// [`matmul`] on the given threads.
#[allow(clippy::too_many_arguments)]
pub(crate) fn product(
    (m, k, n): (usize, usize, usize),
    a: &[f32],
    a_layout: Layout,
    b: &[f32],
    b_layout: Layout,
    c: &mut [f32],
    accumulate: bool,
    threads: Threads,
) {
    assert_eq!(a.len(), m * k, "matmul: lhs length");
    assert_eq!(b.len(), k * n, "matmul: rhs length");
    assert_eq!(c.len(), m * n, "matmul: dst length");
    if m == 0 || n == 0 {
        return;
    }
    if k == 0 {
        if !accumulate {
            c.fill(0.0);
        }
        return;
    }
    let (a_rs, a_cs) = a_layout.strides(m, k);
    let (b_rs, b_cs) = b_layout.strides(k, n);
    let whole = Block {
        m,
        n,
        k,
        c: c.as_mut_ptr(),
        c_rs: n as isize,
        a: a.as_ptr(),
        a_rs,
        a_cs,
        b: b.as_ptr(),
        b_rs,
        b_cs,
        accumulate,
        threads,
    };
    match whole.halves() {
        // SAFETY: the two halves cover disjoint rows (or columns) of `c`
        // and read `a` and `b` only; both end before `c`'s borrow does.
        Some((lo, hi)) => {
            rayon::join(|| unsafe { lo.run() }, || unsafe { hi.run() });
        }
        // SAFETY: the three lengths are checked above against the shapes,
        // and the strides describe exactly those row-major buffers.
        None => unsafe { whole.run() },
    };
}

/// One product `c (m, n) (+)= a (m, k) b (k, n)` on raw strided operands,
/// a whole call of [`matmul`] or one of its halves.
#[derive(Clone, Copy)]
struct Block {
    m: usize,
    n: usize,
    k: usize,
    c: *mut f32,
    c_rs: isize,
    a: *const f32,
    a_rs: isize,
    a_cs: isize,
    b: *const f32,
    b_rs: isize,
    b_cs: isize,
    accumulate: bool,
    threads: Threads,
}

// SAFETY: a `Block` is only sent to another thread by `matmul`, whose two
// halves write disjoint parts of `c` while the caller's borrows are alive.
unsafe impl Send for Block {}
unsafe impl Sync for Block {}

/// Fewest rows (or columns) to cut in two: each half keeps at least 16
/// (and a column cut at least 16 rows), so that no half falls to gemm's
/// vector paths (one row or column) or its small-output path (at most
/// 16 x 16 outputs), whose sums run in another order.
const MIN_HALF: usize = 32;

impl Block {
    /// The two halves of a product worth splitting on this pool, rows
    /// first (contiguous in `c`), columns when there are too few rows.
    fn halves(&self) -> Option<(Block, Block)> {
        let macs = self.m * self.n * self.k;
        if !(SPLIT_MACS..PARALLEL_MACS).contains(&macs)
            || self.k > ONE_DEPTH_BLOCK
            || self.k < 3
            || self.threads == Threads::This
            || rayon::current_num_threads() < 2
        {
            return None;
        }
        // Cut at a multiple of 16 rows (or columns): whole tiles in the first half.
        let cut = |len: usize| (len / 2).div_ceil(16) * 16;
        if self.m >= 2 * MIN_HALF {
            let h = cut(self.m);
            let (mut lo, mut hi) = (*self, *self);
            lo.m = h;
            hi.m = self.m - h;
            hi.c = self.c.wrapping_offset(h as isize * self.c_rs);
            hi.a = self.a.wrapping_offset(h as isize * self.a_rs);
            Some((lo, hi))
        } else if self.n >= 2 * MIN_HALF && self.m >= 16 {
            let h = cut(self.n);
            let (mut lo, mut hi) = (*self, *self);
            lo.n = h;
            hi.n = self.n - h;
            hi.c = self.c.wrapping_add(h);
            hi.b = self.b.wrapping_offset(h as isize * self.b_cs);
            Some((lo, hi))
        } else {
            None
        }
    }

    /// # Safety
    /// The pointers and strides must describe in-bounds operands, with `c`
    /// written by no one else meanwhile.
    unsafe fn run(&self) {
        let macs = self.m * self.n * self.k;
        gemm::gemm(
            self.m,
            self.n,
            self.k,
            self.c,
            1,
            self.c_rs,
            self.accumulate,
            self.a,
            self.a_cs,
            self.a_rs,
            self.b,
            self.b_cs,
            self.b_rs,
            if self.accumulate { 1.0 } else { 0.0 },
            1.0,
            false,
            false,
            false,
            match self.threads {
                Threads::Pool => parallelism(macs),
                Threads::This => gemm::Parallelism::None,
            },
        );
    }
}

/// The depth block in which [`product`] sums a `(m, k, n)` product on one
/// thread, when gemm takes its blocked path: every output is then a chain
/// of fused multiply-adds over the depth in order, from zero, in blocks of
/// this many depths, each block's chain added to the output (stored, for
/// the first block without `accumulate`). `None` where gemm takes one of
/// its other paths (a depth of at most 2, a single row or column, at most
/// 256 outputs with both operands contiguous along the depth), which sum
/// in other orders.
///
/// The rule is gemm 0.19's (`gemm_basic_generic`): it transposes the
/// problem when `c`'s rows are longer than one value; up to 64 by 64
/// (transposed) outputs the block is `min(k, 512)`, else `kernel_params`
/// cuts the depth into `ceil(k / 512)` equal blocks (its L1 bound is 512
/// on x86 caches). [`depth_blocks_hold`] checks the rule against gemm
/// itself on the running CPU.
pub(crate) fn depth_block(
    (m, k, n): (usize, usize, usize),
    a_layout: Layout,
    b_layout: Layout,
) -> Option<usize> {
    let (_, a_cs) = a_layout.strides(m, k);
    let (b_rs, _) = b_layout.strides(k, n);
    // gemm's lhs column and rhs row strides after its transposition.
    let (m, n, lhs_cs, rhs_rs) = if n > 1 {
        (n, m, b_rs, a_cs)
    } else {
        (m, n, a_cs, b_rs)
    };
    let horizontal = lhs_cs == 1 && rhs_rs == 1 && m * n <= 256;
    if m <= 1 || n <= 1 || k <= 2 || horizontal {
        return None;
    }
    Some(if m <= 64 && n <= 64 {
        k.min(ONE_DEPTH_BLOCK)
    } else {
        k.div_ceil(k.div_ceil(ONE_DEPTH_BLOCK))
    })
}

/// Whether [`product`] sums as [`depth_block`] says on this CPU, checked
/// once per process on a product of each kind (one block of 512 and a
/// rest; three equal blocks) against chains of `f32::mul_add`. False on a
/// CPU without FMA, where gemm's portable kernel rounds each product.
pub(crate) fn depth_blocks_hold() -> bool {
    static HOLD: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    *HOLD.get_or_init(|| {
        [(3, 600, 2), (65, 1100, 2)].into_iter().all(|(m, k, n)| {
            let value = |i: usize, salt: usize| ((i * 7919 + salt) % 1999) as f32 / 999.0 - 1.0;
            let a: Vec<f32> = (0..m * k).map(|i| value(i, 1)).collect();
            let b: Vec<f32> = (0..k * n).map(|i| value(i, 2)).collect();
            let Some(block) = depth_block((m, k, n), Layout::Plain, Layout::Plain) else {
                return false;
            };
            let mut c = vec![0.0f32; m * n];
            product(
                (m, k, n),
                &a,
                Layout::Plain,
                &b,
                Layout::Plain,
                &mut c,
                false,
                Threads::This,
            );
            (0..m * n).all(|o| {
                let (i, j) = (o / n, o % n);
                let mut sum = 0.0f32;
                for d0 in (0..k).step_by(block) {
                    let mut s = 0.0f32;
                    for d in d0..(d0 + block).min(k) {
                        s = a[i * k + d].mul_add(b[d * n + j], s);
                    }
                    sum = if d0 == 0 { s } else { sum + s };
                }
                sum.to_bits() == c[o].to_bits()
            })
        })
    })
}

/// One thread below [`PARALLEL_MACS`], else all of rayon's.
fn parallelism(macs: usize) -> gemm::Parallelism {
    if macs >= PARALLEL_MACS && rayon::current_num_threads() > 1 {
        gemm::Parallelism::Rayon(0)
    } else {
        gemm::Parallelism::None
    }
}

/// The instruction set gemm picks on this CPU: "avx512f", "avx2+fma" or
/// "portable" (benches and run logs print it beside speeds).
pub fn isa() -> &'static str {
    #[cfg(target_arch = "x86_64")]
    {
        if is_x86_feature_detected!("avx512f") {
            return "avx512f";
        }
        if is_x86_feature_detected!("avx2") && is_x86_feature_detected!("fma") {
            return "avx2+fma";
        }
    }
    "portable"
}

#[cfg(test)]
mod tests {
    use super::*;

    fn naive(
        m: usize,
        k: usize,
        n: usize,
        a: &[f32],
        ta: Layout,
        b: &[f32],
        tb: Layout,
    ) -> Vec<f32> {
        let at = |i: usize, p: usize| match ta {
            Layout::Plain => a[i * k + p],
            Layout::Transposed => a[p * m + i],
        };
        let bt = |p: usize, j: usize| match tb {
            Layout::Plain => b[p * n + j],
            Layout::Transposed => b[j * k + p],
        };
        let mut c = vec![0.0f32; m * n];
        for i in 0..m {
            for j in 0..n {
                let mut s = 0.0f64;
                for p in 0..k {
                    s += f64::from(at(i, p)) * f64::from(bt(p, j));
                }
                c[i * n + j] = s as f32;
            }
        }
        c
    }

    fn values(len: usize, seed: u32) -> Vec<f32> {
        (0..len)
            .map(|i| (((i as u32).wrapping_mul(2654435761) ^ seed) % 1000) as f32 / 500.0 - 1.0)
            .collect()
    }

    #[test]
    fn every_layout_and_accumulation_matches_a_direct_loop() {
        for &(m, k, n) in &[
            (1, 1, 1),
            (3, 5, 2),
            (17, 33, 9),
            (64, 4, 70),
            (70, 130, 1),
            (1, 200, 65),
        ] {
            for ta in [Layout::Plain, Layout::Transposed] {
                for tb in [Layout::Plain, Layout::Transposed] {
                    let (a, b) = (values(m * k, 7), values(k * n, 11));
                    let want = naive(m, k, n, &a, ta, &b, tb);
                    {
                        let mut c = vec![f32::NAN; m * n];
                        matmul((m, k, n), &a, ta, &b, tb, &mut c, false);
                        for (x, y) in c.iter().zip(&want) {
                            assert!(
                                (x - y).abs() <= 1e-4 * (1.0 + y.abs()),
                                "{m}x{k}x{n} {ta:?} {tb:?}: {x} vs {y}"
                            );
                        }
                        let mut acc = vec![1.0f32; m * n];
                        matmul((m, k, n), &a, ta, &b, tb, &mut acc, true);
                        for (x, y) in acc.iter().zip(&want) {
                            assert!(
                                (x - (y + 1.0)).abs() <= 1e-4 * (2.0 + y.abs()),
                                "accumulate: {x} vs {y} + 1"
                            );
                        }
                    }
                }
            }
        }
    }

    /// `values(m * n, 9)`, then the product (summed into it with
    /// `accumulate`) on a pool of `threads` threads.
    fn on_threads(
        threads: usize,
        (m, k, n): (usize, usize, usize),
        a: &[f32],
        ta: Layout,
        b: &[f32],
        tb: Layout,
        accumulate: bool,
    ) -> Vec<f32> {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let mut c = values(m * n, 9);
        pool.install(|| matmul((m, k, n), a, ta, b, tb, &mut c, accumulate));
        c
    }

    #[test]
    fn a_split_product_has_the_bits_of_one_call() {
        // From SPLIT_MACS (depth up to one block) the product runs as two
        // halves on two threads: by rows, or by columns when rows are few.
        // Every element must come out as one call sums it, and be the product.
        let shapes = [
            (256, 400, 300), // TD3 forward
            (400, 256, 300), // its weight gradient
            (256, 300, 400), // its input gradient
            (256, 256, 256), // SAC
            (257, 301, 403),
            (70, 512, 97),
            (32, 400, 300), // column cut
            (17, 512, 401), // column cut, odd
        ];
        for &(m, k, n) in &shapes {
            assert!(m * k * n >= SPLIT_MACS && k <= ONE_DEPTH_BLOCK);
            let whole = Block {
                m,
                n,
                k,
                c: std::ptr::null_mut(),
                c_rs: n as isize,
                a: std::ptr::null(),
                a_rs: k as isize,
                a_cs: 1,
                b: std::ptr::null(),
                b_rs: n as isize,
                b_cs: 1,
                accumulate: false,
                threads: Threads::Pool,
            };
            let pool2 = rayon::ThreadPoolBuilder::new()
                .num_threads(2)
                .build()
                .unwrap();
            assert!(
                pool2.install(|| whole.halves()).is_some(),
                "{m}x{k}x{n} is cut"
            );
            for ta in [Layout::Plain, Layout::Transposed] {
                for tb in [Layout::Plain, Layout::Transposed] {
                    for accumulate in [false, true] {
                        let (a, b) = (values(m * k, 3), values(k * n, 5));
                        let run =
                            |threads| on_threads(threads, (m, k, n), &a, ta, &b, tb, accumulate);
                        let one = run(1);
                        let two = run(2);
                        assert!(
                            one.iter().zip(&two).all(|(x, y)| x.to_bits() == y.to_bits()),
                            "{m}x{k}x{n} {ta:?} {tb:?} accumulate {accumulate}: halves differ from one call"
                        );
                        let want = naive(m, k, n, &a, ta, &b, tb);
                        let base = values(m * n, 9);
                        for ((x, y), c0) in two.iter().zip(&want).zip(&base) {
                            let y = if accumulate { y + c0 } else { *y };
                            assert!((x - y).abs() <= 1e-3 * (1.0 + y.abs()), "{x} vs {y}");
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn a_split_product_has_the_bits_of_one_thread() {
        // Above PARALLEL_MACS gemm splits the product over the pool's
        // threads; every element must come out as one thread sums it.
        for &(m, k, n, ta, tb) in &[
            (256, 3136, 512, Layout::Plain, Layout::Plain),
            (3136, 256, 512, Layout::Transposed, Layout::Plain),
            (257, 513, 515, Layout::Plain, Layout::Transposed),
        ] {
            assert!(m * k * n >= PARALLEL_MACS);
            let (a, b) = (values(m * k, 3), values(k * n, 5));
            let run = |threads| on_threads(threads, (m, k, n), &a, ta, &b, tb, true);
            let one = run(1);
            for threads in [2, 3] {
                let split = run(threads);
                assert!(
                    one.iter()
                        .zip(&split)
                        .all(|(x, y)| x.to_bits() == y.to_bits()),
                    "{m}x{k}x{n} on {threads} threads differs from one thread"
                );
            }
            // And it is the product.
            let want = naive(m, k, n, &a, ta, &b, tb);
            let base = values(m * n, 9);
            for ((x, y), c0) in one.iter().zip(&want).zip(&base) {
                assert!(
                    (x - (y + c0)).abs() <= 1e-3 * (1.0 + y.abs()),
                    "{x} vs {y} + {c0}"
                );
            }
        }
    }

    #[test]
    fn an_empty_inner_dimension_gives_zeros_or_leaves_the_sum() {
        let mut c = vec![5.0f32; 6];
        matmul(
            (2, 0, 3),
            &[],
            Layout::Plain,
            &[],
            Layout::Plain,
            &mut c,
            true,
        );
        assert_eq!(c, vec![5.0; 6]);
        matmul(
            (2, 0, 3),
            &[],
            Layout::Plain,
            &[],
            Layout::Plain,
            &mut c,
            false,
        );
        assert_eq!(c, vec![0.0; 6]);
    }
}
