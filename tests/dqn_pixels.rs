//! The DQN family on pixels: an image observation shape
//! gives the Q network a CNN encoder (XuanCe's CarRacing Basic_CNN by
//! default), CarRacing-v3 gets XuanCe's CarRacing-v3 settings, the network
//! exports in PyTorch's layout, and the encoder learns from pixels.
//!
//! No Python needed: the specs below describe image environments without
//! running one (`tests/bridge_paper.rs` trains on CarRacing-v3 itself).

mod pixels_common;

use hirl::agent::{self, Actions, AnyAgent, OffPolicyAgent};
use hirl::buffer::Batch;
use hirl::env::{EnvSpec, Physics};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::collections::BTreeMap;

fn image_spec(id: &str, shape: [usize; 3], n_actions: usize) -> EnvSpec {
    pixels_common::image_spec(id, shape, n_actions, Physics::Gymnasium("gymnasium-box2d"))
}

fn off(
    algo: &str,
    spec: &EnvSpec,
    set: &[(&str, toml::Value)],
    seed: u64,
) -> Box<dyn OffPolicyAgent> {
    let overrides: Vec<(String, toml::Value)> = set
        .iter()
        .map(|(k, v)| (k.to_string(), v.clone()))
        .collect();
    match agent::build(algo, spec, &overrides, 100_000, seed).unwrap() {
        AnyAgent::Off(a) => a,
        AnyAgent::On(_) => panic!("{algo} is off-policy"),
    }
}

/// `(name, shape)` of every exported tensor of `net`.
fn shapes(a: &mut dyn OffPolicyAgent, net: &str) -> Vec<(String, Vec<usize>)> {
    let nets = a.networks();
    let (_, q) = nets.into_iter().find(|(n, _)| *n == net).unwrap();
    hirl::nn::safetensors::export_tensors(net, &*q)
        .into_iter()
        .map(|(n, dims, _)| (n, dims))
        .collect()
}

#[test]
fn carracing_gets_xuances_cnn_and_settings() {
    let spec = image_spec("CarRacing-v3", [96, 96, 3], 5);
    let mut a = off("dqn", &spec, &[], 1);
    // XuanCe's Basic_CNN (filters 16, 16, 32; kernels 8, 4, 3) then the
    // q_hidden_size [512] head, as nn.Conv2d / nn.Linear store them.
    let want: Vec<(String, Vec<usize>)> = [
        ("q.encoder.0.weight", vec![16, 3, 8, 8]),
        ("q.encoder.0.bias", vec![16]),
        ("q.encoder.2.weight", vec![16, 16, 4, 4]),
        ("q.encoder.2.bias", vec![16]),
        ("q.encoder.4.weight", vec![32, 16, 3, 3]),
        ("q.encoder.4.bias", vec![32]),
        ("q.head.0.weight", vec![512, 32]),
        ("q.head.0.bias", vec![512]),
        ("q.head.2.weight", vec![5, 512]),
        ("q.head.2.bias", vec![5]),
    ]
    .into_iter()
    .map(|(n, d)| (n.to_string(), d))
    .collect();
    assert_eq!(shapes(a.as_mut(), "q"), want);
    let s = a.schedule();
    assert_eq!(
        (s.n_envs, s.buffer_size, s.batch_size, s.learning_starts),
        (2, 20_000, 32, 1_000)
    );
    let arch = a.networks()[0].1.architecture();
    assert_eq!(arch["kind"], "encoded");
    assert_eq!(arch["encoder"]["paddings"], serde_json::json!([2, 1, 1]));
    assert_eq!(arch["encoder"]["pool"], serde_json::json!([1, 1]));
    assert_eq!(arch["encoder"]["input_layout"], "hwc");
    let scale = arch["encoder"]["input_scale"].as_f64().unwrap();
    assert!((scale - 1.0 / 255.0).abs() < 1e-9, "{scale}");

    // The HI keys of the preset reach hi-dqn only; --set still wins.
    let hi = agent::algorithm("hi-dqn")
        .unwrap()
        .env_presets("CarRacing-v3");
    let get = |k: &str| {
        hi.iter()
            .find(|(key, _, _)| *key == k)
            .map(|(_, v, _)| v.clone())
    };
    assert_eq!(get("concept_warmup"), Some(toml::Value::Integer(10_000)));
    assert_eq!(
        get("concept_standardise"),
        Some(toml::Value::Boolean(false))
    );
    assert_eq!(
        get("concept_precision"),
        Some(toml::Value::String("f32".into()))
    );
    let plain = agent::algorithm("dqn").unwrap().env_presets("CarRacing-v3");
    assert!(plain.iter().all(|(k, _, _)| *k != "concept_warmup"));
    let ddqn = off(
        "ddqn",
        &spec,
        &[("batch_size", toml::Value::Integer(64))],
        1,
    );
    let s = ddqn.schedule();
    assert_eq!((s.buffer_size, s.batch_size), (20_000, 64));
    // Elsewhere the presets do not apply.
    let other = off("dqn", &image_spec("pixels", [96, 96, 3], 5), &[], 1);
    assert_eq!(other.schedule().buffer_size, 100_000);
}

