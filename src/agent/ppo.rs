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

use super::actor_critic::{gaussian_keys, rollout_keys, AdvNormScope, MeanActivation, PgPolicy};
use super::beta::BetaRamp;
use super::family::{AnyAgent, Family};
use super::hi_discrete::{check_concept_features, concept_input, ConceptBelief, HiDiscreteParams};
use super::pixels::CnnParams;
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
#[serde(default)]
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
    /// Normalise advantages (XuanCe's `use_advnorm`).
    pub normalize_advantage: bool,
    /// Mean and std of the normalisation over the whole rollout
    /// (`"rollout"`) or over each minibatch (`"minibatch"`, XuanCe's).
    pub adv_norm_scope: AdvNormScope,
    /// Running observation normalisation.
    pub normalize_obs: bool,
    /// Running return-based reward scaling.
    pub normalize_reward: bool,
    /// Clip of normalised observations and rewards (XuanCe: 5).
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
    /// Pixels only: the CNN encoder, the `cnn_*` keys (XuanCe's
    /// `AC_CNN_Atari`: orthogonal gain sqrt 2, also on `rep_arch`).
    #[serde(flatten)]
    pub cnn: CnnParams,
    /// HI-PPO (`hi-ppo`): its keys exist on the HI variant only.
    #[serde(flatten, with = "crate::agent::hi_option")]
    pub hi: Option<HiPpoParams>,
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
            adv_norm_scope: AdvNormScope::Rollout,
            normalize_obs: true,
            normalize_reward: true,
            norm_clip: 5.0,
            init_log_std: 0.0,
            mean_activation: MeanActivation::Identity,
            clip_actions: true,
            cnn: CnnParams {
                filters: vec![32, 64, 64],
                kernels: vec![8, 4, 3],
                strides: vec![4, 2, 1],
                paddings: vec![2, 1, 1],
                pool: false,
                input_scale: 1.0 / 255.0,
                init_gain: std::f64::consts::SQRT_2,
            },
            hi: None,
        }
    }
}

/// HI-PPO's keys: the concepts and belief and the beta ramp. Defaults: the
/// authors' (K = 10, `beta = min(t / 49000, 0.05)`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HiPpoParams {
    /// HI: concepts and their belief; the warm-up defaults to one rollout.
    #[serde(flatten)]
    pub concepts: HiDiscreteParams,
    /// HI, pixels only: concepts on the network's representation (the
    /// encoder, then the fc trunk: AC_CNN_Atari's 512 features) instead of
    /// the raw frames (default false, the authors'; see
    /// [`CONCEPT_FEATURES_DOC`](super::hi_discrete::CONCEPT_FEATURES_DOC)).
    pub concept_features: bool,
    /// HI: beta at minibatch update 0, after `beta_steps` minibatch
    /// updates, and the length of the ramp (authors: 0.05 * 49000).
    #[serde(flatten)]
    pub beta: BetaRamp,
}

impl Default for HiPpoParams {
    fn default() -> Self {
        Self {
            concepts: HiDiscreteParams {
                n_concepts: 10,
                concept_warmup: 2_560,
                concept_standardise: true,
                concept_precision: crate::concept::FitPrecision::F64,
                pseudo_count: 0.0,
                forgetting: 1.0,
            },
            concept_features: false,
            beta: BetaRamp {
                beta_start: 0.0,
                beta_end: 0.05,
                beta_steps: 2_450,
            },
        }
    }
}

impl PpoParams {
    /// Whether the HI concepts read the network's representation.
    fn concept_features(&self) -> bool {
        self.hi.as_ref().is_some_and(|h| h.concept_features)
    }
}

impl ParamGuard for PpoParams {
    fn check_ref(&self) -> Result<(), ConfigError> {
        super::validate_layer_sizes("rep_arch", &self.rep_arch)?;
        super::validate_layer_sizes("net_arch", &self.net_arch)?;
        super::validate_layer_sizes("critic_arch", &self.critic_arch)?;
        self.cnn.spec(self.activation.into())?;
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
        if let Some(hi) = &self.hi {
            hi.concepts.check_ref()?;
            hi.beta.check_ref()?;
        }
        Ok(())
    }
}

