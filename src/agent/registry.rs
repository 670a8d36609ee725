//! The algorithms the CLI and experiments can name, with their
//! hyperparameter structs, presets and the keys each one refuses.

use super::a2c::{A2c, A2cParams};
use super::ddpg::{ddpg, DdpgParams};
use super::dqn::{Dqn, DqnParams};
use super::hi_discrete::HI_KEYS;
use super::ppo::{Ppo, PpoParams};
use super::sac::{Sac, SacParams, HI_SAC_KEYS};
use super::td3::{Td3, Td3Params, HI_TD3_KEYS};
use super::{AgentError, OffPolicyAgent, OnPolicyAgent};
use crate::config::{allowed_table, resolve, ConfigError};
use crate::env::{EnvSpec, Space};

/// An agent ready for its training loop.
pub enum AnyAgent {
    /// Driven by the off-policy loop.
    Off(Box<dyn OffPolicyAgent>),
    /// Driven by the on-policy loop.
    On(Box<dyn OnPolicyAgent>),
}

impl AnyAgent {
    /// The agent as a policy (acting, evaluation).
    pub fn policy_mut(&mut self) -> &mut dyn super::Policy {
        match self {
            AnyAgent::Off(a) => a.as_mut(),
            AnyAgent::On(a) => a.as_mut(),
        }
    }

    /// The agent as a learner (checkpoints, warm starts).
    pub fn learner_mut(&mut self) -> &mut dyn super::Learner {
        match self {
            AnyAgent::Off(a) => a.as_mut(),
            AnyAgent::On(a) => a.as_mut(),
        }
    }
}

/// What `hirl list` shows of an algorithm.
#[derive(Debug, Clone)]
pub struct AlgoInfo {
    /// CLI name.
    pub name: &'static str,
    /// One line.
    pub summary: &'static str,
    /// Action spaces it supports.
    pub actions: &'static str,
    /// Keys it takes, with their defaults.
    pub defaults: toml::Table,
}

struct Entry {
    name: &'static str,
    summary: &'static str,
    family: Family,
    presets: &'static [(&'static str, bool)],
}

#[derive(Clone, Copy)]
enum Family {
    Dqn,
    Ppo,
    A2c,
    Sac,
    Td3,
    Ddpg,
}

impl Family {
    /// (discrete, continuous) support.
    fn supports(self) -> (bool, bool) {
        match self {
            Family::Dqn => (true, false),
            Family::Ppo | Family::A2c => (true, true),
            Family::Sac | Family::Td3 | Family::Ddpg => (false, true),
        }
    }
}

const DQN_FLAGS: &[&str] = &["hi", "double", "dueling"];

const ENTRIES: &[Entry] = &[
    Entry {
        name: "dqn",
        summary: "DQN (Mnih et al. 2015), XuanCe defaults",
        family: Family::Dqn,
        presets: &[],
    },
    Entry {
        name: "ddqn",
        summary: "Double DQN",
        family: Family::Dqn,
        presets: &[("double", true)],
    },
    Entry {
        name: "dueling-dqn",
        summary: "Dueling DQN",
        family: Family::Dqn,
        presets: &[("dueling", true)],
    },
    Entry {
        name: "hi-dqn",
        summary: "HI-Q: DQN with the concept-belief fused target (paper eq. 4-7)",
        family: Family::Dqn,
        presets: &[("hi", true)],
    },
    Entry {
        name: "ppo",
        summary: "PPO-Clip, XuanCe defaults",
        family: Family::Ppo,
        presets: &[],
    },
    Entry {
        name: "hi-ppo",
        summary: "HI-PPO: PPO with the fused policy in the ratio (paper eq. 8-10)",
        family: Family::Ppo,
        presets: &[("hi", true)],
    },
    Entry {
        name: "a2c",
        summary: "A2C, XuanCe defaults",
        family: Family::A2c,
        presets: &[],
    },
    Entry {
        name: "sac",
        summary: "SAC with automatic entropy tuning, XuanCe MuJoCo defaults",
        family: Family::Sac,
        presets: &[],
    },
    Entry {
        name: "hi-sac",
        summary: "HI-SAC: fused Gaussian belief in actor and critic (paper eq. 11-14)",
        family: Family::Sac,
        presets: &[("hi", true)],
    },
    Entry {
        name: "td3",
        summary: "TD3 (actor on Q_min as the paper writes it), XuanCe MuJoCo defaults",
        family: Family::Td3,
        presets: &[],
    },
    Entry {
        name: "hi-td3",
        summary: "HI-TD3: actor on the belief-blended action (paper appendix)",
        family: Family::Td3,
        presets: &[("hi", true)],
    },
    Entry {
        name: "ddpg",
        summary: "DDPG, XuanCe MuJoCo defaults",
        family: Family::Ddpg,
        presets: &[],
    },
];

