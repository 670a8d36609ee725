//! The algorithms the CLI and experiments can name: one row per algorithm
//! (name, summary, family, the XuanCe config file its defaults come from,
//! the flags and defaults its name presets, its action spaces). An HI row
//! names its baseline row and inherits everything from it (family, presets,
//! config file, task presets, image support); it only turns the family's HI
//! option on, and may add presets of its own. Each family's hyperparameter
//! struct and build function are in its own file ([`Family`](super::family::Family)
//! values named `FAMILY`).
//!
//! Adding an algorithm family: its file (params struct, `ParamGuard`,
//! `FAMILY`) and its rows here. The row order is the order of `hirl list`,
//! of result tables and of figures.

use super::env_presets::{EnvPreset, ENV_PRESETS};
use super::family::{AnyAgent, BuildError, FamilyOps};
use super::preset::Preset;
use super::{a2c, ddpg, dqn, ppo, sac, td3};
use crate::config::ConfigError;
use crate::env::{EnvSpec, Space};

/// Which action spaces an algorithm acts in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ActionSupport {
    /// `Discrete` only.
    Discrete,
    /// `Box` only.
    Continuous,
    /// Either (a categorical or a Gaussian head).
    Both,
}

impl ActionSupport {
    /// `"discrete"`, `"continuous"` or `"discrete and continuous"`.
    #[must_use]
    pub fn as_str(self) -> &'static str {
        match self {
            ActionSupport::Discrete => "discrete",
            ActionSupport::Continuous => "continuous",
            ActionSupport::Both => "discrete and continuous",
        }
    }

    fn refuses(self, space: &Space) -> Option<&'static str> {
        match (self, space) {
            (ActionSupport::Continuous, Space::Discrete { .. }) => Some("discrete"),
            (ActionSupport::Discrete, Space::Box { .. }) => Some("continuous"),
            _ => None,
        }
    }
}

/// One registered algorithm.
pub struct Algorithm {
    /// CLI name.
    pub name: &'static str,
    /// One line.
    pub summary: &'static str,
    family: &'static dyn FamilyOps,
    /// The XuanCe 1.4.4 config file (under `xuance/configs/`) its defaults
    /// are transcribed from ([`super::provenance`]).
    config_file: &'static str,
    /// Values of the family's flags this name fixes (the others are false),
    /// and the defaults where its XuanCe configuration differs from its
    /// family's (see [`super::provenance`]); an HI algorithm's come after
    /// its baseline's.
    presets: &'static [(&'static str, Preset)],
    /// Action spaces it acts in.
    pub actions: ActionSupport,
    /// For an HI algorithm, the baseline it is compared with and inherits
    /// from.
    base: Option<&'static Algorithm>,
    /// Whether it reads image observations (through a CNN encoder).
    pub images: bool,
}

static HI_DQN: Algorithm = Algorithm::hi(
    "hi-dqn",
    "HI-Q: DQN with the concept-belief fused target (paper eq. 4-7)",
    &DQN,
);

static DQN: Algorithm = Algorithm {
    name: "dqn",
    summary: "DQN (Mnih et al. 2015), XuanCe defaults",
    family: &dqn::FAMILY,
    config_file: "dqn/classic_control/CartPole-v1.yaml",
    presets: &[],
    actions: ActionSupport::Discrete,
    base: None,
    images: true,
};

static DDQN: Algorithm = Algorithm {
    name: "ddqn",
    summary: "Double DQN, XuanCe defaults",
    family: &dqn::FAMILY,
    config_file: "ddqn/classic_control/CartPole-v1.yaml",
    // XuanCe 1.4.4 configs/ddqn/classic_control/{CartPole,Acrobot}-v1.yaml:
    // buffer 200k, batch 128, sync 100, epsilon over 10k env steps of
    // the 300k budget (decay_step_greedy 100000 / 10 envs).
    presets: &[
        ("double", Preset::Flag(true)),
        ("buffer_size", Preset::Int(200_000)),
        ("batch_size", Preset::Int(128)),
        ("target_update_interval", Preset::Int(100)),
        ("exploration_fraction", Preset::Float(10_000.0 / 300_000.0)),
    ],
    actions: ActionSupport::Discrete,
    base: None,
    images: true,
};

static DUELING_DQN: Algorithm = Algorithm {
    name: "dueling-dqn",
    summary: "Dueling DQN, XuanCe defaults",
    family: &dqn::FAMILY,
    config_file: "dueldqn/classic_control/CartPole-v1.yaml",
    // XuanCe 1.4.4 configs/dueldqn/*: epsilon over 20k env steps of the
    // 500k budget (decay_step_greedy 200000 / 10 envs).
    presets: &[
        ("dueling", Preset::Flag(true)),
        ("exploration_fraction", Preset::Float(20_000.0 / 500_000.0)),
    ],
    actions: ActionSupport::Discrete,
    base: None,
    images: true,
};

