//! Defaults that depend on the task: where XuanCe 1.4.4 has a config file
//! for an algorithm on a task (`configs/<algo>/box2d/CarRacing-v3.yaml`)
//! whose values differ from the classic-control file the algorithm's
//! defaults come from ([`super::provenance`]), those values apply on that
//! task, over the algorithm's own presets and under `--set`. Each value
//! names its source. `hirl list --algo NAME` prints them.

use super::preset::Preset;

/// One task's values for a set of algorithms.
#[derive(Debug, Clone, Copy)]
pub struct EnvPreset {
    /// The environment id they apply to.
    pub env: &'static str,
    /// The algorithms they apply to.
    pub algos: &'static [&'static str],
    /// The config file(s) the values come from.
    pub source: &'static str,
    /// `(key, value, source)`; HI keys apply to the HI algorithm only.
    pub values: &'static [(&'static str, Preset, &'static str)],
}

/// Every task preset.
pub static ENV_PRESETS: &[EnvPreset] = &[EnvPreset {
    env: "CarRacing-v3",
    algos: &["dqn", "ddqn", "dueling-dqn", "hi-dqn"],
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
    ],
}];

/// The presets of `algo` on `env`, in table order.
pub fn env_presets<'a>(
    algo: &'a str,
    env: &'a str,
) -> impl Iterator<Item = &'static (&'static str, Preset, &'static str)> + 'a {
    ENV_PRESETS
        .iter()
        .filter(move |p| p.env == env && p.algos.contains(&algo))
        .flat_map(|p| p.values.iter())
}
