//! DDPG (Lillicrap et al. 2016), a baseline of the paper's Table 1.
//!
//! DDPG is TD3 without its three additions (twin critics, target-policy
//! smoothing, delayed actor updates), so this file holds DDPG's own
//! hyperparameters (XuanCe's MuJoCo DDPG: [400, 300], batch 100,
//! exploration noise 0.5 -> 0.1, learning starts 10k) and runs the update of
//! `td3.rs` with those additions switched off.

use super::family::{no_env_check, AnyAgent, Family};
use super::td3::{Td3, Td3Params};
use super::AgentError;
use crate::config::{Checked, ConfigError, ParamGuard};
use crate::env::Space;
use crate::nn::ActivationName;
use serde::{Deserialize, Serialize};

/// DDPG hyperparameters. Defaults: XuanCe's MuJoCo DDPG.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DdpgParams {
    /// Hidden sizes of the actor.
    pub net_arch: Vec<usize>,
    /// Hidden sizes of the critic.
    pub critic_arch: Vec<usize>,
    /// Hidden activation.
    pub activation: ActivationName,
    /// Parallel environments.
    pub n_envs: usize,
    /// Actor learning rate.
    pub learning_rate: f64,
    /// Critic learning rate.
    pub critic_learning_rate: f64,
    /// Adam's epsilon (actor and critic).
    pub adam_eps: f64,
    /// Discount.
    pub gamma: f64,
    /// Polyak coefficient of the targets.
    pub tau: f64,
    /// Replay capacity.
    pub buffer_size: usize,
    /// Minibatch size.
    pub batch_size: usize,
    /// Env steps of uniform random actions before learning starts.
    pub learning_starts: u64,
    /// Gaussian exploration noise std at the start.
    pub exploration_noise_start: f64,
    /// Gaussian exploration noise std at the end of its decay.
    pub exploration_noise_end: f64,
    /// Env steps over which the noise decays linearly from start to end
    /// (0: the whole run). XuanCe reaches `end_noise` after
    /// `running_steps / parallels` env steps.
    pub exploration_noise_steps: u64,
}

impl Default for DdpgParams {
    fn default() -> Self {
        Self {
            net_arch: vec![400, 300],
            critic_arch: vec![400, 300],
            activation: ActivationName::Relu,
            n_envs: 4,
            learning_rate: 1e-3,
            critic_learning_rate: 1e-3,
            adam_eps: 1e-5,
            gamma: 0.99,
            tau: 0.005,
            buffer_size: 200_000,
            batch_size: 100,
            learning_starts: 10_000,
            exploration_noise_start: 0.5,
            exploration_noise_end: 0.1,
            exploration_noise_steps: 0,
        }
    }
}

impl From<DdpgParams> for Td3Params {
    /// The TD3 settings that make DDPG: one critic, no target-policy
    /// smoothing, an actor step after every critic step.
    fn from(p: DdpgParams) -> Self {
        Td3Params {
            net_arch: p.net_arch,
            critic_arch: p.critic_arch,
            activation: p.activation,
            n_envs: p.n_envs,
            learning_rate: p.learning_rate,
            critic_learning_rate: p.critic_learning_rate,
            adam_eps: p.adam_eps,
            gamma: p.gamma,
            tau: p.tau,
            buffer_size: p.buffer_size,
            batch_size: p.batch_size,
            learning_starts: p.learning_starts,
            exploration_noise_start: p.exploration_noise_start,
            exploration_noise_end: p.exploration_noise_end,
            exploration_noise_steps: p.exploration_noise_steps,
            policy_delay: 1,
            target_policy_noise: 0.0,
            twin_critic: false,
            actor_q: super::td3::ActorQ::Q1,
            hi: None,
            ..Td3Params::default()
        }
    }
}

impl ParamGuard for DdpgParams {
    /// DDPG's parameters are checked as the TD3 settings they make.
    fn check_ref(&self) -> Result<(), ConfigError> {
        Td3Params::from(self.clone()).check_ref()
    }
}

/// The DDPG family in the registry: `ddpg`.
pub(super) const FAMILY: Family<DdpgParams> = Family {
    name: "ddpg",
    flags: &[],
    hi: None,
    check_env: no_env_check,
    build: |p, env, total_steps, seed| {
        let obs = env.observation_space.dim();
        let agent = ddpg(p, obs, &env.action_space, total_steps, seed)?;
        Ok(AnyAgent::Off(Box::new(agent)))
    },
};

/// Builds a DDPG agent: TD3's update with DDPG's settings.
pub fn ddpg(
    p: Checked<DdpgParams>,
    obs_dim: usize,
    action_space: &Space,
    total_steps: u64,
    seed: u64,
) -> Result<Td3, AgentError> {
    Td3::new(p, obs_dim, action_space, total_steps, seed)
}
