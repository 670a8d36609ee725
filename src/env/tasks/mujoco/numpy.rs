//! The NumPy 2.4.6 arithmetic the v5 rewards depend on, reproduced so that
//! rewards and info terms match Gymnasium bit for bit:
//! `np.sum` of a contiguous array (pairwise summation, `pairwise_sum` in
//! `loops_utils.h`), `np.sum(np.square(a))` of a float32 action (float32
//! throughout, NEP 50), and `np.linalg.norm` of a small float64 vector (a
//! BLAS `ddot`, which OpenBLAS's Haswell kernel accumulates with fused
//! multiply-adds in order, then `sqrt`; measured against NumPy's wheel).

use std::ops::Add;

/// NumPy's pairwise sum (blocks of 8 accumulators up to 128 elements, halves
/// above), started from 0 as `np.add.reduce` does.
pub fn pairwise_sum<T: Copy + Default + Add<Output = T>>(a: &[T]) -> T {
    T::default() + pairwise(a)
}

fn pairwise<T: Copy + Default + Add<Output = T>>(a: &[T]) -> T {
    let n = a.len();
    if n < 8 {
        let mut res = T::default();
        for &x in a {
            res = res + x;
        }
        res
    } else if n <= 128 {
        let mut r = [T::default(); 8];
        r.copy_from_slice(&a[..8]);
        let mut i = 8;
        while i < n - n % 8 {
            for (j, acc) in r.iter_mut().enumerate() {
                *acc = *acc + a[i + j];
            }
            i += 8;
        }
        let mut res = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]));
        for &x in &a[i..] {
            res = res + x;
        }
        res
    } else {
        let mut n2 = n / 2;
        n2 -= n2 % 8;
        pairwise(&a[..n2]) + pairwise(&a[n2..])
    }
}

/// `np.sum(np.square(a))` for a float32 array: squares and sum in float32.
pub fn sum_sq_f32(a: &[f32]) -> f32 {
    let mut sq = [0f32; 32];
    if a.len() <= sq.len() {
        for (s, x) in sq.iter_mut().zip(a) {
            *s = x * x;
        }
        pairwise_sum(&sq[..a.len()])
    } else {
        let v: Vec<f32> = a.iter().map(|x| x * x).collect();
        pairwise_sum(&v)
    }
}

/// `np.sum(np.square(a))` for a float64 array (`f(x)` applied first, e.g. a clip).
pub fn sum_sq_f64_with(a: &[f64], f: impl Fn(f64) -> f64) -> f64 {
    let v: Vec<f64> = a
        .iter()
        .map(|x| {
            let y = f(*x);
            y * y
        })
        .collect();
    pairwise_sum(&v)
}

/// `np.linalg.norm(v)` of a small float64 vector: `sqrt` of the dot product
/// accumulated in order with fused multiply-adds.
pub fn norm(v: &[f64]) -> f64 {
    let Some((first, rest)) = v.split_first() else {
        return 0.0;
    };
    let mut acc = first * first;
    for x in rest {
        acc = x.mul_add(*x, acc);
    }
    acc.sqrt()
}

/// `np.clip(x, lo, hi)` for one float64.
pub fn clip(x: f64, lo: f64, hi: f64) -> f64 {
    // np.clip is minimum(maximum(x, lo), hi); NaN stays NaN
    let y = if x < lo { lo } else { x };
    if y > hi {
        hi
    } else {
        y
    }
}
