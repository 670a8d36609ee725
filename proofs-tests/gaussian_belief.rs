//! Claim 7 (paper eq. 11, the HI-SAC belief update by the product of
//! Gaussians): the posterior mean lies between the belief mean and the actor
//! mean, the posterior variance is below both variances, and under repeated
//! updates the variance collapses to 0 (the precision only grows), freezing
//! the belief. The documented fixes keep the variance away from 0. Eq. 11
//! (`eq:sac_updateb`, paper line 284) is also checked value for value against
//! its closed form for K > 1 concepts, D > 1 dimensions and unequal
//! variances, through `update` and through the batch update the agent uses
//! (docs/method.md §3.7: one product per concept present in the batch, with
//! the actor's mean and variance averaged over that concept's states).

use hirl_core::belief::{GaussianBelief, VarianceFix};
use proptest::prelude::*;

/// Eq. 11 for one dimension: `(mu, var)` of the product of `N(mu_e, var_e)`
/// (the belief) and `N(mu_c, var_c)` (the actor), written as the paper does.
fn product(mu_e: f64, var_e: f64, mu_c: f64, var_c: f64) -> (f64, f64) {
    (
        (var_c * mu_e + var_e * mu_c) / (var_c + var_e),
        1.0 / (1.0 / var_c + 1.0 / var_e),
    )
}

fn rel_close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * (1.0 + a.abs().max(b.abs()))
}

/// (concept, actor mean per dim, actor variance per dim) for K = 4, D = 3.
fn actor_rows(n: usize) -> impl Strategy<Value = Vec<(usize, Vec<f64>, Vec<f64>)>> {
    proptest::collection::vec(
        (
            0usize..4,
            proptest::collection::vec(-3.0..3.0f64, 3),
            proptest::collection::vec(0.01..5.0f64, 3),
        ),
        n,
    )
}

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

    /// Eq. 11 through `update`, K = 4 concepts, D = 3 dimensions, unequal
    /// variances: the updated concept matches the closed form in every
    /// dimension, and no other concept moves.
    #[test]
    fn claim7_update_is_eq11_for_k_concepts_and_d_dims(rows in actor_rows(40)) {
        let (k, d) = (4, 3);
        let mut b = GaussianBelief::new(k, d, VarianceFix::None).unwrap();
        let mut mean = vec![vec![0.0f64; d]; k];
        let mut var = vec![vec![1.0f64; d]; k];
        for (c, mu_c, var_c) in &rows {
            b.update(*c, mu_c, var_c).unwrap();
            for j in 0..d {
                (mean[*c][j], var[*c][j]) = product(mean[*c][j], var[*c][j], mu_c[j], var_c[j]);
            }
            for kk in 0..k {
                for j in 0..d {
                    prop_assert!(rel_close(b.mean(kk)[j], mean[kk][j]) && rel_close(b.var(kk)[j], var[kk][j]),
                        "concept {} dim {} after updating {}: ({}, {}) vs ({}, {})", kk, j, c, b.mean(kk)[j], b.var(kk)[j], mean[kk][j], var[kk][j]);
                }
            }
        }
    }

    /// Eq. 11 through the batch update HI-SAC calls: for each concept present
    /// in the batch, one product with the batch-averaged actor mean and
    /// variance; absent concepts keep their belief. Checked over several
    /// batches against the closed form.
    #[test]
    fn claim7_batch_update_is_eq11_of_the_concept_averages(
        batches in proptest::collection::vec(actor_rows(12), 1..5),
    ) {
        let (k, d) = (4, 3);
        let mut b = GaussianBelief::new(k, d, VarianceFix::None).unwrap();
        let mut mean = vec![vec![0.0f64; d]; k];
        let mut var = vec![vec![1.0f64; d]; k];
        for batch in &batches {
            let concepts: Vec<usize> = batch.iter().map(|r| r.0).collect();
            let mu: Vec<f32> = batch.iter().flat_map(|r| r.1.iter().map(|&x| x as f32)).collect();
            let va: Vec<f32> = batch.iter().flat_map(|r| r.2.iter().map(|&x| x as f32)).collect();
            b.update_from_batch(&concepts, &mu, &va).unwrap();
            for kk in 0..k {
                let members: Vec<usize> = (0..batch.len()).filter(|&i| concepts[i] == kk).collect();
                if members.is_empty() {
                    continue;
                }
                for j in 0..d {
                    let n = members.len() as f64;
                    let mu_c = members.iter().map(|&i| f64::from(mu[i * d + j])).sum::<f64>() / n;
                    let var_c = members.iter().map(|&i| f64::from(va[i * d + j])).sum::<f64>() / n;
                    (mean[kk][j], var[kk][j]) = product(mean[kk][j], var[kk][j], mu_c, var_c);
                }
            }
            for kk in 0..k {
                for j in 0..d {
                    prop_assert!(rel_close(b.mean(kk)[j], mean[kk][j]) && rel_close(b.var(kk)[j], var[kk][j]),
                        "concept {} dim {}: ({}, {}) vs ({}, {})", kk, j, b.mean(kk)[j], b.var(kk)[j], mean[kk][j], var[kk][j]);
                }
            }
        }
    }

    /// The fixes as docs/method.md §3.7 states them: precision decay puts
    /// `var_e / rho` into eq. 11; the floor raises the product's variance to
    /// `min_var`. Checked against the closed form.
    #[test]
    fn claim7_fixes_match_their_closed_forms(
        rows in proptest::collection::vec((-3.0..3.0f64, 0.01..5.0f64), 1..30),
        rho in 0.05..0.99f64,
        min_var in 0.001..0.5f64,
    ) {
        let mut decay = GaussianBelief::new(2, 1, VarianceFix::PrecisionDecay { rho }).unwrap();
        let mut floor = GaussianBelief::new(2, 1, VarianceFix::Floor { min_var }).unwrap();
        let (mut dm, mut dv, mut fm, mut fv) = (0.0, 1.0, 0.0, 1.0);
        for &(mu_c, var_c) in &rows {
            decay.update(1, &[mu_c], &[var_c]).unwrap();
            floor.update(1, &[mu_c], &[var_c]).unwrap();
            (dm, dv) = product(dm, dv / rho, mu_c, var_c);
            let (m, v) = product(fm, fv, mu_c, var_c);
            (fm, fv) = (m, v.max(min_var));
            prop_assert!(rel_close(decay.mean(1)[0], dm) && rel_close(decay.var(1)[0], dv), "decay ({}, {}) vs ({}, {})", decay.mean(1)[0], decay.var(1)[0], dm, dv);
            prop_assert!(rel_close(floor.mean(1)[0], fm) && rel_close(floor.var(1)[0], fv), "floor ({}, {}) vs ({}, {})", floor.mean(1)[0], floor.var(1)[0], fm, fv);
        }
        prop_assert_eq!(decay.mean(0), &[0.0]);
        prop_assert_eq!(floor.var(0), &[1.0]);
    }
}
