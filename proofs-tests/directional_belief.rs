//! Claim 8 (appendix, HI-TD3 equations): the directional belief
//! `b_k <- normalise((1 - eta) b_k + eta g)` stays a unit vector (or 0 before
//! its first update), the fusion coefficient `beta = clamp(b . g_hat, 0, 1)`
//! lies in [0, 1], the fused step has norm c, and the blended action
//! `clamp(pi(s) + B, -1, 1)` stays in [-1, 1].

use hirl_core::belief::DirectionalBelief;
use hirl_core::fusion::directional::{blend_action, directional_step, norm};
use proptest::prelude::*;

fn vectors(d: usize, n: usize) -> impl Strategy<Value = Vec<Vec<f32>>> {
    proptest::collection::vec(
        proptest::collection::vec(prop_oneof![Just(0.0f32), -1e3..1e3f32, -1e-6..1e-6f32], d),
        n,
    )
}

proptest! {
    /// The belief is unit-norm after every update with a non-zero gradient.
    #[test]
    fn claim8_directional_belief_stays_unit_norm(
        (d, grads, concepts) in (1usize..=8).prop_flat_map(|d| (Just(d), vectors(d, 200), proptest::collection::vec(0usize..4, 200))),
        eta in 0.001..=1.0f32,
    ) {
        let mut b = DirectionalBelief::new(4, d, eta).unwrap();
        for (g, &k) in grads.iter().zip(&concepts) {
            b.update(k, g).unwrap();
            let n = norm(b.direction(k));
            prop_assert!(n == 0.0 || (n - 1.0).abs() < 1e-5, "norm {}", n);
        }
    }

    /// The blended action stays in [-1, 1], beta in [0, 1], the step has norm c.
    #[test]
    fn claim8_blended_action_in_bounds(
        (a, g, braw) in (1usize..=8).prop_flat_map(|d| (
            proptest::collection::vec(-1.0..=1.0f32, d),
            proptest::collection::vec(-1e3..1e3f32, d),
            proptest::collection::vec(-1.0..1.0f32, d),
        )),
        c in 0.0..2.0f32,
    ) {
        let mut b = braw.clone();
        hirl_core::fusion::directional::normalise_in_place(&mut b);
        let mut step = vec![0.0; a.len()];
        let beta = directional_step(&g, &b, c, &mut step);
        prop_assert!((0.0..=1.0).contains(&beta));
        let n = norm(&step);
        prop_assert!(n == 0.0 || (n - c).abs() <= 1e-4 * c.max(1.0), "step norm {} vs c {}", n, c);
        let mut out = vec![0.0; a.len()];
        blend_action(&a, &step, &mut out);
        prop_assert!(out.iter().all(|x| (-1.0..=1.0).contains(x)));
    }
}
