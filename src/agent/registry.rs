//! The algorithms the CLI and experiments can name: one row per algorithm
//! (name, summary, family, the flags its name fixes, its action spaces, and
//! for an HI algorithm the baseline it is compared with). Each family's
//! hyperparameter struct and build function are in its own file
//! ([`Family`](super::family::Family) values named `FAMILY`).
//!
//! Adding an algorithm family: its file (params struct, `Validate`,
//! `FAMILY`) and its rows here. The row order is the order of `hirl list`,
//! of result tables and of figures.

use super::env_presets::env_presets;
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
    /// Values of the family's flags this name fixes (the others are false),
    /// and the defaults where its XuanCe configuration differs from its
    /// family's (see [`super::provenance`]).
    presets: &'static [(&'static str, Preset)],
    /// Action spaces it acts in.
    pub actions: ActionSupport,
    /// For an HI algorithm, the baseline it is compared with (same family,
    /// same hyperparameters but the HI keys).
    pub baseline: Option<&'static str>,
    /// Whether it reads image observations (through a CNN encoder).
    pub images: bool,
}

/// Every algorithm, in display order (each HI algorithm before its family).
static ALGORITHMS: &[Algorithm] = &[
    Algorithm {
        name: "hi-dqn",
        summary: "HI-Q: DQN with the concept-belief fused target (paper eq. 4-7)",
        family: &dqn::FAMILY,
        presets: &[("hi", Preset::Flag(true))],
        actions: ActionSupport::Discrete,
        baseline: Some("dqn"),
        images: true,
    },
    Algorithm {
        name: "dqn",
        summary: "DQN (Mnih et al. 2015), XuanCe defaults",
        family: &dqn::FAMILY,
        presets: &[],
        actions: ActionSupport::Discrete,
        baseline: None,
        images: true,
    },
    Algorithm {
        name: "ddqn",
        summary: "Double DQN, XuanCe defaults",
        family: &dqn::FAMILY,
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
        baseline: None,
        images: true,
    },
    Algorithm {
        name: "dueling-dqn",
        summary: "Dueling DQN, XuanCe defaults",
        family: &dqn::FAMILY,
        // XuanCe 1.4.4 configs/dueldqn/*: epsilon over 20k env steps of the
        // 500k budget (decay_step_greedy 200000 / 10 envs).
        presets: &[
            ("dueling", Preset::Flag(true)),
            ("exploration_fraction", Preset::Float(20_000.0 / 500_000.0)),
        ],
        actions: ActionSupport::Discrete,
        baseline: None,
        images: true,
    },
    Algorithm {
        name: "hi-ppo",
        summary: "HI-PPO: PPO with the fused policy in the ratio (paper eq. 8-10)",
        family: &ppo::FAMILY,
        presets: &[("hi", Preset::Flag(true))],
        // The belief is over discrete actions (paper section 5.2).
        actions: ActionSupport::Discrete,
        baseline: Some("ppo"),
        images: true,
    },
    Algorithm {
        name: "ppo",
        summary: "PPO-Clip, XuanCe defaults",
        family: &ppo::FAMILY,
        presets: &[],
        actions: ActionSupport::Both,
        baseline: None,
        images: true,
    },
    Algorithm {
        name: "a2c",
        summary: "A2C, XuanCe defaults",
        family: &a2c::FAMILY,
        presets: &[],
        actions: ActionSupport::Both,
        baseline: None,
        images: false,
    },
    Algorithm {
        name: "hi-sac",
        summary: "HI-SAC: fused Gaussian belief in actor and critic (paper eq. 11-14)",
        family: &sac::FAMILY,
        presets: &[("hi", Preset::Flag(true))],
        actions: ActionSupport::Continuous,
        baseline: Some("sac"),
        images: false,
    },
    Algorithm {
        name: "sac",
        summary: "SAC with automatic entropy tuning, XuanCe MuJoCo defaults",
        family: &sac::FAMILY,
        presets: &[],
        actions: ActionSupport::Continuous,
        baseline: None,
        images: false,
    },
    Algorithm {
        name: "hi-td3",
        summary: "HI-TD3: actor on the belief-blended action (paper appendix)",
        family: &td3::FAMILY,
        presets: &[("hi", Preset::Flag(true))],
        actions: ActionSupport::Continuous,
        baseline: Some("td3"),
        images: false,
    },
    Algorithm {
        name: "td3",
        summary: "TD3 (actor on Q_min as the paper writes it), XuanCe MuJoCo defaults",
        family: &td3::FAMILY,
        presets: &[],
        actions: ActionSupport::Continuous,
        baseline: None,
        images: false,
    },
    Algorithm {
        name: "ddpg",
        summary: "DDPG, XuanCe MuJoCo defaults",
        family: &ddpg::FAMILY,
        presets: &[],
        actions: ActionSupport::Continuous,
        baseline: None,
        images: false,
    },
];