fn entry(algo: &str) -> Result<&'static Entry, ConfigError> {
    ENTRIES
        .iter()
        .find(|e| e.name == algo)
        .ok_or_else(|| ConfigError::Unknown {
            what: "algorithm",
            value: algo.to_string(),
            known: ENTRIES
                .iter()
                .map(|e| e.name)
                .collect::<Vec<_>>()
                .join(", "),
        })
}

fn presets(e: &Entry) -> Vec<(&'static str, toml::Value)> {
    e.presets
        .iter()
        .map(|&(k, v)| (k, toml::Value::Boolean(v)))
        .collect()
}

/// Keys an algorithm refuses: the flags its name fixes, and the HI keys for a baseline.
fn hidden(e: &Entry) -> Vec<&'static str> {
    let is_hi = e.presets.iter().any(|&(k, v)| k == "hi" && v);
    let mut h: Vec<&str> = match e.family {
        Family::Dqn => DQN_FLAGS.to_vec(),
        Family::Ppo | Family::Sac => vec!["hi"],
        Family::Td3 => vec!["hi", "twin_critic"],
        Family::A2c | Family::Ddpg => vec![],
    };
    if !is_hi {
        h.extend_from_slice(match e.family {
            Family::Sac => HI_SAC_KEYS,
            Family::Td3 => HI_TD3_KEYS,
            Family::Ddpg | Family::A2c => &[],
            _ => HI_KEYS,
        });
    }
    h
}

/// Every algorithm with its keys and defaults.
pub fn algorithms() -> Vec<AlgoInfo> {
    ENTRIES
        .iter()
        .map(|e| {
            let (p, h) = (presets(e), hidden(e));
            let defaults = match e.family {
                Family::Dqn => allowed_table::<DqnParams>(&p, &h),
                Family::Ppo => allowed_table::<PpoParams>(&p, &h),
                Family::A2c => allowed_table::<A2cParams>(&p, &h),
                Family::Sac => allowed_table::<SacParams>(&p, &h),
                Family::Td3 => allowed_table::<Td3Params>(&p, &h),
                Family::Ddpg => allowed_table::<DdpgParams>(&p, &h),
            };
            let actions = match e.family.supports() {
                (true, true) => "discrete and continuous",
                (true, false) => "discrete",
                _ => "continuous",
            };
            AlgoInfo {
                name: e.name,
                summary: e.summary,
                actions,
                defaults,
            }
        })
        .collect()
}