static HI_PPO: Algorithm = Algorithm::hi(
    "hi-ppo",
    "HI-PPO: PPO with the fused policy in the ratio (paper eq. 8-10)",
    &PPO,
)
// The belief is over discrete actions (paper section 5.2).
.acting_in(ActionSupport::Discrete);

static PPO: Algorithm = Algorithm {
    name: "ppo",
    summary: "PPO-Clip, XuanCe defaults",
    family: &ppo::FAMILY,
    config_file: "ppo/classic_control/CartPole-v1.yaml",
    presets: &[],
    actions: ActionSupport::Both,
    base: None,
    images: true,
};

static A2C: Algorithm = Algorithm {
    name: "a2c",
    summary: "A2C, XuanCe defaults",
    family: &a2c::FAMILY,
    config_file: "a2c/classic_control/CartPole-v1.yaml",
    presets: &[],
    actions: ActionSupport::Both,
    base: None,
    images: false,
};

static HI_SAC: Algorithm = Algorithm::hi(
    "hi-sac",
    "HI-SAC: fused Gaussian belief in actor and critic (paper eq. 11-14)",
    &SAC,
);

static SAC: Algorithm = Algorithm {
    name: "sac",
    summary: "SAC with automatic entropy tuning, XuanCe MuJoCo defaults",
    family: &sac::FAMILY,
    config_file: "sac/mujoco.yaml",
    presets: &[],
    actions: ActionSupport::Continuous,
    base: None,
    images: false,
};

static HI_TD3: Algorithm = Algorithm::hi(
    "hi-td3",
    "HI-TD3: actor on the belief-blended action (paper appendix)",
    &TD3,
);

static TD3: Algorithm = Algorithm {
    name: "td3",
    summary: "TD3 (actor on Q_min as the paper writes it), XuanCe MuJoCo defaults",
    family: &td3::FAMILY,
    config_file: "td3/mujoco.yaml",
    presets: &[],
    actions: ActionSupport::Continuous,
    base: None,
    images: false,
};

static DDPG: Algorithm = Algorithm {
    name: "ddpg",
    summary: "DDPG, XuanCe MuJoCo defaults",
    family: &ddpg::FAMILY,
    config_file: "ddpg/mujoco.yaml",
    presets: &[],
    actions: ActionSupport::Continuous,
    base: None,
    images: false,
};

/// Every algorithm, in display order (each HI algorithm before its family).
static ALGORITHMS: &[&Algorithm] = &[
    &HI_DQN,
    &DQN,
    &DDQN,
    &DUELING_DQN,
    &HI_PPO,
    &PPO,
    &A2C,
    &HI_SAC,
    &SAC,
    &HI_TD3,
    &TD3,
    &DDPG,
];

impl Algorithm {
    /// The HI variant of `baseline`: its family with the HI option on, and
    /// everything else the baseline's (presets, config file, task presets,
    /// action spaces, image support) until [`Algorithm::acting_in`] or
    /// [`Algorithm::with_presets`] says otherwise.
    #[must_use]
    pub const fn hi(
        name: &'static str,
        summary: &'static str,
        baseline: &'static Algorithm,
    ) -> Self {
        Self {
            name,
            summary,
            family: baseline.family,
            config_file: baseline.config_file,
            presets: &[],
            actions: baseline.actions,
            base: Some(baseline),
            images: baseline.images,
        }
    }

    /// This algorithm acting in `actions` only.
    #[must_use]
    pub const fn acting_in(self, actions: ActionSupport) -> Self {
        Self { actions, ..self }
    }

