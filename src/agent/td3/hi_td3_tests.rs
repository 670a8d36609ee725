//! HI-TD3 (appendix "HI-TD3") on a 2-D action space through the agent's own
//! actor step, against a direct f64 computation with `g = grad_a Q_min(s, a)`
//! at `a = pi(s)` taken by central differences, for K = 2 concepts whose
//! directions differ: `beta = clamp(b_{c(s)} . g_hat, 0, 1)` (positive in one
//! concept, clamped to 0 in the other), `B = c normalise((1 - beta) g_hat +
//! beta b_{c(s)})` with each sample's own concept, the blended action
//! `clamp(pi(s) + B, -1, 1)` (the clamp active in some rows), and one EMA
//! step per concept towards its batch-mean `g_hat`.

use super::*;
use crate::agent::hi_fixtures::{assert_close, fitting_sample, state, states, unit};

const D: usize = 2;
/// The perturbation length: long enough (the authors' is 0.05) that
/// `pi(s) + B` leaves `[-1, 1]` in some rows of the untrained actor.
const C: f64 = 1.4;
const ETA: f64 = 0.3;

fn agent() -> Td3 {
    let p = Td3Params {
        net_arch: vec![8],
        critic_arch: vec![32],
        n_envs: 1,
        policy_delay: 1,
        hi: Some(HiTd3Params {
            n_concepts: 2,
            concept_warmup: 6,
            eta: ETA,
            perturbation: C,
        }),
        ..Td3Params::default()
    };
    let space = Space::Box {
        low: vec![-1.0; D],
        high: vec![1.0; D],
    };
    Td3::new(p.check().unwrap(), 2, &space, 10_000, 9).unwrap()
}

const CLUSTERS: [usize; 6] = [0, 1, 0, 1, 1, 0];

fn batch() -> Batch {
    Batch {
        len: 6,
        obs: states(&CLUSTERS),
        actions: vec![
            0.2, -0.4, -0.6, 0.1, 0.9, 0.3, -0.2, -0.8, 0.5, 0.5, -0.1, 0.7,
        ],
        rewards: vec![0.5, -1.0, 0.25, 2.0, 0.0, 1.0],
        next_obs: states(&[1, 0, 1, 0, 0, 1]),
        terminated: vec![0.0, 1.0, 0.0, 0.0, 0.0, 0.0],
        indices: (0..6).collect(),
        ..Batch::default()
    }
}

/// `pi(s)` of each row of `obs`.
fn pi(actor: &DeterministicActor, obs: &[f32]) -> Vec<f32> {
    let n = obs.len() / 2;
    actor
        .forward(nn::tensor2(&Cpu::default(), obs, n, 2).unwrap())
        .unwrap()
        .as_vec()
}

fn q_min(critic: &TwinQ, obs: &[f32], act: &[f32]) -> Vec<f64> {
    let (q1, q2) = critic.values(obs, act, obs.len() / 2).unwrap();
    q1.iter()
        .zip(&q2)
        .map(|(a, b)| f64::from(a.min(*b)))
        .collect()
}

/// `g_hat = g / |g|`, `g = grad_a Q_min(s, a)` by central differences, per row.
fn g_hat(critic: &TwinQ, obs: &[f32], a: &[f32]) -> Vec<Vec<f64>> {
    let h = 1e-2f32;
    (0..obs.len() / 2)
        .map(|i| {
            let s = &obs[i * 2..i * 2 + 2];
            let g: Vec<f64> = (0..D)
                .map(|j| {
                    let (mut up, mut down) = (
                        a[i * D..(i + 1) * D].to_vec(),
                        a[i * D..(i + 1) * D].to_vec(),
                    );
                    up[j] += h;
                    down[j] -= h;
                    let q = |x: &[f32]| q_min(critic, s, x)[0];
                    (q(&up) - q(&down)) / (2.0 * f64::from(h))
                })
                .collect();
            unit(&g)
        })
        .collect()
}

