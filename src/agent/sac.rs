//! SAC with automatic entropy tuning, and the HI-RL option (HI-SAC).
//!
//! Paper eq. 11-14 and appendix algorithm HI-SAC; docs/method.md §3.7. Defaults are
//! XuanCe's MuJoCo SAC; the HI defaults are the authors' (K = 10,
//! `beta = min(0.5 + 0.5e-6 t, 1)`, `t` in gradient updates).
//!
//! HI-SAC keeps a Gaussian belief `(mu_k, var_k)` per concept and action
//! dimension over the actor's pre-tanh Gaussian, initialised `N(0, 1)`.
//! - Fusion (eq. 12-13): `mu_B = (1 - beta) mu_pi + beta mu_b`,
//!   `var_B = (1 - beta) var_pi + beta var_b`, sampled with the tanh squash
//!   and its log-probability correction. The critic target uses `B(.|s')`
//!   with the belief of `c(s')`; the actor and temperature losses use
//!   `B(.|s)` with the belief of `c(s)` (eq. 14).
//! - Belief update (eq. 11): after each gradient step, for every concept in
//!   the batch, the product of Gaussians with the actor's mean and variance
//!   averaged over the batch states of that concept.
//!
//! Eq. 11 as written makes `var_k -> 0` (proved in
//! `proofs-tests/gaussian_belief.rs`); `variance_fix` offers a precision
//! decay or a floor. Variances are variances: the authors' code passes the
//! standard deviation where eq. 11-12 have `sigma^2`; we do not. Acting uses
//! the un-fused actor (the pseudocode's `a_t ~ pi_theta(.|s_t)`) unless
//! `act_fused` is set.

use super::beta::BetaRamp;
use super::concepts::WarmupConcepts;
use super::continuous::{normal, uniform, ActionScale};
use super::family::{no_env_check, AnyAgent, Family};
use super::{
    ensure_finite, metric_set, off_policy_schedule, Actions, AgentError, AgentMetrics, Metrics,
    OffPolicyAgent, OffPolicySchedule, Policy,
};
use crate::belief::{GaussianBelief, VarianceFix};
use crate::buffer::Batch;
use crate::config::{
    check, check_count, check_positive, check_range, Checked, ConfigError, ParamGuard,
};
use crate::env::Space;
use crate::nn::ActivationName;
use crate::nn::{self, Adam, AdamConfig, NetSpec, SquashedGaussianActor, Tp, TwinQ, T1, T2};
use dfdx::prelude::*;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// SAC hyperparameters. Defaults: XuanCe's MuJoCo SAC.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct SacParams {
    /// Hidden sizes of the actor.
    pub net_arch: Vec<usize>,
    /// Hidden sizes of each critic.
    pub critic_arch: Vec<usize>,
    /// Hidden activation.
    pub activation: ActivationName,
    /// Parallel environments.
    pub n_envs: usize,
    /// Actor learning rate.
    pub learning_rate: f64,
    /// Critic learning rate.
    pub critic_learning_rate: f64,
    /// Adam epsilon.
    pub adam_eps: f64,
    /// Discount.
    pub gamma: f64,
    /// Polyak coefficient of the target critics.
    pub tau: f64,
    /// Replay capacity.
    pub buffer_size: usize,
    /// Minibatch size.
    pub batch_size: usize,
    /// Env steps of uniform random actions before learning starts.
    pub learning_starts: u64,
    /// Loop iterations between training phases.
    pub train_freq: u64,
    /// Gradient steps per training phase.
    pub gradient_steps: usize,
    /// Learn the temperature alpha towards `target_entropy`.
    pub auto_alpha: bool,
    /// Initial (or fixed) temperature.
    pub alpha: f64,
    /// Entropy target (0: the usual `-action_dim`).
    pub target_entropy: f64,
    /// HI-SAC (`hi-sac`): its keys exist on the HI variant only.
    #[serde(flatten, with = "crate::agent::hi_option")]
    pub hi: Option<HiSacParams>,
}

impl Default for SacParams {
    fn default() -> Self {
        Self {
            net_arch: vec![256, 256],
            critic_arch: vec![256, 256],
            activation: ActivationName::Relu,
            n_envs: 4,
            learning_rate: 1e-3,
            critic_learning_rate: 1e-3,
            adam_eps: 1e-5,
            gamma: 0.99,
            tau: 0.005,
            buffer_size: 1_000_000,
            batch_size: 256,
            learning_starts: 10_000,
            train_freq: 1,
            gradient_steps: 1,
            auto_alpha: true,
            alpha: 1.0,
            target_entropy: 0.0,
            hi: None,
        }
    }
}

