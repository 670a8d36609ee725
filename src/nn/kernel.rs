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
//! One thread: gemm's rayon mode, which splits a product's output blocks
//! over threads, was measured and left out (its `rayon` feature is off). On
//! this 2-core machine the split was slower at every shape the agents use (one bench run of SAC 7.5 s with one thread, 10.5 s
//! with two; PPO and DQN over twice as slow): waking the other core costs
//! more than a 256-wide product takes. Whole critics on two threads did
//! not pay either (see `TwinQ::regression`).
//!
//! Products of at least [`PARALLEL_MACS`] multiply-adds (a pixel
//! network's first fc layer: 256 x 3136 x 512 for SB3's NatureCNN at batch
//! 256) are the exception: gemm splits them over rayon's threads
//! (`RAYON_NUM_THREADS`; `hirl reproduce` gives each run cores / jobs). Each
//! output element is still summed by one thread in the same order, so the
//! bits do not depend on the thread count (`tests/nn_kernel.rs`).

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

/// Multiply-adds from which a product is split over rayon's threads: above
/// every MLP product of the agents (a SAC critic's 256x256x256 is 16.8M)
/// and a conv layer's image chunks (those run on threads of their own).
pub const PARALLEL_MACS: usize = 1 << 26;

/// `c = op(a) op(b)` (or `c += op(a) op(b)` with `accumulate`), where op(a)
/// is `(m, k)`, op(b) is `(k, n)` and `c` is `(m, n)` row-major.
///
/// # Panics
/// If a slice's length is not its shape's (a caller's bug: every caller in
/// this crate checks shapes first and returns an `NnError`).
pub fn matmul(
    (m, k, n): (usize, usize, usize),
    a: &[f32],
    a_layout: Layout,
    b: &[f32],
    b_layout: Layout,
    c: &mut [f32],
    accumulate: bool,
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
    // SAFETY: the three lengths are checked above against the shapes, and
    // the strides describe exactly those row-major buffers, so every index
    // gemm forms is in bounds; `c` does not alias `a` or `b` (`&mut`).
    unsafe {
        gemm::gemm(
            m,
            n,
            k,
            c.as_mut_ptr(),
            1,
            n as isize,
            accumulate,
            a.as_ptr(),
            a_cs,
            a_rs,
            b.as_ptr(),
            b_cs,
            b_rs,
            if accumulate { 1.0 } else { 0.0 },
            1.0,
            false,
            false,
            false,
            parallelism(m * n * k),
        );
    }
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
            let run = |threads: usize| {
                let pool = rayon::ThreadPoolBuilder::new()
                    .num_threads(threads)
                    .build()
                    .unwrap();
                let mut c = values(m * n, 9);
                pool.install(|| matmul((m, k, n), &a, ta, &b, tb, &mut c, true));
                c
            };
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
