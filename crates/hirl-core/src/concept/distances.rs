//! The nearest-centroid pass of [`KMeansConcepts`](super::KMeansConcepts):
//! weighted squared distances of a batch of states to every centroid.
//!
//! `dist[i, k] = sum_j w_j (x_ij - c_kj)^2`, each sum taken in one fixed
//! order with fixed roundings: `j` ascending, `t = x_ij - c_kj`, `(w_j * t)
//! * t` added to the running sum (the plain per-pair loop's bits). With
//! every `w_j = 1` (K-means on raw features) the product by `w_j` is skipped,
//! which is the same value: `1 * t` is `t` exactly.
//!
//! The work is laid out as a matrix product: the centroids transposed once
//! into groups of `L` columns ([`Columns`], `[group, dim, L]`, zero-padded),
//! and for each group and block of [`ROWS`] states one running sum per
//! (state, centroid) pair, held in registers while `j` runs, so that
//! `ROWS * L` independent sums advance side by side in vector lanes instead
//! of one dependent chain per pair. `L` is 16 with AVX-512, 8 otherwise
//! (chosen at run time); element-wise lane arithmetic only (no fused
//! multiply-add, no reassociation), so every instruction set gives the same
//! bits.

/// States whose sums advance together (one register of lanes each).
const ROWS: usize = 8;

/// Centroids `[K, dim]` transposed into groups of `lanes` columns.
#[derive(Clone)]
pub(crate) struct Columns {
    lanes: usize,
    k: usize,
    dim: usize,
    data: Vec<f32>,
}

impl std::fmt::Debug for Columns {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "Columns {{ lanes: {}, k: {}, dim: {} }}",
            self.lanes, self.k, self.dim
        )
    }
}

/// The lane width of this CPU: 16 with AVX-512, else 8.
fn lane_width() -> usize {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx512f") {
        return 16;
    }
    8
}

impl Columns {
    /// The centroids (`[K, dim]`, row-major) laid out for this CPU.
    pub(crate) fn new(centroids: &[f32], dim: usize) -> Self {
        Self::with_lanes(centroids, dim, lane_width())
    }

    fn with_lanes(centroids: &[f32], dim: usize, lanes: usize) -> Self {
        let k = centroids.len() / dim;
        let mut data = vec![0.0f32; k.div_ceil(lanes) * dim * lanes];
        for (c, centroid) in centroids.chunks_exact(dim).enumerate() {
            let group = &mut data[(c / lanes) * dim * lanes..];
            for (j, &v) in centroid.iter().enumerate() {
                group[j * lanes + c % lanes] = v;
            }
        }
        Self {
            lanes,
            k,
            dim,
            data,
        }
    }

