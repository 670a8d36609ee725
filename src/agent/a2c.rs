//! A2C (synchronous advantage actor-critic), discrete and continuous
//! actions.
//!
//! A baseline of the paper's Table 1. Defaults are XuanCe's A2C for
//! CartPole-v1 where the committed rows allow (`hirl list --algo a2c`
//! names each deviation): shared representation [256], heads [256], leaky
//! ReLU, 10 envs, horizon 128, one gradient step per rollout on the whole
//! batch (`n_epochs` passes of `n_minibatches` shuffled minibatches as
//! XuanCe's `n_epochs` and `n_minibatch` otherwise), lr 4e-4, GAE(0.95),
//! gamma 0.98, advantage/observation/reward normalisation.
//!
//! Loss: `-mean(log pi(a|s) A) + vf_coef mean((V - R)^2) - ent_coef mean(H[pi])`.

use super::actor_critic::{gaussian_keys, rollout_keys, AdvNormScope, MeanActivation, PgPolicy};
use super::family::{no_env_check, AnyAgent, Family};
use super::{
    ensure_finite, metric_set, Actions, AgentError, AgentMetrics, Metrics, Normalization,
    OnPolicyAgent, OnPolicySchedule, Policy, RolloutStep,
};
use crate::buffer::{RolloutBatch, RolloutBuffer};
use crate::config::{
    check, check_count, check_positive, check_range, Checked, ConfigError, ParamGuard,
};
use crate::env::Space;
use crate::nn::ActivationName;
use crate::nn::{self, Adam, AdamConfig};
use dfdx::prelude::*;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// A2C hyperparameters. Defaults: XuanCe's A2C for CartPole-v1.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct A2cParams {
    /// Hidden sizes of the shared representation.
    pub rep_arch: Vec<usize>,
    /// Hidden sizes of the actor head.
    pub net_arch: Vec<usize>,
    /// Hidden sizes of the critic head.
    pub critic_arch: Vec<usize>,
    /// Hidden activation.
    pub activation: ActivationName,
    /// Parallel environments.
    pub n_envs: usize,
    /// Steps per environment per rollout.
    pub n_steps: usize,
    /// Passes over each rollout (XuanCe's `n_epochs`).
    pub n_epochs: usize,
    /// Minibatches per pass, of `n_envs * n_steps / n_minibatches` shuffled
    /// rows each (XuanCe's `n_minibatch`, its integer division, the rest a
    /// last smaller one). With one epoch of one minibatch the update is one
    /// step on the whole rollout in stored order.
    pub n_minibatches: usize,
    /// Adam learning rate.
    pub learning_rate: f64,
    /// Adam epsilon.
    pub adam_eps: f64,
    /// Discount.
    pub gamma: f64,
    /// GAE lambda.
    pub gae_lambda: f64,
    /// Entropy bonus coefficient.
    pub ent_coef: f64,
    /// Value loss coefficient.
    pub vf_coef: f64,
    /// Gradient-norm clipping (0: none).
    pub max_grad_norm: f64,
    /// Normalise advantages (XuanCe's `use_advnorm`).
    pub normalize_advantage: bool,
    /// Mean and std of the normalisation over the whole rollout
    /// (`"rollout"`) or over each minibatch (`"minibatch"`, XuanCe's).
    pub adv_norm_scope: AdvNormScope,
    /// Running observation normalisation.
    pub normalize_obs: bool,
    /// Running return-based reward scaling.
    pub normalize_reward: bool,
    /// Clip of normalised observations and rewards.
    pub norm_clip: f64,
    /// Initial log-std of the Gaussian policy (continuous actions).
    pub init_log_std: f64,
    /// What the Gaussian mean goes through: `"identity"` (the actor's
    /// output, in the env's units) or `"tanh"` (XuanCe's
    /// `activation_action`: the Gaussian in `[-1, 1]` units, each sample
    /// mapped onto the action bounds for the env); continuous actions only.
    pub mean_activation: MeanActivation,
    /// Clip sampled actions to the bounds before the env gets them (SB3's
    /// convention); `false` passes them as sampled (XuanCe's). Continuous
    /// actions only.
    pub clip_actions: bool,
}

