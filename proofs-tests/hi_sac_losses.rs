//! HI-SAC's critic target and actor objective (paper eq. 13-14,
//! `eq:sac_B` line 300 and `eq:sac_updateparameter` lines 305-316;
//! docs/method.md §3.7) against a direct f64 computation, for K > 1 concepts:
//! each sample's `B = N(mu_B, var_B)` fuses the actor's moments with the
//! Gaussian belief of its own concept (eq. 12), `log B` is the tanh-squashed
//! log-density, and
//! `y = r + gamma (1 - terminated) (min(Q1', Q2') - alpha log B(a'|s'))`,
//! `actor = alpha log B(a|s) - min(Q1, Q2)(s, a)`.
//! Checked on the agent's own functions (`hirl::agent::sac::{fuse,
//! soft_target, actor_objective}`) and `hirl::nn::squashed_gaussian`.

use dfdx::prelude::*;
use hirl::agent::sac::{actor_objective, fuse, soft_target};
use hirl::belief::{GaussianBelief, VarianceFix};
use hirl::fusion::gaussian::squashed_gaussian_log_prob;
use hirl::nn;
use proptest::prelude::*;

/// One sample: concept, actor mean and log-std per dim, noise per dim, r, terminated, Q1', Q2'.
type Row = (usize, Vec<f32>, Vec<f32>, Vec<f32>, f32, bool, f32, f32);

fn rows(k: usize, d: usize) -> impl Strategy<Value = Vec<Row>> {
    proptest::collection::vec(
        (
            0..k,
            proptest::collection::vec(-1.5..1.5f32, d),
            proptest::collection::vec(-2.0..0.5f32, d),
            proptest::collection::vec(-1.5..1.5f32, d),
            -1.0..1.0f32,
            any::<bool>(),
            -5.0..5.0f32,
            -5.0..5.0f32,
        ),
        1..8,
    )
}

proptest! {
    #[test]
    fn claim7_hi_sac_target_and_actor_objective_with_k_concepts(
        r in rows(3, 2),
        beliefs in proptest::collection::vec((proptest::collection::vec(-1.0..1.0f64, 2), proptest::collection::vec(0.05..2.0f64, 2)), 3),
        beta in 0.0..=1.0f32,
        alpha in 0.01..1.0f32,
        gamma in 0.5..0.999f32,
    ) {
        let (k, d, n) = (3, 2, r.len());
        let mut belief = GaussianBelief::new(k, d, VarianceFix::None).unwrap();
        for (c, (mu, var)) in beliefs.iter().enumerate() {
            belief.update(c, mu, var).unwrap();
        }
        // The belief rows of each sample's own concept, as HI-SAC builds them.
        let (mut mu_b, mut var_b) = (vec![0.0f32; n * d], vec![0.0f32; n * d]);
        for (i, row) in r.iter().enumerate() {
            belief.write_f32(row.0, &mut mu_b[i * d..(i + 1) * d], &mut var_b[i * d..(i + 1) * d]);
        }
        let dev = Cpu::default();
        let flat = |f: fn(&Row) -> &Vec<f32>| r.iter().flat_map(|x| f(x).clone()).collect::<Vec<f32>>();
        let (mean, log_std, eps) = (flat(|x| &x.1), flat(|x| &x.2), flat(|x| &x.3));
        let (mean_f, log_std_f) = fuse(
            nn::tensor2(&dev, &mean, n, d).unwrap(),
            nn::tensor2(&dev, &log_std, n, d).unwrap(),
            nn::tensor2(&dev, &mu_b, n, d).unwrap(),
            nn::tensor2(&dev, &var_b, n, d).unwrap(),
            beta,
        );
        let (_, log_b) = nn::squashed_gaussian(mean_f, log_std_f, &nn::tensor2(&dev, &eps, n, d).unwrap()).unwrap();
        let log_b = log_b.as_vec();
        let rewards: Vec<f32> = r.iter().map(|x| x.4).collect();
        let terminated: Vec<f32> = r.iter().map(|x| f32::from(u8::from(x.5))).collect();
        let q1: Vec<f32> = r.iter().map(|x| x.6).collect();
        let q2: Vec<f32> = r.iter().map(|x| x.7).collect();
        let y = soft_target(&rewards, &terminated, &q1, &q2, &log_b, gamma, alpha);
        let actor = actor_objective(nn::tensor1(&dev, &log_b), nn::tensor1(&dev, &q1), nn::tensor1(&dev, &q2), alpha).as_vec();
        for (i, row) in r.iter().enumerate() {
            // Direct: eq. 12 with concept row.0's belief, then log B of the squashed sample.
            let (bm, bv) = (belief.mean(row.0), belief.var(row.0));
            let b64 = f64::from(beta);
            let mu: Vec<f64> = (0..d).map(|j| (1.0 - b64) * f64::from(row.1[j]) + b64 * bm[j]).collect();
            let var: Vec<f64> = (0..d).map(|j| (1.0 - b64) * (2.0 * f64::from(row.2[j])).exp() + b64 * bv[j]).collect();
            let u: Vec<f64> = (0..d).map(|j| mu[j] + var[j].sqrt() * f64::from(row.3[j])).collect();
            let want_log_b = squashed_gaussian_log_prob(&u, &mu, &var);
            // The network adds 1e-6 inside log(1 - tanh^2); compare away from saturation.
            if u.iter().all(|x| x.abs() < 3.0) {
                prop_assert!((f64::from(log_b[i]) - want_log_b).abs() < 1e-2 * (1.0 + want_log_b.abs()), "log B {} vs {}", log_b[i], want_log_b);
            }
            let lb = f64::from(log_b[i]);
            let live = if row.5 { 0.0 } else { 1.0 };
            let want_y = f64::from(row.4) + f64::from(gamma) * live * (f64::from(row.6.min(row.7)) - f64::from(alpha) * lb);
            prop_assert!((f64::from(y[i]) - want_y).abs() < 1e-4 * (1.0 + want_y.abs()), "y {} vs {}", y[i], want_y);
            let want_actor = f64::from(alpha) * lb - f64::from(row.6.min(row.7));
            prop_assert!((f64::from(actor[i]) - want_actor).abs() < 1e-4 * (1.0 + want_actor.abs()), "actor {} vs {}", actor[i], want_actor);
        }
    }
}
