//! Claim 6: the convergence lemma's hypothesis (`lemma:convergence2`, paper
//! line 683: `max_a q_t(a|s) -> 1`) is needed; without it the fixed point is
//! in general not `Q*`. (This shows the hypothesis matters; it is not a
//! converse of the lemma.)
//!
//! - With a limiting belief weight `beta_star > 0` and a belief that is not
//!   greedy, the fixed point of the HI operator
//!   `T_B Q(s,a) = r + gamma E_s' sum_a' B(a'|s') Q(s',a')`,
//!   `B = (1 - beta_star) greedy(Q) + beta_star b` (eq. 2 in the target of
//!   `eq:q-target`, line 234), is below `Q*` at every entry.
//! - With eq. 6 (`eq:Q-q_t`, line 227) at a constant temperature tau (as the
//!   paper writes it, "tau is softmax temperature constant", line 230), the
//!   fixed point is not `Q*` either.

mod common;

use common::{action_gaps, mdp};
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
        let gaps = action_gaps(&q_star, na);
        prop_assume!(gaps.iter().all(|&g| g > 0.05));
        let q_b = hi_fixed_point(&m, &vec![1.0 / na as f64; na], beta);
        for s in 0..ns {
            for a in 0..na {
                let i = s * na + a;
                prop_assert!(q_b[i] < q_star[i] - 1e-6, "({}, {}): {} vs Q* {}", s, a, q_b[i], q_star[i]);
            }
        }
    }

    /// Eq. 6 with a constant tau on random MDPs whose action gaps in Q* are
    /// all in (0.01, 1): softmax at tau in [0.5, 2] puts mass above
    /// e^-2 / A on a worse action in every state, so the fixed point of the
    /// smoothed operator is below Q* at every entry, by more than 1e-6.
    #[test]
    fn claim6_constant_tau_fixed_point_is_below_q_star(m in mdp(0.5..0.95), tau in 0.5..2.0f64) {
        let na = m.n_actions();
        let q_star = value_iteration(&m, 1e-12).unwrap();
        let gaps = action_gaps(&q_star, na);
        prop_assume!(gaps.iter().all(|&g| g > 0.01 && g < 1.0));
        let op = |q: &[f64], out: &mut [f64]| {
            smoothed_bellman(&m, q, |_, row, dist| smoothing::top_k_softmax(row, na, tau, dist).unwrap(), out)
        };
        // A softmax (Boltzmann) operator with a constant temperature is not a
        // contraction in general (it can oscillate: Asadi and Littman 2017),
        // so fixed-point iteration may not settle; the statement is about
        // the fixed point, so cases where none is reached are rejected, not
        // failed (a contraction at gamma <= 0.95 reaches 1e-12 in ~600 steps).
        let q_tau = fixed_point(&m, op, 1e-12, 20_000, "softmax operator");
        prop_assume!(q_tau.is_ok(), "no fixed point reached");
        let q_tau = q_tau.unwrap();
        for i in 0..q_tau.len() {
            prop_assert!(q_tau[i] < q_star[i] - 1e-6, "entry {}: {} vs Q* {}", i, q_tau[i], q_star[i]);
        }
    }
}

/// Eq. 6 with a constant tau, a counterexample: the bandit loop (one state,
/// rewards (1, 0), gamma 0.9) with top-2 softmax at tau = 1. Since
/// Q(0) - Q(1) = 1 at every iterate, q = (p, 1 - p) with p = e / (1 + e) and
/// the fixed point solves V = p + gamma V: Q = (1 + 0.9 V, 0.9 V) with
/// V = p / 0.1 = 7.31, i.e. (7.58, 6.58), 2.42 below Q* = (10, 9).
#[test]
fn claim6_constant_tau_counterexample() {
    let m = FiniteMdp::new(1, 2, 0.9, vec![1.0, 1.0], vec![1.0, 0.0]).unwrap();
    let op = |q: &[f64], out: &mut [f64]| {
        smoothed_bellman(
            &m,
            q,
            |_, row, dist| smoothing::top_k_softmax(row, 2, 1.0, dist).unwrap(),
            out,
        )
    };
    let q_tau = fixed_point(&m, op, 1e-13, 1_000_000, "softmax operator").unwrap();
    let p = 1f64.exp() / (1.0 + 1f64.exp());
    let v = p / (1.0 - 0.9);
    assert!(
        (q_tau[0] - (1.0 + 0.9 * v)).abs() < 1e-9 && (q_tau[1] - 0.9 * v).abs() < 1e-9,
        "{q_tau:?}"
    );
    assert!(10.0 - q_tau[0] > 2.4);
}
