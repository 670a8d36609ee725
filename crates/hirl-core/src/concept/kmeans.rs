//! K-means concepts (docs/method.md §3.1): linfa-clustering K-means (k-means++ init)
//! on standardised features, nearest centroid in L2 on the same features.
//!
//! Standardisation uses the mean and standard deviation of the fitting sample
//! (a feature with zero spread keeps scale 1, as scikit-learn's StandardScaler
//! does), so that one large-scale feature does not decide every cluster.
//! Assignment is done in raw coordinates with per-feature weights
//! `w_j = 1 / std_j^2`, which is the same L2 distance on standardised features
//! without standardising each query.

use super::{ConceptError, ConceptMap, ConceptRemap};
use linfa::prelude::*;
use linfa_clustering::KMeans;
use ndarray::Array2;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// Hyperparameters of K-means concept formation, checked by [`fit`](Self::fit).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[must_use]
pub struct KMeansConceptParams {
    /// Number of concepts K (>= 1, and at most the number of distinct fitting states).
    pub n_concepts: usize,
    /// Seed of the k-means++ initialisation.
    pub seed: u64,
    /// Maximum Lloyd iterations per run (>= 1; default 300, as scikit-learn).
    pub max_iter: u64,
    /// Convergence tolerance on centroid movement (> 0; default 1e-4).
    pub tolerance: f64,
    /// Independent k-means++ restarts, best inertia kept (>= 1; default 1,
    /// scikit-learn's `n_init="auto"` for k-means++).
    pub n_runs: usize,
    /// Standardise features before clustering (default true; docs/method.md §3.1).
    pub standardise: bool,
}

impl KMeansConceptParams {
    /// Defaults for `n_concepts` concepts.
    pub fn new(n_concepts: usize) -> Self {
        Self {
            n_concepts,
            seed: 0,
            max_iter: 300,
            tolerance: 1e-4,
            n_runs: 1,
            standardise: true,
        }
    }

    /// Sets the seed.
    pub fn seed(mut self, seed: u64) -> Self {
        self.seed = seed;
        self
    }

    /// Sets the maximum number of iterations.
    pub fn max_iter(mut self, max_iter: u64) -> Self {
        self.max_iter = max_iter;
        self
    }

    /// Sets the number of restarts.
    pub fn n_runs(mut self, n_runs: usize) -> Self {
        self.n_runs = n_runs;
        self
    }

    /// Turns feature standardisation on or off.
    pub fn standardise(mut self, on: bool) -> Self {
        self.standardise = on;
        self
    }

    /// Checks every field that does not depend on the data.
    pub fn check(&self) -> Result<(), ConceptError> {
        if self.n_concepts == 0 {
            return Err(ConceptError::ZeroConcepts);
        }
        if self.max_iter == 0 {
            return Err(ConceptError::OutOfRange {
                name: "max_iter",
                value: 0.0,
                range: ">= 1",
            });
        }
        if !(self.tolerance > 0.0 && self.tolerance.is_finite()) {
            return Err(ConceptError::OutOfRange {
                name: "tolerance",
                value: self.tolerance,
                range: "(0, inf)",
            });
        }
        if self.n_runs == 0 {
            return Err(ConceptError::OutOfRange {
                name: "n_runs",
                value: 0.0,
                range: ">= 1",
            });
        }
        Ok(())
    }