/// Errors of [`build`]: a configuration error (exit status 2) or an agent that failed to build.
#[derive(Debug, thiserror::Error)]
pub enum BuildError {
    #[error(transparent)]
    Config(#[from] ConfigError),
    #[error(transparent)]
    Agent(#[from] AgentError),
}

/// Checks an algorithm name and its overrides against an environment
/// without building networks (the CLI's up-front validation).
pub fn check(
    algo: &str,
    env: &EnvSpec,
    overrides: &[(String, toml::Value)],
) -> Result<(), ConfigError> {
    let e = entry(algo)?;
    let (p, h) = (presets(e), hidden(e));
    let (discrete, continuous) = e.family.supports();
    // HI-PPO's belief is over discrete actions (paper section 5.2).
    let hi_ppo = matches!(e.family, Family::Ppo) && e.presets.contains(&("hi", true));
    let space = match env.action_space {
        Space::Box { .. } if hi_ppo => Some("continuous"),
        Space::Discrete { .. } if !discrete => Some("discrete"),
        Space::Box { .. } if !continuous => Some("continuous"),
        _ => None,
    };
    if let Some(space) = space {
        return Err(ConfigError::Incompatible {
            algo: algo.into(),
            env: env.id.into(),
            space,
        });
    }
    match e.family {
        Family::Dqn => {
            let params = resolve::<DqnParams>(algo, &p, overrides, &h)?;
            check_top_k(
                params.hi.then_some(params.top_k),
                env.action_space.n().unwrap_or(0),
            )
        }
        Family::Ppo => resolve::<PpoParams>(algo, &p, overrides, &h).map(|_| ()),
        Family::A2c => resolve::<A2cParams>(algo, &p, overrides, &h).map(|_| ()),
        Family::Sac => resolve::<SacParams>(algo, &p, overrides, &h).map(|_| ()),
        Family::Td3 => resolve::<Td3Params>(algo, &p, overrides, &h).map(|_| ()),
        Family::Ddpg => resolve::<DdpgParams>(algo, &p, overrides, &h).map(|_| ()),
    }
}

/// Builds algorithm `algo` for `env` with `overrides`; `total_steps` is the
/// run budget (epsilon and learning-rate schedules), `seed` decides everything.
pub fn build(
    algo: &str,
    env: &EnvSpec,
    overrides: &[(String, toml::Value)],
    total_steps: u64,
    seed: u64,
) -> Result<AnyAgent, BuildError> {
    check(algo, env, overrides)?;
    let e = entry(algo)?;
    let (p, h) = (presets(e), hidden(e));
    let obs_dim = env.observation_space.dim();
    let n_actions = env.action_space.n().unwrap_or(0);
    Ok(match e.family {
        Family::Dqn => {
            let params = resolve::<DqnParams>(algo, &p, overrides, &h)?;
            AnyAgent::Off(Box::new(Dqn::new(
                params,
                obs_dim,
                n_actions,
                total_steps,
                seed,
            )?))
        }
        Family::Ppo => {
            let params = resolve::<PpoParams>(algo, &p, overrides, &h)?;
            AnyAgent::On(Box::new(Ppo::new(
                params,
                obs_dim,
                &env.action_space,
                total_steps,
                seed,
            )?))
        }
        Family::A2c => {
            let params = resolve::<A2cParams>(algo, &p, overrides, &h)?;
            AnyAgent::On(Box::new(A2c::new(
                params,
                obs_dim,
                &env.action_space,
                seed,
            )?))
        }
        Family::Sac => {
            let params = resolve::<SacParams>(algo, &p, overrides, &h)?;
            AnyAgent::Off(Box::new(Sac::new(
                params,
                obs_dim,
                &env.action_space,
                seed,
            )?))
        }
        Family::Td3 => {
            let params = resolve::<Td3Params>(algo, &p, overrides, &h)?;
            let agent = Td3::new(params, obs_dim, &env.action_space, total_steps, seed)?;
            AnyAgent::Off(Box::new(agent))
        }
        Family::Ddpg => {
            let params = resolve::<DdpgParams>(algo, &p, overrides, &h)?;
            let agent = ddpg(&params, obs_dim, &env.action_space, total_steps, seed)?;
            AnyAgent::Off(Box::new(agent))
        }
    })
}

fn check_top_k(top_k: Option<usize>, n_actions: usize) -> Result<(), ConfigError> {
    match top_k {
        Some(k) if k > n_actions => Err(ConfigError::OutOfRange {
            field: "top_k",
            value: k.to_string(),
            allowed: format!("1..={n_actions} (the number of actions)"),
        }),
        _ => Ok(()),
    }
}
