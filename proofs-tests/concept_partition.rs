//! Concept formation (Definition "Concept Formation in State Space",
//! `ccf`, paper lines 163-167): the concepts `C_1, ..., C_K` are disjoint and
//! cover the state space, so every state belongs to exactly one concept.
//! With K-means (line 169; docs/method.md §3.1) a state's concept is its
//! nearest centroid in the L2 metric of the standardised features, the first
//! one on ties: a total, deterministic function of the state, which these
//! tests check on states inside and outside the fitting sample, together with
//! the standardisation (weights `1 / std_j^2` of the sample) and the
//! centroids (each the mean of the sample states assigned to it).

use hirl_core::concept::{ConceptMap, KMeansConceptParams};
use proptest::prelude::*;
use rand::{Rng, SeedableRng};

/// `n` states around `k` random centres in `dim` dimensions, feature j on scale `10^j`.
fn blobs(n: usize, k: usize, dim: usize, seed: u64) -> Vec<f32> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let centres: Vec<f32> = (0..k * dim)
        .map(|i| rng.gen_range(-10.0..10.0f32) * 10f32.powi((i % dim) as i32))
        .collect();
    (0..n * dim)
        .map(|i| {
            let (p, j) = (i / dim, i % dim);
            centres[(p % k) * dim + j] + rng.gen_range(-0.3..0.3f32) * 10f32.powi(j as i32)
        })
        .collect()
}

/// The weighted squared distance the concepts use.
fn dist(x: &[f32], c: &[f32], w: &[f32]) -> f64 {
    x.iter()
        .zip(c)
        .zip(w)
        .map(|((&xi, &ci), &wi)| f64::from(wi) * (f64::from(xi) - f64::from(ci)).powi(2))
        .sum()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    /// Every state, in or out of the sample, gets exactly one concept in
    /// 0..K, the same one on every call and in a batch, and it is a nearest
    /// centroid; fitting twice with one seed gives the same partition.
    #[test]
    fn claim_concepts_partition_the_state_space(
        k in 1usize..=5,
        dim in 1usize..=4,
        seed in any::<u64>(),
        queries in proptest::collection::vec(-2e3..2e3f32, 4 * 30),
    ) {
        let n = 60;
        let states = blobs(n, k, dim, seed);
        let params = KMeansConceptParams::new(k).seed(seed);
        let map = params.fit(&states, dim).unwrap();
        prop_assert_eq!(map.n_concepts(), k);
        prop_assert_eq!(&map, &params.fit(&states, dim).unwrap());
        let queries = &queries[..30 * dim];
        let all: Vec<f32> = states.iter().chain(queries).copied().collect();
        let mut batch = vec![usize::MAX; all.len() / dim];
        map.assign_batch(&all, &mut batch).unwrap();
        for (i, x) in all.chunks_exact(dim).enumerate() {
            let c = map.assign(x).unwrap();
            prop_assert!(c < k);
            prop_assert_eq!(c, map.assign(x).unwrap());
            prop_assert_eq!(c, batch[i]);
            let d = dist(x, map.centroid(c), map.weights());
            for j in 0..k {
                let dj = dist(x, map.centroid(j), map.weights());
                prop_assert!(d <= dj * (1.0 + 1e-5) + 1e-9, "state {} in concept {} at {} but concept {} at {}", i, c, d, j, dj);
            }
        }
    }

    /// The metric is the L2 distance of standardised features (weights
    /// 1 / std_j^2 of the fitting sample, 1 for a constant feature), and each
    /// centroid is the mean of the sample states it holds (Lloyd's fixed point).
    #[test]
    fn claim_concepts_standardise_and_centroids_are_means(
        k in 1usize..=4,
        dim in 1usize..=3,
        seed in any::<u64>(),
    ) {
        let n = 80;
        let mut states = blobs(n, k, dim, seed);
        if dim > 1 {
            // A constant feature keeps scale 1.
            states.iter_mut().skip(dim - 1).step_by(dim).for_each(|x| *x = 7.0);
        }
        let map = KMeansConceptParams::new(k).seed(seed).fit(&states, dim).unwrap();
        for j in 0..dim {
            let col: Vec<f64> = states.iter().skip(j).step_by(dim).map(|&x| f64::from(x)).collect();
            let mean = col.iter().sum::<f64>() / n as f64;
            let sd = (col.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64).sqrt();
            let want = if sd > 1e-12 { 1.0 / (sd * sd) } else { 1.0 };
            let got = f64::from(map.weights()[j]);
            prop_assert!((got - want).abs() <= 1e-4 * want, "weight {}: {} vs {}", j, got, want);
        }
        let mut labels = vec![0; n];
        map.assign_batch(&states, &mut labels).unwrap();
        // The inertia is the mean squared standardised distance to the nearest centroid.
        let inertia: f64 = states.chunks_exact(dim).zip(&labels).map(|(x, &c)| dist(x, map.centroid(c), map.weights())).sum::<f64>() / n as f64;
        prop_assert!((map.inertia() - inertia).abs() <= 1e-3 * (1.0 + inertia), "inertia {} vs {}", map.inertia(), inertia);
        for c in 0..k {
            let members: Vec<usize> = (0..n).filter(|&i| labels[i] == c).collect();
            if members.is_empty() {
                continue;
            }
            for j in 0..dim {
                let m = members.iter().map(|&i| f64::from(states[i * dim + j])).sum::<f64>() / members.len() as f64;
                let scale = 1.0 / f64::from(map.weights()[j]).sqrt();
                let got = f64::from(map.centroid(c)[j]);
                prop_assert!((got - m).abs() <= 1e-2 * scale, "centroid {} dim {}: {} vs mean {}", c, j, got, m);
            }
        }
    }
}