    /// Fits K concepts to the row-major sample `states` of `[n, dim]` states.
    pub fn fit(&self, states: &[f32], dim: usize) -> Result<KMeansConcepts, ConceptError> {
        self.check()?;
        if dim == 0 {
            return Err(ConceptError::ZeroDim);
        }
        if !states.len().is_multiple_of(dim) {
            return Err(ConceptError::DimMismatch {
                what: "states (not a multiple of dim)",
                got: states.len(),
                expected: (states.len() / dim + 1) * dim,
            });
        }
        let n = states.len() / dim;
        if self.n_concepts > n {
            return Err(ConceptError::TooFewSamples {
                k: self.n_concepts,
                n,
                what: "",
            });
        }
        if let Some(i) = states.iter().position(|x| !x.is_finite()) {
            return Err(ConceptError::NonFinite { index: i / dim });
        }
        let distinct = count_distinct(states, dim, self.n_concepts);
        if distinct < self.n_concepts {
            return Err(ConceptError::TooFewSamples {
                k: self.n_concepts,
                n: distinct,
                what: "distinct",
            });
        }

        // Standardise with the sample's mean and std.
        let mut mean = vec![0.0f64; dim];
        let mut scale = vec![1.0f64; dim];
        if self.standardise {
            for s in states.chunks_exact(dim) {
                for (m, &x) in mean.iter_mut().zip(s) {
                    *m += f64::from(x);
                }
            }
            mean.iter_mut().for_each(|m| *m /= n as f64);
            let mut var = vec![0.0f64; dim];
            for s in states.chunks_exact(dim) {
                for ((v, &x), &m) in var.iter_mut().zip(s).zip(&mean) {
                    *v += (f64::from(x) - m).powi(2);
                }
            }
            for (sc, v) in scale.iter_mut().zip(&var) {
                let sd = (v / n as f64).sqrt();
                *sc = if sd > 1e-12 { sd } else { 1.0 };
            }
        }
        let data = Array2::from_shape_fn((n, dim), |(i, j)| {
            (f64::from(states[i * dim + j]) - mean[j]) / scale[j]
        });
        let dataset = DatasetBase::from(data);
        let rng = ChaCha8Rng::seed_from_u64(self.seed);
        let model = KMeans::params_with_rng(self.n_concepts, rng)
            .max_n_iterations(self.max_iter)
            .tolerance(self.tolerance)
            .n_runs(self.n_runs)
            .fit(&dataset)
            .map_err(|e| ConceptError::Fit(e.to_string()))?;
        let c = model.centroids();
        if c.iter().any(|x| !x.is_finite()) {
            return Err(ConceptError::Fit("a centroid is not finite".into()));
        }
        let mut centroids = Vec::with_capacity(self.n_concepts * dim);
        for k in 0..self.n_concepts {
            for j in 0..dim {
                centroids.push((c[[k, j]] * scale[j] + mean[j]) as f32);
            }
        }
        let weights = scale.iter().map(|s| (1.0 / (s * s)) as f32).collect();
        Ok(KMeansConcepts {
            dim,
            n_concepts: self.n_concepts,
            centroids,
            weights,
            inertia: model.inertia(),
        })
    }
}

/// Counts distinct rows, stopping once `enough` have been seen.
fn count_distinct(states: &[f32], dim: usize, enough: usize) -> usize {
    let mut seen: Vec<&[f32]> = Vec::with_capacity(enough);
    for s in states.chunks_exact(dim) {
        if !seen.contains(&s) {
            seen.push(s);
            if seen.len() >= enough {
                break;
            }
        }
    }
    seen.len()
}

/// K concepts given by centroids; a state belongs to the concept of its
/// nearest centroid (standardised L2, first index on ties).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct KMeansConcepts {
    dim: usize,
    n_concepts: usize,
    /// Centroids in raw state coordinates, row-major `[K, dim]`.
    centroids: Vec<f32>,
    /// Per-feature weights `1 / std_j^2` of the fitting sample.
    weights: Vec<f32>,
    /// Mean (over the fitting sample) squared standardised distance to the
    /// nearest centroid at fit time: linfa's inertia, which divides by n.
    inertia: f64,
}

impl KMeansConcepts {
    /// A map of the right shape with zero centroids and unit weights, to be
    /// overwritten by a checkpoint.
    pub fn placeholder(n_concepts: usize, dim: usize) -> Self {
        Self {
            dim,
            n_concepts,
            centroids: vec![0.0; n_concepts * dim],
            weights: vec![1.0; dim],
            inertia: 0.0,
        }
    }

    /// Centroid of concept `k` in raw state coordinates.
    pub fn centroid(&self, k: usize) -> &[f32] {
        &self.centroids[k * self.dim..(k + 1) * self.dim]
    }

    /// K-means inertia at fit time: the mean squared standardised distance of
    /// the fitting states to their nearest centroid.
    pub fn inertia(&self) -> f64 {
        self.inertia
    }

    /// Per-feature weights `1/std^2` used by the distance.
    pub fn weights(&self) -> &[f32] {
        &self.weights
    }

    /// Nearest concept of `x` and its weighted squared distance, using `weights`.
    fn nearest(&self, x: &[f32], weights: &[f32]) -> (usize, f32) {
        let mut d = vec![0.0f32; self.n_concepts];
        batch_distances(&self.centroids, weights, x, &mut d);
        argmin_first(&d)
    }

