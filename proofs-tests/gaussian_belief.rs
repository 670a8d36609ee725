//! Claim 7 (paper eq. 11, the HI-SAC belief update by the product of
//! Gaussians): the posterior mean lies between the belief mean and the actor
//! mean, the posterior variance is below both variances, and under repeated
//! updates the variance collapses to 0 (the precision only grows), freezing
//! the belief. The documented fixes keep the variance away from 0.

use hirl_core::belief::{GaussianBelief, VarianceFix};
use proptest::prelude::*;

proptest! {
    /// Eq. 11, one step: mean between the two means, variance below both.
    #[test]
    fn claim7_posterior_between_means_and_below_variances(
        prior in proptest::collection::vec((-5.0..5.0f64, 1e-3..10.0f64), 1..5),
        actor_mu in -5.0..5.0f64,
        actor_var in 1e-3..10.0f64,
    ) {
        let mut b = GaussianBelief::new(1, 1, VarianceFix::None).unwrap();
        for (mu, var) in prior {
            b.update(0, &[mu], &[var]).unwrap();
        }
        let (mu_e, var_e) = (b.mean(0)[0], b.var(0)[0]);
        b.update(0, &[actor_mu], &[actor_var]).unwrap();
        let (mu, var) = (b.mean(0)[0], b.var(0)[0]);
        let (lo, hi) = (mu_e.min(actor_mu), mu_e.max(actor_mu));
        prop_assert!(mu >= lo - 1e-12 && mu <= hi + 1e-12, "{} not in [{}, {}]", mu, lo, hi);
        prop_assert!(var < var_e && var < actor_var, "{} vs {} and {}", var, var_e, actor_var);
    }

    /// The collapse: after n updates with actor variances at most v_max the
    /// belief variance is at most 1 / (1 + n / v_max), so it goes to 0 and a
    /// later actor mean, however different, barely moves the belief.
    #[test]
    fn claim7_variance_collapses_and_belief_freezes(
        actor in proptest::collection::vec((-1.0..1.0f64, 0.05..2.0f64), 2_000),
    ) {
        let mut b = GaussianBelief::new(1, 1, VarianceFix::None).unwrap();
        for (i, &(mu, var)) in actor.iter().enumerate() {
            b.update(0, &[mu], &[var]).unwrap();
            let bound = 1.0 / (1.0 + (i + 1) as f64 / 2.0);
            prop_assert!(b.var(0)[0] <= bound + 1e-15);
        }
        prop_assert!(b.var(0)[0] < 1e-3);
        let before = b.mean(0)[0];
        b.update(0, &[before + 10.0], &[0.5]).unwrap();
        prop_assert!((b.mean(0)[0] - before).abs() < 0.02, "moved {}", b.mean(0)[0] - before);
    }

    /// The fixes: with precision decay rho the variance stays at least
    /// (1 - rho) * min actor variance; with a floor it stays at the floor.
    #[test]
    fn claim7_fixes_prevent_the_collapse(
        actor in proptest::collection::vec((-1.0..1.0f64, 0.05..2.0f64), 2_000),
        rho in 0.5..0.99f64,
    ) {
        let mut decay = GaussianBelief::new(1, 1, VarianceFix::PrecisionDecay { rho }).unwrap();
        let mut floor = GaussianBelief::new(1, 1, VarianceFix::Floor { min_var: 0.01 }).unwrap();
        for &(mu, var) in &actor {
            decay.update(0, &[mu], &[var]).unwrap();
            floor.update(0, &[mu], &[var]).unwrap();
        }
        prop_assert!(decay.var(0)[0] >= (1.0 - rho) * 0.05 - 1e-12);
        prop_assert!(floor.var(0)[0] >= 0.01);
    }
}
