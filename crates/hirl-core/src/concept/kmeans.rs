//! K-means concepts (docs/method.md §3.1): linfa-clustering K-means (k-means++ init)
//! on standardised features, nearest centroid in L2 on the same features.
//!
//! Standardisation uses the mean and standard deviation of the fitting sample
//! (a feature with zero spread keeps scale 1, as scikit-learn's StandardScaler
//! does), so that one large-scale feature does not decide every cluster.
//! Assignment is done in raw coordinates with per-feature weights
//! `w_j = 1 / std_j^2`, which is the same L2 distance on standardised features
//! without standardising each query.

use super::distances::Columns;
use super::lane_l2::LaneL2;
use super::{ConceptError, ConceptMap, ConceptRemap};
use linfa::prelude::*;
use linfa_clustering::KMeans;
use linfa_nn::distance::{Distance, L2Dist};
use ndarray::Array2;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::sync::OnceLock;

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
    /// Arithmetic of the fit (default f64; f32 fits large samples such as
    /// pixel frames without a copy, see [`FitPrecision`]).
    #[serde(default)]
    pub precision: FitPrecision,
}

/// The arithmetic linfa's K-means runs in.
///
/// - `F64` (the default): linfa on an f64 copy of the (standardised) sample
///   with its own L2 distance.
/// - `F32`: linfa on the f32 sample itself (a view when not standardising,
///   one standardised f32 copy otherwise) with [`LaneL2`], a squared L2
///   distance summed in 16 vector lanes. For 5,000 Atari frames this avoids
///   1.13 GB of f64 copy and runs the fit several times faster; sums are
///   taken in another order and precision, so the centroids differ in their
///   last bits from the f64 fit's.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FitPrecision {
    /// linfa in f64 on a copy of the sample.
    #[default]
    F64,
    /// linfa in f32 on the sample in place.
    F32,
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
            precision: FitPrecision::F64,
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

    /// Sets the arithmetic of the fit.
    pub fn precision(mut self, precision: FitPrecision) -> Self {
        self.precision = precision;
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
        let (centroids, inertia) = match self.precision {
            FitPrecision::F64 => self.lloyd_f64(states, dim, &mean, &scale)?,
            FitPrecision::F32 => self.lloyd_f32(states, dim, &mean, &scale)?,
        };
        if centroids.iter().any(|x| !x.is_finite()) {
            return Err(ConceptError::Fit("a centroid is not finite".into()));
        }
        let weights = scale.iter().map(|s| (1.0 / (s * s)) as f32).collect();
        Ok(KMeansConcepts {
            dim,
            n_concepts: self.n_concepts,
            centroids,
            weights,
            inertia,
            columns: OnceLock::new(),
        })
    }

    /// linfa's K-means on `data` (`[n, dim]`) with distance `dist`: the
    /// centroids in raw coordinates (`[K, dim]`, undoing `mean` and `scale`)
    /// and the inertia.
    fn lloyd<F: linfa::Float + Into<f64>, D: Distance<F> + std::fmt::Debug>(
        &self,
        data: ndarray::ArrayView2<'_, F>,
        dist: D,
        mean: &[f64],
        scale: &[f64],
    ) -> Result<(Vec<f32>, f64), ConceptError> {
        let dim = data.ncols();
        let rng = ChaCha8Rng::seed_from_u64(self.seed);
        let model = KMeans::params_with(self.n_concepts, rng, dist)
            .max_n_iterations(self.max_iter)
            .tolerance(F::cast(self.tolerance))
            .n_runs(self.n_runs)
            .fit(&DatasetBase::from(data))
            .map_err(|e| ConceptError::Fit(e.to_string()))?;
        let c = model.centroids();
        let centroids = (0..self.n_concepts * dim)
            .map(|i| {
                let v: f64 = c[[i / dim, i % dim]].into();
                (v * scale[i % dim] + mean[i % dim]) as f32
            })
            .collect();
        Ok((centroids, model.inertia().into()))
    }

    /// f64: linfa's own L2 distance on a standardised f64 copy.
    fn lloyd_f64(
        &self,
        states: &[f32],
        dim: usize,
        mean: &[f64],
        scale: &[f64],
    ) -> Result<(Vec<f32>, f64), ConceptError> {
        let n = states.len() / dim;
        let data = Array2::from_shape_fn((n, dim), |(i, j)| {
            (f64::from(states[i * dim + j]) - mean[j]) / scale[j]
        });
        self.lloyd(data.view(), L2Dist, mean, scale)
    }

    /// f32: [`LaneL2`] on the sample itself when `mean` and `scale` are the
    /// identity, else on one standardised f32 copy.
    fn lloyd_f32(
        &self,
        states: &[f32],
        dim: usize,
        mean: &[f64],
        scale: &[f64],
    ) -> Result<(Vec<f32>, f64), ConceptError> {
        let n = states.len() / dim;
        let identity = mean.iter().all(|&m| m == 0.0) && scale.iter().all(|&s| s == 1.0);
        let copy: Vec<f32>;
        let data = if identity {
            states
        } else {
            copy = states
                .chunks_exact(dim)
                .flat_map(|s| {
                    s.iter()
                        .zip(mean.iter().zip(scale))
                        .map(|(&x, (&m, &sc))| ((f64::from(x) - m) / sc) as f32)
                })
                .collect();
            &copy
        };
        let view = ndarray::ArrayView2::from_shape((n, dim), data)
            .map_err(|e| ConceptError::Fit(e.to_string()))?;
        self.lloyd(view, LaneL2, mean, scale)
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
#[derive(Clone, Serialize, Deserialize)]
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
    /// The centroids laid out for the distance pass, made on first use.
    #[serde(skip)]
    columns: OnceLock<Columns>,
}

