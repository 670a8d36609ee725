//! PPO (clipped surrogate) for discrete and continuous actions, with the
//! HI-RL option (HI-PPO, discrete actions only).
//!
//! Paper eq. 8-10 and appendix algorithm HI-PPO; docs/method.md §3.6. Defaults are
//! XuanCe's PPO for CartPole-v1; the HI defaults are the authors' (K = 10,
//! `beta = min(t / 49000, 0.05)`, `t` in minibatch updates).
//!
//! HI-PPO fuses the policy with the concept belief,
//! `B(.|s) = (1 - beta) pi_theta(.|s) + beta b(.|c(s))`, and uses the ratio
//! `B(a|s) / pi_old(a|s)` in the clipped surrogate, where `pi_old` is the
//! un-mixed rollout policy; gradients flow through `pi_theta` only; the
//! entropy bonus is the entropy of `B`. At `theta = theta_old` the ratio is
//! `(1 - beta) + beta b(a|c(s)) / pi_old(a|s)`, not 1 (CRUCIAL and easy to
//! overlook: the clip is already active at the first epoch where `b` and
//! `pi_old` disagree). With `beta = 0` the HI path is skipped and the update
//! is PPO's, bit for bit.

use super::actor_critic::PgPolicy;
use super::family::{AnyAgent, Family};
use super::hi_discrete::{check_concept_features, concept_input, HI_KEYS};
use super::hi_discrete::{ConceptBelief, HiDiscreteParams};
use super::pixels::cnn_keys;
use super::{
    ensure_finite, Actions, AgentError, Metrics, OnPolicyAgent, OnPolicySchedule, Policy,
    RolloutStep,
};
use crate::buffer::{AdvNorm, RolloutBatch, RolloutBuffer};
use crate::config::{check, check_count, check_positive, check_range, ConfigError, Validate};
use crate::env::Space;
use crate::fusion::BetaSchedule;
use crate::nn::ActivationName;
use crate::nn::{self, Adam, AdamConfig};
use dfdx::prelude::*;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// HI-PPO's ratio `B(a|s) / pi_old(a|s)` and the entropy of `B` (paper
/// eq. 9-10), with `B = (1 - beta) softmax(logits) + beta b`; `belief` is
/// `b(.|c(s))` row-major `[n, A]`, a constant (gradients flow through the
/// logits only); `old_log_probs` are `log pi_old(a|s)` of the taken actions.
/// At `theta = theta_old` the ratio is `(1 - beta) + beta b(a|c(s)) / pi_old(a|s)`
/// (`proofs-tests/hi_ppo_surrogate.rs`).
pub fn hi_ratio<T: nn::Tp>(
    logits: nn::T2<T>,
    belief: &[f32],
    beta: f32,
    actions: &[usize],
    old_log_probs: nn::T1,
) -> Result<(nn::T1<T>, nn::T1<T>), AgentError> {
    let (n, na) = *logits.shape();
    let scaled: Vec<f32> = belief.iter().map(|x| x * beta).collect();
    let belief = nn::tensor2(logits.device(), &scaled, n, na)?;
    // B = (1 - beta) pi_theta + beta b; gradients flow through pi_theta only.
    let fused = nn::softmax(logits) * (1.0 - beta) + belief;
    let fused_log = (fused.with_empty_tape() + 1e-8).ln();
    let entropy = (fused.with_empty_tape() * fused_log)
        .sum::<(usize,), Axis<1>>()
        .negate();
    let b_a = nn::gather(fused, actions)?;
    Ok((b_a / old_log_probs.exp(), entropy))
}

/// PPO's clipped surrogate per sample (paper eq. 8 and 10):
/// `min(rho A, clip(rho, 1 - eps, 1 + eps) A)`; the loss is minus its mean.
pub fn clipped_surrogate<T: nn::Tp>(ratio: nn::T1<T>, advantages: nn::T1, clip: f32) -> nn::T1<T> {
    let surr1 = ratio.with_empty_tape() * advantages.clone();
    let surr2 = ratio.clamp(1.0 - clip, 1.0 + clip) * advantages;
    surr1.minimum(surr2)
}

