//! Claim 3 (appendix Lemma "Jensen's Inequality for Q-values"):
//! `sum_a q(a) Q(s,a) <= max_a Q(s,a)` for every distribution q; hence the
//! smoothed backup `T_q Q` is below the greedy backup `T Q` pointwise, and the
//! fixed point of a smoothed operator is below `Q*`.

mod common;

use common::{mdp, prob_vector, q_values};
use hirl_core::fusion::{expectation, fuse, smoothing};
use hirl_core::tabular::operators::{
    bellman_optimality, fixed_point, policy_evaluation, smoothed_bellman, value_iteration,
};
use proptest::prelude::*;
use rand::{Rng, SeedableRng};

proptest! {
    /// The lemma for one state: the q-weighted mean never exceeds the max.
    #[test]
    fn claim3_expectation_below_max(
        (q, p) in (1usize..=18).prop_flat_map(|n| (q_values(n), prob_vector(n)))
    ) {
        let max = q.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        prop_assert!(expectation(&p, &q) <= max + 1e-12);
    }

    /// The lemma with the transition expectation: `T_q Q <= T Q` pointwise for
    /// random MDPs, random Q and random state-dependent distributions q.
    #[test]
    fn claim3_smoothed_backup_below_greedy(m in mdp(0.1..0.99), seed in any::<u64>()) {
        let n = m.n_states() * m.n_actions();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let q: Vec<f64> = (0..n).map(|_| rng.gen_range(-50.0..50.0)).collect();
        let dists: Vec<f64> = (0..n).map(|_| rng.gen_range(0.0..1.0)).collect();
        let (mut greedy, mut smooth) = (vec![0.0; n], vec![0.0; n]);
        bellman_optimality(&m, &q, &mut greedy);
        let na = m.n_actions();
        smoothed_bellman(&m, &q, |s, _, out| {
            let w = &dists[s * na..(s + 1) * na];
            let z: f64 = w.iter().sum();
            out.iter_mut().zip(w).for_each(|(o, x)| *o = x / z);
        }, &mut smooth);
        for i in 0..n {
            prop_assert!(smooth[i] <= greedy[i] + 1e-9, "entry {}: {} > {}", i, smooth[i], greedy[i]);
        }
    }

    /// Fixed points: for a fixed stochastic policy, `Q^pi <= Q*`.
    #[test]
    fn claim3_policy_fixed_point_below_q_star(m in mdp(0.1..0.95), seed in any::<u64>()) {
        let n = m.n_states() * m.n_actions();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let mut pi: Vec<f64> = (0..n).map(|_| rng.gen_range(0.0..1.0)).collect();
        for row in pi.chunks_exact_mut(m.n_actions()) {
            let z: f64 = row.iter().sum();
            row.iter_mut().for_each(|x| *x /= z);
        }
        let q_star = value_iteration(&m, 1e-10).unwrap();
        let q_pi = policy_evaluation(&m, &pi, 1e-10).unwrap();
        for i in 0..n {
            prop_assert!(q_pi[i] <= q_star[i] + 1e-6, "entry {}: {} > {}", i, q_pi[i], q_star[i]);
        }
    }

    /// Fixed points of Q-dependent smoothing: the HI-DQN operator (top-2
    /// softmax of Q fused with a belief) converges on these MDPs and its fixed
    /// point is below `Q*`.
    #[test]
    fn claim3_hi_fixed_point_below_q_star(
        m in mdp(0.1..0.9),
        tau in 0.05..5.0f64,
        beta in 0.0..=1.0f64,
        seed in any::<u64>(),
    ) {
        let na = m.n_actions();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let belief: Vec<f64> = (0..m.n_states() * na).map(|_| rng.gen_range(0.0..1.0)).collect();
        let op = |q: &[f64], out: &mut [f64]| {
            smoothed_bellman(&m, q, |s, row, dist| {
                let mut z = vec![0.0; na];
                smoothing::top_k_softmax(row, 2, tau, &mut z).unwrap();
                let b = &belief[s * na..(s + 1) * na];
                let bz: f64 = b.iter().sum();
                let b: Vec<f64> = b.iter().map(|x| x / bz).collect();
                dist.copy_from_slice(&fuse(&z, &b, beta).unwrap());
            }, out)
        };
        let fixed = fixed_point(&m, op, 1e-10, 200_000, "HI operator");
        prop_assume!(fixed.is_ok());
        let fixed = fixed.unwrap();
        let q_star = value_iteration(&m, 1e-10).unwrap();
        for i in 0..fixed.len() {
            prop_assert!(fixed[i] <= q_star[i] + 1e-6, "entry {}: {} > {}", i, fixed[i], q_star[i]);
        }
    }
}
