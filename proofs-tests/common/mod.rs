//! Shared proptest strategies for the claim tests.
#![allow(dead_code)]

use hirl_core::tabular::FiniteMdp;
use proptest::prelude::*;

/// A probability vector of length `n`, including vectors with exact zeros.
pub fn prob_vector(n: usize) -> impl Strategy<Value = Vec<f64>> {
    proptest::collection::vec(prop_oneof![Just(0.0), 0.0..1.0f64], n).prop_map(|mut w| {
        let s: f64 = w.iter().sum();
        if s == 0.0 {
            w[0] = 1.0;
        } else {
            w.iter_mut().for_each(|x| *x /= s);
        }
        w
    })
}

/// `n` finite Q-values on a realistic scale, with ties made likely.
pub fn q_values(n: usize) -> impl Strategy<Value = Vec<f64>> {
    proptest::collection::vec(prop_oneof![Just(1.0), -100.0..100.0f64], n)
}

/// A random finite MDP with 2-6 states, 2-4 actions and the given discount range.
pub fn mdp(gamma: std::ops::Range<f64>) -> impl Strategy<Value = FiniteMdp> {
    (2usize..=6, 2usize..=4, gamma, any::<u64>())
        .prop_map(|(s, a, g, seed)| FiniteMdp::random(s, a, g, seed).expect("valid random MDP"))
}

/// Asserts `p` is a probability vector to `tol`.
pub fn assert_probability(p: &[f64], tol: f64) -> Result<(), TestCaseError> {
    for (i, &x) in p.iter().enumerate() {
        prop_assert!(x >= 0.0 && x.is_finite(), "entry {} = {} in {:?}", i, x, p);
    }
    let s: f64 = p.iter().sum();
    prop_assert!((s - 1.0).abs() <= tol, "sum {} of {:?}", s, p);
    Ok(())
}

/// Per state, the gap between the best and the second-best entry of a
/// row-major `[S, A]` Q-function (`A >= 2`).
pub fn action_gaps(q: &[f64], n_actions: usize) -> Vec<f64> {
    q.chunks_exact(n_actions)
        .map(|row| {
            let mut s = row.to_vec();
            s.sort_by(|a, b| b.partial_cmp(a).unwrap());
            s[0] - s[1]
        })
        .collect()
}
