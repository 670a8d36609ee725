//! The Gaussian head's options: the mean through `tanh` onto the bounds,
//! its log-probability on the tape, and unclipped env actions.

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
        Activation::Tanh,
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
    let f = p.net.features(p.obs_tensor(obs, n).unwrap()).unwrap();
    p.net.actor.forward(f).unwrap().as_vec()
}

#[test]
fn tanh_mean_is_the_bounds_center_plus_half_range_times_tanh() {
    let n = 6;
    let mut p = policy(MeanActivation::Tanh, true, 0.0);
    let obs = observations(n);
    let raw = raw_output(&p, &obs, n);
    let Actions::Continuous(mean) = p.act(&obs, n, false).unwrap() else {
        panic!("continuous head")
    };
    for (i, (&m, &o)) in mean.iter().zip(&raw).enumerate() {
        let (lo, hi) = (LOW[i % 3], HIGH[i % 3]);
        let want = 0.5 * (lo + hi) + 0.5 * (hi - lo) * o.tanh();
        assert!((m - want).abs() < 1e-6, "mean {m} vs {want} at {i}");
        assert!((lo..=hi).contains(&m), "mean {m} outside [{lo}, {hi}]");
    }
    // Inputs this large saturate an untrained actor somewhere: the raw
    // output leaves the bounds where the squashed mean cannot.
    assert!(raw
        .iter()
        .enumerate()
        .any(|(i, &o)| o < LOW[i % 3] || o > HIGH[i % 3]));
}

#[test]
fn identity_mean_is_the_actor_output() {
    let n = 4;
    let mut p = policy(MeanActivation::Identity, false, 0.0);
    let obs = observations(n);
    let raw = raw_output(&p, &obs, n);
    let Actions::Continuous(mean) = p.act(&obs, n, false).unwrap() else {
        panic!("continuous head")
    };
    assert_eq!(mean, raw);
}

#[test]
fn unit_bounds_take_tanh_alone() {
    let space = Space::Box {
        low: vec![-1.0; 2],
        high: vec![1.0; 2],
    };
    let gaussian = GaussianKeys {
        init_log_std: -1.0,
        mean_activation: MeanActivation::Tanh,
        clip_actions: false,
    };
    let mut p = PgPolicy::new(
        5,
        None,
        &space,
        [&[8], &[8], &[8]],
        Activation::ReLU,
        gaussian,
        3,
    )
    .unwrap();
    let obs = observations(3);
    let raw = raw_output(&p, &obs, 3);
    let Actions::Continuous(mean) = p.act(&obs, 3, false).unwrap() else {
        panic!("continuous head")
    };
    let want: Vec<f32> = raw.iter().map(|o| o.tanh()).collect();
    assert_eq!(mean, want, "XuanCe's tanh(mu), bit for bit");
}

#[test]
fn log_probability_and_its_gradient_go_through_the_tanh_mean() {
    let (n, d) = (5, 3);
    let log_std = -0.5f32;
    let p = policy(MeanActivation::Tanh, true, log_std);
    let obs = observations(n);
    let raw = raw_output(&p, &obs, n);
    let actions: Vec<f32> = (0..n * d).map(|i| 0.3 * ((i % 7) as f32 - 3.0)).collect();
    let batch = RolloutBatch {
        len: n,
        obs: obs.clone(),
        actions: actions.clone(),
        ..RolloutBatch::default()
    };
    let x = p.obs_tensor(&obs, n).unwrap();
    let (logp, _, _) = p.evaluate(x.leaky_trace(), &batch).unwrap();
    let got = logp.as_vec();
    let std = log_std.exp();
    let half_log_2pi = 0.5 * (2.0 * std::f32::consts::PI).ln();
    // d sum(logp) / d raw output = (a - m) / std^2 * half_range * (1 - tanh^2).
    let mut dlogp_draw = vec![0.0f32; n * d];
    for row in 0..n {
        let mut want = 0.0f32;
        for j in 0..d {
            let (lo, hi) = (LOW[j], HIGH[j]);
            let t = raw[row * d + j].tanh();
            let m = 0.5 * (lo + hi) + 0.5 * (hi - lo) * t;
            let z = (actions[row * d + j] - m) / std;
            want += -0.5 * z * z - log_std - half_log_2pi;
            dlogp_draw[row * d + j] = z / std * 0.5 * (hi - lo) * (1.0 - t * t);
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
fn clip_actions_decides_what_the_env_gets() {
    let n = 8;
    let obs = observations(n);
    for clip in [true, false] {
        // A wide Gaussian: samples leave the bounds.
        let mut p = policy(MeanActivation::Tanh, clip, 1.5);
        let step = p.act_rollout(&obs, n).unwrap();
        let Actions::Continuous(sampled) = &step.actions else {
            panic!("continuous head")
        };
        let outside = sampled
            .iter()
            .enumerate()
            .any(|(i, &a)| a < LOW[i % 3] || a > HIGH[i % 3]);
        assert!(outside, "std e^1.5 leaves the bounds somewhere");
        match (clip, &step.env_actions) {
            (true, Some(Actions::Continuous(env))) => {
                for (i, (&e, &a)) in env.iter().zip(sampled).enumerate() {
                    assert_eq!(e, a.clamp(LOW[i % 3], HIGH[i % 3]));
                }
            }
            (false, None) => {}
            (clip, other) => panic!("clip_actions = {clip}: env actions {other:?}"),
        }
        let Actions::Continuous(acted) = p.act(&obs, n, true).unwrap() else {
            panic!("continuous head")
        };
        let inside = acted
            .iter()
            .enumerate()
            .all(|(i, &a)| (LOW[i % 3]..=HIGH[i % 3]).contains(&a));
        assert_eq!(inside, clip, "act gives the env's actions");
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
