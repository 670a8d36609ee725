//! [`LaneL2`]: the L2 distance of linfa's f32 K-means fit
//! ([`FitPrecision::F32`](super::FitPrecision)), summed in vector lanes.
//!
//! linfa's own `L2Dist` sums `(a_j - b_j)^2` in one dependent chain, one
//! element per add latency; on 28,224-pixel frames that chain is the whole
//! cost of a fit. Here `j` is split over [`LANES`] running sums (lane
//! `j % LANES`), added together at the end: the same value up to rounding,
//! the same bits on every CPU (element-wise lane arithmetic only, no fused
//! multiply-add; the instruction set only widens the registers).

use linfa_nn::distance::Distance;
use ndarray::{ArrayView, Dimension, Zip};

/// Running sums per distance.
pub(crate) const LANES: usize = 16;

/// Squared L2 distance summed in [`LANES`] lanes; `distance` is its root.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LaneL2;

impl Distance<f32> for LaneL2 {
    fn distance<D: Dimension>(&self, a: ArrayView<f32, D>, b: ArrayView<f32, D>) -> f32 {
        self.rdistance(a, b).sqrt()
    }

    fn rdistance<D: Dimension>(&self, a: ArrayView<f32, D>, b: ArrayView<f32, D>) -> f32 {
        match (a.as_slice(), b.as_slice()) {
            (Some(a), Some(b)) => squared_distance(a, b),
            _ => {
                let mut sum = 0.0f32;
                Zip::from(&a)
                    .and(&b)
                    .for_each(|&x, &y| sum += (x - y) * (x - y));
                sum
            }
        }
    }

    fn rdist_to_dist(&self, rdist: f32) -> f32 {
        rdist.sqrt()
    }

    fn dist_to_rdist(&self, dist: f32) -> f32 {
        dist * dist
    }
}

/// `sum_j (a_j - b_j)^2` with `j` split over [`LANES`] sums (lane `j % LANES`,
/// the tail in the first lanes), the lanes then added in index order.
pub(crate) fn squared_distance(a: &[f32], b: &[f32]) -> f32 {
    assert_eq!(a.len(), b.len(), "squared_distance of unequal lengths");
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx512f") {
            // SAFETY: the CPU has AVX-512F (checked above), all the body needs.
            return unsafe { squared_distance_avx512(a, b) };
        }
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2 (checked above), all the body needs.
            return unsafe { squared_distance_avx2(a, b) };
        }
    }
    squared_distance_body(a, b)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn squared_distance_avx512(a: &[f32], b: &[f32]) -> f32 {
    squared_distance_body(a, b)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn squared_distance_avx2(a: &[f32], b: &[f32]) -> f32 {
    squared_distance_body(a, b)
}

#[inline(always)]
fn squared_distance_body(a: &[f32], b: &[f32]) -> f32 {
    let mut acc = [0.0f32; LANES];
    let (ca, cb) = (a.chunks_exact(LANES), b.chunks_exact(LANES));
    let (ta, tb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        for l in 0..LANES {
            let t = x[l] - y[l];
            acc[l] += t * t;
        }
    }
    for (l, (x, y)) in ta.iter().zip(tb).enumerate() {
        let t = x - y;
        acc[l] += t * t;
    }
    acc.iter().fold(0.0, |s, &v| s + v)
}

#[cfg(test)]
mod tests {
    use super::*;
    use ndarray::{Array1, Array2};

    /// The lane order written out: lane sums in f32, then added in order.
    fn by_lanes(a: &[f32], b: &[f32]) -> f32 {
        let mut acc = [0.0f32; LANES];
        for (j, (x, y)) in a.iter().zip(b).enumerate() {
            acc[j % LANES] += (x - y) * (x - y);
        }
        acc.iter().fold(0.0, |s, &v| s + v)
    }

    fn vectors(n: usize) -> (Vec<f32>, Vec<f32>) {
        let a = (0..n)
            .map(|j| ((j * 37 % 101) as f32) * 0.73 - 20.0)
            .collect();
        let b = (0..n)
            .map(|j| ((j * 53 % 89) as f32) * 1.31 - 40.0)
            .collect();
        (a, b)
    }

    #[test]
    fn sums_in_the_documented_lane_order_for_every_tail_length() {
        for n in [0, 1, 15, 16, 17, 33, 1000, 28_224] {
            let (a, b) = vectors(n);
            assert_eq!(
                squared_distance(&a, &b).to_bits(),
                by_lanes(&a, &b).to_bits(),
                "n {n}"
            );
            let direct: f64 = a
                .iter()
                .zip(&b)
                .map(|(&x, &y)| (f64::from(x) - f64::from(y)).powi(2))
                .sum();
            let got = f64::from(squared_distance(&a, &b));
            assert!(
                (got - direct).abs() <= 1e-5 * direct.max(1.0),
                "n {n}: {got} vs {direct}"
            );
        }
    }

    #[test]
    fn linfa_distance_views_agree_with_the_slices() {
        let (a, b) = vectors(40);
        let (a1, b1) = (Array1::from(a.clone()), Array1::from(b.clone()));
        assert_eq!(
            LaneL2.rdistance(a1.view(), b1.view()),
            squared_distance(&a, &b)
        );
        assert_eq!(
            LaneL2.distance(a1.view(), b1.view()),
            squared_distance(&a, &b).sqrt()
        );
        // A strided view (a column of a row-major matrix) takes the plain sum.
        let m = Array2::from_shape_vec((20, 2), a.clone()).unwrap();
        let col: Vec<f32> = a.iter().step_by(2).copied().collect();
        let zeros = Array1::<f32>::zeros(20);
        let direct: f32 = col.iter().map(|x| x * x).sum();
        assert_eq!(LaneL2.rdistance(m.column(0), zeros.view()), direct);
        assert_eq!(LaneL2.dist_to_rdist(3.0), 9.0);
        assert_eq!(LaneL2.rdist_to_dist(9.0), 3.0);
    }
}