    /// Fits a new map with `params` on `states` and relates its concepts to
    /// this one's by nearest centroid (in the new map's standardised metric).
    pub fn refit(
        &self,
        states: &[f32],
        params: &KMeansConceptParams,
    ) -> Result<(KMeansConcepts, ConceptRemap), ConceptError> {
        let new = params.fit(states, self.dim)?;
        let new_to_old = (0..new.n_concepts)
            .map(|j| self.nearest(new.centroid(j), &new.weights).0)
            .collect();
        let old_to_new = (0..self.n_concepts)
            .map(|i| new.nearest(self.centroid(i), &new.weights).0)
            .collect();
        Ok((
            new,
            ConceptRemap {
                new_to_old,
                old_to_new,
            },
        ))
    }
}

impl ConceptMap for KMeansConcepts {
    fn n_concepts(&self) -> usize {
        self.n_concepts
    }

    fn dim(&self) -> usize {
        self.dim
    }

    fn assign(&self, state: &[f32]) -> Result<usize, ConceptError> {
        if state.len() != self.dim {
            return Err(ConceptError::DimMismatch {
                what: "state",
                got: state.len(),
                expected: self.dim,
            });
        }
        let (k, d) = self.nearest(state, &self.weights);
        if d.is_finite() {
            Ok(k)
        } else {
            Err(ConceptError::NonFinite { index: 0 })
        }
    }

    fn assign_batch(&self, states: &[f32], out: &mut [usize]) -> Result<(), ConceptError> {
        if states.len() != out.len() * self.dim {
            return Err(ConceptError::DimMismatch {
                what: "states",
                got: states.len(),
                expected: out.len() * self.dim,
            });
        }
        let k = self.n_concepts;
        let mut dist = vec![0.0f32; out.len() * k];
        batch_distances(&self.centroids, &self.weights, states, &mut dist);
        for (i, (o, d)) in out.iter_mut().zip(dist.chunks_exact(k)).enumerate() {
            let (best, d) = argmin_first(d);
            if !d.is_finite() {
                return Err(ConceptError::NonFinite { index: i });
            }
            *o = best;
        }
        Ok(())
    }
}

/// The first index of the smallest value and the value (`(0, inf)` when
/// none is below infinity: a NaN distance is never the nearest).
fn argmin_first(d: &[f32]) -> (usize, f32) {
    let mut best = (0, f32::INFINITY);
    for (k, &v) in d.iter().enumerate() {
        if v < best.1 {
            best = (k, v);
        }
    }
    best
}

/// States whose sums advance together (one register of lanes each).
const ROWS: usize = 8;