    /// This algorithm with `presets` of its own (after its baseline's).
    #[must_use]
    pub const fn with_presets(self, presets: &'static [(&'static str, Preset)]) -> Self {
        Self { presets, ..self }
    }

    /// True for an HI-RL algorithm (one with a baseline).
    #[must_use]
    pub fn is_hi(&self) -> bool {
        self.base.is_some()
    }

    /// For an HI algorithm, the name of the baseline it is compared with
    /// (same family, same hyperparameters but the HI keys).
    #[must_use]
    pub fn baseline(&self) -> Option<&'static str> {
        self.base.map(|b| b.name)
    }

    /// Its family's name (`dqn` for dqn, ddqn, dueling-dqn and hi-dqn).
    #[must_use]
    pub fn family(&self) -> &'static str {
        self.family.name()
    }

    /// The XuanCe 1.4.4 config file its defaults are transcribed from.
    #[must_use]
    pub fn config_file(&self) -> &'static str {
        self.config_file
    }

    /// Its presets: its baseline's, then its own.
    fn presets(&self) -> Vec<(&'static str, toml::Value)> {
        let mut presets = self.base.map(Algorithm::presets).unwrap_or_default();
        presets.extend(self.presets.iter().map(|&(k, v)| (k, v.value())));
        presets
    }

    /// Whether the task preset `preset` names this algorithm or its baseline.
    #[must_use]
    pub fn uses_env_preset(&self, preset: &EnvPreset) -> bool {
        preset.algos.contains(&self.name) || self.base.is_some_and(|b| b.uses_env_preset(preset))
    }

    /// The task presets of `table` on `env` under its baseline's name, then
    /// under its own, a later value of a key replacing an earlier one.
    fn env_values(
        &self,
        table: &'static [EnvPreset],
        env: &str,
    ) -> Vec<(&'static str, Preset, &'static str)> {
        let mut values = self
            .base
            .map(|b| b.env_values(table, env))
            .unwrap_or_default();
        let own = table
            .iter()
            .filter(|p| p.applies_to(env) && p.algos.contains(&self.name));
        for &(key, value, source) in own.flat_map(|p| p.values.iter()) {
            values.retain(|(k, _, _)| *k != key);
            values.push((key, value, source));
        }
        values
    }

    /// The task presets of this algorithm on `env` that are keys it takes
    /// (so HI keys only for an HI algorithm), with their sources.
    fn env_presets_in(
        &self,
        env: &str,
        keys: &toml::Table,
    ) -> Vec<(&'static str, toml::Value, &'static str)> {
        let flags = self.family.flags();
        self.env_values(ENV_PRESETS, env)
            .into_iter()
            .filter(|(k, _, _)| keys.contains_key(*k) && !flags.contains(k))
            .map(|(k, v, src)| (k, v.value(), src))
            .collect()
    }

    /// The task presets of this algorithm on `env`, with their sources, that
    /// apply to it (for `hirl list`).
    #[must_use]
    pub fn env_presets(&self, env: &str) -> Vec<(&'static str, toml::Value, &'static str)> {
        self.env_presets_in(env, &self.family.defaults(self.is_hi()))
    }

    /// Every key with its default (flags included): the family's, with the
    /// HI option on for an HI algorithm, then its presets, then on `env` the
    /// task's ([`super::env_presets`]).
    fn table_on(&self, env: Option<&str>) -> toml::Table {
        let mut table = self.family.defaults(self.is_hi());
        for (k, v) in self.presets() {
            table.insert(k.to_string(), v);
        }
        if let Some(env) = env {
            for (k, v, _) in self.env_presets_in(env, &table) {
                table.insert(k.to_string(), v);
            }
        }
        table
    }

    /// The keys it takes, with their defaults (its name's flags left out).
    #[must_use]
    pub fn defaults(&self) -> toml::Table {
        let flags = self.family.flags();
        let mut table = self.table_on(None);
        table.retain(|k, _| !flags.contains(&k));
        table
    }

    fn refuse_action_space(&self, env: &EnvSpec) -> Result<(), ConfigError> {
        match self.actions.refuses(&env.action_space) {
            Some(space) => Err(ConfigError::Incompatible {
                algo: self.name.into(),
                env: env.id.to_string(),
                space,
            }),
            None => Ok(()),
        }
    }

    /// Checks `overrides` against this algorithm and `env` without building
    /// networks.
    pub fn check(
        &self,
        env: &EnvSpec,
        overrides: &[(String, toml::Value)],
    ) -> Result<(), ConfigError> {
        self.refuse_action_space(env)?;
        self.family
            .check(self.name, self.table_on(Some(&env.id)), overrides, env)
    }

    /// Every hyperparameter's value on `env` with `overrides` (checked as
    /// [`Algorithm::check`] does), as one flat table: the run's identity.
    pub fn resolved(
        &self,
        env: &EnvSpec,
        overrides: &[(String, toml::Value)],
    ) -> Result<toml::Table, ConfigError> {
        self.refuse_action_space(env)?;
        self.family
            .record(self.name, self.table_on(Some(&env.id)), overrides, env)
    }

    /// Builds the agent for `env` with `overrides`; `total_steps` is the run
    /// budget (epsilon and learning-rate schedules), `seed` decides everything.
    pub fn build(
        &self,
        env: &EnvSpec,
        overrides: &[(String, toml::Value)],
        total_steps: u64,
        seed: u64,
    ) -> Result<AnyAgent, BuildError> {
        self.refuse_action_space(env)?;
        let table = self.table_on(Some(&env.id));
        self.family
            .build(self.name, table, overrides, env, total_steps, seed)
    }
}

/// Every registered algorithm, in display order.
#[must_use]
pub fn algorithms() -> &'static [&'static Algorithm] {
    ALGORITHMS
}

