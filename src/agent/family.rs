//! How an algorithm family plugs into the registry: its hyperparameter
//! struct `P` (serde defaults, [`Validate`]) and a [`Family`] value, written
//! in the agent's own file next to `P`, that says which keys the
//! algorithms' names fix, which keys only the HI variant takes, and how to
//! build the agent for an environment. [`FamilyOps`] erases `P` so that the
//! registry is one table.

use super::{AgentError, OffPolicyAgent, OnPolicyAgent};
use crate::config::{allowed_table, resolve, ConfigError, Validate};
use crate::env::EnvSpec;
use serde::de::DeserializeOwned;
use serde::Serialize;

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

/// One algorithm family (DQN, PPO, ...): what the registry needs of it.
pub struct Family<P> {
    /// Boolean keys whose value an algorithm's name fixes (`hi`, `double`,
    /// ...): refused by `--set`, set by the registry's presets.
    pub flags: &'static [&'static str],
    /// Keys only the HI variant takes (refused by the baseline).
    pub hi_keys: &'static [&'static str],
    /// Checks against the environment beyond `P`'s own ranges.
    pub check_env: fn(&P, &EnvSpec) -> Result<(), ConfigError>,
    /// Builds the agent: `(params, env, total env steps, seed)`.
    pub build: fn(P, &EnvSpec, u64, u64) -> Result<AnyAgent, AgentError>,
}

/// No checks beyond `P`'s own ([`Family::check_env`] of most families).
pub fn no_env_check<P>(_: &P, _: &EnvSpec) -> Result<(), ConfigError> {
    Ok(())
}

/// A [`Family`] with its hyperparameter type erased.
pub trait FamilyOps: Sync {
    /// See [`Family::flags`].
    fn flags(&self) -> &'static [&'static str];
    /// See [`Family::hi_keys`].
    fn hi_keys(&self) -> &'static [&'static str];
    /// The keys an algorithm takes, with their defaults.
    fn defaults(&self, presets: &[(&str, toml::Value)], hidden: &[&str]) -> toml::Table;
    /// Resolves and checks `overrides` (unknown key, type, range, env).
    fn check(
        &self,
        algo: &str,
        presets: &[(&str, toml::Value)],
        overrides: &[(String, toml::Value)],
        hidden: &[&str],
        env: &EnvSpec,
    ) -> Result<(), ConfigError>;
    /// Resolves and checks `overrides`; returns every hyperparameter's
    /// value (the run's identity in its checkpoints).
    fn resolved_table(
        &self,
        algo: &str,
        presets: &[(&str, toml::Value)],
        overrides: &[(String, toml::Value)],
        hidden: &[&str],
        env: &EnvSpec,
    ) -> Result<toml::Table, ConfigError>;
    /// Resolves, checks and builds.
    #[allow(clippy::too_many_arguments)]
    fn build(
        &self,
        algo: &str,
        presets: &[(&str, toml::Value)],
        overrides: &[(String, toml::Value)],
        hidden: &[&str],
        env: &EnvSpec,
        total_steps: u64,
        seed: u64,
    ) -> Result<AnyAgent, BuildError>;
}

/// Errors of building an agent: a configuration error (exit status 2) or an
/// agent that failed to build.
#[derive(Debug, thiserror::Error)]
pub enum BuildError {
    #[error(transparent)]
    Config(#[from] ConfigError),
    #[error(transparent)]
    Agent(#[from] AgentError),
}

impl<P> Family<P>
where
    P: Serialize + DeserializeOwned + Default + Validate,
{
    fn resolved(
        &self,
        algo: &str,
        presets: &[(&str, toml::Value)],
        overrides: &[(String, toml::Value)],
        hidden: &[&str],
        env: &EnvSpec,
    ) -> Result<P, ConfigError> {
        let p = resolve::<P>(algo, presets, overrides, hidden)?;
        (self.check_env)(&p, env)?;
        Ok(p)
    }
}

impl<P> FamilyOps for Family<P>
where
    P: Serialize + DeserializeOwned + Default + Validate,
{
    fn flags(&self) -> &'static [&'static str] {
        self.flags
    }

    fn hi_keys(&self) -> &'static [&'static str] {
        self.hi_keys
    }

    fn defaults(&self, presets: &[(&str, toml::Value)], hidden: &[&str]) -> toml::Table {
        allowed_table::<P>(presets, hidden)
    }

    fn check(
        &self,
        algo: &str,
        presets: &[(&str, toml::Value)],
        overrides: &[(String, toml::Value)],
        hidden: &[&str],
        env: &EnvSpec,
    ) -> Result<(), ConfigError> {
        self.resolved(algo, presets, overrides, hidden, env)
            .map(|_| ())
    }

    fn resolved_table(
        &self,
        algo: &str,
        presets: &[(&str, toml::Value)],
        overrides: &[(String, toml::Value)],
        hidden: &[&str],
        env: &EnvSpec,
    ) -> Result<toml::Table, ConfigError> {
        let p = self.resolved(algo, presets, overrides, hidden, env)?;
        toml::Table::try_from(&p).map_err(|e| ConfigError::Build {
            algo: algo.to_string(),
            message: format!("its hyperparameters as a table: {e}"),
        })
    }

    fn build(
        &self,
        algo: &str,
        presets: &[(&str, toml::Value)],
        overrides: &[(String, toml::Value)],
        hidden: &[&str],
        env: &EnvSpec,
        total_steps: u64,
        seed: u64,
    ) -> Result<AnyAgent, BuildError> {
        let p = self.resolved(algo, presets, overrides, hidden, env)?;
        Ok((self.build)(p, env, total_steps, seed)?)
    }
}
