//! Claim 1 (paper eq. 2): the fused distribution
//! `B = (1 - beta) Z + beta b` is a probability vector for every `beta` in
//! `[0, 1]` and every pair of probability vectors `Z`, `b`; and so is every
//! smoothing operator's output that HI-DQN feeds into it (paper eq. 6 and the
//! appendix table of smoothing strategies).

mod common;

use common::{assert_probability, prob_vector, q_values};
use hirl_core::fusion::{fuse, smoothing, Smoothing};
use proptest::prelude::*;

fn pair() -> impl Strategy<Value = (Vec<f64>, Vec<f64>)> {
    (1usize..=18).prop_flat_map(|n| (prob_vector(n), prob_vector(n)))
}

/// The support `top-k(s')` of eq. 6 (paper line 227): the indices of the k
/// largest entries, ties at the k-th place going to the lower index (a
/// stable sort by decreasing value), as `smoothing.rs` documents.
fn top_k_support(q: &[f64], k: usize) -> Vec<usize> {
    let mut idx: Vec<usize> = (0..q.len()).collect();
    idx.sort_by(|&i, &j| q[j].partial_cmp(&q[i]).unwrap().then(i.cmp(&j)));
    idx.truncate(k);
    idx.sort_unstable();
    idx
}

/// Eq. 6 exactly: `out` is `exp(Q(a)/tau) / sum_{a' in top-k} exp(Q(a')/tau)`
/// on the k largest entries and 0 elsewhere (finite `q`).
fn check_top_k(q: &[f64], k: usize, tau: f64, out: &[f64]) -> Result<(), TestCaseError> {
    let support = top_k_support(q, k);
    let m = support
        .iter()
        .map(|&i| q[i])
        .fold(f64::NEG_INFINITY, f64::max);
    let z: f64 = support.iter().map(|&i| ((q[i] - m) / tau).exp()).sum();
    for (i, &o) in out.iter().enumerate() {
        let want = if support.contains(&i) {
            ((q[i] - m) / tau).exp() / z
        } else {
            0.0
        };
        prop_assert!(
            (o - want).abs() <= 1e-12,
            "top-{} of {:?} at tau {}: out[{}] = {} != {} (support {:?})",
            k,
            q,
            tau,
            i,
            o,
            want,
            support
        );
    }
    Ok(())
}