/// The algorithm named `name`.
pub fn algorithm(name: &str) -> Result<&'static Algorithm, ConfigError> {
    ALGORITHMS
        .iter()
        .find(|a| a.name == name)
        .copied()
        .ok_or_else(|| ConfigError::unknown("algorithm", name, ALGORITHMS.iter().map(|a| a.name)))
}

/// `(hi, baseline)` name pairs, in display order.
pub fn hi_pairs() -> impl Iterator<Item = (&'static str, &'static str)> {
    ALGORITHMS
        .iter()
        .filter_map(|a| a.baseline().map(|b| (a.name, b)))
}

/// [`Algorithm::check`] of the algorithm named `algo`.
pub fn check(
    algo: &str,
    env: &EnvSpec,
    overrides: &[(String, toml::Value)],
) -> Result<(), ConfigError> {
    algorithm(algo)?.check(env, overrides)
}

/// [`Algorithm::build`] of the algorithm named `algo`.
pub fn build(
    algo: &str,
    env: &EnvSpec,
    overrides: &[(String, toml::Value)],
    total_steps: u64,
    seed: u64,
) -> Result<AnyAgent, BuildError> {
    algorithm(algo)?.build(env, overrides, total_steps, seed)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A preset (of a row, or of a task the row's algorithm gets) whose key
    /// its family does not have would be dropped or shown unused: every key
    /// must be one of the family's (the HI keys count for task presets,
    /// which baselines share with their HI variants).
    #[test]
    fn every_preset_names_a_key_of_its_family() {
        for a in algorithms() {
            let own = a.family.defaults(a.is_hi());
            for (k, _) in a.presets() {
                assert!(own.contains_key(k), "{}: preset `{k}` is no key", a.name);
            }
            let all = a.family.defaults(a.family.has_hi());
            for preset in ENV_PRESETS.iter().filter(|p| a.uses_env_preset(p)) {
                for (k, _, _) in preset.values {
                    assert!(
                        all.contains_key(*k),
                        "{} on {:?}: task preset `{k}` is no key",
                        a.name,
                        preset.envs
                    );
                }
            }
        }
        for preset in ENV_PRESETS {
            for name in preset.algos {
                assert!(algorithm(name).is_ok(), "task preset for unknown `{name}`");
            }
        }
    }

    /// An HI algorithm gets its baseline's task presets; one that names the
    /// HI algorithm replaces them key by key.
    #[test]
    fn an_hi_algorithms_own_task_presets_replace_its_baselines() {
        static TABLE: &[EnvPreset] = &[
            EnvPreset {
                envs: &["Task-v0"],
                algos: &["hi-dqn"],
                source: "test",
                values: &[("batch_size", Preset::Int(7), "hi")],
            },
            EnvPreset {
                envs: &["Task-v0"],
                algos: &["dqn"],
                source: "test",
                values: &[
                    ("batch_size", Preset::Int(3), "base"),
                    ("n_envs", Preset::Int(2), "base"),
                ],
            },
        ];
        let keys = |a: &Algorithm| -> Vec<(&str, &str)> {
            a.env_values(TABLE, "Task-v0")
                .into_iter()
                .map(|(k, _, src)| (k, src))
                .collect()
        };
        assert_eq!(keys(&DQN), [("batch_size", "base"), ("n_envs", "base")]);
        assert_eq!(keys(&HI_DQN), [("n_envs", "base"), ("batch_size", "hi")]);
        assert_eq!(keys(&DDQN), []);
        assert!(DQN.env_values(TABLE, "Other-v0").is_empty());
    }

    /// An HI row's own presets apply after its baseline's, and to it only.
    #[test]
    fn an_hi_rows_own_presets_come_after_its_baselines() {
        static K4: Algorithm = Algorithm::hi("hi-ddqn", "test row", &DDQN).with_presets(&[
            ("n_concepts", Preset::Int(4)),
            ("batch_size", Preset::Int(64)),
        ]);
        let t = K4.table_on(None);
        assert_eq!(t["n_concepts"], toml::Value::Integer(4));
        assert_eq!(t["batch_size"], toml::Value::Integer(64));
        assert_eq!(t["buffer_size"], toml::Value::Integer(200_000));
        assert_eq!(t["double"], toml::Value::Boolean(true));
        assert_eq!(t["hi"], toml::Value::Boolean(true));
        assert_eq!(DDQN.table_on(None)["batch_size"], toml::Value::Integer(128));
        // The task's presets still win over the row's.
        let t = K4.table_on(Some("CarRacing-v3"));
        assert_eq!(t["batch_size"], toml::Value::Integer(32));
        assert_eq!(t["n_concepts"], toml::Value::Integer(4));
    }
}
