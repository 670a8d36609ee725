//! HI-PPO's ratio and clipped surrogate (paper eq. 8-10) at `theta_old`,
//! through the agent's own update, against a direct f64 computation, with
//! K = 2 concepts whose beliefs differ: on the first minibatch the ratio is
//! `B(a|s) / pi_old(a|s) = (1 - beta) + beta b(a|c(s)) / pi_old(a|s)`, with
//! `beta` at the minibatch update count.

use super::*;
use crate::agent::hi_fixtures::{assert_close, check_counts, fitting_sample, state, states};
use crate::buffer::{ActionKind, AdvNorm, StepData};

const CLIP: f64 = 0.2;

fn agent() -> Ppo {
    let p = PpoParams {
        rep_arch: vec![8],
        net_arch: vec![8],
        critic_arch: vec![8],
        n_envs: 2,
        n_steps: 4,
        n_epochs: 1,
        batch_size: 8,
        hi: Some(HiPpoParams {
            concepts: HiDiscreteParams {
                n_concepts: 2,
                concept_warmup: 6,
                ..HiPpoParams::default().concepts
            },
            concept_features: false,
            beta: BetaRamp {
                beta_start: 0.0,
                beta_end: 0.8,
                beta_steps: 2_000,
            },
        }),
        ..PpoParams::default()
    };
    Ppo::new(
        p.check().unwrap(),
        &[2],
        &Space::Discrete { n: 3 },
        100_000,
        5,
    )
    .unwrap()
}

/// A rollout of 4 steps of 2 copies, one in each cluster, from the agent's own policy.
fn rollout(a: &mut Ppo) -> RolloutBuffer {
    let mut buf = RolloutBuffer::new(4, 2, 2, ActionKind::Discrete).unwrap();
    for t in 0..4 {
        let obs = states(&[t % 2, (t + 1) % 2]);
        let step = a.act_rollout(&obs, 2, 0).unwrap();
        let Actions::Discrete(actions) = &step.actions else {
            panic!("discrete head")
        };
        let data = StepData {
            obs: &obs,
            rewards: &[0.3 * t as f32, 1.0 - 0.5 * t as f32],
            terminated: &[t == 2, false],
            truncated: &[false, false],
            values: &step.values,
            log_probs: &step.log_probs,
            final_values: &[0.0, 0.0],
        };
        buf.add_discrete(&data, actions).unwrap();
    }
    buf.compute_gae(&[0.1, -0.2], 0.98, 0.95, AdvNorm::Buffer)
        .unwrap();
    buf
}