/// PPO hyperparameters. Defaults: XuanCe's PPO for CartPole-v1.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PpoParams {
    /// Hidden sizes of the representation shared by actor and critic (XuanCe's
    /// `representation_hidden_size`; empty: none).
    pub rep_arch: Vec<usize>,
    /// Hidden sizes of the actor head.
    pub net_arch: Vec<usize>,
    /// Hidden sizes of the critic.
    pub critic_arch: Vec<usize>,
    /// Hidden activation: relu, tanh, leaky_relu, sigmoid.
    pub activation: ActivationName,
    /// Parallel environments.
    pub n_envs: usize,
    /// Steps per environment per rollout (XuanCe's horizon).
    pub n_steps: usize,
    /// Epochs over each rollout.
    pub n_epochs: usize,
    /// Minibatch size (XuanCe: n_envs * n_steps / 8 = 320).
    pub batch_size: usize,
    /// Adam learning rate.
    pub learning_rate: f64,
    /// Adam epsilon.
    pub adam_eps: f64,
    /// Anneal learning rate and clip range linearly to 0 over the run (rl-zoo style).
    pub linear_decay: bool,
    /// Discount.
    pub gamma: f64,
    /// GAE lambda.
    pub gae_lambda: f64,
    /// Clip range epsilon of the surrogate.
    pub clip_range: f64,
    /// Entropy bonus coefficient.
    pub ent_coef: f64,
    /// Value loss coefficient.
    pub vf_coef: f64,
    /// Gradient-norm clipping (0: none).
    pub max_grad_norm: f64,
    /// Normalise advantages over the rollout (XuanCe).
    pub normalize_advantage: bool,
    /// Running observation normalisation.
    pub normalize_obs: bool,
    /// Running return-based reward scaling.
    pub normalize_reward: bool,
    /// Clip of normalised observations and rewards (XuanCe: 5).
    pub norm_clip: f64,
    /// Initial log-std of the Gaussian policy (continuous actions).
    pub init_log_std: f64,
    /// Pixels only: filters of each conv layer of the encoder.
    pub cnn_filters: Vec<usize>,
    /// Pixels only: kernel side of each conv layer.
    pub cnn_kernels: Vec<usize>,
    /// Pixels only: stride of each conv layer.
    pub cnn_strides: Vec<usize>,
    /// Pixels only: zero padding of each conv layer (XuanCe: `(k - s) // 2`).
    pub cnn_paddings: Vec<usize>,
    /// Pixels only: adaptive max-pool of the last conv layer to 1 x 1.
    pub cnn_pool: bool,
    /// Pixels only: factor on the raw observation before the encoder.
    pub cnn_input_scale: f64,
    /// Pixels only: orthogonal gain of the conv layers and of the
    /// representation layers (`rep_arch`) on their features.
    pub cnn_init_gain: f64,
    /// HI-PPO (the HI keys below are only accepted by `hi-ppo`).
    pub hi: bool,
    /// HI: number of concepts K.
    pub n_concepts: usize,
    /// HI: env steps of own behaviour before K-means is fitted (default: one rollout).
    pub concept_warmup: u64,
    /// HI: K-means on standardised features (false: on the raw observation).
    pub concept_standardise: bool,
    /// HI, pixels only: concepts on the network's representation (the
    /// encoder, then the fc trunk: AC_CNN_Atari's 512 features) instead of
    /// the raw frames (default false, the authors'; see
    /// [`CONCEPT_FEATURES_DOC`](super::hi_discrete::CONCEPT_FEATURES_DOC)).
    pub concept_features: bool,
    /// HI: Dirichlet pseudo-count of the belief.
    pub pseudo_count: f64,
    /// HI: per-visit forgetting of the belief.
    pub forgetting: f64,
    /// HI: beta at minibatch update 0.
    pub beta_start: f64,
    /// HI: beta after `beta_steps` minibatch updates.
    pub beta_end: f64,
    /// HI: minibatch updates of the linear beta ramp (authors: 0.05 * 49000).
    pub beta_steps: u64,
}

impl Default for PpoParams {
    fn default() -> Self {
        Self {
            rep_arch: vec![128],
            net_arch: vec![128],
            critic_arch: vec![128],
            activation: ActivationName::LeakyRelu,
            n_envs: 10,
            n_steps: 256,
            n_epochs: 8,
            batch_size: 320,
            learning_rate: 4e-4,
            adam_eps: 1e-5,
            linear_decay: false,
            gamma: 0.98,
            gae_lambda: 0.95,
            clip_range: 0.2,
            ent_coef: 0.01,
            vf_coef: 0.25,
            max_grad_norm: 0.5,
            normalize_advantage: true,
            normalize_obs: true,
            normalize_reward: true,
            norm_clip: 5.0,
            init_log_std: 0.0,
            cnn_filters: vec![32, 64, 64],
            cnn_kernels: vec![8, 4, 3],
            cnn_strides: vec![4, 2, 1],
            cnn_paddings: vec![2, 1, 1],
            cnn_pool: false,
            cnn_input_scale: 1.0 / 255.0,
            cnn_init_gain: std::f64::consts::SQRT_2,
            hi: false,
            n_concepts: 10,
            concept_warmup: 2_560,
            concept_standardise: true,
            concept_features: false,
            pseudo_count: 0.0,
            forgetting: 1.0,
            beta_start: 0.0,
            beta_end: 0.05,
            beta_steps: 2_450,
        }
    }
}

