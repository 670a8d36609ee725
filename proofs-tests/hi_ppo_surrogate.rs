//! HI-PPO (paper eq. 9-10, `eq:cbdppo_beta` line 249 and `eq:cbdppo_loss`
//! line 254; docs/method.md §3.6): the ratio of the clipped surrogate is
//! `B(a|s) / pi_old(a|s)` with `B = (1 - beta) pi_theta + beta b`, so at
//! `theta = theta_old` it equals `(1 - beta) + beta b(a|c(s)) / pi_old(a|s)`,
//! not 1; the entropy bonus is the entropy of `B`; and the surrogate clips the
//! ratio to `[1 - eps, 1 + eps]` as eq. 8 and 10 state:
//! `min(rho A, clip(rho, 1 - eps, 1 + eps) A)`. Checked on the agent's own
//! functions (`hirl::agent::ppo::{hi_ratio, clipped_surrogate}`) against a
//! direct f64 computation, for any logits, belief, beta and actions.

use dfdx::prelude::*;
use hirl::agent::ppo::{clipped_surrogate, hi_ratio};
use hirl::nn;
use proptest::prelude::*;

fn softmax(row: &[f32]) -> Vec<f64> {
    let m = row.iter().cloned().fold(f32::NEG_INFINITY, f32::max);
    let e: Vec<f64> = row.iter().map(|&x| f64::from(x - m).exp()).collect();
    let z: f64 = e.iter().sum();
    e.iter().map(|x| x / z).collect()
}

fn cases() -> impl Strategy<Value = (usize, usize, Vec<f32>, Vec<f32>, Vec<usize>)> {
    (1usize..=6, 2usize..=5).prop_flat_map(|(n, a)| {
        (
            Just(n),
            Just(a),
            proptest::collection::vec(-4.0..4.0f32, n * a),
            proptest::collection::vec(prop_oneof![Just(0.0f32), 0.0..1.0f32], n * a),
            proptest::collection::vec(0..a, n),
        )
    })
}

proptest! {
    /// At theta = theta_old the HI-PPO ratio is (1 - beta) + beta b / pi_old,
    /// and the entropy is -sum B ln(B + 1e-8).
    #[test]
    fn claim_hi_ppo_ratio_at_theta_old((n, na, logits, braw, actions) in cases(), beta in 0.0..=1.0f32) {
        let mut belief = braw.clone();
        for row in belief.chunks_exact_mut(na) {
            let z: f32 = row.iter().sum();
            if z == 0.0 { row[0] = 1.0 } else { row.iter_mut().for_each(|x| *x /= z) }
        }
        let dev = Cpu::default();
        let pi: Vec<Vec<f64>> = logits.chunks_exact(na).map(softmax).collect();
        let old_logp: Vec<f32> = (0..n).map(|i| pi[i][actions[i]].ln() as f32).collect();
        let (ratio, entropy) = hi_ratio(
            nn::tensor2(&dev, &logits, n, na).unwrap(),
            &belief,
            beta,
            &actions,
            nn::tensor1(&dev, &old_logp),
        ).unwrap();
        let (ratio, entropy) = (ratio.as_vec(), entropy.as_vec());
        for i in 0..n {
            let (a, b) = (actions[i], f64::from(belief[i * na + actions[i]]));
            let want = (1.0 - f64::from(beta)) + f64::from(beta) * b / pi[i][a];
            prop_assert!((f64::from(ratio[i]) - want).abs() <= 1e-4 * want.max(1.0), "ratio {} vs {}", ratio[i], want);
            let fused: Vec<f64> = (0..na).map(|j| (1.0 - f64::from(beta)) * pi[i][j] + f64::from(beta) * f64::from(belief[i * na + j])).collect();
            let h: f64 = -fused.iter().map(|p| p * (p + 1e-8).ln()).sum::<f64>();
            prop_assert!((f64::from(entropy[i]) - h).abs() < 1e-4, "entropy {} vs {}", entropy[i], h);
        }
        if beta == 0.0 {
            prop_assert!(ratio.iter().all(|r| (r - 1.0).abs() < 1e-5), "PPO's ratio is 1 at theta_old: {:?}", ratio);
        }
    }

    /// Eq. 8 and 10: min(rho A, clip(rho, 1 - eps, 1 + eps) A), per sample.
    #[test]
    fn claim_hi_ppo_clipped_surrogate(
        rows in proptest::collection::vec((0.0..3.0f32, -5.0..5.0f32), 1..16),
        eps in 0.01..0.5f32,
    ) {
        let dev = Cpu::default();
        let rho: Vec<f32> = rows.iter().map(|r| r.0).collect();
        let adv: Vec<f32> = rows.iter().map(|r| r.1).collect();
        let got = clipped_surrogate(nn::tensor1(&dev, &rho), nn::tensor1(&dev, &adv), eps).as_vec();
        for i in 0..rows.len() {
            let want = (rho[i] * adv[i]).min(rho[i].clamp(1.0 - eps, 1.0 + eps) * adv[i]);
            prop_assert!((got[i] - want).abs() <= 1e-6 * (1.0 + want.abs()), "{} vs {}", got[i], want);
        }
    }
}
