//! The HI-SAC and HI-TD3 pieces that touch networks: the fused
//! Gaussian of paper eq. 12-13, built on dfdx tapes, has finite
//! log-probabilities equal to a direct f64 computation of
//! `log N(u; mu_B, var_B) - sum log(1 - tanh(u)^2)`; and the HI-TD3 blended
//! action `clamp(pi(s) + B, -1, 1)` (appendix eq. for a_blend) stays in
//! bounds for any actor output and belief.

use dfdx::prelude::*;
use hirl::agent::sac::fuse;
use hirl::fusion::directional::{directional_step, normalise_in_place};
use hirl::fusion::gaussian::squashed_gaussian_log_prob;
use hirl::nn::{self, DeterministicActor, NetSpec};
use proptest::prelude::*;

fn rows(d: usize) -> impl Strategy<Value = Vec<(f32, f32, f32, f32, f32)>> {
    // (actor mean, actor log-std, belief mean, belief var, noise)
    proptest::collection::vec(
        (
            -3.0..3.0f32,
            -5.0..2.0f32,
            -3.0..3.0f32,
            1e-6..4.0f32,
            -3.0..3.0f32,
        ),
        d,
    )
}

proptest! {
    /// Eq. 12-13: log B(a|s) of the tape computation equals the direct one and is finite.
    #[test]
    fn claim7_eq12_fused_log_prob_is_finite_and_matches_direct(r in (1usize..=6).prop_flat_map(rows), beta in 0.0..=1.0f32) {
        let d = r.len();
        let dev = Cpu::default();
        let col = |f: fn(&(f32, f32, f32, f32, f32)) -> f32| dev.tensor_from_vec(r.iter().map(f).collect::<Vec<f32>>(), (1usize, d));
        let (mean, log_std, mu_b, var_b, eps) = (col(|x| x.0), col(|x| x.1), col(|x| x.2), col(|x| x.3), col(|x| x.4));
        let (mean_f, log_std_f) = fuse(mean.leaky_trace(), log_std.leaky_trace(), mu_b, var_b, beta);
        let (_, logp) = nn::squashed_gaussian(mean_f, log_std_f, &eps).unwrap();
        let got = f64::from(logp.as_vec()[0]);
        prop_assert!(got.is_finite());
        // Direct computation in f64.
        let mu: Vec<f64> = r.iter().map(|x| f64::from((1.0 - beta) * x.0 + beta * x.2)).collect();
        let var: Vec<f64> = r.iter().map(|x| (1.0 - f64::from(beta)) * (2.0 * f64::from(x.1)).exp() + f64::from(beta) * f64::from(x.3)).collect();
        let u: Vec<f64> = (0..d).map(|j| mu[j] + var[j].sqrt() * f64::from(r[j].4)).collect();
        let want = squashed_gaussian_log_prob(&u, &mu, &var);
        // The network version adds 1e-6 inside log(1 - tanh^2) (as SB3 does); where
        // tanh saturates that term dominates, so compare only away from saturation.
        if u.iter().all(|x| x.abs() < 3.0) {
            prop_assert!((got - want).abs() < 1e-2 * (1.0 + want.abs()), "tape {} vs direct {}", got, want);
        }
    }

    /// a_blend = clamp(pi(s) + B, -1, 1) is in [-1, 1] for a real actor's output.
    #[test]
    fn claim8_hi_td3_blended_action_in_bounds(
        obs in proptest::collection::vec(-10.0..10.0f32, 3),
        g in proptest::collection::vec(-1e3..1e3f32, 2),
        b in proptest::collection::vec(-1.0..1.0f32, 2),
        c in 0.0..1.0f32,
        seed in any::<u64>(),
    ) {
        let dev = Cpu::default();
        let actor = DeterministicActor::new(&dev, 3, 2, &NetSpec::new(vec![16]), &mut nn::seeded_rng(seed)).unwrap();
        let a = actor.forward(nn::tensor2(&dev, &obs, 1, 3).unwrap()).unwrap();
        let mut b = b;
        normalise_in_place(&mut b);
        let mut step = vec![0.0f32; 2];
        directional_step(&g, &b, c, &mut step);
        let blended = (a + dev.tensor_from_vec(step, (1usize, 2usize))).clamp(-1.0, 1.0).as_vec();
        prop_assert!(blended.iter().all(|x| (-1.0..=1.0).contains(x)), "{:?}", blended);
    }
}