/// HI-SAC's keys: the concepts, the beta ramp of the Gaussian fusion and
/// the variance fix of eq. 11.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HiSacParams {
    /// HI: number of concepts K.
    pub n_concepts: usize,
    /// HI: env steps before K-means is fitted.
    pub concept_warmup: u64,
    /// HI: beta at update 0, after `beta_steps` updates, and the updates of
    /// the linear ramp (authors: 1e6).
    #[serde(flatten)]
    pub beta: BetaRamp,
    /// HI: eq. 11 as written ("none"), "precision_decay" or "floor".
    pub variance_fix: VarianceFixName,
    /// HI: rho of the precision decay, or the floor of the variance.
    pub variance_fix_value: f64,
    /// HI: act with the fused distribution instead of the actor's.
    pub act_fused: bool,
}

impl Default for HiSacParams {
    fn default() -> Self {
        Self {
            n_concepts: 10,
            concept_warmup: 10_000,
            beta: BetaRamp {
                beta_start: 0.5,
                beta_end: 1.0,
                beta_steps: 1_000_000,
            },
            variance_fix: VarianceFixName::None,
            variance_fix_value: 0.99,
            act_fused: false,
        }
    }
}

/// How HI-SAC's Gaussian belief avoids eq. 11's variance collapse, by name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum VarianceFixName {
    /// eq. 11 as written (precision only grows).
    None,
    /// Precisions decay by `variance_fix_value` before each update.
    PrecisionDecay,
    /// Variances never fall below `variance_fix_value`.
    Floor,
}

impl HiSacParams {
    fn variance_fix(&self) -> Result<VarianceFix, ConfigError> {
        match self.variance_fix {
            VarianceFixName::None => Ok(VarianceFix::None),
            VarianceFixName::PrecisionDecay => {
                check(
                    self.variance_fix_value > 0.0 && self.variance_fix_value < 1.0,
                    "variance_fix_value",
                    self.variance_fix_value,
                    "(0, 1) for precision_decay",
                )?;
                Ok(VarianceFix::PrecisionDecay {
                    rho: self.variance_fix_value,
                })
            }
            VarianceFixName::Floor => {
                check_positive("variance_fix_value", self.variance_fix_value)?;
                Ok(VarianceFix::Floor {
                    min_var: self.variance_fix_value,
                })
            }
        }
    }
}

impl ParamGuard for SacParams {
    fn check_ref(&self) -> Result<(), ConfigError> {
        super::validate_net_arch("net_arch", &self.net_arch)?;
        super::validate_net_arch("critic_arch", &self.critic_arch)?;
        check_count("n_envs", self.n_envs)?;
        check_positive("learning_rate", self.learning_rate)?;
        check_positive("critic_learning_rate", self.critic_learning_rate)?;
        check_positive("adam_eps", self.adam_eps)?;
        check_range("gamma", self.gamma, 0.0, 1.0)?;
        check(self.tau > 0.0 && self.tau <= 1.0, "tau", self.tau, "(0, 1]")?;
        check_count("buffer_size", self.buffer_size)?;
        check_count("batch_size", self.batch_size)?;
        check(self.train_freq >= 1, "train_freq", self.train_freq, ">= 1")?;
        check_count("gradient_steps", self.gradient_steps)?;
        check_positive("alpha", self.alpha)?;
        check(
            self.target_entropy.is_finite(),
            "target_entropy",
            self.target_entropy,
            "finite",
        )?;
        if let Some(hi) = &self.hi {
            super::concepts::validate_concept_keys(hi.n_concepts, hi.concept_warmup)?;
            hi.variance_fix()?;
            hi.beta.check_ref()?;
        }
        Ok(())
    }
}

/// The SAC family in the registry: `sac`, `hi-sac`.
pub(super) const FAMILY: Family<SacParams> = Family {
    name: "sac",
    flags: &["hi"],
    hi: Some(|p| p.hi = Some(HiSacParams::default())),
    check_env: no_env_check,
    build: |p, env, _total_steps, seed| {
        let obs = env.observation_space.dim();
        Ok(AnyAgent::Off(Box::new(Sac::new(
            p,
            obs,
            &env.action_space,
            seed,
        )?)))
    },
};