#[test]
fn bad_cnn_settings_and_shapes_are_refused_before_training() {
    let spec = image_spec("pixels", [20, 20, 3], 2);
    let overrides = |k: &str, v: toml::Value| vec![(k.to_string(), v)];
    let cases = [
        overrides(
            "cnn_kernels",
            toml::Value::Array(vec![toml::Value::Integer(8)]),
        ),
        overrides("cnn_filters", toml::Value::Array(vec![])),
        overrides("cnn_input_scale", toml::Value::Float(0.0)),
    ];
    for o in cases {
        let e = agent::build("dqn", &spec, &o, 1000, 1)
            .err()
            .expect("refused");
        assert!(e.to_string().contains(&o[0].0), "{e}");
    }
    // A kernel larger than the padded image.
    let tiny = image_spec("pixels", [4, 4, 3], 2);
    assert!(agent::build("dqn", &tiny, &[], 1000, 1).is_err());
    // A 3-D shape with no channel dimension of at most 4 at either end.
    let odd = image_spec("pixels", [20, 20, 20], 2);
    let e = agent::build("dqn", &odd, &[], 1000, 1)
        .err()
        .expect("refused");
    assert!(e.to_string().contains("[20, 20, 20]"), "{e}");
}

/// A pixel bandit: the bright half of a 20x20 RGB frame (left or right,
/// with noise) says which of two actions pays 1; every step terminates.
fn frames(rng: &mut ChaCha8Rng, n: usize) -> (Vec<f32>, Vec<usize>) {
    let (h, w, c) = (20, 20, 3);
    let mut obs = Vec::with_capacity(n * h * w * c);
    let mut sides = Vec::with_capacity(n);
    for _ in 0..n {
        let side = rng.gen_range(0..2);
        for _y in 0..h {
            for x in 0..w {
                let bright = (x < w / 2) == (side == 0);
                for _ in 0..c {
                    let base = if bright { 180 } else { 40 };
                    obs.push((base + rng.gen_range(0..60)) as f32);
                }
            }
        }
        sides.push(side);
    }
    (obs, sides)
}

fn batch(rng: &mut ChaCha8Rng, n: usize) -> Batch {
    let (obs, sides) = frames(rng, n);
    let actions: Vec<usize> = (0..n).map(|_| rng.gen_range(0..2)).collect();
    let rewards = sides
        .iter()
        .zip(&actions)
        .map(|(s, a)| f32::from(u8::from(s == a)))
        .collect();
    Batch {
        len: n,
        next_obs: obs.clone(),
        obs,
        actions: Vec::new(),
        actions_discrete: actions,
        rewards,
        terminated: vec![1.0; n],
        indices: (0..n).collect(),
        ids: Vec::new(),
    }
}

fn greedy_accuracy(a: &mut dyn OffPolicyAgent, rng: &mut ChaCha8Rng) -> f64 {
    let (obs, sides) = frames(rng, 200);
    let Actions::Discrete(acts) = a.act(&obs, 200, false, 0).unwrap() else {
        panic!("discrete actions")
    };
    acts.iter().zip(&sides).filter(|(a, s)| a == s).count() as f64 / 200.0
}

