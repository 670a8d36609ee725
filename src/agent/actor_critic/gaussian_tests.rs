//! The Gaussian head's options: the mean through `tanh` in `[-1, 1]` units
//! with samples mapped onto the bounds, its log-probability on the tape,
//! and unclipped env actions.

use super::*;
use crate::agent::Actions;

const LOW: [f32; 3] = [-0.4, -3.0, -1.0];
const HIGH: [f32; 3] = [0.4, 1.0, 1.0];

fn policy(mean_activation: MeanActivation, clip_actions: bool, init_log_std: f32) -> PgPolicy {
    let space = Space::Box {
        low: LOW.to_vec(),
        high: HIGH.to_vec(),
    };
    let gaussian = GaussianKeys {
        init_log_std,
        mean_activation,
        clip_actions,
    };
    PgPolicy::new(
        5,
        None,
        &space,
        [&[16], &[16], &[16]],
        Activation::ReLU,
        gaussian,
        7,
    )
    .unwrap()
}

fn observations(n: usize) -> Vec<f32> {
    (0..n * 5)
        .map(|i| ((i * 37 % 23) as f32 - 11.0) * 0.7)
        .collect()
}

/// The actor's raw output rows, computed without the head's mean map.
fn raw_output(p: &PgPolicy, obs: &[f32], n: usize) -> Vec<f32> {
    let f = p
        .net
        .features(p.obs_rows(obs, n, NoneTape).unwrap())
        .unwrap();
    p.net.actor.forward(f).unwrap().as_vec()
}

/// `[-1, 1]` units onto the bounds, unclipped.
fn onto_bounds(i: usize, u: f32) -> f32 {
    let (lo, hi) = (LOW[i % 3], HIGH[i % 3]);
    lo + (u + 1.0) * 0.5 * (hi - lo)
}

fn continuous(a: Actions) -> Vec<f32> {
    match a {
        Actions::Continuous(v) => v,
        Actions::Discrete(_) => panic!("continuous head"),
    }
}

#[test]
fn tanh_mean_is_tanh_of_the_output_and_acts_onto_the_bounds() {
    let n = 6;
    let mut p = policy(MeanActivation::Tanh, true, 0.0);
    let obs = observations(n);
    let raw = raw_output(&p, &obs, n);
    // The network's mean, in [-1, 1] units: tanh of the actor, bit for bit.
    let mean = p
        .net
        .logits(p.obs_rows(&obs, n, NoneTape).unwrap())
        .unwrap()
        .as_vec();
    let tanh: Vec<f32> = raw.iter().map(|o| o.tanh()).collect();
    assert_eq!(mean, tanh);
    // The env's deterministic action: that mean mapped onto the bounds.
    let acted = continuous(p.act(&obs, n, false).unwrap());
    for (i, (&a, &m)) in acted.iter().zip(&mean).enumerate() {
        let want = onto_bounds(i, m);
        assert!((a - want).abs() < 1e-6, "action {a} vs {want} at {i}");
        assert!((LOW[i % 3]..=HIGH[i % 3]).contains(&a), "{a} at {i}");
    }
    // Inputs this large saturate an untrained actor somewhere: the raw
    // output leaves [-1, 1] where the mean cannot.
    assert!(raw.iter().any(|o| o.abs() > 1.0));
}

#[test]
fn identity_mean_is_the_actor_output_in_env_units() {
    let n = 4;
    let mut p = policy(MeanActivation::Identity, false, 0.0);
    let obs = observations(n);
    let raw = raw_output(&p, &obs, n);
    assert_eq!(continuous(p.act(&obs, n, false).unwrap()), raw);
}