/// What the environment adds to the checks: `concept_features` only on
/// images (where there is an encoder).
fn check_env(p: &PpoParams, obs_shape: &[usize]) -> Result<(), ConfigError> {
    check_concept_features(p.concept_features(), obs_shape.len() > 1)
}

/// The PPO family in the registry: `ppo`, `hi-ppo`.
pub(super) const FAMILY: Family<PpoParams> = Family {
    name: "ppo",
    flags: &["hi"],
    hi: Some(|p| p.hi = Some(HiPpoParams::default())),
    check_env: |p, env| check_env(p, &env.observation_shape),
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

metric_set! {
    /// PPO's metrics, in CSV column order.
    enum PpoMetric {
        PolicyLoss => "policy_loss",
        ValueLoss => "value_loss",
        Entropy => "entropy",
        ApproxKl => "approx_kl",
        ClipFraction => "clip_fraction",
        RatioMean => "ratio_mean",
        ClipFractionOld => "clip_fraction_old",
        Beta => "beta",
        LearningRate => "learning_rate",
    }
}

/// Sums over an update's minibatches of the metrics PPO reports as means.
#[derive(Debug, Default)]
struct MinibatchSums {
    policy_loss: f64,
    value_loss: f64,
    entropy: f64,
    approx_kl: f64,
    clip_fraction: f64,
    ratio_mean: f64,
    count: usize,
}

impl MinibatchSums {
    /// Sets each metric to its mean over the minibatches (0 without any).
    fn set_means(&self, metrics: &mut AgentMetrics<PpoMetric>) {
        let n = self.count.max(1) as f64;
        metrics.set(PpoMetric::PolicyLoss, self.policy_loss / n);
        metrics.set(PpoMetric::ValueLoss, self.value_loss / n);
        metrics.set(PpoMetric::Entropy, self.entropy / n);
        metrics.set(PpoMetric::ApproxKl, self.approx_kl / n);
        metrics.set(PpoMetric::ClipFraction, self.clip_fraction / n);
        metrics.set(PpoMetric::RatioMean, self.ratio_mean / n);
    }
}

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
    metrics: AgentMetrics<PpoMetric>,
}

impl Ppo {
    /// Builds the agent for observations of shape `obs_shape` (a vector, or
    /// an image read through the CNN encoder); `total_steps` is the run's
    /// env-step budget (for linear decay).
    pub fn new(
        p: Checked<PpoParams>,
        obs_shape: &[usize],
        action_space: &Space,
        total_steps: u64,
        seed: u64,
    ) -> Result<Self, AgentError> {
        check_env(&p, obs_shape)?;
        let p = p.into_inner();
        let act = crate::nn::Activation::from(p.activation);
        let obs_dim: usize = obs_shape.iter().product();
        let encoder = match super::pixels::image_shape(obs_shape)? {
            Some(image) => Some((image, p.cnn.spec(act)?)),
            None => None,
        };
        let policy = PgPolicy::new(
            obs_dim,
            encoder,
            action_space,
            [&p.rep_arch, &p.net_arch, &p.critic_arch],
            act,
            gaussian_keys!(p),
            seed,
        )?;
        let n_actions = match (policy.n_actions(), &p.hi) {
            (Some(n), _) => n,
            (None, None) => 0,
            (None, Some(_)) => {
                return Err(AgentError::UnsupportedActionSpace {
                    agent: "HI-PPO (defined for discrete actions, paper section 5.2)",
                    needed: "a Discrete",
                    got: action_space.to_string(),
                })
            }
        };
        let opt = Adam::new(
            AdamConfig::new(p.learning_rate as f32)?.eps(p.adam_eps as f32),
            &policy.net,
        );
        let hi = match &p.hi {
            Some(hp) => Some(ConceptBelief::new(
                hp.concepts,
                if hp.concept_features {
                    policy.net.representation_dim()
                } else {
                    obs_dim
                },
                n_actions,
                seed ^ super::KMEANS_STREAM,
            )?),
            None => None,
        };
        Ok(Self {
            total_steps,
            policy,
            opt,
            shuffle_rng: ChaCha8Rng::seed_from_u64(seed.wrapping_add(super::SHUFFLE_STREAM)),
            hi,
            minibatch_updates: 0,
            batch: RolloutBatch::default(),
            metrics: AgentMetrics::new(),
            p,
        })
    }
}

