//! PPO and HI-PPO on pixels: an image observation gives
//! the shared actor-critic a CNN encoder (XuanCe's AC_CNN_Atari by default),
//! the ALE games get XuanCe's ppo/atari.yaml and CarRacing-v3 its
//! ppo/box2d/CarRacing-v3.yaml, the network exports in PyTorch's layout, and
//! PPO and HI-PPO learn from pixels.
//!
//! No Python needed: the specs below describe image environments without
//! running one (`tests/bridge_paper.rs` trains on the bridged games).

mod pixels_common;

use hirl::agent::{self, Actions, AnyAgent, OnPolicyAgent};
use hirl::buffer::{ActionKind, RolloutBuffer, StepData};
use hirl::env::{EnvSpec, Physics};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn image_spec(id: &str, shape: [usize; 3], n_actions: usize) -> EnvSpec {
    pixels_common::image_spec(id, shape, n_actions, Physics::Gymnasium("ale-py"))
}

fn on(
    algo: &str,
    spec: &EnvSpec,
    set: &[(&str, toml::Value)],
    seed: u64,
) -> Box<dyn OnPolicyAgent> {
    let overrides: Vec<(String, toml::Value)> = set
        .iter()
        .map(|(k, v)| (k.to_string(), v.clone()))
        .collect();
    match agent::build(algo, spec, &overrides, 1_000_000, seed).unwrap() {
        AnyAgent::On(a) => a,
        AnyAgent::Off(_) => panic!("{algo} is on-policy"),
    }
}

/// `(name, shape, values)` of every exported tensor.
fn tensors(a: &mut dyn OnPolicyAgent) -> Vec<(String, Vec<usize>, Vec<f32>)> {
    let nets = a.networks();
    let (name, net) = &nets[0];
    hirl::nn::safetensors::export_tensors(name, &**net)
}

/// Norm of row `r` of an exported `[out, ...]` weight.
fn row_norm(shape: &[usize], values: &[f32], r: usize) -> f64 {
    let width = values.len() / shape[0];
    values[r * width..(r + 1) * width]
        .iter()
        .map(|&x| f64::from(x) * f64::from(x))
        .sum::<f64>()
        .sqrt()
}

#[test]
fn atari_gets_xuances_ac_cnn_atari_and_ppo_settings() {
    let spec = image_spec("ALE/Amidar-v5", [4, 84, 84], 10);
    let mut a = on("ppo", &spec, &[], 1);
    // AC_CNN_Atari: convs 32/64/64 (kernels 8/4/3, strides 4/2/1, padding
    // (k - s) // 2: 84 -> 21 -> 10 -> 10), flatten (6400), fc 512; actor and
    // critic heads directly on the 512 features; as nn.Conv2d / nn.Linear
    // store them.
    let got = tensors(a.as_mut());
    let shapes: Vec<(String, Vec<usize>)> =
        got.iter().map(|(n, d, _)| (n.clone(), d.clone())).collect();
    let want: Vec<(String, Vec<usize>)> = [
        ("net.encoder.0.weight", vec![32, 4, 8, 8]),
        ("net.encoder.0.bias", vec![32]),
        ("net.encoder.2.weight", vec![64, 32, 4, 4]),
        ("net.encoder.2.bias", vec![64]),
        ("net.encoder.4.weight", vec![64, 64, 3, 3]),
        ("net.encoder.4.bias", vec![64]),
        ("net.trunk.0.weight", vec![512, 6400]),
        ("net.trunk.0.bias", vec![512]),
        ("net.actor.0.weight", vec![10, 512]),
        ("net.actor.0.bias", vec![10]),
        ("net.critic.0.weight", vec![1, 512]),
        ("net.critic.0.bias", vec![1]),
    ]
    .into_iter()
    .map(|(n, d)| (n.to_string(), d))
    .collect();
    assert_eq!(shapes, want);
    // Orthogonal init: the conv and fc rows have norm sqrt 2 (AC_CNN_Atari's
    // gain), the heads' rows norm 1 (the policy's orthogonal_, gain 1).
    for (name, dims, values) in &got {
        if !name.ends_with("weight") {
            continue;
        }
        let want = if name.contains("encoder") || name.contains("trunk") {
            std::f64::consts::SQRT_2
        } else {
            1.0
        };
        let norm = row_norm(dims, values, 0);
        assert!(
            (norm - want).abs() < 1e-4,
            "{name}: row norm {norm}, want {want}"
        );
    }
    let s = a.schedule();
    assert_eq!((s.n_envs, s.n_steps), (8, 128));
    assert!((s.gamma - 0.99).abs() < 1e-6);
    assert!(!a.normalization().obs && !a.normalization().reward);
    let arch = a.networks()[0].1.architecture();
    assert_eq!(arch["kind"], "shared_actor_critic");
    assert_eq!(arch["encoder"]["input_layout"], "chw");
    assert_eq!(arch["encoder"]["paddings"], serde_json::json!([2, 1, 1]));

    // The HI keys reach hi-ppo only: the authors' 5,000 raw frames.
    let hi = agent::algorithm("hi-ppo")
        .unwrap()
        .env_presets("ALE/Zaxxon-v5");
    let get = |k: &str| {
        hi.iter()
            .find(|(key, _, _)| *key == k)
            .map(|(_, v, _)| v.clone())
    };
    assert_eq!(get("concept_warmup"), Some(toml::Value::Integer(5_000)));
    assert_eq!(
        get("concept_standardise"),
        Some(toml::Value::Boolean(false))
    );
    assert_eq!(
        get("concept_precision"),
        Some(toml::Value::String("f32".into()))
    );
    let plain = agent::algorithm("ppo")
        .unwrap()
        .env_presets("ALE/Zaxxon-v5");
    assert!(plain.iter().all(|(k, _, _)| *k != "concept_warmup"));
    assert!(plain.iter().any(|(k, _, _)| *k == "n_steps"));
    // Every game of the bridge gets them; other ids do not.
    assert!(agent::algorithm("ppo")
        .unwrap()
        .env_presets("CartPole-v1")
        .is_empty());
}

