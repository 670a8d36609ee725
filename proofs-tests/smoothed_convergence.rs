//! Claim 5 (appendix Lemma "Convergence of Smoothed Bellman Operator" and its
//! proof): tabular Q-learning with the smoothed target, where `q_t`
//! concentrates on the greedy action (temperature `tau_t -> 0`) and step sizes
//! are Robbins-Monro (`1/N(s,a)`), converges to `Q*`. Checked on random MDPs
//! against value iteration, together with the proof's boundedness step
//! `|Q_t| <= R_max / (1 - gamma)`.

mod common;

use common::mdp;
use hirl_core::fusion::{fuse, smoothing, BetaSchedule};
use hirl_core::tabular::operators::value_iteration;
use hirl_core::tabular::{
    max_abs_diff, q_learning, QLearningConfig, StepSize, TemperatureSchedule,
};
use proptest::prelude::*;

const STEPS: u64 = 300_000;
const TOL: f64 = 0.2;

proptest! {
    // A statistical claim (finite samples): the cases are drawn from a fixed
    // seed so that CI is deterministic, and the tolerance is 0.2 (8% of the
    // Q range 1 / (1 - 0.6) = 2.5 for rewards in [-1, 1]). With 1/N steps the
    // error shrinks only like N^-(1 - gamma); random seeds found an MDP at
    // 0.124 after 300k updates.
    #![proptest_config(ProptestConfig {
        cases: 24,
        rng_seed: proptest::test_runner::RngSeed::Fixed(123),
        ..ProptestConfig::default()
    })]

    /// Softmax target with tau_t = 1 / (1 + t/100) -> 0 and alpha = 1/N:
    /// the learned Q is within 0.2 of Q* (rewards in [-1, 1], gamma <= 0.6).
    #[test]
    fn claim5_softmax_q_learning_converges_to_q_star(m in mdp(0.3..0.6), seed in any::<u64>()) {
        let temp = TemperatureSchedule { tau0: 1.0, decay: 0.01 };
        let cfg = QLearningConfig { steps: STEPS, step_size: StepSize::Harmonic, seed };
        let q = q_learning(&m, &cfg, |t, _, row, out| {
            smoothing::softmax(row, temp.value(t), out).unwrap();
        }).unwrap();
        let q_star = value_iteration(&m, 1e-12).unwrap();
        let err = max_abs_diff(&q, &q_star);
        prop_assert!(err < TOL, "|Q - Q*| = {}", err);
        let bound = m.r_max() / (1.0 - m.gamma());
        prop_assert!(q.iter().all(|x| x.abs() <= bound + 1e-9));
    }

    /// The HI target with beta_t -> 0: the fused distribution
    /// `(1 - beta_t) softmax_tau_t(Q) + beta_t b` also concentrates on the
    /// greedy action, so the lemma applies and Q-learning reaches Q*.
    #[test]
    fn claim5_hi_q_learning_with_vanishing_beta_converges(
        m in mdp(0.3..0.6),
        seed in any::<u64>(),
        b0 in 0.0..1.0f64,
    ) {
        let temp = TemperatureSchedule { tau0: 1.0, decay: 0.01 };
        let beta = BetaSchedule::exponential(0.5, 0.0, 2_000.0).unwrap();
        let na = m.n_actions();
        let mut belief = vec![(1.0 - b0) / (na as f64 - 1.0); na];
        belief[na - 1] = b0;
        let cfg = QLearningConfig { steps: STEPS, step_size: StepSize::Harmonic, seed };
        let mut z = vec![0.0; na];
        let q = q_learning(&m, &cfg, |t, _, row, out| {
            smoothing::softmax(row, temp.value(t), &mut z).unwrap();
            out.copy_from_slice(&fuse(&z, &belief, beta.value(t)).unwrap());
        }).unwrap();
        let q_star = value_iteration(&m, 1e-12).unwrap();
        let err = max_abs_diff(&q, &q_star);
        prop_assert!(err < TOL, "|Q - Q*| = {}", err);
    }
}
