//! Defaults that depend on the task: where XuanCe 1.4.4 has a config file
//! for an algorithm on a task (`configs/<algo>/box2d/CarRacing-v3.yaml`)
//! whose values differ from the classic-control file the algorithm's
//! defaults come from ([`super::provenance`]), those values apply on that
//! task, over the algorithm's own presets and under `--set`. Each value
//! names its source. `hirl list --algo NAME` prints them.
//!
//! A preset names baselines; an HI algorithm gets its baseline's presets
//! (with the HI keys among them, which no baseline takes), and a preset
//! naming the HI algorithm itself would replace them key by key.

use super::preset::Preset;

/// One task's values for a set of algorithms.
#[derive(Debug, Clone, Copy)]
pub struct EnvPreset {
    /// The environment ids they apply to; a trailing `*` matches any rest
    /// (`ALE/*`: every Atari game).
    pub envs: &'static [&'static str],
    /// The algorithms they apply to (and those algorithms' HI variants).
    pub algos: &'static [&'static str],
    /// The config file(s) the values come from.
    pub source: &'static str,
    /// `(key, value, source)`; HI keys apply to the HI algorithm only.
    pub values: &'static [(&'static str, Preset, &'static str)],
}

impl EnvPreset {
    /// Whether it applies on `env`.
    #[must_use]
    pub fn applies_to(&self, env: &str) -> bool {
        self.envs.iter().any(|p| match p.strip_suffix('*') {
            Some(prefix) => env.starts_with(prefix),
            None => env == *p,
        })
    }
}

/// CarRacing-v3 through the bridge and natively (the same task, 5 actions).
const CAR_RACING: &[&str] = &["CarRacing-v3", crate::env::car_racing::ID_DISCRETE];

/// Why the pixel presets fit K-means in f32 (not a XuanCe or authors' value).
const PIXEL_FIT: &str = "hirl: K-means in f32 on the warm-up frames in place (an f64 copy of 5,000 Atari frames is 1.13 GB)";

/// Every task preset.
pub static ENV_PRESETS: &[EnvPreset] = &[EnvPreset {
    envs: CAR_RACING,
    algos: &["dqn", "ddqn", "dueling-dqn"],
    source: "XuanCe 1.4.4 {dqn,ddqn,dueldqn}/box2d/CarRacing-v3.yaml (the three files hold the same values)",
    values: &[
        // The CNN itself (filters [16, 16, 32], kernels [8, 4, 3], strides
        // [4, 2, 1], padding (k - s) // 2, adaptive max-pool 1x1, input / 255)
        // is the DQN family's default for image observations.
        ("net_arch", Preset::List(&[512]), "q_hidden_size [512] on Basic_CNN's 32 features"),
        ("n_envs", Preset::Int(2), "parallels"),
        ("buffer_size", Preset::Int(20_000), "buffer_size"),
        ("batch_size", Preset::Int(32), "batch_size"),
        ("learning_rate", Preset::Float(1e-4), "learning_rate"),
        (
            "exploration_fraction",
            Preset::Float(250_000.0 / 2_000_000.0),
            "decay_step_greedy 500000 / parallels 2 env steps of running_steps 2000000",
        ),
        ("target_update_interval", Preset::Int(500), "sync_frequency"),
        ("learning_starts", Preset::Int(1_000), "start_training"),
        (
            "concept_warmup",
            Preset::Int(10_000),
            "authors' state_categorizer.py: MiniBatchKMeans on the first 10,000 states (HI-DQN)",
        ),
        (
            "concept_standardise",
            Preset::Flag(false),
            "authors' state_categorizer.py: K-means on the raw flattened frames",
        ),
        ("concept_precision", Preset::Str("f32"), PIXEL_FIT),
    ],
},
EnvPreset {
    envs: CAR_RACING,
    algos: &["ppo"],
    source: "XuanCe 1.4.4 ppo/box2d/CarRacing-v3.yaml (representation Basic_CNN)",
    values: &[
        ("cnn_filters", Preset::List(&[16, 16, 32]), "filters"),
        ("cnn_pool", Preset::Flag(true), "Basic_CNN ends in AdaptiveMaxPool2d((1, 1))"),
        ("cnn_init_gain", Preset::Float(1.0), "Basic_CNN's cnn_block: nn.init.orthogonal_, gain 1"),
        ("rep_arch", Preset::List(&[]), "Basic_CNN has no fc layers (fc_hidden_sizes unused)"),
        ("net_arch", Preset::List(&[]), "actor_hidden_size"),
        ("critic_arch", Preset::List(&[]), "critic_hidden_size"),
        ("activation", Preset::Str("relu"), "activation"),
        ("n_envs", Preset::Int(2), "parallels"),
        ("n_steps", Preset::Int(256), "horizon_size"),
        ("n_epochs", Preset::Int(8), "n_epochs"),
        ("batch_size", Preset::Int(64), "parallels 2 * horizon_size 256 / n_minibatch 8"),
        ("learning_rate", Preset::Float(4e-4), "learning_rate"),
        ("gamma", Preset::Float(0.99), "gamma"),
        ("normalize_obs", Preset::Flag(false), "use_obsnorm"),
        ("normalize_reward", Preset::Flag(false), "use_rewnorm"),
    ],
},
EnvPreset {
    envs: &["ALE/*"],
    algos: &["ppo"],
    source: "XuanCe 1.4.4 ppo/atari.yaml (representation AC_CNN_Atari; the paper's Atari runs)",
    values: &[
        // The CNN itself (filters [32, 64, 64], kernels [8, 4, 3], strides
        // [4, 2, 1], padding (k - s) // 2, input / 255, orthogonal gain
        // sqrt 2) is PPO's default for image observations.
        ("rep_arch", Preset::List(&[512]), "fc_hidden_sizes (AC_CNN_Atari, gain sqrt 2)"),
        ("net_arch", Preset::List(&[]), "actor_hidden_size"),
        ("critic_arch", Preset::List(&[]), "critic_hidden_size"),
        ("activation", Preset::Str("relu"), "activation"),
        ("n_envs", Preset::Int(8), "parallels"),
        ("n_steps", Preset::Int(128), "horizon_size"),
        ("n_epochs", Preset::Int(4), "n_epochs"),
        ("batch_size", Preset::Int(256), "parallels 8 * horizon_size 128 / n_minibatch 4"),
        ("learning_rate", Preset::Float(2.5e-4), "learning_rate"),
        ("gamma", Preset::Float(0.99), "gamma"),
        ("normalize_obs", Preset::Flag(false), "use_obsnorm"),
        ("normalize_reward", Preset::Flag(false), "use_rewnorm"),
        (
            "concept_warmup",
            Preset::Int(5_000),
            "authors' state_categorizer.py: MiniBatchKMeans on the first 5,000 states (HI-PPO)",
        ),
        (
            "concept_standardise",
            Preset::Flag(false),
            "authors' state_categorizer.py: K-means on the raw flattened 84x84x4 frames",
        ),
        ("concept_precision", Preset::Str("f32"), PIXEL_FIT),
    ],
}];