impl Default for A2cParams {
    fn default() -> Self {
        Self {
            rep_arch: vec![256],
            net_arch: vec![256],
            critic_arch: vec![256],
            activation: ActivationName::LeakyRelu,
            n_envs: 10,
            n_steps: 128,
            n_epochs: 1,
            n_minibatches: 1,
            learning_rate: 4e-4,
            adam_eps: 1e-5,
            gamma: 0.98,
            gae_lambda: 0.95,
            ent_coef: 0.01,
            vf_coef: 0.25,
            max_grad_norm: 0.5,
            normalize_advantage: true,
            adv_norm_scope: AdvNormScope::Rollout,
            normalize_obs: true,
            normalize_reward: true,
            norm_clip: 5.0,
            init_log_std: 0.0,
            mean_activation: MeanActivation::Identity,
            clip_actions: true,
        }
    }
}

impl ParamGuard for A2cParams {
    fn check_ref(&self) -> Result<(), ConfigError> {
        super::validate_layer_sizes("rep_arch", &self.rep_arch)?;
        super::validate_net_arch("net_arch", &self.net_arch)?;
        super::validate_net_arch("critic_arch", &self.critic_arch)?;
        check_count("n_envs", self.n_envs)?;
        check_count("n_steps", self.n_steps)?;
        check_count("n_epochs", self.n_epochs)?;
        check(
            (1..=self.n_envs * self.n_steps).contains(&self.n_minibatches),
            "n_minibatches",
            self.n_minibatches,
            "in 1..=n_envs * n_steps (a minibatch holds at least one row)",
        )?;
        check_positive("learning_rate", self.learning_rate)?;
        check_positive("adam_eps", self.adam_eps)?;
        check_range("gamma", self.gamma, 0.0, 1.0)?;
        check_range("gae_lambda", self.gae_lambda, 0.0, 1.0)?;
        check(self.ent_coef >= 0.0, "ent_coef", self.ent_coef, ">= 0")?;
        check(self.vf_coef >= 0.0, "vf_coef", self.vf_coef, ">= 0")?;
        check(
            self.max_grad_norm >= 0.0,
            "max_grad_norm",
            self.max_grad_norm,
            ">= 0 (0: no clipping)",
        )?;
        check_positive("norm_clip", self.norm_clip)
    }
}

/// The A2C family in the registry: `a2c`.
pub(super) const FAMILY: Family<A2cParams> = Family {
    name: "a2c",
    flags: &[],
    hi: None,
    check_env: no_env_check,
    build: |p, env, _total_steps, seed| {
        let obs = env.observation_space.dim();
        Ok(AnyAgent::On(Box::new(A2c::new(
            p,
            obs,
            &env.action_space,
            seed,
        )?)))
    },
};

metric_set! {
    /// A2C's metrics, in CSV column order.
    enum A2cMetric {
        PolicyLoss => "policy_loss",
        ValueLoss => "value_loss",
        Entropy => "entropy",
    }
}

/// An A2C agent.
pub struct A2c {
    p: A2cParams,
    policy: PgPolicy,
    opt: Adam,
    /// Shuffles the rows into minibatches (unused with one of one).
    shuffle_rng: ChaCha8Rng,
    batch: RolloutBatch,
    metrics: AgentMetrics<A2cMetric>,
}

impl A2c {
    /// Builds the agent.
    pub fn new(
        p: Checked<A2cParams>,
        obs_dim: usize,
        action_space: &Space,
        seed: u64,
    ) -> Result<Self, AgentError> {
        let p = p.into_inner();
        let act = crate::nn::Activation::from(p.activation);
        let policy = PgPolicy::new(
            obs_dim,
            None,
            action_space,
            [&p.rep_arch, &p.net_arch, &p.critic_arch],
            act,
            gaussian_keys!(p),
            seed,
        )?;
        let opt = Adam::new(
            AdamConfig::new(p.learning_rate as f32)?.eps(p.adam_eps as f32),
            &policy.net,
        );
        Ok(Self {
            p,
            policy,
            opt,
            shuffle_rng: ChaCha8Rng::seed_from_u64(seed.wrapping_add(super::SHUFFLE_STREAM)),
            batch: RolloutBatch::default(),
            metrics: AgentMetrics::new(),
        })
    }
}

