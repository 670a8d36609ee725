//! Claim 6, the converse of the convergence lemma stated honestly: with a
//! limiting belief weight `beta_star > 0` and a belief that is not greedy, the
//! fixed point of the HI operator
//! `T_B Q(s,a) = r + gamma E_s' sum_a' B(a'|s') Q(s',a')`,
//! `B = (1 - beta_star) greedy(Q) + beta_star b`, is in general not `Q*`.
//! The paper's convergence lemma needs `max_a q_t(a|s) -> 1`, which a fused
//! `B` with `beta_star > 0` and a non-greedy `b` violates.

mod common;

use common::mdp;
use hirl_core::fusion::{fuse, smoothing};
use hirl_core::tabular::operators::{fixed_point, smoothed_bellman, value_iteration};
use hirl_core::tabular::{q_learning, FiniteMdp, QLearningConfig, StepSize};
use proptest::prelude::*;

fn hi_fixed_point(m: &FiniteMdp, belief: &[f64], beta: f64) -> Vec<f64> {
    let na = m.n_actions();
    let op = |q: &[f64], out: &mut [f64]| {
        smoothed_bellman(
            m,
            q,
            |_, row, dist| {
                let mut z = vec![0.0; na];
                smoothing::greedy(row, &mut z).unwrap();
                dist.copy_from_slice(&fuse(&z, belief, beta).unwrap());
            },
            out,
        )
    };
    // B is greedy-with-mixing: the operator is a gamma-contraction (a convex
    // combination of max and a fixed mean), so the iteration converges.
    fixed_point(m, op, 1e-12, 1_000_000, "HI operator").unwrap()
}

/// The counterexample: one state, two actions with rewards 1 and 0, gamma
/// 0.9, uniform belief, beta_star = 0.5. Q* = (10, 9); the HI fixed point
/// solves V = 1 + 0.9 (0.75 Q0 + 0.25 Q1) with Q1 = Q0 - 1, so
/// Q_B = (7.75, 6.75): 2.25 below Q*, and tabular Q-learning with this target
/// converges to Q_B, not Q*.
#[test]
fn claim6_counterexample_fixed_point_is_not_q_star() {
    let m = FiniteMdp::new(1, 2, 0.9, vec![1.0, 1.0], vec![1.0, 0.0]).unwrap();
    let q_star = value_iteration(&m, 1e-12).unwrap();
    let q_b = hi_fixed_point(&m, &[0.5, 0.5], 0.5);
    assert!((q_star[0] - 10.0).abs() < 1e-9 && (q_star[1] - 9.0).abs() < 1e-9);
    assert!(
        (q_b[0] - 7.75).abs() < 1e-9 && (q_b[1] - 6.75).abs() < 1e-9,
        "{q_b:?}"
    );

    let cfg = QLearningConfig {
        steps: 200_000,
        step_size: StepSize::Polynomial(0.7),
        seed: 7,
    };
    let learned = q_learning(&m, &cfg, |_, _, row, out| {
        let mut z = [0.0; 2];
        smoothing::greedy(row, &mut z).unwrap();
        out.copy_from_slice(&fuse(&z, &[0.5, 0.5], 0.5).unwrap());
    })
    .unwrap();
    assert!(
        (learned[0] - 7.75).abs() < 0.05,
        "Q-learning reached {learned:?}"
    );
    assert!(q_star[0] - learned[0] > 2.0);
}

proptest! {
    /// On random MDPs whose optimal action is unique in every state (gap
    /// > 0.05), a uniform belief with beta_star > 0 makes the fixed point
    /// strictly lower than Q* at every (s, a), by at least
    /// gamma * beta_star * (1 - 1/A) * min_gap * min_s' P.
    #[test]
    fn claim6_positive_beta_star_biases_every_entry(m in mdp(0.5..0.95), beta in 0.05..=1.0f64) {
        let (ns, na) = (m.n_states(), m.n_actions());
        let q_star = value_iteration(&m, 1e-12).unwrap();
        let gaps: Vec<f64> = q_star.chunks_exact(na).map(|row| {
            let mut s = row.to_vec();
            s.sort_by(|a, b| b.partial_cmp(a).unwrap());
            s[0] - s[1]
        }).collect();
        prop_assume!(gaps.iter().all(|&g| g > 0.05));
        let q_b = hi_fixed_point(&m, &vec![1.0 / na as f64; na], beta);
        for s in 0..ns {
            for a in 0..na {
                let i = s * na + a;
                prop_assert!(q_b[i] < q_star[i] - 1e-6, "({}, {}): {} vs Q* {}", s, a, q_b[i], q_star[i]);
            }
        }
    }
}