#[test]
fn log_probability_and_its_gradient_go_through_the_tanh_mean() {
    let (n, d) = (5, 3);
    let log_std = -0.5f32;
    let p = policy(MeanActivation::Tanh, true, log_std);
    let obs = observations(n);
    let raw = raw_output(&p, &obs, n);
    // Stored actions are in [-1, 1] units (the rollout keeps the sample).
    let actions: Vec<f32> = (0..n * d).map(|i| 0.3 * ((i % 7) as f32 - 3.0)).collect();
    let batch = RolloutBatch {
        len: n,
        obs: obs.clone(),
        actions: actions.clone(),
        ..RolloutBatch::default()
    };
    let (logp, _, _) = p.evaluate(&batch).unwrap();
    let got = logp.as_vec();
    let std = log_std.exp();
    let half_log_2pi = 0.5 * (2.0 * std::f32::consts::PI).ln();
    // d sum(logp) / d raw output = (a - tanh(o)) / std^2 * (1 - tanh^2(o)).
    let mut dlogp_draw = vec![0.0f32; n * d];
    for row in 0..n {
        let mut want = 0.0f32;
        for j in 0..d {
            let t = raw[row * d + j].tanh();
            let z = (actions[row * d + j] - t) / std;
            want += -0.5 * z * z - log_std - half_log_2pi;
            dlogp_draw[row * d + j] = z / std * (1.0 - t * t);
        }
        assert!(
            (got[row] - want).abs() < 1e-4,
            "logp {} vs {want}",
            got[row]
        );
    }
    // The actor's last layer is linear, so d / d bias_j sums over the rows.
    let grads = logp.sum().backward();
    let bias = p.net.actor.layers.last().unwrap().bias();
    let g = grads.get(bias).as_vec();
    for (j, &gj) in g.iter().enumerate() {
        let want: f32 = (0..n).map(|row| dlogp_draw[row * d + j]).sum();
        assert!(
            (gj - want).abs() < 1e-3 * (1.0 + want.abs()),
            "d logp / d bias[{j}]: {gj} vs {want}"
        );
    }
}

#[test]
fn clip_actions_decides_whether_the_env_gets_actions_inside_the_bounds() {
    let n = 8;
    let obs = observations(n);
    for (mean, clip) in [
        (MeanActivation::Tanh, true),
        (MeanActivation::Tanh, false),
        (MeanActivation::Identity, true),
        (MeanActivation::Identity, false),
    ] {
        // A wide Gaussian: samples leave the bounds.
        let mut p = policy(mean, clip, 1.5);
        let step = p.act_rollout(&obs, n).unwrap();
        let sampled = continuous(step.actions.clone());
        let in_env_units = |i: usize, a: f32| match mean {
            MeanActivation::Tanh => onto_bounds(i, a),
            MeanActivation::Identity => a,
        };
        let outside = |i: usize, a: f32| a < LOW[i % 3] || a > HIGH[i % 3];
        assert!(
            (0..sampled.len()).any(|i| outside(i, in_env_units(i, sampled[i]))),
            "std e^1.5 leaves the bounds somewhere"
        );
        let env = step.env_actions.map(continuous).unwrap_or(sampled.clone());
        for (i, (&e, &a)) in env.iter().zip(&sampled).enumerate() {
            let unclipped = in_env_units(i, a);
            let want = if clip {
                unclipped.clamp(LOW[i % 3], HIGH[i % 3])
            } else {
                unclipped
            };
            assert!(
                (e - want).abs() < 1e-5,
                "{mean:?} clip {clip}: {e} vs {want} at {i}"
            );
        }
        let acted = continuous(p.act(&obs, n, true).unwrap());
        let inside = acted.iter().enumerate().all(|(i, &a)| !outside(i, a));
        assert_eq!(inside, clip, "{mean:?}: act gives the env's actions");
    }
}

#[test]
fn tanh_mean_refuses_unbounded_actions() {
    let space = Space::Box {
        low: vec![f32::NEG_INFINITY],
        high: vec![f32::INFINITY],
    };
    let gaussian = GaussianKeys {
        init_log_std: 0.0,
        mean_activation: MeanActivation::Tanh,
        clip_actions: true,
    };
    let err = PgPolicy::new(
        2,
        None,
        &space,
        [&[4], &[4], &[4]],
        Activation::ReLU,
        gaussian,
        1,
    )
    .err()
    .expect("infinite bounds");
    assert!(err.to_string().contains("finite bounds"), "{err}");
}