/// The HI-SAC state: concepts and their Gaussian beliefs.
struct HiSac {
    concepts: WarmupConcepts,
    belief: GaussianBelief,
    labels: Vec<usize>,
}

impl HiSac {
    /// Belief mean and variance rows `(n, d)` for the states `obs` (`N(0, 1)` before the fit).
    fn rows(
        &mut self,
        obs: &[f32],
        n: usize,
        d: usize,
    ) -> Result<(Vec<f32>, Vec<f32>), AgentError> {
        let (mut mu, mut var) = (vec![0.0f32; n * d], vec![1.0f32; n * d]);
        if self.concepts.assign(obs, &mut self.labels)? {
            for (i, &k) in self.labels.iter().enumerate() {
                self.belief
                    .write_f32(k, &mut mu[i * d..(i + 1) * d], &mut var[i * d..(i + 1) * d]);
            }
        }
        Ok((mu, var))
    }
}

/// Eq. 12 on tapes: the fused mean and log-std from the actor's and the belief's moments.
pub fn fuse<T: Tp>(mean: T2<T>, log_std: T2<T>, mu_b: T2, var_b: T2, beta: f32) -> (T2<T>, T2<T>) {
    let var_pi = (log_std * 2.0).exp();
    let var_fused = var_pi * (1.0 - beta) + var_b * beta;
    let log_std_fused = var_fused.ln() * 0.5;
    let mean_fused = mean * (1.0 - beta) + mu_b * beta;
    (mean_fused, log_std_fused)
}

/// The critic target of HI-SAC (paper eq. 14, `eq:sac_updateparameter`):
/// `y = r + gamma (1 - terminated) (min(Q1', Q2')(s', a') - alpha log B(a'|s'))`,
/// with `a' ~ B(.|s')` and `log_b_next = log B(a'|s')` (plain SAC when B = pi).
pub fn soft_target(
    rewards: &[f32],
    terminated: &[f32],
    q1_next: &[f32],
    q2_next: &[f32],
    log_b_next: &[f32],
    gamma: f32,
    alpha: f32,
) -> Vec<f32> {
    (0..rewards.len())
        .map(|i| {
            rewards[i]
                + gamma
                    * (1.0 - terminated[i])
                    * (q1_next[i].min(q2_next[i]) - alpha * log_b_next[i])
        })
        .collect()
}

/// The per-sample actor objective of HI-SAC (paper eq. 14):
/// `alpha log B(a|s) - min(Q1, Q2)(s, a)` with `a ~ B(.|s)`; the loss is its mean.
pub fn actor_objective<T: Tp + Merge<T>>(log_b: T1<T>, q1: T1<T>, q2: T1<T>, alpha: f32) -> T1<T> {
    log_b * alpha - q1.minimum(q2)
}

/// Scalar Adam for the log-temperature, in f64.
///
/// Not [`nn::Adam`], which cannot reproduce these numbers: it keeps f32
/// parameters and moments (`log_alpha` and its moments are f64 here), takes
/// its gradients from a dfdx tape over a [`nn::HasParams`] network, flushes
/// subnormal moments to zero and computes
/// `x -= (lr / (1 - beta1^t)) m / (sqrt(v) (1 / sqrt(1 - beta2^t)) + adam_eps)`,
/// where this step computes
/// `x -= lr (m / (1 - beta1^t)) / (sqrt(v / (1 - beta2^t)) + 1e-8)`.
struct ScalarAdam {
    lr: f64,
    m: f64,
    v: f64,
    t: i32,
}

impl ScalarAdam {
    fn step(&mut self, x: &mut f64, grad: f64) {
        self.t += 1;
        self.m = 0.9 * self.m + 0.1 * grad;
        self.v = 0.999 * self.v + 0.001 * grad * grad;
        let m_hat = self.m / (1.0 - 0.9f64.powi(self.t));
        let v_hat = self.v / (1.0 - 0.999f64.powi(self.t));
        *x -= self.lr * m_hat / (v_hat.sqrt() + 1e-8);
    }
}

metric_set! {
    /// SAC's metrics, in CSV column order.
    enum SacMetric {
        CriticLoss => "critic_loss",
        ActorLoss => "actor_loss",
        Alpha => "alpha",
        Entropy => "entropy",
        QMean => "q_mean",
        Beta => "beta",
        BeliefVar => "belief_var",
    }
}