/// `dist[i, k] = sum_j w_j (x_ij - c_kj)^2` for every state `i` of `states`
/// and centroid `k` of `centroids` (`[K, dim]`), each sum taken in one fixed
/// order with fixed roundings: `j` ascending, `t = x_ij - c_kj`, `(w_j * t)
/// * t` added to the running sum (the plain per-pair loop's bits).
///
/// The work is laid out as a matrix product: the centroids transposed into
/// groups of `L` columns (`[group, dim, L]`, zero-padded), and for each
/// group and block of [`ROWS`] states one running sum per (state, centroid)
/// pair, held in registers while `j` runs, so that `ROWS * L` independent
/// sums advance side by side in vector lanes instead of one dependent chain
/// per pair. `L` is 16 with AVX-512, 8 with AVX2 (chosen at run time).
fn batch_distances(centroids: &[f32], weights: &[f32], states: &[f32], dist: &mut [f32]) {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx512f") {
            // SAFETY: the CPU has AVX-512F (checked above), all the body needs.
            unsafe { batch_distances_avx512(centroids, weights, states, dist) };
            return;
        }
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2 (checked above), all the body needs.
            unsafe { batch_distances_avx2(centroids, weights, states, dist) };
            return;
        }
    }
    batch_distances_body::<8>(centroids, weights, states, dist);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn batch_distances_avx512(
    centroids: &[f32],
    weights: &[f32],
    states: &[f32],
    dist: &mut [f32],
) {
    batch_distances_body::<16>(centroids, weights, states, dist);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn batch_distances_avx2(
    centroids: &[f32],
    weights: &[f32],
    states: &[f32],
    dist: &mut [f32],
) {
    batch_distances_body::<8>(centroids, weights, states, dist);
}

/// The body of [`batch_distances`] with `L` lanes per group: element-wise
/// lane arithmetic only (no fused multiply-add, no reassociation), so every
/// instruction set gives the same bits.
#[inline(always)]
fn batch_distances_body<const L: usize>(
    centroids: &[f32],
    weights: &[f32],
    states: &[f32],
    dist: &mut [f32],
) {
    let dim = weights.len();
    let k = centroids.len() / dim;
    let n = states.len() / dim;
    let groups = k.div_ceil(L);
    let mut columns = vec![[0.0f32; L]; groups * dim];
    for (c, centroid) in centroids.chunks_exact(dim).enumerate() {
        for (j, &v) in centroid.iter().enumerate() {
            columns[(c / L) * dim + j][c % L] = v;
        }
    }
    for (g, column) in columns.chunks_exact(dim).enumerate() {
        let lanes = L.min(k - g * L);
        for i0 in (0..n).step_by(ROWS) {
            let r = ROWS.min(n - i0);
            let rows: [&[f32]; ROWS] = std::array::from_fn(|i| {
                let at = (i0 + i.min(r - 1)) * dim;
                &states[at..at + dim]
            });
            let mut acc = [[0.0f32; L]; ROWS];
            for (j, (&w, c)) in weights.iter().zip(column).enumerate() {
                for (sum, row) in acc.iter_mut().zip(&rows) {
                    let x = row[j];
                    for l in 0..L {
                        let t = x - c[l];
                        sum[l] += w * t * t;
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

impl crate::checkpoint::Persist for KMeansConcepts {
    fn persist(
        &mut self,
        ar: &mut crate::checkpoint::Archive,
    ) -> Result<(), crate::checkpoint::CheckpointError> {
        ar.slice("centroids", &mut self.centroids)?;
        ar.slice("weights", &mut self.weights)?;
        ar.val("inertia", &mut self.inertia)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::Rng;

    /// Three well-separated blobs in 2-D, the second feature on a 1000x scale.
    fn blobs(n: usize, seed: u64) -> Vec<f32> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let centres = [(0.0f32, 0.0f32), (5.0, 5000.0), (-5.0, 3000.0)];
        let mut v = Vec::new();
        for i in 0..n {
            let (cx, cy) = centres[i % 3];
            v.push(cx + rng.gen_range(-0.5..0.5));
            v.push(cy + rng.gen_range(-500.0..500.0));
        }
        v
    }

    #[test]
    fn recovers_blobs_and_assigns_consistently() {
        let x = blobs(300, 1);
        let m = KMeansConceptParams::new(3).seed(7).fit(&x, 2).unwrap();
        let mut labels = vec![0; 300];
        m.assign_batch(&x, &mut labels).unwrap();
        for i in 0..300 {
            assert_eq!(labels[i], labels[i % 3], "point {i} not with its blob");
            assert_eq!(m.assign(&x[2 * i..2 * i + 2]).unwrap(), labels[i]);
        }
        let distinct: std::collections::BTreeSet<_> = labels.iter().collect();
        assert_eq!(distinct.len(), 3);
    }

    #[test]
    fn same_seed_same_concepts() {
        let x = blobs(90, 2);
        let a = KMeansConceptParams::new(4).seed(3).fit(&x, 2).unwrap();
        let b = KMeansConceptParams::new(4).seed(3).fit(&x, 2).unwrap();
        assert_eq!(a, b);
    }

    #[test]
    fn refit_maps_matching_clusters() {
        let x = blobs(300, 3);
        let a = KMeansConceptParams::new(3).seed(1).fit(&x, 2).unwrap();
        let (b, remap) = a
            .refit(&blobs(300, 4), &KMeansConceptParams::new(3).seed(9))
            .unwrap();
        for j in 0..3 {
            let old = remap.new_to_old[j];
            assert_eq!(remap.old_to_new[old], j);
            assert_eq!(a.assign(b.centroid(j)).unwrap(), old);
        }
    }

    /// The plain per-pair loop that `batch_distances` must reproduce bit for bit.
    fn direct_distance(x: &[f32], c: &[f32], w: &[f32]) -> f32 {
        let mut d = 0.0f32;
        for ((&xi, &ci), &wi) in x.iter().zip(c).zip(w) {
            let t = xi - ci;
            d += wi * t * t;
        }
        d
    }

    #[test]
    fn batch_distances_are_the_per_pair_sums_bit_for_bit() {
        // K = 1, 8, 10, 17 (one lane group, exactly one of 8, a partial
        // second, a third); 1, 7, 8, 9, 17 states (a partial block of ROWS,
        // exactly one, one and a partial, two and a partial); dim 37, values
        // over several magnitudes. The dispatching function and both lane
        // widths of the body (whatever this CPU runs).
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let dim = 37;
        type Body = fn(&[f32], &[f32], &[f32], &mut [f32]);
        let paths: [(&str, Body); 3] = [
            ("dispatch", batch_distances),
            ("8 lanes", batch_distances_body::<8>),
            ("16 lanes", batch_distances_body::<16>),
        ];
        for k in [1, 8, 10, 17] {
            let centroids: Vec<f32> = (0..k * dim).map(|_| rng.gen_range(-300.0..300.0)).collect();
            let weights: Vec<f32> = (0..dim).map(|_| rng.gen_range(1e-3..4.0)).collect();
            for n in [1, 7, 8, 9, 17] {
                let states: Vec<f32> = (0..n * dim).map(|_| rng.gen_range(-300.0..300.0)).collect();
                for (name, path) in paths {
                    let mut got = vec![f32::NAN; n * k];
                    path(&centroids, &weights, &states, &mut got);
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
                                "{name}: k {k} n {n} row {i} centroid {c}"
                            );
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn the_nearest_is_the_first_of_equal_centroids_and_never_a_nan() {
        assert_eq!(argmin_first(&[3.0, 1.0, 1.0, 2.0]), (1, 1.0));
        assert_eq!(argmin_first(&[f32::NAN, 2.0, f32::NAN]), (1, 2.0));
        let (k, d) = argmin_first(&[f32::NAN, f32::INFINITY]);
        assert_eq!(k, 0);
        assert!(d.is_infinite());
        // Through assign_batch: concepts 1 and 2 have the same centroid.
        let m = KMeansConcepts {
            dim: 1,
            n_concepts: 3,
            centroids: vec![-5.0, 2.0, 2.0],
            weights: vec![1.0],
            inertia: 0.0,
        };
        let mut out = vec![9; 3];
        m.assign_batch(&[1.9, 2.1, -4.0], &mut out).unwrap();
        assert_eq!(out, vec![1, 1, 0]);
    }

    #[test]
    fn assign_batch_is_assign_per_row_and_checks_the_length() {
        let x = blobs(30, 5);
        let m = KMeansConceptParams::new(3).fit(&x, 2).unwrap();
        let mut out = vec![usize::MAX; 5];
        m.assign_batch(&x[..10], &mut out).unwrap();
        let want: Vec<usize> = x[..10].chunks(2).map(|s| m.assign(s).unwrap()).collect();
        assert_eq!(out, want);
        // 3 rows of dim 2 need 6 values, not 5 (= 3 + 2) or 7.
        let mut three = vec![0; 3];
        for n in [5, 7] {
            assert_eq!(
                m.assign_batch(&x[..n], &mut three),
                Err(ConceptError::DimMismatch {
                    what: "states",
                    got: n,
                    expected: 6
                })
            );
        }
    }

    #[test]
    fn tolerance_must_be_positive_and_finite() {
        for bad in [0.0, -1.0, f64::INFINITY, f64::NAN] {
            let p = KMeansConceptParams {
                tolerance: bad,
                ..KMeansConceptParams::new(2)
            };
            assert!(
                matches!(
                    p.check(),
                    Err(ConceptError::OutOfRange {
                        name: "tolerance",
                        ..
                    })
                ),
                "tolerance {bad} accepted"
            );
        }
        let ok = KMeansConceptParams {
            tolerance: 1e-3,
            ..KMeansConceptParams::new(2)
        };
        assert_eq!(ok.check(), Ok(()));
    }

    #[test]
    fn bad_inputs_are_typed_errors() {
        let x = blobs(30, 5);
        assert_eq!(
            KMeansConceptParams::new(0).fit(&x, 2),
            Err(ConceptError::ZeroConcepts)
        );
        assert!(matches!(
            KMeansConceptParams::new(31).fit(&x, 2),
            Err(ConceptError::TooFewSamples { k: 31, n: 30, .. })
        ));
        assert!(matches!(
            KMeansConceptParams::new(3).fit(&[1.0, 1.0, 1.0, 1.0, 1.0, 1.0], 2),
            Err(ConceptError::TooFewSamples {
                what: "distinct",
                ..
            })
        ));
        assert!(matches!(
            KMeansConceptParams::new(2).fit(&x[..5], 2),
            Err(ConceptError::DimMismatch { .. })
        ));
        let mut bad = x.clone();
        bad[7] = f32::NAN;
        assert_eq!(
            KMeansConceptParams::new(2).fit(&bad, 2),
            Err(ConceptError::NonFinite { index: 3 })
        );
        let m = KMeansConceptParams::new(2).fit(&x, 2).unwrap();
        assert!(matches!(
            m.assign(&[1.0]),
            Err(ConceptError::DimMismatch { .. })
        ));
        assert!(matches!(
            m.assign(&[f32::NAN, 0.0]),
            Err(ConceptError::NonFinite { .. })
        ));
        let mut out = vec![0; 2];
        assert!(matches!(
            m.assign_batch(&[0.0; 3], &mut out),
            Err(ConceptError::DimMismatch { .. })
        ));
        assert!(KMeansConceptParams::new(2)
            .n_runs(0)
            .fit(&x, 2)
            .unwrap_err()
            .to_string()
            .contains("n_runs"));
        assert!(KMeansConceptParams::new(2)
            .max_iter(0)
            .fit(&x, 2)
            .unwrap_err()
            .to_string()
            .contains("max_iter"));
    }

    #[test]
    fn edge_cases_of_fit_and_assign() {
        let x = blobs(30, 6);
        let mut p = KMeansConceptParams::new(2);
        p.tolerance = 0.0;
        assert!(p.fit(&x, 2).unwrap_err().to_string().contains("tolerance"));
        p.tolerance = f64::NAN;
        assert!(p.fit(&x, 2).is_err());
        assert_eq!(
            KMeansConceptParams::new(2).fit(&x[..5], 2),
            Err(ConceptError::DimMismatch {
                what: "states (not a multiple of dim)",
                got: 5,
                expected: 6
            })
        );
        assert_eq!(
            KMeansConceptParams::new(2).fit(&x, 0),
            Err(ConceptError::ZeroDim)
        );
        // K = n distinct states is allowed: each state is its own concept.
        let four = [0.0f32, 0.0, 1.0, 0.0, 0.0, 1.0, 5.0, 5.0];
        let m = KMeansConceptParams::new(4).seed(2).fit(&four, 2).unwrap();
        let mut labels = [0; 4];
        m.assign_batch(&four, &mut labels).unwrap();
        let distinct: std::collections::BTreeSet<_> = labels.iter().collect();
        assert_eq!(distinct.len(), 4);
        assert!(m.inertia().abs() < 1e-9, "{}", m.inertia());
        // Equidistant centroids: the first index wins (placeholder centroids are all 0).
        let p = KMeansConcepts::placeholder(3, 2);
        assert_eq!(p.assign(&[1.0, -1.0]).unwrap(), 0);
        assert_eq!(
            (p.n_concepts(), p.dim(), p.weights()),
            (3, 2, &[1.0f32, 1.0][..])
        );
        let mut out = [9; 2];
        p.assign_batch(&[1.0, 2.0, 3.0, 4.0], &mut out).unwrap();
        assert_eq!(out, [0, 0]);
        assert!(matches!(
            p.assign_batch(&[f32::INFINITY, 0.0, 0.0, 0.0], &mut out),
            Err(ConceptError::NonFinite { index: 0 })
        ));
    }

    #[test]
    fn concepts_round_trip_through_a_checkpoint() {
        let x = blobs(60, 8);
        let mut m = KMeansConceptParams::new(3).seed(4).fit(&x, 2).unwrap();
        let bytes = crate::checkpoint::Archive::save(&mut m).unwrap();
        let mut back = KMeansConcepts::placeholder(3, 2);
        crate::checkpoint::Archive::load(&mut back, &bytes).unwrap();
        assert_eq!(back, m);
    }
}