impl PpoParams {
    /// The pixel encoder the `cnn_*` keys describe (checked here).
    fn cnn_spec(&self) -> Result<nn::CnnSpec, ConfigError> {
        cnn_keys!(self).spec(crate::nn::Activation::from(self.activation))
    }

    fn hi_params(&self) -> HiDiscreteParams {
        HiDiscreteParams {
            n_concepts: self.n_concepts,
            concept_warmup: self.concept_warmup,
            concept_standardise: self.concept_standardise,
            pseudo_count: self.pseudo_count,
            forgetting: self.forgetting,
        }
    }

    fn beta(&self) -> BetaSchedule {
        BetaSchedule::Linear {
            start: self.beta_start,
            end: self.beta_end,
            steps: self.beta_steps,
        }
    }
}

impl Validate for PpoParams {
    fn validate(&self) -> Result<(), ConfigError> {
        super::validate_layer_sizes("rep_arch", &self.rep_arch)?;
        super::validate_layer_sizes("net_arch", &self.net_arch)?;
        super::validate_layer_sizes("critic_arch", &self.critic_arch)?;
        self.cnn_spec()?;
        check_count("n_envs", self.n_envs)?;
        check_positive("norm_clip", self.norm_clip)?;
        check_count("n_steps", self.n_steps)?;
        check_count("n_epochs", self.n_epochs)?;
        check_count("batch_size", self.batch_size)?;
        check_positive("learning_rate", self.learning_rate)?;
        check_positive("adam_eps", self.adam_eps)?;
        check_range("gamma", self.gamma, 0.0, 1.0)?;
        check_range("gae_lambda", self.gae_lambda, 0.0, 1.0)?;
        check_positive("clip_range", self.clip_range)?;
        check(self.ent_coef >= 0.0, "ent_coef", self.ent_coef, ">= 0")?;
        check(self.vf_coef >= 0.0, "vf_coef", self.vf_coef, ">= 0")?;
        check(
            self.max_grad_norm >= 0.0,
            "max_grad_norm",
            self.max_grad_norm,
            ">= 0 (0: no clipping)",
        )?;
        if self.hi {
            self.hi_params().validate()?;
            super::validate_beta(&self.beta())?;
        }
        Ok(())
    }
}

/// The PPO family in the registry: `ppo`, `hi-ppo`.
pub(super) const FAMILY: Family<PpoParams> = Family {
    flags: &["hi"],
    hi_keys: HI_KEYS,
    check_env: |p, env| {
        let image = env.observation_shape.len() > 1;
        check_concept_features(p.hi && p.concept_features, image)
    },
    build: |p, env, total_steps, seed| {
        let agent = Ppo::new(
            p,
            &env.observation_shape,
            &env.action_space,
            total_steps,
            seed,
        )?;
        Ok(AnyAgent::On(Box::new(agent)))
    },
};

const METRICS: &[&str] = &[
    "policy_loss",
    "value_loss",
    "entropy",
    "approx_kl",
    "clip_fraction",
    "ratio_mean",
    "clip_fraction_old",
    "beta",
    "learning_rate",
];

/// A PPO / HI-PPO agent.
pub struct Ppo {
    p: PpoParams,
    total_steps: u64,
    policy: PgPolicy,
    opt: Adam,
    shuffle_rng: ChaCha8Rng,
    hi: Option<ConceptBelief>,
    minibatch_updates: u64,
    batch: RolloutBatch,
    metrics: Metrics,
}