/// A SAC / HI-SAC agent.
pub struct Sac {
    p: SacParams,
    dev: Cpu,
    obs_dim: usize,
    scale: ActionScale,
    actor: SquashedGaussianActor,
    critic: TwinQ,
    critic_target: TwinQ,
    actor_opt: Adam,
    critic_opt: Adam,
    log_alpha: f64,
    alpha_opt: ScalarAdam,
    target_entropy: f64,
    rng: ChaCha8Rng,
    hi: Option<HiSac>,
    updates: u64,
    metrics: AgentMetrics<SacMetric>,
}

impl Sac {
    /// Builds the agent for a `Box` action space.
    pub fn new(
        p: Checked<SacParams>,
        obs_dim: usize,
        action_space: &Space,
        seed: u64,
    ) -> Result<Self, AgentError> {
        let p = p.into_inner();
        let scale = ActionScale::from_space(action_space)?;
        let d = scale.dim();
        let dev = Cpu::seed_from_u64(seed);
        let mut init = ChaCha8Rng::seed_from_u64(seed);
        let act = crate::nn::Activation::from(p.activation);
        let actor = SquashedGaussianActor::new(
            &dev,
            obs_dim,
            d,
            &NetSpec::new(p.net_arch.clone()).activation(act),
            &mut init,
        )?;
        let critic = TwinQ::new(
            &dev,
            obs_dim,
            d,
            &NetSpec::new(p.critic_arch.clone()).activation(act),
            &mut init,
        )?;
        let actor_opt = Adam::new(
            AdamConfig::new(p.learning_rate as f32)?.eps(p.adam_eps as f32),
            &actor,
        );
        let critic_opt = Adam::new(
            AdamConfig::new(p.critic_learning_rate as f32)?.eps(p.adam_eps as f32),
            &critic,
        );
        let hi = match &p.hi {
            Some(hp) => Some(HiSac {
                concepts: WarmupConcepts::new(
                    hp.n_concepts,
                    hp.concept_warmup,
                    obs_dim,
                    seed ^ super::KMEANS_STREAM,
                ),
                belief: GaussianBelief::new(hp.n_concepts, d, hp.variance_fix()?)?,
                labels: Vec::new(),
            }),
            None => None,
        };
        Ok(Self {
            target_entropy: if p.target_entropy == 0.0 {
                -(d as f64)
            } else {
                p.target_entropy
            },
            log_alpha: p.alpha.ln(),
            alpha_opt: ScalarAdam {
                lr: p.learning_rate,
                m: 0.0,
                v: 0.0,
                t: 0,
            },
            critic_target: nn::target_copy(&critic),
            dev,
            obs_dim,
            scale,
            actor,
            critic,
            actor_opt,
            critic_opt,
            rng: ChaCha8Rng::seed_from_u64(seed.wrapping_add(super::EXPLORATION_STREAM)),
            hi,
            updates: 0,
            metrics: AgentMetrics::new(),
            p,
        })
    }

    fn beta(&self) -> f32 {
        match (&self.hi, &self.p.hi) {
            (Some(_), Some(hp)) => hp.beta.value(self.updates) as f32,
            _ => 0.0,
        }
    }

    /// `(mean, log_std)` of the distribution used at `obs`: the actor's, or
    /// the fused B when HI is on and `fused` (eq. 12).
    fn dist<T: Tp>(
        &mut self,
        x: T2<T>,
        obs: &[f32],
        n: usize,
        fused: bool,
    ) -> Result<(T2<T>, T2<T>), AgentError> {
        let (mean, log_std) = self.actor.mean_log_std(x)?;
        let beta = self.beta();
        match self.hi.as_mut() {
            Some(hi) if fused => {
                let d = self.scale.dim();
                let (mu_b, var_b) = hi.rows(obs, n, d)?;
                let mu_b = self.dev.tensor_from_vec(mu_b, (n, d));
                let var_b = self.dev.tensor_from_vec(var_b, (n, d));
                Ok(fuse(mean, log_std, mu_b, var_b, beta))
            }
            _ => Ok((mean, log_std)),
        }
    }