impl Ppo {
    /// HI-PPO's `beta_t` at the minibatch update count `t` (0 without HI).
    fn hi_beta(&self) -> f32 {
        match (&self.hi, &self.p.hi) {
            (Some(_), Some(hp)) => hp.beta.value(self.minibatch_updates) as f32,
            _ => 0.0,
        }
    }
}

/// Per row of a minibatch, on the tape: the ratio, the entropy of the
/// distribution the surrogate optimises, and `V(s)`.
type RatioEntropyValue<T> = (nn::T1<T>, nn::T1<T>, nn::T1<T>);

/// HI-PPO's ratio `B(a|s) / pi_old(a|s)`, the entropy of `B` and `V(s)` of a
/// minibatch (eq. 9-10), with `b(.|c(s))` of each row's concept.
fn hi_minibatch(
    hi: &mut ConceptBelief,
    policy: &PgPolicy,
    concept_features: bool,
    b: &RolloutBatch,
    beta: f32,
    old_log_probs: nn::T1,
) -> Result<RatioEntropyValue<OwnedTape<f32, Cpu>>, AgentError> {
    let n = b.len;
    let na = policy.n_actions().expect("HI-PPO is discrete");
    let obs = policy.obs_rows(&b.obs, n, OwnedTape::default())?;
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

    fn normalization(&self) -> Normalization {
        rollout_keys!(self.p).normalization()
    }
}

impl OnPolicyAgent for Ppo {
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

    fn observe(&mut self, obs: &[f32], actions: &Actions, _step: u64) -> Result<(), AgentError> {
        if let (Some(hi), Actions::Discrete(a)) = (self.hi.as_mut(), actions) {
            let n = obs.len() / self.policy.obs_dim;
            let input = concept_input(obs, self.p.concept_features(), |o| {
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
        self.metrics.set(PpoMetric::LearningRate, lr);
        let mut sums = MinibatchSums::default();
        for _ in 0..self.p.n_epochs {
            for idx in rollout.minibatch_indices(self.p.batch_size, &mut self.shuffle_rng)? {
                rollout.fill_batch(&idx, &mut self.batch)?;
                let b = &self.batch;
                let n = b.len;
                let dev = self.policy.dev.clone();
                let adv = dev.tensor_from_vec(b.advantages.clone(), (n,));
                let old_logp = dev.tensor_from_vec(b.log_probs.clone(), (n,));
                let beta = self.hi_beta();
                self.metrics.set(PpoMetric::Beta, f64::from(beta));

                // ---- ratio and entropy: PPO, or HI-PPO with the fused B ----
                let (ratio, entropy, values) = if beta > 0.0 {
                    let hi = self.hi.as_mut().expect("beta > 0 only with HI");
                    let features = self.p.concept_features();
                    hi_minibatch(hi, &self.policy, features, b, beta, old_logp)?
                } else {
                    let (logp, entropy, values) = self.policy.evaluate(b)?;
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
                if sums.count == 0 {
                    // The first minibatch is evaluated at theta = theta_old: PPO's ratio is 1
                    // there, HI-PPO's is (1 - beta) + beta b / pi_old (docs/method.md §3.6).
                    self.metrics.set(PpoMetric::ClipFractionOld, clipped);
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
                sums.policy_loss += f64::from(pl);
                sums.value_loss += f64::from(vl);
                sums.entropy += f64::from(ent);
                sums.approx_kl += approx_kl;
                sums.clip_fraction += clipped;
                sums.ratio_mean += ratio_mean;
                sums.count += 1;
            }
        }
        sums.set_means(&mut self.metrics);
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
        let input = concept_input(states, self.p.concept_features(), |o| {
            self.policy.representation(o, n)
        })?;
        match self.hi.as_mut() {
            Some(hi) => hi.fit_now(&input),
            None => Err(AgentError::NoConcepts {
                agent: "PPO without HI",
            }),
        }
    }
}

#[cfg(test)]
mod hi_surrogate_tests;