impl Ppo {
    /// Builds the agent for observations of shape `obs_shape` (a vector, or
    /// an image read through the CNN encoder); `total_steps` is the run's
    /// env-step budget (for linear decay).
    pub fn new(
        p: PpoParams,
        obs_shape: &[usize],
        action_space: &Space,
        total_steps: u64,
        seed: u64,
    ) -> Result<Self, AgentError> {
        p.validate()?;
        let act = crate::nn::Activation::from(p.activation);
        let obs_dim: usize = obs_shape.iter().product();
        let encoder = match super::pixels::image_shape(obs_shape)? {
            Some(image) => Some((image, p.cnn_spec()?)),
            None => None,
        };
        let policy = PgPolicy::new(
            obs_dim,
            encoder,
            action_space,
            [&p.rep_arch, &p.net_arch, &p.critic_arch],
            act,
            p.init_log_std as f32,
            seed,
        )?;
        let n_actions = match (policy.n_actions(), p.hi) {
            (Some(n), _) => n,
            (None, false) => 0,
            (None, true) => {
                return Err(AgentError::Other(
                    "HI-PPO is defined for discrete actions (paper section 5.2)".into(),
                ))
            }
        };
        let opt = Adam::new(
            AdamConfig::new(p.learning_rate as f32)?.eps(p.adam_eps as f32),
            &policy.net,
        );
        check_concept_features(p.hi && p.concept_features, policy.net.encoder.is_some())?;
        let hi = if p.hi {
            Some(ConceptBelief::new(
                p.hi_params(),
                if p.concept_features {
                    policy.net.representation_dim()
                } else {
                    obs_dim
                },
                n_actions,
                seed ^ super::KMEANS_STREAM,
            )?)
        } else {
            None
        };
        Ok(Self {
            total_steps,
            policy,
            opt,
            shuffle_rng: ChaCha8Rng::seed_from_u64(seed.wrapping_add(super::SHUFFLE_STREAM)),
            hi,
            minibatch_updates: 0,
            batch: RolloutBatch::default(),
            metrics: Metrics::new(METRICS),
            p,
        })
    }
}

impl Ppo {
    /// HI-PPO's `beta_t` at the minibatch update count `t` (0 without HI).
    fn hi_beta(&self) -> f32 {
        self.hi
            .as_ref()
            .map_or(0.0, |_| self.p.beta().value(self.minibatch_updates) as f32)
    }
}

/// Per row of a minibatch, on the tape: the ratio, the entropy of the
/// distribution the surrogate optimises, and `V(s)`.
type RatioEntropyValue<T> = (nn::T1<T>, nn::T1<T>, nn::T1<T>);

/// HI-PPO's ratio `B(a|s) / pi_old(a|s)`, the entropy of `B` and `V(s)` of a
/// minibatch (eq. 9-10), with `b(.|c(s))` of each row's concept.
fn hi_minibatch<T: nn::Tp>(
    hi: &mut ConceptBelief,
    policy: &PgPolicy,
    concept_features: bool,
    obs: nn::T2<T>,
    b: &RolloutBatch,
    beta: f32,
    old_log_probs: nn::T1,
) -> Result<RatioEntropyValue<T>, AgentError> {
    let n = b.len;
    let na = policy.n_actions().expect("HI-PPO is discrete");
    let (logits, values) = policy.net.logits_and_value(obs)?;
    let mut belief = vec![0.0f32; n * na];
    let input = concept_input(&b.obs, concept_features, |o| policy.representation(o, n))?;
    hi.belief_batch(&input, &mut belief)?;
    let (ratio, entropy) = hi_ratio(logits, &belief, beta, &b.actions_discrete, old_log_probs)?;
    Ok((ratio, entropy, values))
}

impl Policy for Ppo {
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

    fn normalization(&self) -> super::Normalization {
        super::Normalization {
            obs: self.p.normalize_obs,
            reward: self.p.normalize_reward,
            clip: self.p.norm_clip,
            gamma: self.p.gamma,
        }
    }
}