    /// The critic target of a batch (eq. 14): `a' ~ B(.|s')` with the
    /// belief of `c(s')` (the actor's own distribution without HI), drawn
    /// with the agent's noise, and [`soft_target`] with `log B(a'|s')`.
    fn critic_target(&mut self, b: &Batch, alpha: f32) -> Result<Vec<f32>, AgentError> {
        let (n, d) = (b.len, self.scale.dim());
        let next_obs = nn::tensor2(&self.dev, &b.next_obs, n, self.obs_dim)?;
        let (mean_n, log_std_n) = self.dist(next_obs, &b.next_obs, n, true)?;
        let eps_n = self
            .dev
            .tensor_from_vec(normal(&mut self.rng, n * d), (n, d));
        let (a_next, logp_next) = nn::squashed_gaussian(mean_n, log_std_n, &eps_n)?;
        let (q1_t, q2_t) = self
            .critic_target
            .values(&b.next_obs, &a_next.as_vec(), n)?;
        let logp_next = logp_next.as_vec();
        Ok(soft_target(
            &b.rewards,
            &b.terminated,
            &q1_t,
            &q2_t,
            &logp_next,
            self.p.gamma as f32,
            alpha,
        ))
    }

    /// Eq. 11 after a gradient step: for each concept of the batch states
    /// `states` (`obs` as a tensor), the product of its Gaussian belief with
    /// the updated actor's mean and variance `exp(2 log_std)` averaged over
    /// those states. Sets `belief_var`; nothing without HI.
    fn hi_belief_update(&mut self, obs: T2, states: &[f32]) -> Result<(), AgentError> {
        let d = self.scale.dim();
        if let Some(hi) = self.hi.as_mut() {
            if hi.concepts.assign(states, &mut hi.labels)? {
                let (mean, log_std) = self.actor.mean_log_std(obs)?;
                let var: Vec<f32> = log_std.as_vec().iter().map(|&l| (2.0 * l).exp()).collect();
                hi.belief
                    .update_from_batch(&hi.labels, &mean.as_vec(), &var)?;
            }
            let k = hi.belief.n_concepts();
            let mean_var = (0..k)
                .map(|c| hi.belief.var(c).iter().sum::<f64>() / d as f64)
                .sum::<f64>()
                / k as f64;
            self.metrics.set(SacMetric::BeliefVar, mean_var);
        }
        Ok(())
    }
}

impl Policy for Sac {
    fn act(
        &mut self,
        obs: &[f32],
        n: usize,
        explore: bool,
        step: u64,
    ) -> Result<Actions, AgentError> {
        let d = self.scale.dim();
        let mut a = if explore && step < self.p.learning_starts {
            uniform(&mut self.rng, n * d)
        } else {
            let x = nn::tensor2(&self.dev, obs, n, self.obs_dim)?;
            let fused = self.p.hi.as_ref().is_some_and(|h| h.act_fused);
            let (mean, log_std) = self.dist(x, obs, n, fused)?;
            if explore {
                let eps = self
                    .dev
                    .tensor_from_vec(normal(&mut self.rng, n * d), (n, d));
                nn::squashed_gaussian(mean, log_std, &eps)?.0.as_vec()
            } else {
                mean.tanh().as_vec()
            }
        };
        self.scale.to_env(&mut a);
        Ok(Actions::Continuous(a))
    }

    fn metrics(&self) -> &Metrics {
        &self.metrics
    }
}

impl OffPolicyAgent for Sac {
    fn schedule(&self) -> OffPolicySchedule {
        off_policy_schedule!(self.p)
    }

    fn observe(&mut self, obs: &[f32], _actions: &Actions, _step: u64) -> Result<(), AgentError> {
        if let Some(hi) = self.hi.as_mut() {
            hi.concepts.observe(obs)?;
        }
        Ok(())
    }

