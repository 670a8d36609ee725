//! HI-SAC (paper eq. 11-14) through the agent's own update, against a direct
//! f64 computation with the agent's noise draws, for K = 2 concepts whose
//! Gaussian beliefs differ and every `s'` in the other concept than its `s`:
//! the critic target uses `a' ~ B(.|s')` and `log B(a'|s')` with the belief
//! of `c(s')`; the actor and temperature losses `B(.|s)` with the belief of
//! `c(s)`; eq. 11 the product of each concept's belief with the updated
//! actor's batch mean and variance `exp(2 log_std)`.

use super::*;
use crate::agent::hi_fixtures::{assert_close, fitting_sample, scaled, state, states};

/// The fixture's states at a quarter of their scale.
fn obs(clusters: &[usize]) -> Vec<f32> {
    scaled(states(clusters), 0.25)
}
use crate::fusion::gaussian::squashed_gaussian_log_prob;

const D: usize = 2;
const ALPHA: f64 = 0.5;
/// Updates before the tested one: beta = 0.3 + 0.6 * 20 / 100.
const T: u64 = 20;
const BETA: f64 = 0.42;

/// An HI-SAC agent with fitted concepts, beliefs that differ between them
/// and `T` updates counted; returns the concept of each cluster.
fn agent() -> (Sac, [usize; 2]) {
    let p = SacParams {
        net_arch: vec![8],
        critic_arch: vec![8],
        n_envs: 1,
        hi: Some(HiSacParams {
            n_concepts: 2,
            concept_warmup: 6,
            beta: BetaRamp {
                beta_start: 0.3,
                beta_end: 0.9,
                beta_steps: 100,
            },
            ..HiSacParams::default()
        }),
        alpha: ALPHA,
        ..SacParams::default()
    };
    let space = Space::Box {
        low: vec![-1.0; D],
        high: vec![1.0; D],
    };
    let mut a = Sac::new(p.check().unwrap(), 2, &space, 3).unwrap();
    super::super::Learner::fit_concepts(&mut a, &scaled(fitting_sample(), 0.25)).unwrap();
    let hi = a.hi.as_mut().unwrap();
    let concept = |j: usize| {
        let mut l = Vec::new();
        assert!(hi
            .concepts
            .assign(&scaled(state(j, 0).to_vec(), 0.25), &mut l)
            .unwrap());
        l[0]
    };
    let k = [concept(0), concept(1)];
    assert_ne!(k[0], k[1]);
    hi.belief.update(k[0], &[0.8, -0.5], &[0.3, 0.6]).unwrap();
    hi.belief.update(k[1], &[-0.7, 0.4], &[1.5, 0.2]).unwrap();
    a.updates = T;
    (a, k)
}

/// `s` in clusters 0, 1, 0, 1 and `s'` in the other one.
fn batch() -> Batch {
    Batch {
        len: 4,
        obs: obs(&[0, 1, 0, 1]),
        actions: vec![0.2, -0.4, -0.6, 0.1, 0.9, 0.3, -0.2, -0.8],
        rewards: vec![0.5, -1.0, 0.25, 2.0],
        next_obs: obs(&[1, 0, 1, 0]),
        terminated: vec![0.0, 1.0, 0.0, 0.0],
        indices: vec![0, 1, 2, 3],
        ..Batch::default()
    }
}

/// Per row of `obs`: the tanh-squashed sample `tanh(u)` of eq. 12-13's fused
/// Gaussian (the actor's moments and `belief` (mean, var) of the row's
/// cluster), `u = mu_B + sqrt(var_B) eps`, and `log B` of it, in f64.
fn fused_samples(
    actor: &SquashedGaussianActor,
    obs: &[f32],
    beliefs: &[(Vec<f64>, Vec<f64>)],
    clusters: &[usize],
    beta: f64,
    eps: &[f32],
) -> (Vec<f32>, Vec<f64>) {
    let n = clusters.len();
    let (mean, log_std) = actor
        .mean_log_std(nn::tensor2(&Cpu::default(), obs, n, 2).unwrap())
        .unwrap();
    let (mean, log_std) = (mean.as_vec(), log_std.as_vec());
    let (mut acts, mut log_b) = (Vec::new(), Vec::new());
    for i in 0..n {
        let (bm, bv) = &beliefs[clusters[i]];
        let mu: Vec<f64> = (0..D)
            .map(|j| (1.0 - beta) * f64::from(mean[i * D + j]) + beta * bm[j])
            .collect();
        let var: Vec<f64> = (0..D)
            .map(|j| (1.0 - beta) * (2.0 * f64::from(log_std[i * D + j])).exp() + beta * bv[j])
            .collect();
        let u: Vec<f64> = (0..D)
            .map(|j| mu[j] + var[j].sqrt() * f64::from(eps[i * D + j]))
            .collect();
        acts.extend(u.iter().map(|x| x.tanh() as f32));
        log_b.push(squashed_gaussian_log_prob(&u, &mu, &var));
    }
    (acts, log_b)
}