impl OnPolicyAgent for Ppo {
    fn schedule(&self) -> OnPolicySchedule {
        OnPolicySchedule {
            n_envs: self.p.n_envs,
            n_steps: self.p.n_steps,
            gamma: self.p.gamma as f32,
            gae_lambda: self.p.gae_lambda as f32,
            adv_norm: if self.p.normalize_advantage {
                AdvNorm::Buffer
            } else {
                AdvNorm::None
            },
        }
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

    fn observe(&mut self, obs: &[f32], actions: &Actions, _step: u64) -> Result<(), AgentError> {
        if let (Some(hi), Actions::Discrete(a)) = (self.hi.as_mut(), actions) {
            let n = obs.len() / self.policy.obs_dim;
            let input = concept_input(obs, self.p.concept_features, |o| {
                self.policy.representation(o, n)
            })?;
            hi.observe(&input, a)?;
        }
        Ok(())
    }

    fn update(&mut self, rollout: &RolloutBuffer, step: u64) -> Result<(), AgentError> {
        let progress = if self.p.linear_decay {
            1.0 - (step as f64 / self.total_steps as f64).min(1.0)
        } else {
            1.0
        };
        let lr = self.p.learning_rate * progress;
        let clip = (self.p.clip_range * progress) as f32;
        self.opt.set_lr((lr as f32).max(1e-12))?;
        self.metrics.set("learning_rate", lr);
        let (mut sums, mut count) = ([0.0f64; 6], 0usize);
        for _ in 0..self.p.n_epochs {
            for idx in rollout.minibatch_indices(self.p.batch_size, &mut self.shuffle_rng)? {
                rollout.fill_batch(&idx, &mut self.batch)?;
                let b = &self.batch;
                let n = b.len;
                let dev = self.policy.dev.clone();
                let obs = self.policy.obs_tensor(&b.obs, n)?;
                let adv = dev.tensor_from_vec(b.advantages.clone(), (n,));
                let old_logp = dev.tensor_from_vec(b.log_probs.clone(), (n,));
                let beta = self.hi_beta();
                self.metrics.set("beta", f64::from(beta));

                // ---- ratio and entropy: PPO, or HI-PPO with the fused B ----
                let (ratio, entropy, values) = if beta > 0.0 {
                    let hi = self.hi.as_mut().expect("beta > 0 only with HI");
                    let features = self.p.concept_features;
                    hi_minibatch(
                        hi,
                        &self.policy,
                        features,
                        obs.leaky_trace(),
                        b,
                        beta,
                        old_logp,
                    )?
                } else {
                    let (logp, entropy, values) = self.policy.evaluate(obs.leaky_trace(), b)?;
                    ((logp - old_logp).exp(), entropy, values)
                };
                // Diagnostics from the ratio before the gradient step.
                let r = ratio.as_vec();
                let approx_kl = r
                    .iter()
                    .map(|&x| f64::from((x - 1.0) - x.max(1e-12).ln()))
                    .sum::<f64>()
                    / n as f64;
                let clipped =
                    r.iter().filter(|&&x| (x - 1.0).abs() > clip).count() as f64 / n as f64;
                let ratio_mean = r.iter().map(|&x| f64::from(x)).sum::<f64>() / n as f64;
                if count == 0 {
                    // The first minibatch is evaluated at theta = theta_old: PPO's ratio is 1
                    // there, HI-PPO's is (1 - beta) + beta b / pi_old (docs/method.md §3.6).
                    self.metrics.set("clip_fraction_old", clipped);
                }

                // ---- clipped surrogate + value loss - entropy bonus ----
                let policy_loss = clipped_surrogate(ratio, adv, clip).mean().negate();
                let value_loss = nn::mse_to_target(values, &b.returns)?;
                let entropy_mean = entropy.mean();
                let (pl, vl, ent) = (
                    policy_loss.array(),
                    value_loss.array(),
                    entropy_mean.array(),
                );
                let loss = policy_loss + value_loss * self.p.vf_coef as f32
                    - entropy_mean * self.p.ent_coef as f32;
                ensure_finite(loss.array(), "PPO loss", step)?;
                let mut grads = loss.backward();
                if self.p.max_grad_norm > 0.0 {
                    nn::clip_grad_norm(&self.policy.net, &mut grads, self.p.max_grad_norm as f32)?;
                }
                self.opt.step(&mut self.policy.net, &mut grads)?;
                self.minibatch_updates += 1;
                for (s, v) in sums.iter_mut().zip([
                    pl as f64, vl as f64, ent as f64, approx_kl, clipped, ratio_mean,
                ]) {
                    *s += v;
                }
                count += 1;
            }
        }
        for (name, s) in [
            "policy_loss",
            "value_loss",
            "entropy",
            "approx_kl",
            "clip_fraction",
            "ratio_mean",
        ]
        .iter()
        .zip(sums)
        {
            self.metrics.set(name, s / count.max(1) as f64);
        }
        Ok(())
    }
}

impl super::Learner for Ppo {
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
        ar.part("hi", &mut self.hi)?;
        ar.val("minibatch_updates", &mut self.minibatch_updates)?;
        ar.section("metrics", &mut self.metrics)
    }

    fn fit_concepts(&mut self, states: &[f32]) -> Result<(), AgentError> {
        let n = states.len() / self.policy.obs_dim;
        let input = concept_input(states, self.p.concept_features, |o| {
            self.policy.representation(o, n)
        })?;
        match self.hi.as_mut() {
            Some(hi) => hi.fit_now(&input),
            None => Err(AgentError::Other(
                "PPO without HI has no concepts to fit".into(),
            )),
        }
    }
}

#[cfg(test)]
mod hi_surrogate_tests;
