//! HI-DQN's target (paper eq. 4-7) through the agent's own update path,
//! against a direct f64 computation, with K = 2 concepts whose beliefs
//! differ and every `s'` in the other concept than its `s`:
//! `y = r + gamma (1 - terminated) sum_a B(a|s') Q_target(s', a)`,
//! `B = (1 - beta_t) q_t(.|s') + beta_t b(.|c(s'))`, `q_t` the top-2 softmax of
//! `Q_target(s', .)` at temperature `1 / inv_temp_t`, both at the update count.

use super::*;
use crate::agent::hi_fixtures::{assert_close, check_counts, fitting_sample, state, states};

const N_ACTIONS: usize = 3;

fn agent() -> Dqn {
    let hi = HiDqnParams::default();
    let p = DqnParams {
        net_arch: vec![16],
        n_envs: 3,
        hi: Some(HiDqnParams {
            concepts: HiDiscreteParams {
                n_concepts: 2,
                concept_warmup: 6,
                ..hi.concepts
            },
            inv_temp_start: 0.5,
            inv_temp_slope: 0.05,
            beta: BetaRamp {
                beta_start: 0.1,
                beta_end: 0.9,
                beta_steps: 100,
            },
            ..hi
        }),
        ..DqnParams::default()
    };
    Dqn::new(p.check().unwrap(), &[2], N_ACTIONS, 10_000, 7).unwrap()
}

/// `softmax(q / tau)` over the `k` largest entries of `q` (ties to the lower index).
fn top_k_softmax(q: &[f64], k: usize, tau: f64) -> Vec<f64> {
    let mut order: Vec<usize> = (0..q.len()).collect();
    order.sort_by(|&a, &b| q[b].partial_cmp(&q[a]).unwrap().then(a.cmp(&b)));
    let top = &order[..k];
    let m = top.iter().map(|&i| q[i]).fold(f64::NEG_INFINITY, f64::max);
    let e: Vec<f64> = (0..q.len())
        .map(|i| {
            if top.contains(&i) {
                ((q[i] - m) / tau).exp()
            } else {
                0.0
            }
        })
        .collect();
    let s: f64 = e.iter().sum();
    e.iter().map(|x| x / s).collect()
}

/// The fixed batch: `s` in clusters 0, 1, 0, 1 and `s'` in the other one.
fn batch() -> Batch {
    Batch {
        len: 4,
        obs: states(&[0, 1, 0, 1]),
        actions_discrete: vec![0, 1, 2, 1],
        rewards: vec![0.5, -1.0, 0.25, 2.0],
        next_obs: states(&[1, 0, 1, 0]),
        terminated: vec![0.0, 0.0, 1.0, 0.0],
        indices: vec![0, 1, 2, 3],
        ..Batch::default()
    }
}

/// Direct HI-Q targets for `batch` with the beliefs `b[cluster]` given per
/// cluster of `s'` (`next_clusters`), at `beta` and temperature `tau`.
fn direct_targets(
    a: &Dqn,
    b: &Batch,
    next_clusters: &[usize],
    beliefs: &[Vec<f64>; 2],
    beta: f64,
    tau: f64,
) -> Vec<f64> {
    let q_t = a.q_target.values(&a.dev, &b.next_obs, b.len).unwrap();
    (0..b.len)
        .map(|i| {
            let q: Vec<f64> = q_t[i * N_ACTIONS..(i + 1) * N_ACTIONS]
                .iter()
                .map(|&x| f64::from(x))
                .collect();
            let z = top_k_softmax(&q, 2, tau);
            let belief = &beliefs[next_clusters[i]];
            let expect: f64 = (0..N_ACTIONS)
                .map(|k| ((1.0 - beta) * z[k] + beta * belief[k]) * q[k])
                .sum();
            f64::from(b.rewards[i]) + 0.99 * (1.0 - f64::from(b.terminated[i])) * expect
        })
        .collect()
}

/// An agent with fitted concepts and counts that differ between the clusters
/// (cluster 0 mostly action 0, cluster 1 mostly action 2); returns the beliefs.
fn agent_with_beliefs() -> (Dqn, [Vec<f64>; 2]) {
    let mut a = agent();
    super::super::Learner::fit_concepts(&mut a, &fitting_sample()).unwrap();
    let steps: [([usize; 3], [usize; 3]); 3] = [
        ([0, 1, 0], [0, 2, 0]),
        ([1, 0, 1], [2, 1, 1]),
        ([0, 1, 1], [0, 2, 2]),
    ];
    for (clusters, actions) in steps {
        OffPolicyAgent::observe(
            &mut a,
            &states(&clusters),
            &Actions::Discrete(actions.to_vec()),
            0,
        )
        .unwrap();
    }
    let beliefs = [vec![0.75, 0.25, 0.0], vec![0.0, 0.2, 0.8]];
    let b = beliefs.clone();
    let hi = a.hi.as_ref().unwrap();
    for (j, want) in b.iter().enumerate() {
        let k = hi.concepts_of(&state(j, 0)).unwrap().unwrap()[0];
        let got = hi.belief().belief(k).unwrap();
        assert_eq!(&got, want, "b(.|c) of cluster {j}");
    }
    (a, beliefs)
}

