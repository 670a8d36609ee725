//! Fixtures of the HI agents' equation tests: 2-D states in two clusters far
//! apart, so that K-means with K = 2 gives each cluster its own concept, and
//! f64 versions of the formulas the tests compare the agents with.

/// The two cluster centres.
pub const CENTRES: [[f32; 2]; 2] = [[-3.0, 2.0], [3.0, -2.5]];

/// The `i`-th state of cluster `j` (the centre plus a small fixed jitter).
pub fn state(j: usize, i: usize) -> [f32; 2] {
    let jitter = [0.0, 0.11, -0.07, 0.05, -0.13, 0.09][i % 6];
    [CENTRES[j][0] + jitter, CENTRES[j][1] - 0.6 * jitter]
}

/// States of the clusters `js`, one per entry, flat (`i`-th jitter for the `i`-th).
pub fn states(js: &[usize]) -> Vec<f32> {
    js.iter()
        .enumerate()
        .flat_map(|(i, &j)| state(j, i))
        .collect()
}

/// A fitting sample: 12 states of each cluster, interleaved.
pub fn fitting_sample() -> Vec<f32> {
    states(&[0, 1].repeat(12))
}

/// `states` times `s` (for the continuous agents, whose tanh outputs
/// saturate on the far-apart clusters; K-means standardises, so the
/// concepts are the same).
pub fn scaled(states: Vec<f32>, s: f32) -> Vec<f32> {
    states.into_iter().map(|x| x * s).collect()
}

/// `v / |v|` in f64.
pub fn unit(v: &[f64]) -> Vec<f64> {
    let n = v.iter().map(|x| x * x).sum::<f64>().sqrt();
    v.iter().map(|x| x / n).collect()
}

/// The relative difference `|a - b| / (1 + |b|)`, asserted below `tol`.
#[track_caller]
pub fn assert_close(got: f64, want: f64, tol: f64, what: &str) {
    assert!(
        (got - want).abs() <= tol * (1.0 + want.abs()),
        "{what}: agent {got} vs direct {want}"
    );
}

/// Env steps of three environment copies: the cluster of each copy's state
/// and the action it took. The copies sit in different clusters at most
/// steps; with a warm-up of 6 env steps the concepts are fitted at the
/// second step, and four steps follow the fit.
pub const COUNT_STEPS: [([usize; 3], [usize; 3]); 6] = [
    ([0, 1, 1], [0, 2, 2]),
    ([1, 0, 0], [1, 0, 0]),
    ([0, 1, 0], [1, 2, 0]),
    ([1, 1, 0], [2, 2, 1]),
    ([0, 0, 1], [0, 0, 1]),
    ([1, 0, 1], [2, 1, 2]),
];

/// Eq. 3's counts `N(cluster, a)` over [`COUNT_STEPS`] (3 actions).
pub fn direct_counts() -> [[f64; 3]; 2] {
    let mut n = [[0.0; 3]; 2];
    for (clusters, actions) in COUNT_STEPS {
        for (j, a) in clusters.into_iter().zip(actions) {
            n[j][a] += 1.0;
        }
    }
    n
}

/// Feeds [`COUNT_STEPS`] to `observe(obs, actions)` and checks that the
/// counts `counts(concept)` of each cluster's concept (`concept_of` of its
/// centre) equal [`direct_counts`], at every step after the fit, which
/// comes with the second step (the 6th warm-up state), not before.
pub fn check_counts(
    mut observe: impl FnMut(&[f32], &[usize]),
    concept_of: impl Fn(&[f32]) -> Option<usize>,
    counts: impl Fn(usize) -> Vec<f64>,
) {
    let mut want = [[0.0; 3]; 2];
    for (step, (clusters, actions)) in COUNT_STEPS.into_iter().enumerate() {
        observe(&states(&clusters), &actions);
        for (j, a) in clusters.into_iter().zip(actions) {
            want[j][a] += 1.0;
        }
        let fitted = concept_of(&state(0, 0));
        if step == 0 {
            // 3 of the 6 warm-up states: the fit waits for the 6th.
            assert_eq!(fitted, None, "fitted after 3 of the 6 warm-up states");
            continue;
        }
        let k0 = fitted.unwrap_or_else(|| panic!("not fitted after {} states", 3 * (step + 1)));
        let k1 = concept_of(&state(1, 0)).unwrap();
        assert_ne!(k0, k1, "the two clusters share a concept");
        for (j, k) in [(0, k0), (1, k1)] {
            assert_eq!(
                counts(k),
                want[j],
                "N(c, .) of cluster {j} after step {step}"
            );
        }
    }
    assert_eq!(want, direct_counts());
}