#[test]
fn hi_ppo_ratio_and_surrogate_at_theta_old_are_eq8_10_at_the_minibatch_count() {
    let mut a = agent();
    super::super::Learner::fit_concepts(&mut a, &fitting_sample()).unwrap();
    // Cluster 0 took action 0 three times and action 1 once; cluster 1 action 2 four times.
    for (clusters, actions) in [
        ([0, 1], [0, 2]),
        ([1, 0], [2, 0]),
        ([0, 1], [1, 2]),
        ([1, 0], [2, 0]),
    ] {
        OnPolicyAgent::observe(
            &mut a,
            &states(&clusters),
            &Actions::Discrete(actions.to_vec()),
            0,
        )
        .unwrap();
    }
    let beliefs = [[0.75, 0.25, 0.0], [0.0, 0.0, 1.0]];
    let hi = a.hi.as_ref().unwrap();
    let concept = |j: usize| hi.concepts_of(&state(j, 0)).unwrap().unwrap()[0];
    let (k0, k1) = (concept(0), concept(1));
    assert_ne!(k0, k1);
    assert_eq!(hi.belief().belief(k0).unwrap(), beliefs[0]);
    assert_eq!(hi.belief().belief(k1).unwrap(), beliefs[1]);

    let buf = rollout(&mut a);
    let mut all = RolloutBatch::default();
    buf.fill_batch(&(0..8).collect::<Vec<_>>(), &mut all)
        .unwrap();
    let labels =
        a.hi.as_ref()
            .unwrap()
            .concepts_of(&all.obs)
            .unwrap()
            .unwrap();
    let logits = a
        .policy
        .net
        .logits(a.policy.obs_rows(&all.obs, all.len, NoneTape).unwrap())
        .unwrap()
        .as_vec();

    // Direct, in f64, at t = 1000 minibatch updates: beta = 0.8 * 1000 / 2000.
    let t = 1_000u64;
    a.minibatch_updates = t;
    let beta = 0.8 * t as f64 / 2_000.0;
    let (mut ratios, mut surr, mut entropy) = (Vec::new(), Vec::new(), 0.0);
    for i in 0..all.len {
        let row: Vec<f64> = logits[i * 3..(i + 1) * 3]
            .iter()
            .map(|&x| f64::from(x))
            .collect();
        let m = row.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        let z: f64 = row.iter().map(|x| (x - m).exp()).sum();
        let pi: Vec<f64> = row.iter().map(|x| (x - m).exp() / z).collect();
        let belief = if labels[i] == k0 {
            beliefs[0]
        } else {
            beliefs[1]
        };
        let fused: Vec<f64> = (0..3)
            .map(|k| (1.0 - beta) * pi[k] + beta * belief[k])
            .collect();
        let act = all.actions_discrete[i];
        let pi_old = f64::from(all.log_probs[i]).exp();
        let rho = fused[act] / pi_old;
        // At theta_old: rho = (1 - beta) + beta b(a|c(s)) / pi_old(a|s).
        assert_close(
            rho,
            (1.0 - beta) + beta * belief[act] / pi_old,
            1e-5,
            "rho at theta_old",
        );
        let adv = f64::from(all.advantages[i]);
        surr.push((rho * adv).min(rho.clamp(1.0 - CLIP, 1.0 + CLIP) * adv));
        entropy -= fused.iter().map(|p| p * (p + 1e-8).ln()).sum::<f64>();
        ratios.push(rho);
    }
    let n = all.len as f64;
    let clipped = ratios.iter().filter(|r| (*r - 1.0).abs() > CLIP).count() as f64 / n;
    assert!(
        clipped > 0.0 && clipped < 1.0,
        "clip fraction {clipped}: the fixture should clip some rows"
    );

    OnPolicyAgent::update(&mut a, &buf, 40_000).unwrap();
    let m = |name: &str| a.metrics.get(name).unwrap();
    assert_close(m("beta"), beta, 1e-6, "beta");
    assert_close(
        m("ratio_mean"),
        ratios.iter().sum::<f64>() / n,
        1e-5,
        "mean ratio",
    );
    assert_eq!(
        m("clip_fraction_old"),
        clipped,
        "clip fraction at theta_old"
    );
    assert_close(
        m("policy_loss"),
        -surr.iter().sum::<f64>() / n,
        1e-5,
        "policy loss",
    );
    assert_close(m("entropy"), entropy / n, 1e-5, "entropy of B");
    assert_eq!(a.minibatch_updates, t + 1);
}

#[test]
fn hi_ppo_observe_counts_every_env_copy_in_its_own_concept() {
    let a = std::cell::RefCell::new(agent());
    check_counts(
        |obs, actions| {
            OnPolicyAgent::observe(
                &mut *a.borrow_mut(),
                obs,
                &Actions::Discrete(actions.to_vec()),
                0,
            )
            .unwrap()
        },
        |s| {
            a.borrow()
                .hi
                .as_ref()
                .unwrap()
                .concepts_of(s)
                .unwrap()
                .map(|l| l[0])
        },
        |k| a.borrow().hi.as_ref().unwrap().belief().counts(k).to_vec(),
    );
}

/// `B`'s entropy stays finite where `B` has an action of probability 0
/// (the belief never saw it and the policy's softmax underflows): `0 ln(0 +
/// 1e-8) = 0`, not `0 ln(0 - 1e-8)`, a NaN.
#[test]
fn hi_ppo_entropy_is_finite_where_b_is_zero() {
    let dev = Cpu::default();
    // pi = softmax([0, -200]) = [1, 0] in f32; b = [1, 0]; B = [1, 0].
    let (ratio, entropy) = hi_ratio(
        nn::tensor2(&dev, &[0.0, -200.0], 1, 2).unwrap(),
        &[1.0, 0.0],
        0.5,
        &[0],
        nn::tensor1(&dev, &[0.0]),
    )
    .unwrap();
    assert_eq!(ratio.as_vec(), vec![1.0]);
    let h = entropy.as_vec()[0];
    assert!(
        h.is_finite() && h.abs() < 1e-6,
        "entropy of B = [1, 0]: {h}"
    );
}