impl Policy for A2c {
    fn act(
        &mut self,
        obs: &[f32],
        n: usize,
        explore: bool,
        _step: u64,
    ) -> Result<Actions, AgentError> {
        self.policy.act(obs, n, explore)
    }

    fn metrics(&self) -> &Metrics {
        &self.metrics
    }

    fn normalization(&self) -> Normalization {
        rollout_keys!(self.p).normalization()
    }
}

impl OnPolicyAgent for A2c {
    fn schedule(&self) -> OnPolicySchedule {
        rollout_keys!(self.p).schedule()
    }

    fn act_rollout(
        &mut self,
        obs: &[f32],
        n: usize,
        _step: u64,
    ) -> Result<RolloutStep, AgentError> {
        self.policy.act_rollout(obs, n)
    }

    fn values(&mut self, obs: &[f32], n: usize) -> Result<Vec<f32>, AgentError> {
        self.policy.values(obs, n)
    }

    fn update(&mut self, rollout: &RolloutBuffer, step: u64) -> Result<(), AgentError> {
        let rows = rollout.steps() * self.p.n_envs;
        let minibatches = if self.p.n_epochs == 1 && self.p.n_minibatches == 1 {
            // One step on the whole rollout, in stored order.
            vec![(0..rows).collect()]
        } else {
            let size = rows / self.p.n_minibatches;
            let mut all = Vec::new();
            for _ in 0..self.p.n_epochs {
                all.extend(rollout.minibatch_indices(size, &mut self.shuffle_rng)?);
            }
            all
        };
        let mut sums = [0.0f64; 3];
        for idx in &minibatches {
            rollout.fill_batch(idx, &mut self.batch)?;
            let b = &self.batch;
            let n = b.len;
            let adv = self.policy.dev.tensor_from_vec(b.advantages.clone(), (n,));
            let (logp, entropy, values) = self.policy.evaluate(b)?;
            let entropy = entropy.mean();
            let policy_loss = (logp * adv).mean().negate();
            let value_loss = nn::mse_to_target(values, &b.returns)?;
            let (pl, vl, ent) = (policy_loss.array(), value_loss.array(), entropy.array());
            let loss =
                policy_loss + value_loss * self.p.vf_coef as f32 - entropy * self.p.ent_coef as f32;
            ensure_finite(loss.array(), "A2C loss", step)?;
            let mut grads = loss.backward();
            if self.p.max_grad_norm > 0.0 {
                nn::clip_grad_norm(&self.policy.net, &mut grads, self.p.max_grad_norm as f32)?;
            }
            self.opt.step(&mut self.policy.net, &mut grads)?;
            for (sum, v) in sums.iter_mut().zip([pl, vl, ent]) {
                *sum += f64::from(v);
            }
        }
        // Means over the update's minibatches (one: its own values).
        let [pl, vl, ent] = sums.map(|s| s / minibatches.len() as f64);
        self.metrics.set(A2cMetric::PolicyLoss, pl);
        self.metrics.set(A2cMetric::ValueLoss, vl);
        self.metrics.set(A2cMetric::Entropy, ent);
        Ok(())
    }
}

impl super::Learner for A2c {
    fn persist_networks(
        &mut self,
        ar: &mut crate::checkpoint::Archive,
    ) -> Result<(), crate::checkpoint::CheckpointError> {
        crate::nn::persist_params(ar, "net", &mut self.policy.net)
    }

    fn networks(&mut self) -> Vec<(&'static str, &mut dyn crate::nn::Exportable)> {
        vec![("net", &mut self.policy.net)]
    }

    fn persist_state(
        &mut self,
        ar: &mut crate::checkpoint::Archive,
    ) -> Result<(), crate::checkpoint::CheckpointError> {
        ar.section("policy", &mut self.policy)?;
        ar.section("opt", &mut self.opt)?;
        ar.section("shuffle_rng", &mut self.shuffle_rng)?;
        ar.section("metrics", &mut self.metrics)
    }
}

#[cfg(test)]
mod minibatch_tests;