/// The direct perturbations of each row and their betas, with `dirs[cluster]`.
fn direct_steps(
    g: &[Vec<f64>],
    dirs: &[Vec<f64>; 2],
    clusters: &[usize],
) -> (Vec<Vec<f64>>, Vec<f64>) {
    g.iter()
        .zip(clusters)
        .map(|(g, &j)| {
            let b = &dirs[j];
            let beta = (b[0] * g[0] + b[1] * g[1]).clamp(0.0, 1.0);
            let mix: Vec<f64> = (0..D).map(|k| (1.0 - beta) * g[k] + beta * b[k]).collect();
            (unit(&mix).iter().map(|x| C * x).collect(), beta)
        })
        .unzip()
}

/// The direct EMA: `normalise((1 - eta) b + eta normalise(sum of the cluster's g_hat))`.
fn direct_ema(g: &[Vec<f64>], dirs: &[Vec<f64>; 2], clusters: &[usize], j: usize) -> Vec<f64> {
    let mut sum = vec![0.0; D];
    for (g, _) in g.iter().zip(clusters).filter(|(_, &c)| c == j) {
        sum.iter_mut().zip(g).for_each(|(s, x)| *s += x);
    }
    let g = unit(&sum);
    unit(
        &(0..D)
            .map(|k| (1.0 - ETA) * dirs[j][k] + ETA * g[k])
            .collect::<Vec<_>>(),
    )
}

/// `v` rotated by `angle` radians.
fn rotate(v: &[f64], angle: f64) -> Vec<f64> {
    let (s, c) = angle.sin_cos();
    vec![c * v[0] - s * v[1], s * v[0] + c * v[1]]
}

/// Fits the concepts and sets the direction of each cluster at `angles` from
/// its rows' mean `g_hat` (beta is about the cosine, or 0 past 90 degrees).
/// Returns the concepts and the directions.
fn with_beliefs(a: &mut Td3, angles: [f64; 2]) -> ([usize; 2], [Vec<f64>; 2]) {
    super::super::Learner::fit_concepts(a, &fitting_sample()).unwrap();
    let b = batch();
    let g = g_hat(&a.critic, &b.obs, &pi(&a.actor, &b.obs));
    let mean = |j: usize| {
        let mut m = vec![0.0; D];
        for (g, _) in g.iter().zip(CLUSTERS).filter(|(_, c)| *c == j) {
            m.iter_mut().zip(g).for_each(|(s, x)| *s += x);
        }
        unit(&m)
    };
    let dirs = [rotate(&mean(0), angles[0]), rotate(&mean(1), angles[1])];
    let hi = a.hi.as_mut().unwrap();
    let mut k = [0; 2];
    for j in 0..2 {
        let mut l = Vec::new();
        assert!(hi.concepts.assign(&state(j, 0), &mut l).unwrap());
        k[j] = l[0];
        let dir: Vec<f32> = dirs[j].iter().map(|&x| x as f32).collect();
        hi.belief.update(k[j], &dir).unwrap();
    }
    assert_ne!(k[0], k[1]);
    (k, dirs)
}

fn direction(a: &Td3, k: usize) -> Vec<f64> {
    a.hi.as_ref()
        .unwrap()
        .belief
        .direction(k)
        .iter()
        .map(|&x| f64::from(x))
        .collect()
}

/// Each concept's direction after the update against [`direct_ema`].
fn check_ema(a: &Td3, k: [usize; 2], g: &[Vec<f64>], dirs: &[Vec<f64>; 2]) {
    for (j, &kj) in k.iter().enumerate() {
        let want = direct_ema(g, dirs, &CLUSTERS, j);
        for (got, want) in direction(a, kj).iter().zip(&want) {
            assert_close(*got, *want, 1e-3, &format!("EMA direction of cluster {j}"));
        }
    }
}

