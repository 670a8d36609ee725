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
use crate::config::{ConfigError, Validate};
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

impl DdpgParams {
    /// The TD3 settings that make DDPG.
    pub fn to_td3(&self) -> Td3Params {
        Td3Params {
            net_arch: self.net_arch.clone(),
            critic_arch: self.critic_arch.clone(),
            activation: self.activation,
            n_envs: self.n_envs,
            learning_rate: self.learning_rate,
            critic_learning_rate: self.critic_learning_rate,
            adam_eps: self.adam_eps,
            gamma: self.gamma,
            tau: self.tau,
            buffer_size: self.buffer_size,
            batch_size: self.batch_size,
            learning_starts: self.learning_starts,
            exploration_noise_start: self.exploration_noise_start,
            exploration_noise_end: self.exploration_noise_end,
            exploration_noise_steps: self.exploration_noise_steps,
            policy_delay: 1,
            target_policy_noise: 0.0,
            twin_critic: false,
            actor_q: super::td3::ActorQ::Q1,
            hi: false,
            ..Td3Params::default()
        }
    }
}

impl Validate for DdpgParams {
    fn validate(&self) -> Result<(), ConfigError> {
        self.to_td3().validate()
    }
}

/// The DDPG family in the registry: `ddpg`.
pub(super) const FAMILY: Family<DdpgParams> = Family {
    flags: &[],
    hi_keys: &[],
    check_env: no_env_check,
    build: |p, env, total_steps, seed| {
        let obs = env.observation_space.dim();
        let agent = ddpg(&p, obs, &env.action_space, total_steps, seed)?;
        Ok(AnyAgent::Off(Box::new(agent)))
    },
};

/// Builds a DDPG agent.
pub fn ddpg(
    p: &DdpgParams,
    obs_dim: usize,
    action_space: &Space,
    total_steps: u64,
    seed: u64,
) -> Result<Td3, AgentError> {
    Td3::new(p.to_td3(), obs_dim, action_space, total_steps, seed)
}