    fn update(&mut self, b: &Batch, step: u64) -> Result<(), AgentError> {
        let (n, d) = (b.len, self.scale.dim());
        let alpha = self.log_alpha.exp() as f32;
        let beta = self.beta();
        self.metrics.set(SacMetric::Beta, f64::from(beta));
        let mut actions = b.actions.clone();
        self.scale.from_env(&mut actions);

        // ---- critic: y = r + gamma (1 - d) (min Q_target(s', a') - alpha log B(a'|s')), a' ~ B(.|s') ----
        let y = self.critic_target(b, alpha)?;
        let obs = nn::tensor2(&self.dev, &b.obs, n, self.obs_dim)?;
        let act_t = self.dev.tensor_from_vec(actions, (n, d));
        // mean((Q1 - y)^2) + mean((Q2 - y)^2).
        let critic_step = self.critic.regression(&obs, &act_t, &y, true)?;
        let q_mean = critic_step.q1.iter().map(|&x| f64::from(x)).sum::<f64>() / n as f64;
        let cl = ensure_finite(critic_step.loss, "SAC critic loss", step)?;
        let mut grads = critic_step.grads;
        self.critic_opt.step(&mut self.critic, &mut grads)?;

        // ---- actor: alpha log B(a|s) - min Q(s, a), a ~ B(.|s) (reparameterised) ----
        let (mean, log_std) = self.dist(obs.clone().leaky_trace(), &b.obs, n, true)?;
        let eps = self
            .dev
            .tensor_from_vec(normal(&mut self.rng, n * d), (n, d));
        let (a_pi, logp) = nn::squashed_gaussian(mean, log_std, &eps)?;
        let logp_values = logp.as_vec();
        let (q1_pi, q2_pi) = self.critic.forward_frozen(obs.clone().retaped(), a_pi)?;
        let actor_loss = actor_objective(logp, q1_pi, q2_pi, alpha).mean();
        let al = ensure_finite(actor_loss.array(), "SAC actor loss", step)?;
        let mut grads = actor_loss.backward();
        self.actor_opt.step(&mut self.actor, &mut grads)?;

        // ---- temperature: minimise -log_alpha (log B + target_entropy) ----
        let mean_logp = logp_values.iter().map(|&x| f64::from(x)).sum::<f64>() / n as f64;
        if self.p.auto_alpha {
            let grad = -(mean_logp + self.target_entropy);
            self.alpha_opt.step(&mut self.log_alpha, grad);
        }

        nn::polyak_update(&mut self.critic_target, &self.critic, self.p.tau as f32)?;
        self.updates += 1;

        // ---- HI: eq. 11 with the updated actor's batch moments, per concept ----
        self.hi_belief_update(obs, &b.obs)?;
        self.metrics.set(SacMetric::CriticLoss, f64::from(cl));
        self.metrics.set(SacMetric::ActorLoss, f64::from(al));
        self.metrics.set(SacMetric::Alpha, self.log_alpha.exp());
        self.metrics.set(SacMetric::Entropy, -mean_logp);
        self.metrics.set(SacMetric::QMean, q_mean);
        Ok(())
    }
}

impl crate::checkpoint::Persist for HiSac {
    fn persist(
        &mut self,
        ar: &mut crate::checkpoint::Archive,
    ) -> Result<(), crate::checkpoint::CheckpointError> {
        ar.section("concepts", &mut self.concepts)?;
        ar.section("belief", &mut self.belief)
    }
}

impl crate::checkpoint::Persist for ScalarAdam {
    fn persist(
        &mut self,
        ar: &mut crate::checkpoint::Archive,
    ) -> Result<(), crate::checkpoint::CheckpointError> {
        ar.val("m", &mut self.m)?;
        ar.val("v", &mut self.v)?;
        ar.val("t", &mut self.t)
    }
}

impl super::Learner for Sac {
    fn persist_networks(
        &mut self,
        ar: &mut crate::checkpoint::Archive,
    ) -> Result<(), crate::checkpoint::CheckpointError> {
        crate::nn::persist_params(ar, "actor", &mut self.actor)?;
        crate::nn::persist_params(ar, "critic", &mut self.critic)?;
        crate::nn::persist_params(ar, "critic_target", &mut self.critic_target)
    }

    fn networks(&mut self) -> Vec<(&'static str, &mut dyn crate::nn::Exportable)> {
        vec![
            ("actor", &mut self.actor),
            ("critic", &mut self.critic),
            ("critic_target", &mut self.critic_target),
        ]
    }

    fn persist_state(
        &mut self,
        ar: &mut crate::checkpoint::Archive,
    ) -> Result<(), crate::checkpoint::CheckpointError> {
        self.persist_networks(ar)?;
        ar.section("actor_opt", &mut self.actor_opt)?;
        ar.section("critic_opt", &mut self.critic_opt)?;
        ar.val("log_alpha", &mut self.log_alpha)?;
        ar.section("alpha_opt", &mut self.alpha_opt)?;
        ar.section("rng", &mut self.rng)?;
        ar.part("hi", &mut self.hi)?;
        ar.val("updates", &mut self.updates)?;
        ar.section("metrics", &mut self.metrics)
    }

    fn fit_concepts(&mut self, states: &[f32]) -> Result<(), AgentError> {
        match self.hi.as_mut() {
            Some(hi) => hi.concepts.fit_now(states),
            None => Err(AgentError::NoConcepts {
                agent: "SAC without HI",
            }),
        }
    }
}

#[cfg(test)]
mod hi_sac_tests;