#[test]
fn hi_td3_perturbation_uses_each_samples_concept_and_steps_each_concepts_ema() {
    let mut a = agent();
    // beta about cos(40 deg) in cluster 0 and cos(69 deg) in cluster 1.
    let (k, dirs) = with_beliefs(&mut a, [0.7, -1.2]);
    let b = batch();
    let act = pi(&a.actor, &b.obs);
    let g = g_hat(&a.critic, &b.obs, &act);
    let (want, betas) = direct_steps(&g, &dirs, &CLUSTERS);
    assert!(
        betas.iter().all(|&x| x > 0.2 && x < 0.9),
        "betas: {betas:?}"
    );
    // The fixture tells each sample's own concept from the first sample's.
    let (first, _) = direct_steps(&g, &dirs, &[CLUSTERS[0]; 6]);
    let far = want
        .iter()
        .flatten()
        .zip(first.iter().flatten())
        .any(|(w, f)| (w - f).abs() > 1e-2);
    assert!(far, "the two concepts' directions give the same steps");

    let hi = a.hi.as_mut().unwrap();
    assert!(hi.concepts.assign(&b.obs, &mut hi.labels).unwrap());
    let obs = nn::tensor2(&a.dev, &b.obs, b.len, 2).unwrap();
    let (got, beta_mean) = hi
        .perturbation(&a.critic, true, C as f32, &obs, &act)
        .unwrap();
    for (i, w) in want.iter().enumerate() {
        for j in 0..D {
            assert_close(
                f64::from(got[i * D + j]),
                w[j],
                1e-3,
                &format!("B[{i}][{j}]"),
            );
        }
    }
    assert_close(
        beta_mean,
        betas.iter().sum::<f64>() / b.len as f64,
        1e-3,
        "mean beta",
    );
    check_ema(&a, k, &g, &dirs);
}

#[test]
fn hi_td3_actor_step_maximises_q_of_the_clamped_blended_action() {
    let mut a = agent();
    // beta about cos(40 deg) in cluster 0 and 0 in cluster 1 (195 degrees).
    let (k, dirs) = with_beliefs(&mut a, [0.7, 3.4]);
    let b = batch();
    let actor_before = a.actor.clone();
    OffPolicyAgent::update(&mut a, &b, 30_000).unwrap();
    // Direct, on the critic after its step (the one the actor step used).
    let act = pi(&actor_before, &b.obs);
    let g = g_hat(&a.critic, &b.obs, &act);
    let (steps, betas) = direct_steps(&g, &dirs, &CLUSTERS);
    assert!(
        betas.iter().any(|&x| x > 0.2 && x < 1.0),
        "no beta in (0, 1): {betas:?}"
    );
    assert!(betas.contains(&0.0), "no beta clamped to 0: {betas:?}");
    let raw: Vec<f32> = (0..b.len * D)
        .map(|x| (f64::from(act[x]) + steps[x / D][x % D]) as f32)
        .collect();
    let blended: Vec<f32> = raw.iter().map(|x| x.clamp(-1.0, 1.0)).collect();
    assert!(
        raw.iter().any(|x| x.abs() > 1.0),
        "the clamp is never active: {raw:?}"
    );
    assert!(raw.iter().any(|x| x.abs() < 1.0));
    let loss = |act: &[f32]| -q_min(&a.critic, &b.obs, act).iter().sum::<f64>() / b.len as f64;
    let m = |name: &str| a.metrics.get(name).unwrap();
    assert_close(m("actor_loss"), loss(&blended), 1e-4, "actor loss");
    assert!(
        (loss(&blended) - loss(&raw)).abs() > 1e-3,
        "the clamp does not change the loss: {} vs {}",
        loss(&blended),
        loss(&raw)
    );
    assert_close(
        m("beta_mean"),
        betas.iter().sum::<f64>() / b.len as f64,
        1e-3,
        "mean beta",
    );
    check_ema(&a, k, &g, &dirs);
}
