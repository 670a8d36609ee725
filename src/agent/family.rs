//! How an algorithm family plugs into the registry: its hyperparameter
//! struct `P` (serde defaults, [`ParamGuard`], the HI variant's keys in
//! `hi: Option<...>`) and a [`Family`] value, written in the agent's own
//! file next to `P`, that says which keys the algorithms' names fix, how to
//! turn the HI option on and how to build the agent for an environment.
//! [`FamilyOps`] erases `P` so that the registry is one table.
//!
//! Each resolution checks once: [`resolve`] gives the [`Checked`]
//! parameters, then either the family's environment check runs (checking
//! only) or the agent's constructor, which makes the same check on the
//! shapes it is given (building).

use super::{AgentError, OffPolicyAgent, OnPolicyAgent};
use crate::config::{resolve, to_table, Checked, ConfigError, ParamGuard};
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
    /// The family's name (`dqn`, `ppo`, ...), the first column of
    /// [`super::provenance`]'s table.
    pub name: &'static str,
    /// Boolean keys whose value an algorithm's name fixes (`hi`, `double`,
    /// ...): refused by `--set`, set by the registry.
    pub flags: &'static [&'static str],
    /// Turns the HI option of `P` on, at its defaults (`None`: the family
    /// has no HI variant).
    pub hi: Option<fn(&mut P)>,
    /// Checks against the environment beyond `P`'s own ranges (the check
    /// the agent's constructor makes on the shapes it is given).
    pub check_env: fn(&P, &EnvSpec) -> Result<(), ConfigError>,
    /// Builds the agent: `(params, env, total env steps, seed)`.
    pub build: fn(Checked<P>, &EnvSpec, u64, u64) -> Result<AnyAgent, AgentError>,
}

/// No checks beyond `P`'s own ([`Family::check_env`] of most families).
pub fn no_env_check<P>(_: &P, _: &EnvSpec) -> Result<(), ConfigError> {
    Ok(())
}

/// A [`Family`] with its hyperparameter type erased. `table` arguments are
/// an algorithm's keys with their defaults ([`FamilyOps::defaults`] with its
/// presets applied).
pub trait FamilyOps: Sync {
    /// See [`Family::name`].
    fn name(&self) -> &'static str;
    /// See [`Family::flags`].
    fn flags(&self) -> &'static [&'static str];
    /// Whether the family has an HI variant.
    fn has_hi(&self) -> bool;
    /// Every key of the baseline (`hi` false) or of the HI variant, flags
    /// included, with the family's defaults.
    fn defaults(&self, hi: bool) -> toml::Table;
    /// Resolves and checks `overrides` (unknown key, type, range, env).
    fn check(
        &self,
        algo: &str,
        table: toml::Table,
        overrides: &[(String, toml::Value)],
        env: &EnvSpec,
    ) -> Result<(), ConfigError>;
    /// Resolves and checks `overrides`; returns every hyperparameter's
    /// value as the run's identity in its checkpoints: one flat key=value
    /// table, where a baseline also records its family's HI keys at their
    /// defaults (and `hi = false`), so that identities stay comparable.
    fn record(
        &self,
        algo: &str,
        table: toml::Table,
        overrides: &[(String, toml::Value)],
        env: &EnvSpec,
    ) -> Result<toml::Table, ConfigError>;
    /// Resolves, checks and builds.
    fn build(
        &self,
        algo: &str,
        table: toml::Table,
        overrides: &[(String, toml::Value)],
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
    Agent(AgentError),
}

impl From<AgentError> for BuildError {
    /// A constructor's configuration error stays one.
    fn from(e: AgentError) -> Self {
        match e {
            AgentError::Config(c) => BuildError::Config(c),
            other => BuildError::Agent(other),
        }
    }
}

impl<P> Family<P>
where
    P: Serialize + DeserializeOwned + Default + ParamGuard,
{
    fn resolve(
        &self,
        algo: &str,
        table: toml::Table,
        overrides: &[(String, toml::Value)],
    ) -> Result<Checked<P>, ConfigError> {
        resolve::<P>(algo, table, overrides, self.flags)
    }
}

impl<P> FamilyOps for Family<P>
where
    P: Serialize + DeserializeOwned + Default + ParamGuard,
{
    fn name(&self) -> &'static str {
        self.name
    }

    fn flags(&self) -> &'static [&'static str] {
        self.flags
    }

    fn has_hi(&self) -> bool {
        self.hi.is_some()
    }

    fn defaults(&self, hi: bool) -> toml::Table {
        let mut p = P::default();
        if hi {
            let on = self.hi.expect("an HI algorithm's family has an HI option");
            on(&mut p);
        }
        to_table(&p)
    }

    fn check(
        &self,
        algo: &str,
        table: toml::Table,
        overrides: &[(String, toml::Value)],
        env: &EnvSpec,
    ) -> Result<(), ConfigError> {
        let p = self.resolve(algo, table, overrides)?;
        (self.check_env)(&p, env)
    }

    fn record(
        &self,
        algo: &str,
        table: toml::Table,
        overrides: &[(String, toml::Value)],
        env: &EnvSpec,
    ) -> Result<toml::Table, ConfigError> {
        let p = self.resolve(algo, table, overrides)?;
        (self.check_env)(&p, env)?;
        let mut record = to_table(&*p);
        if self.has_hi() {
            for (k, v) in self.defaults(true) {
                record.entry(k).or_insert(v);
            }
        }
        Ok(record)
    }

    fn build(
        &self,
        algo: &str,
        table: toml::Table,
        overrides: &[(String, toml::Value)],
        env: &EnvSpec,
        total_steps: u64,
        seed: u64,
    ) -> Result<AnyAgent, BuildError> {
        let p = self.resolve(algo, table, overrides)?;
        Ok((self.build)(p, env, total_steps, seed)?)
    }
}