#[test]
fn carracing_ppo_gets_basic_cnn_with_heads_on_its_32_features() {
    let spec = image_spec("CarRacing-v3", [96, 96, 3], 5);
    let mut a = on("ppo", &spec, &[], 2);
    let shapes: Vec<(String, Vec<usize>)> = tensors(a.as_mut())
        .into_iter()
        .map(|(n, d, _)| (n, d))
        .collect();
    let want: Vec<(String, Vec<usize>)> = [
        ("net.encoder.0.weight", vec![16, 3, 8, 8]),
        ("net.encoder.0.bias", vec![16]),
        ("net.encoder.2.weight", vec![16, 16, 4, 4]),
        ("net.encoder.2.bias", vec![16]),
        ("net.encoder.4.weight", vec![32, 16, 3, 3]),
        ("net.encoder.4.bias", vec![32]),
        ("net.actor.0.weight", vec![5, 32]),
        ("net.actor.0.bias", vec![5]),
        ("net.critic.0.weight", vec![1, 32]),
        ("net.critic.0.bias", vec![1]),
    ]
    .into_iter()
    .map(|(n, d)| (n.to_string(), d))
    .collect();
    assert_eq!(shapes, want);
    let s = a.schedule();
    assert_eq!((s.n_envs, s.n_steps), (2, 256));
}

#[test]
fn bad_cnn_settings_are_refused_before_training() {
    let spec = image_spec("pixels", [4, 84, 84], 4);
    for (k, v) in [
        (
            "cnn_strides",
            toml::Value::Array(vec![toml::Value::Integer(4)]),
        ),
        ("cnn_init_gain", toml::Value::Float(-1.0)),
        ("cnn_input_scale", toml::Value::Float(f64::NAN)),
    ] {
        let e = agent::build("hi-ppo", &spec, &[(k.to_string(), v)], 1000, 1)
            .err()
            .expect("refused");
        assert!(e.to_string().contains(k), "{e}");
    }
}

/// A pixel bandit in 4x20x20 stacked grey frames: the bright half (left or
/// right, with noise) says which of two actions pays 1; every step ends the
/// episode.
fn frames(rng: &mut ChaCha8Rng, n: usize) -> (Vec<f32>, Vec<usize>) {
    let (c, h, w) = (4, 20, 20);
    let mut obs = Vec::with_capacity(n * c * h * w);
    let mut sides = Vec::with_capacity(n);
    for _ in 0..n {
        let side = rng.gen_range(0..2);
        for _ in 0..c * h {
            for x in 0..w {
                let bright = (x < w / 2) == (side == 0);
                let base = if bright { 180 } else { 40 };
                obs.push((base + rng.gen_range(0..60)) as f32);
            }
        }
        sides.push(side);
    }
    (obs, sides)
}

