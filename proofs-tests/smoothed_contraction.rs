//! Claim 4 (appendix, Smoothed Bellman Operator, paper lines 656-662): for a
//! fixed action distribution q, `T_q` is a gamma-contraction in the max norm:
//! `|T_q Q1 - T_q Q2|_inf <= gamma |Q1 - Q2|_inf`. So is the HI operator with
//! a greedy Z and a fixed belief b, `B = (1 - beta) greedy(Q) + beta b`
//! (eq. 2 in the target of `eq:q-target`, line 234): a convex combination of
//! the max and a fixed mean.
//!
//! Not claimed, and true only for fixed q: the paper never says the
//! Q-dependent softmax operator contracts (its proof, Step 3, lines 877-909,
//! needs mass `1 - delta_t` on the argmax instead). When q depends on Q (the
//! Boltzmann softmax that the paper and the authors' HI-DQN use), the backup
//! `Q -> sum_a softmax(Q/tau)(a) Q(a)` is not a non-expansion, so `T_q` with a
//! Q-dependent softmax is not a gamma-contraction in general (as known for the
//! Boltzmann operator; Asadi and Littman, 2017).

mod common;

use common::mdp;
use hirl_core::fusion::{expectation, fuse, smoothing};
use hirl_core::tabular::max_abs_diff;
use hirl_core::tabular::operators::{bellman_optimality, policy_bellman, smoothed_bellman};
use proptest::prelude::*;
use rand::{Rng, SeedableRng};

proptest! {
    /// Fixed q: the smoothed operator contracts by gamma.
    #[test]
    fn claim4_fixed_q_operator_is_a_gamma_contraction(m in mdp(0.0..0.999), seed in any::<u64>()) {
        let n = m.n_states() * m.n_actions();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let q1: Vec<f64> = (0..n).map(|_| rng.gen_range(-100.0..100.0)).collect();
        let q2: Vec<f64> = (0..n).map(|_| rng.gen_range(-100.0..100.0)).collect();
        let mut pi: Vec<f64> = (0..n).map(|_| rng.gen_range(0.0..1.0)).collect();
        for row in pi.chunks_exact_mut(m.n_actions()) {
            let z: f64 = row.iter().sum();
            row.iter_mut().for_each(|x| *x /= z);
        }
        let (mut t1, mut t2) = (vec![0.0; n], vec![0.0; n]);
        policy_bellman(&m, &q1, &pi, &mut t1);
        policy_bellman(&m, &q2, &pi, &mut t2);
        let lhs = max_abs_diff(&t1, &t2);
        let rhs = m.gamma() * max_abs_diff(&q1, &q2);
        prop_assert!(lhs <= rhs + 1e-9, "{} > {}", lhs, rhs);
        // The greedy operator contracts too (the classical result).
        bellman_optimality(&m, &q1, &mut t1);
        bellman_optimality(&m, &q2, &mut t2);
        prop_assert!(max_abs_diff(&t1, &t2) <= rhs + 1e-9);
    }

    /// The HI operator with greedy Z and a fixed belief b per state,
    /// `B = (1 - beta) greedy(Q) + beta b`, contracts by gamma.
    #[test]
    fn claim4_hi_operator_with_greedy_z_and_fixed_belief_is_a_gamma_contraction(
        m in mdp(0.0..0.999),
        beta in 0.0..=1.0f64,
        seed in any::<u64>(),
    ) {
        let (n, na) = (m.n_states() * m.n_actions(), m.n_actions());
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let q1: Vec<f64> = (0..n).map(|_| rng.gen_range(-100.0..100.0)).collect();
        let q2: Vec<f64> = (0..n).map(|_| rng.gen_range(-100.0..100.0)).collect();
        let mut belief: Vec<f64> = (0..n).map(|_| rng.gen_range(0.0..1.0)).collect();
        for row in belief.chunks_exact_mut(na) {
            let z: f64 = row.iter().sum();
            row.iter_mut().for_each(|x| *x /= z);
        }
        let hi = |q: &[f64], out: &mut [f64]| {
            smoothed_bellman(&m, q, |s, row, dist| {
                let mut z = vec![0.0; na];
                smoothing::greedy(row, &mut z).unwrap();
                dist.copy_from_slice(&fuse(&z, &belief[s * na..(s + 1) * na], beta).unwrap());
            }, out)
        };
        let (mut t1, mut t2) = (vec![0.0; n], vec![0.0; n]);
        hi(&q1, &mut t1);
        hi(&q2, &mut t2);
        let lhs = max_abs_diff(&t1, &t2);
        let rhs = m.gamma() * max_abs_diff(&q1, &q2);
        prop_assert!(lhs <= rhs + 1e-9, "{} > {}", lhs, rhs);
    }
}

/// A Q-dependent softmax breaks the non-expansion: at Q = (0, -3), tau = 1, a
/// perturbation of size eps moves the Boltzmann backup by about 1.18 eps.
#[test]
fn claim4_converse_boltzmann_backup_expands() {
    let backup = |q: &[f64]| {
        let mut p = [0.0; 2];
        smoothing::softmax(q, 1.0, &mut p).unwrap();
        expectation(&p, q)
    };
    let eps = 1e-3;
    let x = [0.0, -3.0];
    let y = [eps, -3.0 - eps];
    let ratio = (backup(&y) - backup(&x)).abs() / eps;
    assert!(ratio > 1.1, "Lipschitz ratio {ratio} should exceed 1");
}
