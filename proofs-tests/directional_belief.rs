//! Claim 8 (appendix, HI-TD3 equations): the directional belief
//! `b_k <- normalise((1 - eta) b_k + eta g)` stays a unit vector (or 0 before
//! its first update), the fusion coefficient `beta = clamp(b . g_hat, 0, 1)`
//! lies in [0, 1], the fused step has norm c, and the blended action
//! `clamp(pi(s) + B, -1, 1)` stays in [-1, 1]; and each value (the EMA of
//! `eq:td3_update`, paper line 435, for K > 1 concepts; `beta` of
//! `eq:td3_beta`, line 448; `B` of `eq:td3_belief`, line 443; `a_blend` of
//! `eq:td3_blend`, line 453) equals a direct computation, so a step written
//! to the wrong concept or against the gradient fails.

use hirl_core::belief::DirectionalBelief;
use hirl_core::fusion::directional::{blend_action, directional_step, fusion_coefficient, norm};
use proptest::prelude::*;

/// An action in [-1, 1]^d, a gradient in [-g_max, g_max]^d and a raw belief
/// in [-1, 1]^d, for d in 1..=8.
fn action_gradient_belief(g_max: f32) -> impl Strategy<Value = (Vec<f32>, Vec<f32>, Vec<f32>)> {
    (1usize..=8).prop_flat_map(move |d| {
        (
            proptest::collection::vec(-1.0..=1.0f32, d),
            proptest::collection::vec(-g_max..g_max, d),
            proptest::collection::vec(-1.0..1.0f32, d),
        )
    })
}

fn unit(x: &[f64]) -> Vec<f64> {
    let n = x.iter().map(|v| v * v).sum::<f64>().sqrt();
    if n > 0.0 {
        x.iter().map(|v| v / n).collect()
    } else {
        vec![0.0; x.len()]
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn f64s(x: &[f32]) -> Vec<f64> {
    x.iter().map(|&v| f64::from(v)).collect()
}

fn close(got: &[f32], want: &[f64], tol: f64) -> bool {
    got.iter()
        .zip(want)
        .all(|(&g, &w)| (f64::from(g) - w).abs() <= tol)
}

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
        (a, g, braw) in action_gradient_belief(1e3),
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

    /// `eq:td3_update` (paper line 435) for K concepts, checked against a
    /// direct f64 computation after every update: only the updated concept
    /// moves, to `normalise((1 - eta) b_k + eta g_hat)` (the first update sets
    /// `g_hat`); with `with_raw_gradient` the raw `g` enters the EMA.
    #[test]
    fn claim8_ema_matches_direct_computation_for_k_concepts(
        (d, grads, concepts) in (1usize..=6).prop_flat_map(|d| (
            Just(d),
            proptest::collection::vec(proptest::collection::vec(-10.0..10.0f32, d), 60),
            proptest::collection::vec(0usize..5, 60),
        )),
        eta in 0.01..=1.0f32,
        raw in any::<bool>(),
    ) {
        let k_concepts = 5;
        let mut b = DirectionalBelief::new(k_concepts, d, eta).unwrap();
        if raw {
            b = b.with_raw_gradient();
        }
        let mut want = vec![vec![0.0f64; d]; k_concepts];
        for (g, &k) in grads.iter().zip(&concepts) {
            let g64 = f64s(g);
            if norm(g) < 1e-3 {
                continue;
            }
            let g_in = if raw { g64.clone() } else { unit(&g64) };
            let fresh = want[k].iter().all(|&x| x == 0.0);
            let next: Vec<f64> = if fresh {
                unit(&g_in)
            } else {
                want[k].iter().zip(&g_in).map(|(&bk, &gi)| (1.0 - f64::from(eta)) * bk + f64::from(eta) * gi).collect()
            };
            let n: f64 = next.iter().map(|x| x * x).sum::<f64>().sqrt();
            prop_assume!(n > 1e-3);
            want[k] = unit(&next);
            b.update(k, g).unwrap();
            for (j, w) in want.iter().enumerate() {
                prop_assert!(close(b.direction(j), w, 1e-4), "concept {} after an update of {}: {:?} vs {:?}", j, k, b.direction(j), w);
            }
        }
    }

    /// `eq:td3_beta` (line 448, the state's own concept, docs/method.md
    /// §5.18), `eq:td3_belief` (line 443) and `eq:td3_blend` (line 453)
    /// against a direct computation: beta = clamp(b . g_hat, 0, 1),
    /// B = c normalise((1 - beta) g_hat + beta b), which never points against
    /// the gradient (B . g >= 0), and a_blend = clamp(a + B, -1, 1).
    #[test]
    fn claim8_step_and_beta_match_direct_computation(
        (a, g, braw) in action_gradient_belief(10.0),
        c in 0.01..2.0f32,
    ) {
        prop_assume!(norm(&g) > 1e-2);
        let mut b = braw.clone();
        hirl_core::fusion::directional::normalise_in_place(&mut b);
        let (g64, b64) = (f64s(&g), f64s(&b));
        let g_hat = unit(&g64);
        let beta_want = dot(&b64, &g_hat).clamp(0.0, 1.0);
        prop_assert!((f64::from(fusion_coefficient(&b, &g)) - beta_want).abs() < 1e-5);
        let mix: Vec<f64> = g_hat.iter().zip(&b64).map(|(gi, bi)| (1.0 - beta_want) * gi + beta_want * bi).collect();
        let step_want: Vec<f64> = unit(&mix).iter().map(|x| x * f64::from(c)).collect();
        let mut step = vec![0.0; a.len()];
        let beta = directional_step(&g, &b, c, &mut step);
        prop_assert!((f64::from(beta) - beta_want).abs() < 1e-5, "beta {} vs {}", beta, beta_want);
        prop_assert!(close(&step, &step_want, 1e-4), "step {:?} vs {:?}", step, step_want);
        prop_assert!(dot(&f64s(&step), &g64) >= 0.0, "step {:?} against the gradient {:?}", step, g);
        let mut out = vec![0.0; a.len()];
        blend_action(&a, &step, &mut out);
        let blend_want: Vec<f64> = a.iter().zip(&step_want).map(|(&ai, si)| (f64::from(ai) + si).clamp(-1.0, 1.0)).collect();
        prop_assert!(close(&out, &blend_want, 1e-4), "a_blend {:?} vs {:?}", out, blend_want);
    }
}