    /// `dist[i * K + k]` for every state `i` of `states` (`[n, dim]`) and
    /// centroid `k`, with per-feature `weights`.
    pub(crate) fn distances(&self, weights: &[f32], states: &[f32], dist: &mut [f32]) {
        assert_eq!(weights.len(), self.dim, "one weight per feature");
        assert_eq!(
            dist.len(),
            states.len() / self.dim * self.k,
            "K distances per state"
        );
        let unit = weights.iter().all(|&w| w == 1.0);
        #[cfg(target_arch = "x86_64")]
        {
            if self.lanes == 16 && std::arch::is_x86_feature_detected!("avx512f") {
                // SAFETY: the CPU has AVX-512F (checked above), all the body needs.
                unsafe { distances_avx512(self, weights, states, dist, unit) };
                return;
            }
            if self.lanes == 8 && std::arch::is_x86_feature_detected!("avx2") {
                // SAFETY: the CPU has AVX2 (checked above), all the body needs.
                unsafe { distances_avx2(self, weights, states, dist, unit) };
                return;
            }
        }
        match (self.lanes, unit) {
            (16, false) => body::<16, false>(self, weights, states, dist),
            (16, true) => body::<16, true>(self, weights, states, dist),
            (_, false) => body::<8, false>(self, weights, states, dist),
            (_, true) => body::<8, true>(self, weights, states, dist),
        }
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn distances_avx512(c: &Columns, w: &[f32], x: &[f32], d: &mut [f32], unit: bool) {
    if unit {
        body::<16, true>(c, w, x, d)
    } else {
        body::<16, false>(c, w, x, d)
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn distances_avx2(c: &Columns, w: &[f32], x: &[f32], d: &mut [f32], unit: bool) {
    if unit {
        body::<8, true>(c, w, x, d)
    } else {
        body::<8, false>(c, w, x, d)
    }
}

/// The pass with `L` lanes per group; `UNIT`: every weight is 1. A last
/// partial block repeats its last state in the unused rows (their sums are
/// not written).
#[inline(always)]
fn body<const L: usize, const UNIT: bool>(
    columns: &Columns,
    weights: &[f32],
    states: &[f32],
    dist: &mut [f32],
) {
    assert_eq!(columns.lanes, L, "columns laid out for {L} lanes");
    let (dim, k) = (columns.dim, columns.k);
    let n = states.len() / dim;
    for (g, group) in columns.data.chunks_exact(dim * L).enumerate() {
        let lanes = L.min(k - g * L);
        for i0 in (0..n).step_by(ROWS) {
            let r = ROWS.min(n - i0);
            let rows: [&[f32]; ROWS] = std::array::from_fn(|i| {
                let at = (i0 + i.min(r - 1)) * dim;
                &states[at..at + dim]
            });
            let mut acc = [[0.0f32; L]; ROWS];
            for (j, (&w, c)) in weights.iter().zip(group.chunks_exact(L)).enumerate() {
                for (sum, row) in acc.iter_mut().zip(&rows) {
                    let x = row[j];
                    for l in 0..L {
                        let t = x - c[l];
                        if UNIT {
                            sum[l] += t * t;
                        } else {
                            sum[l] += w * t * t;
                        }
                    }
                }
            }
            for (i, sum) in acc.iter().enumerate().take(r) {
                let out = &mut dist[(i0 + i) * k + g * L..];
                out[..lanes].copy_from_slice(&sum[..lanes]);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// The plain per-pair loop the pass must reproduce bit for bit.
    fn direct_distance(x: &[f32], c: &[f32], w: &[f32]) -> f32 {
        let mut d = 0.0f32;
        for ((&xi, &ci), &wi) in x.iter().zip(c).zip(w) {
            let t = xi - ci;
            d += wi * t * t;
        }
        d
    }

    #[test]
    fn distances_are_the_per_pair_sums_bit_for_bit() {
        // K = 1, 8, 10, 17 (one lane group, exactly one of 8, a partial
        // second, a third); 1, 7, 8, 9, 17 states (a partial block of ROWS,
        // exactly one, one and a partial, two and a partial); dim 37, values
        // over several magnitudes, weights random or all 1. This CPU's
        // layout and both lane widths (each on whatever the CPU runs).
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let dim = 37;
        for k in [1, 8, 10, 17] {
            let centroids: Vec<f32> = (0..k * dim).map(|_| rng.gen_range(-300.0..300.0)).collect();
            let layouts = [
                ("this CPU", Columns::new(&centroids, dim)),
                ("8 lanes", Columns::with_lanes(&centroids, dim, 8)),
                ("16 lanes", Columns::with_lanes(&centroids, dim, 16)),
            ];
            let random: Vec<f32> = (0..dim).map(|_| rng.gen_range(1e-3..4.0)).collect();
            for weights in [random, vec![1.0; dim]] {
                for n in [1, 7, 8, 9, 17] {
                    let states: Vec<f32> =
                        (0..n * dim).map(|_| rng.gen_range(-300.0..300.0)).collect();
                    for (name, columns) in &layouts {
                        let mut got = vec![f32::NAN; n * k];
                        columns.distances(&weights, &states, &mut got);
                        for i in 0..n {
                            for c in 0..k {
                                let want = direct_distance(
                                    &states[i * dim..(i + 1) * dim],
                                    &centroids[c * dim..(c + 1) * dim],
                                    &weights,
                                );
                                assert_eq!(
                                    got[i * k + c].to_bits(),
                                    want.to_bits(),
                                    "{name}: k {k} n {n} row {i} centroid {c} unit {}",
                                    weights[0] == 1.0
                                );
                            }
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn the_layout_holds_each_centroid_in_its_lane() {
        // K = 3 over 8 lanes, dim 2: group 0, feature j, lane c.
        let c = Columns::with_lanes(&[1.0, 2.0, 3.0, 4.0, 5.0, 6.0], 2, 8);
        assert_eq!(c.data.len(), 16);
        assert_eq!(&c.data[..3], &[1.0, 3.0, 5.0]);
        assert_eq!(&c.data[8..11], &[2.0, 4.0, 6.0]);
        assert!(c.data[3..8].iter().chain(&c.data[11..]).all(|&v| v == 0.0));
    }
}