impl PartialEq for KMeansConcepts {
    /// The map itself (shape, centroids, weights, inertia), not its layout.
    fn eq(&self, other: &Self) -> bool {
        (
            self.dim,
            self.n_concepts,
            &self.centroids,
            &self.weights,
            self.inertia,
        ) == (
            other.dim,
            other.n_concepts,
            &other.centroids,
            &other.weights,
            other.inertia,
        )
    }
}

impl std::fmt::Debug for KMeansConcepts {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("KMeansConcepts")
            .field("dim", &self.dim)
            .field("n_concepts", &self.n_concepts)
            .field("centroids", &self.centroids)
            .field("weights", &self.weights)
            .field("inertia", &self.inertia)
            .finish()
    }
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
            columns: OnceLock::new(),
        }
    }

    fn columns(&self) -> &Columns {
        self.columns
            .get_or_init(|| Columns::new(&self.centroids, self.dim))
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
        self.columns().distances(weights, x, &mut d);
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
        self.columns().distances(&self.weights, states, &mut dist);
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

impl crate::checkpoint::Persist for KMeansConcepts {
    fn persist(
        &mut self,
        ar: &mut crate::checkpoint::Archive,
    ) -> Result<(), crate::checkpoint::CheckpointError> {
        ar.slice("centroids", &mut self.centroids)?;
        self.columns = OnceLock::new();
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

    /// Frame-like states: three 200-pixel patterns in [0, 255] plus noise.
    fn frames(n: usize, seed: u64) -> Vec<f32> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        (0..n * 200)
            .map(|e| {
                let (i, j) = (e / 200, e % 200);
                let base = ((j * (i % 3 + 1) * 41) % 256) as f32;
                (base + rng.gen_range(-20.0..20.0)).clamp(0.0, 255.0)
            })
            .collect()
    }

    #[test]
    fn f32_fit_finds_the_f64_fits_clusters_and_lloyds_fixed_point() {
        for (x, dim, standardise) in [(blobs(300, 1), 2, true), (frames(300, 2), 200, false)] {
            let p = KMeansConceptParams::new(3).seed(7).standardise(standardise);
            let m64 = p.fit(&x, dim).unwrap();
            let m32 = p.precision(FitPrecision::F32).fit(&x, dim).unwrap();
            assert_ne!(m32, m64, "the f32 fit is not the f64 one");
            let n = x.len() / dim;
            let (mut l32, mut l64) = (vec![0; n], vec![0; n]);
            m32.assign_batch(&x, &mut l32).unwrap();
            m64.assign_batch(&x, &mut l64).unwrap();
            for i in 0..n {
                assert_eq!(l32[i], l32[i % 3], "f32: point {i} not with its cluster");
                assert_eq!(l64[i], l64[i % 3], "f64: point {i} not with its cluster");
            }
            let distinct: std::collections::BTreeSet<_> = l32.iter().collect();
            assert_eq!(distinct.len(), 3);
            // Each f32 centroid is the mean of its members (Lloyd's fixed
            // point) and the f64 fit's centroid of the same members.
            for k in 0..3 {
                let members: Vec<_> = (0..n).filter(|&i| l32[i] == k).collect();
                let k64 = l64[members[0]];
                for j in 0..dim {
                    let mean = members
                        .iter()
                        .map(|&i| f64::from(x[i * dim + j]))
                        .sum::<f64>()
                        / members.len() as f64;
                    let scale = mean.abs().max(1.0);
                    let (c32, c64) = (m32.centroid(k)[j], m64.centroid(k64)[j]);
                    assert!(
                        (f64::from(c32) - mean).abs() < 1e-4 * scale,
                        "{c32} vs mean {mean}"
                    );
                    assert!(
                        (f64::from(c64) - mean).abs() < 1e-4 * scale,
                        "{c64} vs mean {mean}"
                    );
                }
            }
            assert!((m32.inertia() - m64.inertia()).abs() < 1e-4 * m64.inertia());
        }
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
            columns: OnceLock::new(),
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
        // An assignment before the load lays out the placeholder's centroids;
        // the loaded map must assign with its own.
        assert_eq!(back.assign(&x[..2]).unwrap(), 0);
        crate::checkpoint::Archive::load(&mut back, &bytes).unwrap();
        assert_eq!(back, m);
        let (mut a, mut b) = (vec![0; 60], vec![0; 60]);
        m.assign_batch(&x, &mut a).unwrap();
        back.assign_batch(&x, &mut b).unwrap();
        assert_eq!(a, b);
        assert!(
            a.iter().any(|&c| c != 0),
            "the blobs fall in several concepts"
        );
    }
}