impl Algorithm {
    /// True for an HI-RL algorithm (one with a baseline).
    #[must_use]
    pub fn is_hi(&self) -> bool {
        self.baseline.is_some()
    }

    /// The keys only this family's HI variant takes.
    #[must_use]
    pub fn hi_keys(&self) -> &'static [&'static str] {
        self.family.hi_keys()
    }

    fn presets(&self) -> Vec<(&'static str, toml::Value)> {
        self.presets.iter().map(|&(k, v)| (k, v.value())).collect()
    }

    /// Its presets on `env`: the algorithm's, then the task's
    /// ([`super::env_presets`]) replacing them key by key (HI keys only for
    /// the HI algorithm).
    fn presets_on(&self, env: &str) -> Vec<(&'static str, toml::Value)> {
        let mut p = self.presets();
        for (k, v, _) in self.env_presets(env) {
            p.retain(|(key, _)| *key != k);
            p.push((k, v));
        }
        p
    }

    /// The task presets of this algorithm on `env`, with their sources,
    /// that apply to it (for `hirl list`).
    #[must_use]
    pub fn env_presets(&self, env: &str) -> Vec<(&'static str, toml::Value, &'static str)> {
        let hidden = self.hidden();
        env_presets(self.name, env)
            .filter(|(k, _, _)| !hidden.contains(k))
            .map(|&(k, v, src)| (k, v.value(), src))
            .collect()
    }

    /// Keys this algorithm refuses: its family's flags (its name fixes
    /// them), and the HI keys unless it is the HI variant.
    fn hidden(&self) -> Vec<&'static str> {
        let mut h = self.family.flags().to_vec();
        if !self.is_hi() {
            h.extend_from_slice(self.family.hi_keys());
        }
        h
    }

    /// The keys it takes, with their defaults.
    #[must_use]
    pub fn defaults(&self) -> toml::Table {
        self.family.defaults(&self.presets(), &self.hidden())
    }

    /// Checks `overrides` against this algorithm and `env` without building
    /// networks.
    pub fn check(
        &self,
        env: &EnvSpec,
        overrides: &[(String, toml::Value)],
    ) -> Result<(), ConfigError> {
        if let Some(space) = self.actions.refuses(&env.action_space) {
            return Err(ConfigError::Incompatible {
                algo: self.name.into(),
                env: env.id.to_string(),
                space,
            });
        }
        self.family.check(
            self.name,
            &self.presets_on(&env.id),
            overrides,
            &self.hidden(),
            env,
        )
    }

    /// Every hyperparameter's value on `env` with `overrides` (checked as
    /// [`Algorithm::check`] does).
    pub fn resolved(
        &self,
        env: &EnvSpec,
        overrides: &[(String, toml::Value)],
    ) -> Result<toml::Table, ConfigError> {
        self.check(env, overrides)?;
        self.family.resolved_table(
            self.name,
            &self.presets_on(&env.id),
            overrides,
            &self.hidden(),
            env,
        )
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
        self.check(env, overrides)?;
        self.family.build(
            self.name,
            &self.presets_on(&env.id),
            overrides,
            &self.hidden(),
            env,
            total_steps,
            seed,
        )
    }
}

/// Every registered algorithm, in display order.
#[must_use]
pub fn algorithms() -> &'static [Algorithm] {
    ALGORITHMS
}

/// The algorithm named `name`.
pub fn algorithm(name: &str) -> Result<&'static Algorithm, ConfigError> {
    ALGORITHMS
        .iter()
        .find(|a| a.name == name)
        .ok_or_else(|| ConfigError::unknown("algorithm", name, ALGORITHMS.iter().map(|a| a.name)))
}

/// `(hi, baseline)` name pairs, in display order.
pub fn hi_pairs() -> impl Iterator<Item = (&'static str, &'static str)> {
    ALGORITHMS
        .iter()
        .filter_map(|a| a.baseline.map(|b| (a.name, b)))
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