proptest! {
    /// Eq. 2: B is a probability vector for any beta in [0, 1].
    #[test]
    fn claim1_fusion_is_a_probability_vector((z, b) in pair(), beta in 0.0..=1.0f64) {
        let fused = fuse(&z, &b, beta).unwrap();
        assert_probability(&fused, 1e-12)?;
    }

    /// Eq. 2 at the ends: beta = 0 is the agent's Z, beta = 1 is the belief.
    #[test]
    fn claim1_fusion_endpoints((z, b) in pair()) {
        prop_assert_eq!(fuse(&z, &b, 0.0).unwrap(), z.clone());
        prop_assert_eq!(fuse(&z, &b, 1.0).unwrap(), b);
    }

    /// The same in f32, the precision agents use.
    #[test]
    fn claim1_fusion_f32((z, b) in pair(), beta in 0.0..=1.0f32) {
        let z: Vec<f32> = z.iter().map(|&x| x as f32).collect();
        let b: Vec<f32> = b.iter().map(|&x| x as f32).collect();
        let fused: Vec<f64> = fuse(&z, &b, beta).unwrap().iter().map(|&x| f64::from(x)).collect();
        assert_probability(&fused, 1e-5)?;
    }

    /// Eq. 6 and the appendix table: softmax, top-k softmax, clipped max and
    /// clipped softmax of any finite Q row are probability vectors; top-k puts
    /// mass on exactly k actions at most.
    #[test]
    fn claim1_smoothing_operators_are_probability_vectors(
        q in (1usize..=18).prop_flat_map(q_values),
        tau in 1e-3..100.0f64,
        mass in 0.0..=1.0f64,
        k_frac in 0.0..1.0f64,
    ) {
        let n = q.len();
        let k = 1 + ((n as f64 - 1.0) * k_frac) as usize;
        let mut out = vec![0.0; n];
        for op in [Smoothing::Greedy, Smoothing::Softmax, Smoothing::TopKSoftmax { k }] {
            op.apply(&q, tau, &mut out).unwrap();
            assert_probability(&out, 1e-9)?;
        }
        smoothing::top_k_softmax(&q, k, tau, &mut out).unwrap();
        prop_assert!(out.iter().filter(|&&x| x > 0.0).count() <= k);
        check_top_k(&q, k, tau, &out)?;
        // The smoothing table (paper lines 700-720), formula by formula.
        Smoothing::Softmax.apply(&q, tau, &mut out).unwrap();
        check_top_k(&q, n, tau, &out)?;
        Smoothing::Greedy.apply(&q, tau, &mut out).unwrap();
        let first_max = top_k_support(&q, 1)[0];
        prop_assert!(out.iter().enumerate().all(|(i, &x)| x == if i == first_max { 1.0 } else { 0.0 }), "greedy {:?} -> {:?}", q, out);
        smoothing::clipped_max(&q, mass, &mut out).unwrap();
        assert_probability(&out, 1e-9)?;
        for (i, &x) in out.iter().enumerate() {
            let want = if n == 1 { 1.0 } else if i == first_max { 1.0 - mass } else { mass / (n - 1) as f64 };
            prop_assert!((x - want).abs() <= 1e-12, "clipped max {:?} at {}: {:?}", q, mass, out);
        }
        let index_set: Vec<usize> = (0..n).step_by(2).collect();
        smoothing::clipped_softmax(&q, tau, &index_set, &mut out).unwrap();
        assert_probability(&out, 1e-9)?;
        prop_assert!(out.iter().enumerate().all(|(i, &x)| i % 2 == 0 || x == 0.0));
        let sub: Vec<f64> = index_set.iter().map(|&i| q[i]).collect();
        let sub_out: Vec<f64> = index_set.iter().map(|&i| out[i]).collect();
        check_top_k(&sub, sub.len(), tau, &sub_out)?;
    }

    /// Eq. 6 (paper lines 225-228): top-k softmax is the softmax of Q/tau
    /// restricted to exactly the k largest Q-values, with ties at the k-th
    /// place broken towards the lower index; the support never holds a value
    /// below one outside it.
    #[test]
    fn claim1_top_k_support_is_exactly_the_k_largest(
        q in (1usize..=12).prop_flat_map(|n| proptest::collection::vec(prop_oneof![Just(1.0), Just(-2.0), -10.0..10.0f64], n)),
        k_frac in 0.0..1.0f64,
        tau in 0.05..20.0f64,
    ) {
        let n = q.len();
        let k = 1 + ((n as f64 - 1.0) * k_frac) as usize;
        let mut out = vec![0.0; n];
        smoothing::top_k_softmax(&q, k, tau, &mut out).unwrap();
        check_top_k(&q, k, tau, &out)?;
        let inside: Vec<usize> = (0..n).filter(|&i| out[i] > 0.0).collect();
        prop_assert_eq!(inside.len(), k);
        for &i in &inside {
            for j in (0..n).filter(|j| !inside.contains(j)) {
                prop_assert!(q[i] >= q[j], "{} in top-{} but {} outside is larger", q[i], k, q[j]);
            }
        }
        // Through the enum, as HI-DQN calls it.
        let mut via_enum = vec![0.0; n];
        Smoothing::TopKSoftmax { k }.apply(&q, tau, &mut via_enum).unwrap();
        prop_assert_eq!(via_enum, out);
    }

    /// The HI-DQN target distribution (docs/method.md §3.5): top-k softmax of Q fused
    /// with a belief is a probability vector supported on top-k and supp(b).
    #[test]
    fn claim1_hi_dqn_target_distribution(
        (q, b) in (2usize..=18).prop_flat_map(|n| (q_values(n), prob_vector(n))),
        beta in 0.0..=1.0f64,
        inv_temp in 0.1..10.0f64,
    ) {
        let mut z = vec![0.0; q.len()];
        smoothing::top_k_softmax(&q, 2, 1.0 / inv_temp, &mut z).unwrap();
        let fused = fuse(&z, &b, beta).unwrap();
        assert_probability(&fused, 1e-12)?;
        for i in 0..q.len() {
            if z[i] == 0.0 && b[i] == 0.0 {
                prop_assert_eq!(fused[i], 0.0);
            }
        }
    }
}

/// Infinite Q-values still give probability vectors (explicit edge cases).
#[test]
fn claim1_smoothing_with_infinities() {
    let rows = [
        vec![f64::NEG_INFINITY, 1.0, 2.0],
        vec![f64::INFINITY, 1.0, f64::INFINITY],
        vec![f64::NEG_INFINITY; 3],
    ];
    for q in &rows {
        let mut out = vec![0.0; 3];
        for op in [
            Smoothing::Greedy,
            Smoothing::Softmax,
            Smoothing::TopKSoftmax { k: 2 },
        ] {
            op.apply(q, 0.5, &mut out).unwrap();
            let s: f64 = out.iter().sum();
            assert!(
                (s - 1.0).abs() < 1e-12 && out.iter().all(|x| *x >= 0.0),
                "{op:?} {q:?} -> {out:?}"
            );
        }
    }
}
