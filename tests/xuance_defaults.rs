//! The registry's defaults against XuanCe 1.4.4's config files, transcribed
//! by hand below (tag 1.4.4, commit 2e3f206c71d303c0c6cf62a919efb038331c616a
//! of github.com/agi-brain/xuance, files under `xuance/configs/`). A default
//! either equals XuanCe's value or is recorded as a deviation with its reason
//! in `hirl::agent::provenance` (and then shown by `hirl list --algo NAME`).
//! The experiment budgets are checked against XuanCe's `running_steps`.

use hirl::agent::algorithm;
use hirl::agent::provenance::{config_file, origin, Origin};
use std::path::Path;

/// A transcribed value.
#[derive(Debug, Clone, Copy)]
enum V {
    I(i64),
    F(f64),
    B(bool),
    S(&'static str),
    L(&'static [i64]),
}

/// (our algorithm, XuanCe config file, our key, XuanCe's value in our units).
/// Units: epsilon decay as a fraction of the budget = decay_step_greedy /
/// parallels / running_steps; PPO batch = parallels * horizon_size /
/// n_minibatch; DQN net_arch = representation_hidden_size + q_hidden_size.
const TABLE: &[(&str, &str, &str, V)] = &[
    // dqn/classic_control/CartPole-v1.yaml (Acrobot-v1.yaml holds the same values)
    (
        "dqn",
        "dqn/classic_control/CartPole-v1.yaml",
        "net_arch",
        V::L(&[128, 128]),
    ),
    (
        "dqn",
        "dqn/classic_control/CartPole-v1.yaml",
        "activation",
        V::S("relu"),
    ),
    (
        "dqn",
        "dqn/classic_control/CartPole-v1.yaml",
        "n_envs",
        V::I(10),
    ),
    (
        "dqn",
        "dqn/classic_control/CartPole-v1.yaml",
        "buffer_size",
        V::I(100_000),
    ),
    (
        "dqn",
        "dqn/classic_control/CartPole-v1.yaml",
        "batch_size",
        V::I(256),
    ),
    (
        "dqn",
        "dqn/classic_control/CartPole-v1.yaml",
        "learning_rate",
        V::F(0.001),
    ),
    (
        "dqn",
        "dqn/classic_control/CartPole-v1.yaml",
        "gamma",
        V::F(0.99),
    ),
    (
        "dqn",
        "dqn/classic_control/CartPole-v1.yaml",
        "exploration_initial_eps",
        V::F(0.5),
    ),
    (
        "dqn",
        "dqn/classic_control/CartPole-v1.yaml",
        "exploration_final_eps",
        V::F(0.01),
    ),
    (
        "dqn",
        "dqn/classic_control/CartPole-v1.yaml",
        "exploration_fraction",
        V::F(100_000.0 / 10.0 / 200_000.0),
    ),
    (
        "dqn",
        "dqn/classic_control/CartPole-v1.yaml",
        "target_update_interval",
        V::I(50),
    ),
    (
        "dqn",
        "dqn/classic_control/CartPole-v1.yaml",
        "train_freq",
        V::I(1),
    ),
    (
        "dqn",
        "dqn/classic_control/CartPole-v1.yaml",
        "learning_starts",
        V::I(1000),
    ),
    (
        "dqn",
        "dqn/classic_control/CartPole-v1.yaml",
        "max_grad_norm",
        V::F(0.0),
    ),
    // ddqn/classic_control/CartPole-v1.yaml (Acrobot-v1.yaml the same)
    (
        "ddqn",
        "ddqn/classic_control/CartPole-v1.yaml",
        "net_arch",
        V::L(&[128, 128]),
    ),
    (
        "ddqn",
        "ddqn/classic_control/CartPole-v1.yaml",
        "activation",
        V::S("relu"),
    ),
    (
        "ddqn",
        "ddqn/classic_control/CartPole-v1.yaml",
        "n_envs",
        V::I(10),
    ),
    (
        "ddqn",
        "ddqn/classic_control/CartPole-v1.yaml",
        "buffer_size",
        V::I(200_000),
    ),
    (
        "ddqn",
        "ddqn/classic_control/CartPole-v1.yaml",
        "batch_size",
        V::I(128),
    ),
    (
        "ddqn",
        "ddqn/classic_control/CartPole-v1.yaml",
        "learning_rate",
        V::F(0.001),
    ),
    (
        "ddqn",
        "ddqn/classic_control/CartPole-v1.yaml",
        "gamma",
        V::F(0.99),
    ),
    (
        "ddqn",
        "ddqn/classic_control/CartPole-v1.yaml",
        "exploration_initial_eps",
        V::F(0.5),
    ),
    (
        "ddqn",
        "ddqn/classic_control/CartPole-v1.yaml",
        "exploration_final_eps",
        V::F(0.01),
    ),
    (
        "ddqn",
        "ddqn/classic_control/CartPole-v1.yaml",
        "exploration_fraction",
        V::F(100_000.0 / 10.0 / 300_000.0),
    ),
    (
        "ddqn",
        "ddqn/classic_control/CartPole-v1.yaml",
        "target_update_interval",
        V::I(100),
    ),
    (
        "ddqn",
        "ddqn/classic_control/CartPole-v1.yaml",
        "learning_starts",
        V::I(1000),
    ),
    // dueldqn/classic_control/CartPole-v1.yaml (Acrobot-v1.yaml the same)
    (
        "dueling-dqn",
        "dueldqn/classic_control/CartPole-v1.yaml",
        "net_arch",
        V::L(&[128, 128]),
    ),
    (
        "dueling-dqn",
        "dueldqn/classic_control/CartPole-v1.yaml",
        "n_envs",
        V::I(10),
    ),
    (
        "dueling-dqn",
        "dueldqn/classic_control/CartPole-v1.yaml",
        "buffer_size",
        V::I(100_000),
    ),
    (
        "dueling-dqn",
        "dueldqn/classic_control/CartPole-v1.yaml",
        "batch_size",
        V::I(256),
    ),
    (
        "dueling-dqn",
        "dueldqn/classic_control/CartPole-v1.yaml",
        "learning_rate",
        V::F(0.001),
    ),
    (
        "dueling-dqn",
        "dueldqn/classic_control/CartPole-v1.yaml",
        "gamma",
        V::F(0.99),
    ),
    (
        "dueling-dqn",
        "dueldqn/classic_control/CartPole-v1.yaml",
        "exploration_initial_eps",
        V::F(0.5),
    ),
    (
        "dueling-dqn",
        "dueldqn/classic_control/CartPole-v1.yaml",
        "exploration_final_eps",
        V::F(0.01),
    ),
    (
        "dueling-dqn",
        "dueldqn/classic_control/CartPole-v1.yaml",
        "exploration_fraction",
        V::F(200_000.0 / 10.0 / 500_000.0),
    ),
    (
        "dueling-dqn",
        "dueldqn/classic_control/CartPole-v1.yaml",
        "target_update_interval",
        V::I(50),
    ),
    (
        "dueling-dqn",
        "dueldqn/classic_control/CartPole-v1.yaml",
        "learning_starts",
        V::I(1000),
    ),
    // ppo/classic_control/CartPole-v1.yaml (Acrobot-v1.yaml the same but running_steps)
    (
        "ppo",
        "ppo/classic_control/CartPole-v1.yaml",
        "rep_arch",
        V::L(&[128]),
    ),
    (
        "ppo",
        "ppo/classic_control/CartPole-v1.yaml",
        "net_arch",
        V::L(&[128]),
    ),
    (
        "ppo",
        "ppo/classic_control/CartPole-v1.yaml",
        "critic_arch",
        V::L(&[128]),
    ),
    (
        "ppo",
        "ppo/classic_control/CartPole-v1.yaml",
        "activation",
        V::S("leaky_relu"),
    ),
    (
        "ppo",
        "ppo/classic_control/CartPole-v1.yaml",
        "n_envs",
        V::I(10),
    ),
    (
        "ppo",
        "ppo/classic_control/CartPole-v1.yaml",
        "n_steps",
        V::I(256),
    ),
    (
        "ppo",
        "ppo/classic_control/CartPole-v1.yaml",
        "n_epochs",
        V::I(8),
    ),
    (
        "ppo",
        "ppo/classic_control/CartPole-v1.yaml",
        "batch_size",
        V::I(10 * 256 / 8),
    ),
    (
        "ppo",
        "ppo/classic_control/CartPole-v1.yaml",
        "learning_rate",
        V::F(0.0004),
    ),
    (
        "ppo",
        "ppo/classic_control/CartPole-v1.yaml",
        "vf_coef",
        V::F(0.25),
    ),
    (
        "ppo",
        "ppo/classic_control/CartPole-v1.yaml",
        "ent_coef",
        V::F(0.01),
    ),
    (
        "ppo",
        "ppo/classic_control/CartPole-v1.yaml",
        "clip_range",
        V::F(0.2),
    ),
    (
        "ppo",
        "ppo/classic_control/CartPole-v1.yaml",
        "gamma",
        V::F(0.98),
    ),
    (
        "ppo",
        "ppo/classic_control/CartPole-v1.yaml",
        "gae_lambda",
        V::F(0.95),
    ),
    (
        "ppo",
        "ppo/classic_control/CartPole-v1.yaml",
        "normalize_advantage",
        V::B(true),
    ),
    (
        "ppo",
        "ppo/classic_control/CartPole-v1.yaml",
        "max_grad_norm",
        V::F(0.5),
    ),
    (
        "ppo",
        "ppo/classic_control/CartPole-v1.yaml",
        "normalize_obs",
        V::B(true),
    ),
    (
        "ppo",
        "ppo/classic_control/CartPole-v1.yaml",
        "normalize_reward",
        V::B(true),
    ),
    (
        "ppo",
        "ppo/classic_control/CartPole-v1.yaml",
        "norm_clip",
        V::F(5.0),
    ),
    // use_advnorm: DummyOnPolicyBuffer.sample normalises each minibatch.
    (
        "ppo",
        "ppo/classic_control/CartPole-v1.yaml",
        "adv_norm_scope",
        V::S("minibatch"),
    ),
    // a2c/classic_control/CartPole-v1.yaml
    (
        "a2c",
        "a2c/classic_control/CartPole-v1.yaml",
        "adv_norm_scope",
        V::S("minibatch"),
    ),
    (
        "a2c",
        "a2c/classic_control/CartPole-v1.yaml",
        "rep_arch",
        V::L(&[128]),
    ),
    (
        "a2c",
        "a2c/classic_control/CartPole-v1.yaml",
        "net_arch",
        V::L(&[128]),
    ),
    (
        "a2c",
        "a2c/classic_control/CartPole-v1.yaml",
        "critic_arch",
        V::L(&[128]),
    ),
    (
        "a2c",
        "a2c/classic_control/CartPole-v1.yaml",
        "activation",
        V::S("leaky_relu"),
    ),
    (
        "a2c",
        "a2c/classic_control/CartPole-v1.yaml",
        "n_envs",
        V::I(10),
    ),
    (
        "a2c",
        "a2c/classic_control/CartPole-v1.yaml",
        "n_steps",
        V::I(256),
    ),
    (
        "a2c",
        "a2c/classic_control/CartPole-v1.yaml",
        "learning_rate",
        V::F(0.0004),
    ),
    (
        "a2c",
        "a2c/classic_control/CartPole-v1.yaml",
        "vf_coef",
        V::F(0.25),
    ),
    (
        "a2c",
        "a2c/classic_control/CartPole-v1.yaml",
        "ent_coef",
        V::F(0.01),
    ),
    (
        "a2c",
        "a2c/classic_control/CartPole-v1.yaml",
        "gamma",
        V::F(0.98),
    ),
    (
        "a2c",
        "a2c/classic_control/CartPole-v1.yaml",
        "gae_lambda",
        V::F(0.95),
    ),
    (
        "a2c",
        "a2c/classic_control/CartPole-v1.yaml",
        "max_grad_norm",
        V::F(0.5),
    ),
    (
        "a2c",
        "a2c/classic_control/CartPole-v1.yaml",
        "n_epochs",
        V::I(1),
    ),
    (
        "a2c",
        "a2c/classic_control/CartPole-v1.yaml",
        "n_minibatches",
        V::I(8),
    ),
    // sac/mujoco.yaml
    ("sac", "sac/mujoco.yaml", "net_arch", V::L(&[256, 256])),
    ("sac", "sac/mujoco.yaml", "critic_arch", V::L(&[256, 256])),
    ("sac", "sac/mujoco.yaml", "activation", V::S("leaky_relu")),
    ("sac", "sac/mujoco.yaml", "n_envs", V::I(4)),
    ("sac", "sac/mujoco.yaml", "buffer_size", V::I(1_000_000)),
    ("sac", "sac/mujoco.yaml", "batch_size", V::I(256)),
    ("sac", "sac/mujoco.yaml", "learning_rate", V::F(0.001)),
    (
        "sac",
        "sac/mujoco.yaml",
        "critic_learning_rate",
        V::F(0.001),
    ),
    ("sac", "sac/mujoco.yaml", "gamma", V::F(0.99)),
    ("sac", "sac/mujoco.yaml", "tau", V::F(0.005)),
    ("sac", "sac/mujoco.yaml", "auto_alpha", V::B(true)),
    ("sac", "sac/mujoco.yaml", "train_freq", V::I(1)),
    ("sac", "sac/mujoco.yaml", "learning_starts", V::I(10_000)),
    // td3/mujoco.yaml
    ("td3", "td3/mujoco.yaml", "net_arch", V::L(&[400, 300])),
    ("td3", "td3/mujoco.yaml", "critic_arch", V::L(&[400, 300])),
    ("td3", "td3/mujoco.yaml", "activation", V::S("leaky_relu")),
    ("td3", "td3/mujoco.yaml", "n_envs", V::I(4)),
    ("td3", "td3/mujoco.yaml", "buffer_size", V::I(200_000)),
    ("td3", "td3/mujoco.yaml", "batch_size", V::I(256)),
    ("td3", "td3/mujoco.yaml", "learning_rate", V::F(0.001)),
    ("td3", "td3/mujoco.yaml", "policy_delay", V::I(2)),
    (
        "td3",
        "td3/mujoco.yaml",
        "critic_learning_rate",
        V::F(0.001),
    ),
    ("td3", "td3/mujoco.yaml", "gamma", V::F(0.99)),
    ("td3", "td3/mujoco.yaml", "tau", V::F(0.005)),
    (
        "td3",
        "td3/mujoco.yaml",
        "exploration_noise_start",
        V::F(0.1),
    ),
    ("td3", "td3/mujoco.yaml", "exploration_noise_end", V::F(0.1)),
    ("td3", "td3/mujoco.yaml", "train_freq", V::I(1)),
    ("td3", "td3/mujoco.yaml", "learning_starts", V::I(25_000)),
    // ddpg/mujoco.yaml
    ("ddpg", "ddpg/mujoco.yaml", "net_arch", V::L(&[400, 300])),
    ("ddpg", "ddpg/mujoco.yaml", "critic_arch", V::L(&[400, 300])),
    ("ddpg", "ddpg/mujoco.yaml", "activation", V::S("leaky_relu")),
    ("ddpg", "ddpg/mujoco.yaml", "n_envs", V::I(4)),
    ("ddpg", "ddpg/mujoco.yaml", "buffer_size", V::I(200_000)),
    ("ddpg", "ddpg/mujoco.yaml", "batch_size", V::I(100)),
    ("ddpg", "ddpg/mujoco.yaml", "learning_rate", V::F(0.001)),
    (
        "ddpg",
        "ddpg/mujoco.yaml",
        "critic_learning_rate",
        V::F(0.001),
    ),
    ("ddpg", "ddpg/mujoco.yaml", "gamma", V::F(0.99)),
    ("ddpg", "ddpg/mujoco.yaml", "tau", V::F(0.005)),
    (
        "ddpg",
        "ddpg/mujoco.yaml",
        "exploration_noise_start",
        V::F(0.5),
    ),
    (
        "ddpg",
        "ddpg/mujoco.yaml",
        "exploration_noise_end",
        V::F(0.1),
    ),
    ("ddpg", "ddpg/mujoco.yaml", "learning_starts", V::I(10_000)),
];

fn matches(ours: &toml::Value, theirs: V) -> bool {
    match (ours, theirs) {
        (toml::Value::Integer(a), V::I(b)) => *a == b,
        (toml::Value::Float(a), V::F(b)) => (a - b).abs() <= 1e-12 * b.abs().max(1.0),
        (toml::Value::Boolean(a), V::B(b)) => *a == b,
        (toml::Value::String(a), V::S(b)) => a == b,
        (toml::Value::Array(a), V::L(b)) => {
            a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.as_integer() == Some(*y))
        }
        _ => false,
    }
}

#[test]
fn every_default_is_xuances_or_a_recorded_deviation() {
    let mut deviations = Vec::new();
    for &(algo, file, key, theirs) in TABLE {
        assert_eq!(config_file(algo), Some(file), "{algo}: config file");
        let defaults = algorithm(algo).unwrap().defaults();
        let ours = defaults
            .get(key)
            .unwrap_or_else(|| panic!("{algo} has no key {key}"));
        let recorded = origin(algo, key);
        if matches(ours, theirs) {
            assert!(
                !matches!(recorded, Some(Origin::Deviation(_))),
                "{algo}.{key} = {ours} equals XuanCe's {file} yet is listed as a deviation"
            );
            assert!(
                matches!(
                    recorded,
                    Some(Origin::XuanCe(_)) | Some(Origin::XuanCeDerived(_))
                ),
                "{algo}.{key}: provenance {recorded:?} should name XuanCe's {file}"
            );
        } else {
            assert!(
                matches!(recorded, Some(Origin::Deviation(_))),
                "{algo}.{key} = {ours} but XuanCe's {file} has {theirs:?}, and no deviation is recorded"
            );
            deviations.push(format!("{algo}.{key}"));
        }
    }
    // The deviations that remain (each with its reason in provenance.rs).
    assert_eq!(
        deviations,
        [
            "ppo.adv_norm_scope",
            "a2c.adv_norm_scope",
            "a2c.rep_arch",
            "a2c.net_arch",
            "a2c.critic_arch",
            "a2c.n_steps",
            "a2c.n_minibatches",
            "sac.activation",
            "td3.activation",
            "ddpg.activation",
        ]
    );
}

#[test]
fn every_default_of_every_algorithm_has_a_recorded_origin() {
    for a in hirl::agent::algorithms() {
        for key in a.defaults().keys() {
            assert!(
                origin(a.name, key).is_some(),
                "{}.{key}: no origin in provenance.rs",
                a.name
            );
        }
    }
}

/// XuanCe's `running_steps` per (task, algorithm), from the same files
/// (box2d/LunarLander-v3.yaml for LunarLander; CarRacing's for both its
/// bridged and its native id).
const BUDGETS: &[(&str, &str, u64)] = &[
    ("CartPole-v1", "dqn", 200_000),
    ("CartPole-v1", "ddqn", 300_000),
    ("CartPole-v1", "dueling-dqn", 500_000),
    ("CartPole-v1", "ppo", 120_000),
    ("Acrobot-v1", "dqn", 200_000),
    ("Acrobot-v1", "ddqn", 300_000),
    ("Acrobot-v1", "dueling-dqn", 500_000),
    ("Acrobot-v1", "ppo", 300_000),
    ("LunarLander-v3", "dqn", 300_000),
    ("LunarLander-v3", "ddqn", 300_000),
    ("LunarLander-v3", "dueling-dqn", 500_000),
    ("LunarLander-v3", "ppo", 300_000),
    ("CarRacing-v3", "dqn", 2_000_000),
    ("CarRacing-v3", "ddqn", 2_000_000),
    ("CarRacing-v3", "dueling-dqn", 2_000_000),
    ("CarRacing-v3", "ppo", 300_000),
    ("CarRacing-box2d", "dqn", 2_000_000),
    ("CarRacing-box2d", "ddqn", 2_000_000),
    ("CarRacing-box2d", "dueling-dqn", 2_000_000),
    ("CarRacing-box2d", "ppo", 300_000),
];

#[test]
fn table1_discrete_budgets_are_xuances() {
    let spec = hirl::run::experiment::load(Path::new("experiments"), "table1-discrete").unwrap();
    for &(env, algo, steps) in BUDGETS {
        let e = spec.env.iter().find(|e| e.id == env).unwrap();
        let budget = e.full.0.get(algo).or_else(|| e.full.0.get("default"));
        assert_eq!(budget, Some(&steps), "{env} {algo}");
    }
    // XuanCe's LunarLander DDQN keeps DQN's buffer, batch and target sync.
    let lunar = spec.env.iter().find(|e| e.id == "LunarLander-v3").unwrap();
    let ddqn = &lunar.run_set["ddqn"];
    assert_eq!(ddqn["buffer_size"].as_integer(), Some(100_000));
    assert_eq!(ddqn["batch_size"].as_integer(), Some(256));
    assert_eq!(ddqn["target_update_interval"].as_integer(), Some(50));
}

/// XuanCe 1.4.4's settings of DDPG, PPO and A2C, in our keys and units:
/// (algorithm, key, `{ddpg,ppo,a2c}/mujoco.yaml` (the ten MuJoCo tasks),
/// `{ddpg,ppo,a2c}/box2d/BipedalWalker-v3.yaml`). PPO batch = parallels *
/// horizon_size / n_minibatch; DDPG noise steps = running_steps / parallels
/// (2M / 10 on BipedalWalker, whose file runs 2M); `adv_norm_scope`
/// "minibatch" is DummyOnPolicyBuffer.sample's normalisation; Adam eps
/// 1e-8 is torch's default in the DDPG learner. A2C's 5 epochs of 8
/// minibatches on BipedalWalker have no key here: hirl's A2C takes one
/// full-batch step, the spec says so.
const CONTINUOUS_ROWS: &[(&str, &str, V, V)] = &[
    ("ddpg", "net_arch", V::L(&[400, 300]), V::L(&[256, 256])),
    ("ddpg", "critic_arch", V::L(&[400, 300]), V::L(&[256, 256])),
    ("ddpg", "activation", V::S("leaky_relu"), V::S("leaky_relu")),
    ("ddpg", "n_envs", V::I(4), V::I(10)),
    ("ddpg", "buffer_size", V::I(200_000), V::I(200_000)),
    ("ddpg", "batch_size", V::I(100), V::I(256)),
    ("ddpg", "learning_rate", V::F(1e-3), V::F(1e-3)),
    ("ddpg", "critic_learning_rate", V::F(1e-3), V::F(1e-3)),
    ("ddpg", "gamma", V::F(0.99), V::F(0.99)),
    ("ddpg", "tau", V::F(0.005), V::F(0.005)),
    ("ddpg", "exploration_noise_start", V::F(0.5), V::F(0.5)),
    ("ddpg", "exploration_noise_end", V::F(0.1), V::F(0.1)),
    (
        "ddpg",
        "exploration_noise_steps",
        V::I(250_000),
        V::I(200_000),
    ),
    ("ddpg", "learning_starts", V::I(10_000), V::I(1_000)),
    ("ddpg", "adam_eps", V::F(1e-8), V::F(1e-8)),
    ("ppo", "rep_arch", V::L(&[]), V::L(&[128])),
    ("ppo", "net_arch", V::L(&[256, 256]), V::L(&[128])),
    ("ppo", "critic_arch", V::L(&[256, 256]), V::L(&[128])),
    ("ppo", "activation", V::S("leaky_relu"), V::S("leaky_relu")),
    ("ppo", "n_envs", V::I(16), V::I(10)),
    ("ppo", "n_steps", V::I(256), V::I(256)),
    ("ppo", "n_epochs", V::I(16), V::I(8)),
    ("ppo", "batch_size", V::I(512), V::I(320)),
    ("ppo", "learning_rate", V::F(4e-4), V::F(4e-4)),
    ("ppo", "vf_coef", V::F(0.25), V::F(0.25)),
    ("ppo", "ent_coef", V::F(0.0), V::F(0.01)),
    ("ppo", "clip_range", V::F(0.2), V::F(0.2)),
    ("ppo", "gamma", V::F(0.99), V::F(0.98)),
    ("ppo", "gae_lambda", V::F(0.95), V::F(0.95)),
    ("ppo", "normalize_advantage", V::B(true), V::B(true)),
    (
        "ppo",
        "adv_norm_scope",
        V::S("minibatch"),
        V::S("minibatch"),
    ),
    ("ppo", "max_grad_norm", V::F(0.5), V::F(0.5)),
    ("ppo", "normalize_obs", V::B(true), V::B(true)),
    ("ppo", "normalize_reward", V::B(true), V::B(true)),
    ("ppo", "norm_clip", V::F(5.0), V::F(5.0)),
    ("ppo", "init_log_std", V::F(-1.0), V::F(-1.0)),
    ("ppo", "mean_activation", V::S("tanh"), V::S("tanh")),
    ("ppo", "clip_actions", V::B(false), V::B(false)),
    ("a2c", "rep_arch", V::L(&[256]), V::L(&[64])),
    ("a2c", "net_arch", V::L(&[256]), V::L(&[64])),
    ("a2c", "critic_arch", V::L(&[256]), V::L(&[64])),
    ("a2c", "activation", V::S("leaky_relu"), V::S("leaky_relu")),
    ("a2c", "n_envs", V::I(16), V::I(10)),
    ("a2c", "n_steps", V::I(16), V::I(128)),
    ("a2c", "learning_rate", V::F(7e-4), V::F(4e-4)),
    ("a2c", "vf_coef", V::F(0.25), V::F(0.25)),
    ("a2c", "ent_coef", V::F(0.0), V::F(0.01)),
    ("a2c", "gamma", V::F(0.99), V::F(0.98)),
    ("a2c", "gae_lambda", V::F(0.95), V::F(0.95)),
    ("a2c", "normalize_advantage", V::B(true), V::B(true)),
    (
        "a2c",
        "adv_norm_scope",
        V::S("minibatch"),
        V::S("minibatch"),
    ),
    ("a2c", "max_grad_norm", V::F(0.5), V::F(0.5)),
    ("a2c", "normalize_obs", V::B(true), V::B(true)),
    ("a2c", "normalize_reward", V::B(true), V::B(true)),
    ("a2c", "norm_clip", V::F(5.0), V::F(5.0)),
    ("a2c", "init_log_std", V::F(-1.0), V::F(-1.0)),
    ("a2c", "mean_activation", V::S("tanh"), V::S("tanh")),
    ("a2c", "clip_actions", V::B(false), V::B(false)),
    ("a2c", "n_epochs", V::I(1), V::I(5)),
    ("a2c", "n_minibatches", V::I(1), V::I(8)),
];

/// Every DDPG, PPO and A2C run of table1-continuous's paper rows (the ten
/// MuJoCo tasks and BipedalWalker-v3) trains with XuanCe's values of its
/// file: the spec's overrides over the algorithm's defaults, as the run
/// gets them, at the paper's 1M steps.
#[test]
fn table1_continuous_ddpg_ppo_a2c_run_xuances_settings() {
    let spec = hirl::run::experiment::load(Path::new("experiments"), "table1-continuous").unwrap();
    let plan = hirl::run::experiment::plan(&spec, false, None).unwrap();
    let mut checked = 0;
    for run in &plan {
        let bipedal = match run.env.as_str() {
            "BipedalWalker-v3" => true,
            env if env.ends_with("-v5") => false,
            _ => continue,
        };
        let values: Vec<_> = CONTINUOUS_ROWS
            .iter()
            .filter(|r| r.0 == run.algo)
            .map(|&(_, key, mujoco, box2d)| (key, if bipedal { box2d } else { mujoco }))
            .collect();
        if values.is_empty() {
            continue;
        }
        assert_eq!(run.steps, 1_000_000, "{} {}", run.env, run.algo);
        let defaults = algorithm(&run.algo).unwrap().defaults();
        for (key, theirs) in values {
            let ours = run
                .overrides
                .iter()
                .rev()
                .find(|(k, _)| k == key)
                .map(|(_, v)| v)
                .or_else(|| defaults.get(key))
                .unwrap_or_else(|| panic!("{} has no key {key}", run.algo));
            assert!(
                matches(ours, theirs),
                "{} {} {key}: ours {ours}, XuanCe's {theirs:?}",
                run.env,
                run.algo
            );
        }
        checked += 1;
    }
    assert_eq!(checked, 11 * 3 * 3, "11 rows x 3 algorithms x 3 seeds");
}