fn greedy_accuracy(a: &mut dyn OnPolicyAgent, rng: &mut ChaCha8Rng) -> f64 {
    let (obs, sides) = frames(rng, 200);
    let Actions::Discrete(acts) = a.act(&obs, 200, false, 0).unwrap() else {
        panic!("discrete actions")
    };
    acts.iter().zip(&sides).filter(|(a, s)| a == s).count() as f64 / 200.0
}

/// Threshold: a policy that ignores the frame is right half the time; 40
/// rollouts of 8 x 16 steps put PPO and HI-PPO (concepts on the raw frames
/// after 256 steps, or with `concept_features` on the 64-wide
/// representation; beta up to 0.05) from 0.69 to 1.00 on seed 3
/// (measured), so 0.95 leaves room for another kernel's rounding but not for
/// an encoder that does not see the image.
#[test]
fn ppo_and_hi_ppo_learn_a_pixel_bandit_through_the_encoder() {
    let spec = image_spec("pixels", [4, 20, 20], 2);
    let arr = |v: &[i64]| toml::Value::Array(v.iter().map(|&i| toml::Value::Integer(i)).collect());
    for (algo, features) in [("ppo", false), ("hi-ppo", false), ("hi-ppo", true)] {
        let mut set = vec![
            ("rep_arch", arr(&[64])),
            ("net_arch", arr(&[])),
            ("critic_arch", arr(&[])),
            ("n_envs", toml::Value::Integer(8)),
            ("n_steps", toml::Value::Integer(16)),
            ("batch_size", toml::Value::Integer(32)),
            ("n_epochs", toml::Value::Integer(4)),
            ("normalize_obs", toml::Value::Boolean(false)),
            ("normalize_reward", toml::Value::Boolean(false)),
        ];
        if algo == "hi-ppo" {
            set.extend([
                ("n_concepts", toml::Value::Integer(2)),
                ("concept_warmup", toml::Value::Integer(256)),
                ("concept_standardise", toml::Value::Boolean(false)),
                ("concept_features", toml::Value::Boolean(features)),
                ("beta_steps", toml::Value::Integer(100)),
            ]);
        }
        let mut a = on(algo, &spec, &set, 3);
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let before = greedy_accuracy(a.as_mut(), &mut rng);
        let (n_envs, n_steps) = (8, 16);
        let dim = 4 * 20 * 20;
        let mut rollout = RolloutBuffer::new(n_steps, n_envs, dim, ActionKind::Discrete).unwrap();
        let mut step = 0u64;
        for _ in 0..40 {
            rollout.reset();
            let mut last = Vec::new();
            for _ in 0..n_steps {
                let (obs, sides) = frames(&mut rng, n_envs);
                let rs = a.act_rollout(&obs, n_envs, step).unwrap();
                let Actions::Discrete(acts) = &rs.actions else {
                    panic!("discrete")
                };
                let rewards: Vec<f32> = acts
                    .iter()
                    .zip(&sides)
                    .map(|(x, s)| f32::from(u8::from(x == s)))
                    .collect();
                let data = StepData {
                    obs: &obs,
                    rewards: &rewards,
                    terminated: &[true; 8],
                    truncated: &[false; 8],
                    values: &rs.values,
                    log_probs: &rs.log_probs,
                    final_values: &[0.0; 8],
                };
                rollout.add_discrete(&data, acts).unwrap();
                a.observe(&obs, &rs.actions, step).unwrap();
                step += n_envs as u64;
                last = obs;
            }
            let s = a.schedule();
            let values = a.values(&last, n_envs).unwrap();
            rollout
                .compute_gae(&values, s.gamma, s.gae_lambda, s.adv_norm)
                .unwrap();
            a.update(&rollout, step).unwrap();
        }
        let after = greedy_accuracy(a.as_mut(), &mut rng);
        eprintln!("{algo}: greedy accuracy {before} before, {after} after 40 rollouts");
        if algo == "hi-ppo" {
            let beta = a.metrics().get("beta").unwrap();
            assert!(beta > 0.0, "HI-PPO's beta stayed {beta}");
        }
        assert!(after >= 0.95, "{algo}: accuracy {before} -> {after}");
    }
}