/// Threshold: a policy that ignores the frame is right half the time; 300
/// updates of batch 32 put DQN and HI-DQN (concepts on the raw frames, or
/// with `concept_features` on the encoder's 32 features) at 100% on seed 7
/// (measured), so 0.95 leaves room for another kernel's rounding but not
/// for an encoder that does not see the image.
#[test]
fn dqn_and_hi_dqn_learn_a_pixel_bandit_through_the_encoder() {
    let spec = image_spec("pixels", [20, 20, 3], 2);
    let arr = |v: &[i64]| toml::Value::Array(v.iter().map(|&i| toml::Value::Integer(i)).collect());
    for (algo, features) in [
        ("dqn", false),
        ("dueling-dqn", false),
        ("hi-dqn", false),
        ("hi-dqn", true),
    ] {
        let mut set = vec![("net_arch", arr(&[64]))];
        if algo == "hi-dqn" {
            set.extend([
                ("n_concepts", toml::Value::Integer(2)),
                ("concept_warmup", toml::Value::Integer(64)),
                ("concept_standardise", toml::Value::Boolean(false)),
                ("concept_features", toml::Value::Boolean(features)),
            ]);
        }
        let mut a = off(algo, &spec, &set, 7);
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let before = greedy_accuracy(a.as_mut(), &mut rng);
        // HI: the beliefs count the acted frames (K-means on the raw pixels after 64).
        let (obs, _) = frames(&mut rng, 64);
        let acts: Vec<usize> = (0..64).map(|_| rng.gen_range(0..2)).collect();
        a.observe(&obs, &Actions::Discrete(acts), 0).unwrap();
        for step in 0..300 {
            let b = batch(&mut rng, 32);
            a.update(&b, step).unwrap();
        }
        let after = greedy_accuracy(a.as_mut(), &mut rng);
        eprintln!("{algo} (features {features}): greedy accuracy {before} before, {after} after 300 updates");
        assert!(after >= 0.95, "{algo}: accuracy {before} -> {after}");
    }
}

#[test]
fn pixel_networks_round_trip_through_safetensors() {
    let spec = image_spec("CarRacing-v3", [96, 96, 3], 5);
    let mut a = off("dueling-dqn", &spec, &[], 3);
    let mut b = off("dueling-dqn", &spec, &[], 4);
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let x: Vec<f32> = (0..2 * 96 * 96 * 3)
        .map(|_| rng.gen_range(0..=255) as f32)
        .collect();
    let out = |ag: &mut dyn OffPolicyAgent| ag.networks()[0].1.infer(&x, 2).unwrap();
    let (ya, yb) = (out(a.as_mut()), out(b.as_mut()));
    assert_ne!(ya, yb, "two seeds, two networks");
    let bytes = {
        let nets = a.networks();
        let refs: Vec<(&str, &dyn hirl::nn::Exportable)> = nets
            .iter()
            .map(|(n, q)| (*n, &**q as &dyn hirl::nn::Exportable))
            .collect();
        hirl::nn::safetensors::encode(&refs, &BTreeMap::new()).unwrap()
    };
    hirl::nn::safetensors::decode_into(&mut b.networks(), &bytes).unwrap();
    assert_eq!(out(b.as_mut()), ya);
    let names: Vec<String> = shapes(b.as_mut(), "q")
        .into_iter()
        .map(|(n, _)| n)
        .collect();
    assert!(
        names.contains(&"q.head.trunk.0.weight".to_string()),
        "{names:?}"
    );
    assert!(
        names.contains(&"q.head.advantage.weight".to_string()),
        "{names:?}"
    );
}

/// The native CarRacing (`CarRacing-box2d`, docs/environments.md) is the same task as
/// the bridged CarRacing-v3, so it gets the same XuanCe presets, for every
/// algorithm of the table's CarRacing row.
#[test]
fn native_car_racing_gets_car_racings_presets() {
    for algo in ["dqn", "ddqn", "dueling-dqn", "hi-dqn", "ppo"] {
        let a = agent::algorithm(algo).unwrap();
        let bridged = a.env_presets("CarRacing-v3");
        assert!(!bridged.is_empty(), "{algo}");
        assert_eq!(a.env_presets("CarRacing-box2d"), bridged, "{algo}");
    }
    assert!(agent::algorithm("dqn")
        .unwrap()
        .env_presets("CarRacingContinuous-box2d")
        .is_empty());
}

/// `concept_features` clusters a CNN encoder's features: refused (naming
/// the key) for vector observations, where there is no encoder.
#[test]
fn concept_features_need_an_encoder() {
    let image = image_spec("pixels", [20, 20, 3], 2);
    let vector = EnvSpec {
        observation_shape: vec![4],
        observation_space: hirl::env::Space::Box {
            low: vec![-1.0; 4],
            high: vec![1.0; 4],
        },
        ..image.clone()
    };
    let set = [("concept_features".to_string(), toml::Value::Boolean(true))];
    for algo in ["hi-dqn", "hi-ppo"] {
        let err = agent::build(algo, &vector, &set, 1000, 0)
            .err()
            .expect("refused")
            .to_string();
        assert!(err.contains("concept_features"), "{algo}: {err}");
        assert!(agent::build(algo, &image, &set, 1000, 0).is_ok(), "{algo}");
    }
}