#[test]
fn hi_dqn_target_is_eq4_7_with_the_belief_of_c_next_state_at_the_update_count() {
    let (mut a, beliefs) = agent_with_beliefs();
    let t = 40u64;
    a.updates = t;
    let beta = 0.1 + (0.9 - 0.1) * (t as f64 / 100.0);
    let inv_temp = 0.5 + 0.05 * t as f64;
    let b = batch();
    let want = direct_targets(&a, &b, &[1, 0, 1, 0], &beliefs, beta, 1.0 / inv_temp);
    let got = a.td_target(&b).unwrap();
    for (i, (&g, &w)) in got.iter().zip(&want).enumerate() {
        assert_close(f64::from(g), w, 1e-5, &format!("y[{i}]"));
    }
    assert_close(a.metrics.get("beta").unwrap(), beta, 1e-6, "beta metric");
    assert_close(
        a.metrics.get("inv_temp").unwrap(),
        inv_temp,
        1e-12,
        "inv_temp metric",
    );
    // The fixture tells the readings apart: the belief of c(s), the inverse
    // temperature used as a temperature, or 1 - beta for beta give other targets.
    let far = |other: Vec<f64>| want.iter().zip(&other).any(|(w, o)| (w - o).abs() > 1e-3);
    assert!(far(direct_targets(
        &a,
        &b,
        &[0, 1, 0, 1],
        &beliefs,
        beta,
        1.0 / inv_temp
    )));
    assert!(far(direct_targets(
        &a,
        &b,
        &[1, 0, 1, 0],
        &beliefs,
        beta,
        inv_temp
    )));
    assert!(far(direct_targets(
        &a,
        &b,
        &[1, 0, 1, 0],
        &beliefs,
        1.0 - beta,
        1.0 / inv_temp
    )));
}

#[test]
fn hi_dqn_update_regresses_q_on_the_eq4_7_target() {
    let (mut a, beliefs) = agent_with_beliefs();
    a.updates = 40;
    let b = batch();
    let want = direct_targets(&a, &b, &[1, 0, 1, 0], &beliefs, 0.42, 1.0 / 2.5);
    let q = a.q.values(&a.dev, &b.obs, b.len).unwrap();
    let loss: f64 = (0..b.len)
        .map(|i| (f64::from(q[i * N_ACTIONS + b.actions_discrete[i]]) - want[i]).powi(2))
        .sum::<f64>()
        / b.len as f64;
    OffPolicyAgent::update(&mut a, &b, 5_000).unwrap();
    assert_close(a.metrics.get("loss").unwrap(), loss, 1e-5, "loss");
    assert_eq!(a.updates, 41);
}

#[test]
fn hi_dqn_observe_counts_every_env_copy_in_its_own_concept() {
    let a = std::cell::RefCell::new(agent());
    check_counts(
        |obs, actions| {
            OffPolicyAgent::observe(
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

/// With replay ids the concept of each stored `s'` is kept per slot: the
/// target is the same as without ids, a slot whose transition changed (a
/// new id) gets the concept of its new `s'`, and a repeated id keeps the
/// concept it was first given.
#[test]
fn hi_dqn_target_with_replay_ids_takes_each_transitions_own_concept() {
    let (mut a, beliefs) = agent_with_beliefs();
    a.updates = 40;
    let (beta, tau) = (0.42, 1.0 / 2.5);
    let mut b = batch();
    b.ids = vec![10, 11, 12, 13];
    let want = direct_targets(&a, &b, &[1, 0, 1, 0], &beliefs, beta, tau);
    let check = |a: &mut Dqn, b: &Batch, want: &[f64], what: &str| {
        let got = a.td_target(b).unwrap();
        for (i, (&g, &w)) in got.iter().zip(want).enumerate() {
            assert_close(f64::from(g), w, 1e-5, &format!("{what}: y[{i}]"));
        }
    };
    check(&mut a, &b, &want, "first replay");
    check(&mut a, &b, &want, "replayed again");
    // Slot 0 now holds another transition (new id) whose s' is in cluster 0.
    let mut moved = b.clone();
    moved.next_obs[..2].copy_from_slice(&state(0, 0));
    moved.ids[0] = 14;
    let want_moved = direct_targets(&a, &moved, &[0, 0, 1, 0], &beliefs, beta, tau);
    check(&mut a, &moved, &want_moved, "slot 0 overwritten");
    // The same id in slot 1 with another state keeps its concept: the id
    // says the transition (and so its state) did not change.
    let mut same_id = b.clone();
    same_id.next_obs[2..4].copy_from_slice(&state(1, 0));
    let want_kept = direct_targets(&a, &same_id, &[1, 0, 1, 0], &beliefs, beta, tau);
    check(&mut a, &same_id, &want_kept, "slot 1, same id");
}