/// Eq. 14's critic target in f64: `a' ~ B(.|s')` with the beliefs of the `s'` clusters.
fn direct_targets(
    a: &Sac,
    b: &Batch,
    beliefs: &[(Vec<f64>, Vec<f64>)],
    next_clusters: &[usize],
    beta: f64,
    eps_n: &[f32],
) -> Vec<f64> {
    let (a_next, log_b) = fused_samples(&a.actor, &b.next_obs, beliefs, next_clusters, beta, eps_n);
    let (q1, q2) = a.critic_target.values(&b.next_obs, &a_next, b.len).unwrap();
    (0..b.len)
        .map(|i| {
            let q = f64::from(q1[i].min(q2[i]));
            f64::from(b.rewards[i])
                + 0.99 * (1.0 - f64::from(b.terminated[i])) * (q - ALPHA * log_b[i])
        })
        .collect()
}

fn beliefs_by_cluster(a: &Sac, k: [usize; 2]) -> Vec<(Vec<f64>, Vec<f64>)> {
    let belief = &a.hi.as_ref().unwrap().belief;
    k.iter()
        .map(|&c| (belief.mean(c).to_vec(), belief.var(c).to_vec()))
        .collect()
}

#[test]
fn hi_sac_critic_target_is_eq14_with_log_b_of_c_next_state() {
    let (mut a, k) = agent();
    let beliefs = beliefs_by_cluster(&a, k);
    let b = batch();
    let eps_n = normal(&mut a.rng.clone(), b.len * D);
    let want = direct_targets(&a, &b, &beliefs, &[1, 0, 1, 0], BETA, &eps_n);
    let got = a.critic_target(&b, ALPHA as f32).unwrap();
    for (i, (&g, &w)) in got.iter().zip(&want).enumerate() {
        assert_close(f64::from(g), w, 1e-4, &format!("y[{i}]"));
    }
    // The fixture tells the readings apart: the belief of c(s), or the
    // actor's own pi (beta = 0), give other targets.
    let far = |other: Vec<f64>| want.iter().zip(&other).any(|(w, o)| (w - o).abs() > 1e-2);
    assert!(far(direct_targets(
        &a,
        &b,
        &beliefs,
        &[0, 1, 0, 1],
        BETA,
        &eps_n
    )));
    assert!(far(direct_targets(
        &a,
        &b,
        &beliefs,
        &[1, 0, 1, 0],
        0.0,
        &eps_n
    )));
}

#[test]
fn hi_sac_update_is_eq11_14_with_b_of_c_state_in_the_actor_and_temperature() {
    let (mut a, k) = agent();
    let beliefs = beliefs_by_cluster(&a, k);
    let b = batch();
    let (n, clusters) = (b.len, [0, 1, 0, 1]);
    let mut rng = a.rng.clone();
    let (eps_n, eps) = (normal(&mut rng, n * D), normal(&mut rng, n * D));
    let (actor_before, critic_before) = (a.actor.clone(), a.critic.clone());
    // Critic: mean((Q1 - y)^2) + mean((Q2 - y)^2) at the stored actions.
    let y = direct_targets(&a, &b, &beliefs, &[1, 0, 1, 0], BETA, &eps_n);
    let (q1, q2) = critic_before.values(&b.obs, &b.actions, n).unwrap();
    let critic_loss: f64 = (0..n)
        .map(|i| (f64::from(q1[i]) - y[i]).powi(2) + (f64::from(q2[i]) - y[i]).powi(2))
        .sum::<f64>()
        / n as f64;

    OffPolicyAgent::update(&mut a, &b, 100).unwrap();
    let m = |name: &str| a.metrics.get(name).unwrap();
    assert_close(m("beta"), BETA, 1e-6, "beta");
    assert_close(m("critic_loss"), critic_loss, 1e-4, "critic loss");

    // Actor: mean(alpha log B(a|s) - min(Q1, Q2)(s, a)), a ~ B(.|s) with the
    // belief of c(s) before the update, on the critic after its step.
    let (a_pi, log_b) = fused_samples(&actor_before, &b.obs, &beliefs, &clusters, BETA, &eps);
    let (q1, q2) = a.critic.values(&b.obs, &a_pi, n).unwrap();
    let actor_loss: f64 = (0..n)
        .map(|i| ALPHA * log_b[i] - f64::from(q1[i].min(q2[i])))
        .sum::<f64>()
        / n as f64;
    let mean_log_b = log_b.iter().sum::<f64>() / n as f64;
    assert_close(m("actor_loss"), actor_loss, 1e-4, "actor loss");
    assert_close(m("entropy"), -mean_log_b, 1e-4, "entropy: -mean log B(a|s)");
    // Temperature: one Adam step on -(mean log B + H_target), H_target = -D;
    // Adam's first step is lr * grad / (|grad| + 1e-8).
    let grad = -(mean_log_b - D as f64);
    let log_alpha = ALPHA.ln() - 1e-3 * grad / (grad.abs() + 1e-8);
    assert_close(m("alpha"), log_alpha.exp(), 1e-9, "alpha");

    // Eq. 11: each concept's belief times N(mean, exp(2 log_std)) of the
    // updated actor averaged over the concept's batch states.
    let (mean, log_std) = a
        .actor
        .mean_log_std(nn::tensor2(&a.dev, &b.obs, n, 2).unwrap())
        .unwrap();
    let (mean, log_std) = (mean.as_vec(), log_std.as_vec());
    assert!(
        log_std.iter().all(|l| l.abs() > 0.02),
        "variance and std coincide: {log_std:?}"
    );
    let belief = &a.hi.as_ref().unwrap().belief;
    let mut var_sum = 0.0;
    for (j, (bm, bv)) in beliefs.iter().enumerate() {
        let rows: Vec<usize> = (0..n).filter(|&i| clusters[i] == j).collect();
        for dim in 0..D {
            let avg = |f: &dyn Fn(usize) -> f64| {
                rows.iter().map(|&i| f(i)).sum::<f64>() / rows.len() as f64
            };
            let mu_c = avg(&|i| f64::from(mean[i * D + dim]));
            let var_c = avg(&|i| (2.0 * f64::from(log_std[i * D + dim])).exp());
            let mu = (var_c * bm[dim] + bv[dim] * mu_c) / (var_c + bv[dim]);
            let var = 1.0 / (1.0 / var_c + 1.0 / bv[dim]);
            assert_close(belief.mean(k[j])[dim], mu, 1e-5, "eq. 11 mean");
            assert_close(belief.var(k[j])[dim], var, 1e-5, "eq. 11 variance");
            var_sum += var;
        }
    }
    // belief_var: the mean over the concepts and dimensions of var_k.
    assert_close(
        m("belief_var"),
        var_sum / (2 * D) as f64,
        1e-5,
        "belief_var",
    );
}

/// Acting greedily: `tanh` of the actor's own mean unless `act_fused`, then
/// of B's mean at `s` (eq. 12 with the belief of `c(s)`), which differs here.
#[test]
fn hi_sac_acts_with_the_actor_unless_act_fused() {
    let (mut a, _) = agent();
    let s = obs(&[0, 1]);
    let step = a.p.learning_starts;
    let greedy = |a: &mut Sac| match a.act(&s, 2, false, step).unwrap() {
        Actions::Continuous(v) => v,
        other => panic!("continuous actions, not {other:?}"),
    };
    let x = nn::tensor2(&a.dev, &s, 2, 2).unwrap();
    let actor = a.actor.mean_log_std(x.clone()).unwrap().0.tanh().as_vec();
    let fused = a.dist(x, &s, 2, true).unwrap().0.tanh().as_vec();
    assert!(
        actor.iter().zip(&fused).any(|(p, b)| (p - b).abs() > 1e-2),
        "the fixture's B and pi must act differently: {actor:?} {fused:?}"
    );
    let close = |got: Vec<f32>, want: &[f32], what: &str| {
        for (g, w) in got.into_iter().zip(want) {
            assert_close(f64::from(g), f64::from(*w), 1e-6, what);
        }
    };
    close(greedy(&mut a), &actor, "act with act_fused = false");
    a.p.hi.as_mut().unwrap().act_fused = true;
    close(greedy(&mut a), &fused, "act with act_fused = true");
}
