//! DQN with the Double, Dueling and HI-RL (HI-Q) options.
//!
//! Paper eq. 1 (DQN target), eq. 4-7 (HI-Q) and appendix algorithm HI-Q;
//! docs/method.md §3.5 and §3.10. Defaults are XuanCe's CartPole/Acrobot DQN
//! configuration; the HI defaults are the authors' (K = 10, top-2 softmax with
//! inverse temperature `min(0.1 + 1e-4 t, 10)`, `beta = min(t / 199000, 0.25)`,
//! `t` counted in learner updates).
//!
//! Targets, for a sampled transition `(s, a, r, s', terminated)`:
//! - DQN:    `y = r + gamma (1 - terminated) max_a' Q_target(s', a')`
//! - Double: `y = r + gamma (1 - terminated) Q_target(s', argmax_a' Q(s', a'))`
//! - HI:     `y = r + gamma (1 - terminated) sum_a' B(a'|s') Q_target(s', a')`,
//!   `B = (1 - beta_t) q_t(.|s') + beta_t b(.|c(s'))`, `q_t` the smoothing
//!   (top-k softmax) of `Q_target(s', .)` (of the online `Q(s', .)` when
//!   `double` is also on).
//!
//! Truncated transitions are stored as not terminated with their true final
//! observation, so they bootstrap.
//!
//! Pixels: when the environment's observation shape is an image (CarRacing's
//! `[96, 96, 3]`), the Q network reads it through a CNN encoder built from the
//! `cnn_*` keys (defaults: XuanCe's `configs/dqn/box2d/CarRacing-v3.yaml`),
//! the raw pixels scaled by `cnn_input_scale`; `net_arch` is then the head
//! on the encoder's features. The HI concepts see the raw observation, as
//! the authors' code does, or with `concept_features` the encoder's features.
//! For vector observations the `cnn_*` keys are unused.

use super::family::{AnyAgent, Family};
use super::hi_discrete::{check_concept_features, concept_input, ConceptBelief, HiDiscreteParams};
use super::pixels::cnn_keys;
use super::{
    ensure_finite, Actions, AgentError, Metrics, OffPolicyAgent, OffPolicySchedule, Policy,
};
use crate::buffer::Batch;
use crate::config::{check, check_count, check_positive, check_range, ConfigError, Validate};
use crate::fusion::{fuse_into, BetaSchedule, Smoothing};
use crate::nn::ActivationName;
use crate::nn::{self, Adam, AdamConfig, Cnn, CnnSpec, NetSpec};
use dfdx::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// DQN hyperparameters. Defaults: XuanCe's DQN for CartPole-v1 / Acrobot-v1.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DqnParams {
    /// Hidden layer sizes of the Q network.
    pub net_arch: Vec<usize>,
    /// Hidden activation: relu, tanh, leaky_relu, sigmoid.
    pub activation: ActivationName,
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
    /// Pixels only: orthogonal gain of the conv layers (XuanCe's
    /// `Basic_CNN`: `nn.init.orthogonal_`, gain 1).
    pub cnn_init_gain: f64,
    /// Parallel environments (one loop iteration steps each once).
    pub n_envs: usize,
    /// Adam learning rate.
    pub learning_rate: f64,
    /// Adam epsilon (XuanCe: 1e-5).
    pub adam_eps: f64,
    /// Discount.
    pub gamma: f64,
    /// Replay capacity (transitions).
    pub buffer_size: usize,
    /// Minibatch size.
    pub batch_size: usize,
    /// Epsilon at the start.
    pub exploration_initial_eps: f64,
    /// Epsilon after the decay.
    pub exploration_final_eps: f64,
    /// Fraction of the run's env steps over which epsilon decays linearly
    /// (XuanCe: 10k env steps, i.e. 0.05 of its 200k budget).
    pub exploration_fraction: f64,
    /// Hard target copy every this many gradient updates.
    pub target_update_interval: u64,
    /// Env steps before learning starts.
    pub learning_starts: u64,
    /// Loop iterations between training phases.
    pub train_freq: u64,
    /// Gradient steps per training phase.
    pub gradient_steps: usize,
    /// Gradient-norm clipping (0: none, XuanCe's default).
    pub max_grad_norm: f64,
    /// Double DQN target.
    pub double: bool,
    /// Dueling head.
    pub dueling: bool,
    /// HI-Q target (the HI keys below are only accepted by `hi-dqn`).
    pub hi: bool,
    /// HI: number of concepts K.
    pub n_concepts: usize,
    /// HI: env steps of own behaviour before K-means is fitted.
    pub concept_warmup: u64,
    /// HI: K-means on standardised features (false: on the raw
    /// observation, the authors' choice for pixels).
    pub concept_standardise: bool,
    /// HI, pixels only: concepts on the CNN encoder's features instead of
    /// the raw frame (default false, the authors' raw pixels; see
    /// [`CONCEPT_FEATURES_DOC`](super::hi_discrete::CONCEPT_FEATURES_DOC)).
    pub concept_features: bool,
    /// HI: Dirichlet pseudo-count of the belief.
    pub pseudo_count: f64,
    /// HI: per-visit forgetting of the belief (1: none).
    pub forgetting: f64,
    /// HI: smoothing of Q(s', .): greedy, softmax, top_k, clipped_max.
    pub smoothing: SmoothingName,
    /// HI: k of the top-k softmax.
    pub top_k: usize,
    /// HI: inverse temperature at update 0.
    pub inv_temp_start: f64,
    /// HI: inverse temperature increase per update.
    pub inv_temp_slope: f64,
    /// HI: inverse temperature cap.
    pub inv_temp_max: f64,
    /// HI: beta at update 0.
    pub beta_start: f64,
    /// HI: beta after `beta_steps` updates (the limit beta_star).
    pub beta_end: f64,
    /// HI: updates of the linear beta ramp (authors: 0.25 * 199000).
    pub beta_steps: u64,
}

impl Default for DqnParams {
    fn default() -> Self {
        Self {
            net_arch: vec![128, 128],
            activation: ActivationName::Relu,
            cnn_filters: vec![16, 16, 32],
            cnn_kernels: vec![8, 4, 3],
            cnn_strides: vec![4, 2, 1],
            cnn_paddings: vec![2, 1, 1],
            cnn_pool: true,
            cnn_input_scale: 1.0 / 255.0,
            cnn_init_gain: 1.0,
            n_envs: 10,
            learning_rate: 1e-3,
            adam_eps: 1e-5,
            gamma: 0.99,
            buffer_size: 100_000,
            batch_size: 256,
            exploration_initial_eps: 0.5,
            exploration_final_eps: 0.01,
            exploration_fraction: 0.05,
            target_update_interval: 50,
            learning_starts: 1_000,
            train_freq: 1,
            gradient_steps: 1,
            max_grad_norm: 0.0,
            double: false,
            dueling: false,
            hi: false,
            n_concepts: 10,
            concept_warmup: 1_000,
            concept_standardise: true,
            concept_features: false,
            pseudo_count: 0.0,
            forgetting: 1.0,
            smoothing: SmoothingName::TopK,
            top_k: 2,
            inv_temp_start: 0.1,
            inv_temp_slope: 1e-4,
            inv_temp_max: 10.0,
            beta_start: 0.0,
            beta_end: 0.25,
            beta_steps: 49_750,
        }
    }
}

/// The smoothing operator of HI-DQN's target, by name (paper eq. 6 and the
/// appendix table; `top_k` takes its k from `top_k`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SmoothingName {
    /// argmax (plain DQN's target).
    Greedy,
    /// softmax over all actions.
    Softmax,
    /// softmax over the `top_k` largest values (the authors' setting).
    TopK,
    /// 1 - tau on the argmax, tau / (A - 1) elsewhere.
    ClippedMax,
}

impl DqnParams {
    fn smoothing_op(&self) -> Result<Smoothing, ConfigError> {
        Ok(match self.smoothing {
            SmoothingName::Greedy => Smoothing::Greedy,
            SmoothingName::Softmax => Smoothing::Softmax,
            SmoothingName::TopK => Smoothing::TopKSoftmax { k: self.top_k },
            SmoothingName::ClippedMax => Smoothing::ClippedMax,
        })
    }

    /// The pixel encoder the `cnn_*` keys describe (checked here).
    fn cnn_spec(&self) -> Result<CnnSpec, ConfigError> {
        cnn_keys!(self).spec(crate::nn::Activation::from(self.activation))
    }

    fn beta(&self) -> BetaSchedule {
        BetaSchedule::Linear {
            start: self.beta_start,
            end: self.beta_end,
            steps: self.beta_steps,
        }
    }
}

impl Validate for DqnParams {
    fn validate(&self) -> Result<(), ConfigError> {
        super::validate_net_arch("net_arch", &self.net_arch)?;
        self.cnn_spec()?;
        check_count("n_envs", self.n_envs)?;
        check_positive("learning_rate", self.learning_rate)?;
        check_positive("adam_eps", self.adam_eps)?;
        check_range("gamma", self.gamma, 0.0, 1.0)?;
        check_count("buffer_size", self.buffer_size)?;
        check_count("batch_size", self.batch_size)?;
        check_range(
            "exploration_initial_eps",
            self.exploration_initial_eps,
            0.0,
            1.0,
        )?;
        check_range(
            "exploration_final_eps",
            self.exploration_final_eps,
            0.0,
            1.0,
        )?;
        check_range("exploration_fraction", self.exploration_fraction, 0.0, 1.0)?;
        check(
            self.target_update_interval >= 1,
            "target_update_interval",
            self.target_update_interval,
            ">= 1",
        )?;
        check(self.train_freq >= 1, "train_freq", self.train_freq, ">= 1")?;
        check_count("gradient_steps", self.gradient_steps)?;
        check(
            self.max_grad_norm >= 0.0,
            "max_grad_norm",
            self.max_grad_norm,
            ">= 0 (0: no clipping)",
        )?;
        if self.hi {
            self.hi_params().validate()?;
            self.smoothing_op()?;
            check(
                self.top_k >= 1,
                "top_k",
                self.top_k,
                ">= 1 and <= number of actions",
            )?;
            check_positive("inv_temp_start", self.inv_temp_start)?;
            check(
                self.inv_temp_slope >= 0.0,
                "inv_temp_slope",
                self.inv_temp_slope,
                ">= 0",
            )?;
            check(
                self.inv_temp_max >= self.inv_temp_start,
                "inv_temp_max",
                self.inv_temp_max,
                ">= inv_temp_start",
            )?;
            super::validate_beta(&self.beta())?;
        }
        Ok(())
    }
}

/// HI-DQN's keys: the shared concept and belief keys
/// ([`HI_KEYS`](super::hi_discrete::HI_KEYS)) and the smoothing of the target.
pub const HI_DQN_KEYS: &[&str] = &[
    "n_concepts",
    "concept_warmup",
    "concept_standardise",
    "concept_features",
    "pseudo_count",
    "forgetting",
    "beta_start",
    "beta_end",
    "beta_steps",
    "top_k",
    "inv_temp_start",
    "inv_temp_slope",
    "inv_temp_max",
    "smoothing",
];

/// The DQN family in the registry: `dqn`, `ddqn`, `dueling-dqn`, `hi-dqn`
/// (and any combination of the three flags).
pub(super) const FAMILY: Family<DqnParams> = Family {
    flags: &["hi", "double", "dueling"],
    hi_keys: HI_DQN_KEYS,
    check_env: |p, env| {
        let n = env.action_space.n().unwrap_or(0);
        check(
            !p.hi || p.top_k <= n,
            "top_k",
            p.top_k,
            &format!("1..={n} (the number of actions)"),
        )?;
        let image = env.observation_shape.len() > 1;
        check_concept_features(p.hi && p.concept_features, image)
    },
    build: |p, env, total_steps, seed| {
        let n = env.action_space.n().unwrap_or(0);
        Ok(AnyAgent::Off(Box::new(Dqn::new(
            p,
            &env.observation_shape,
            n,
            total_steps,
            seed,
        )?)))
    },
};

impl DqnParams {
    fn hi_params(&self) -> HiDiscreteParams {
        HiDiscreteParams {
            n_concepts: self.n_concepts,
            concept_warmup: self.concept_warmup,
            concept_standardise: self.concept_standardise,
            pseudo_count: self.pseudo_count,
            forgetting: self.forgetting,
        }
    }
}

const METRICS: &[&str] = &["loss", "q_mean", "epsilon", "beta", "inv_temp", "updates"];

/// A DQN-family agent.
pub struct Dqn {
    p: DqnParams,
    total_steps: u64,
    n_actions: usize,
    obs_dim: usize,
    dev: Cpu,
    q: QNet,
    q_target: QNet,
    opt: Adam,
    rng: ChaCha8Rng,
    hi: Option<ConceptBelief>,
    smoothing: Smoothing,
    updates: u64,
    metrics: Metrics,
}

impl Dqn {
    /// Builds the agent for observations of shape `obs_shape` (a vector, or
    /// an image read through the CNN encoder) and `n_actions` actions;
    /// `total_steps` sets the epsilon decay; `seed` decides init and
    /// exploration.
    pub fn new(
        p: DqnParams,
        obs_shape: &[usize],
        n_actions: usize,
        total_steps: u64,
        seed: u64,
    ) -> Result<Self, AgentError> {
        p.validate()?;
        let obs_dim: usize = obs_shape.iter().product();
        let image = super::pixels::image_shape(obs_shape)?;
        let dev = Cpu::seed_from_u64(seed);
        let mut init_rng = ChaCha8Rng::seed_from_u64(seed);
        let spec =
            NetSpec::new(p.net_arch.clone()).activation(crate::nn::Activation::from(p.activation));
        let encoder = match image {
            Some(shape) => Some(Cnn::new(&dev, shape, &p.cnn_spec()?, &mut init_rng)?),
            None => None,
        };
        check_concept_features(p.hi && p.concept_features, encoder.is_some())?;
        let head_in = encoder.as_ref().map_or(obs_dim, Cnn::out_dim);
        let q = QNet::new(
            &dev,
            encoder,
            head_in,
            n_actions,
            &spec,
            p.dueling,
            &mut init_rng,
        )?;
        let opt = Adam::new(
            AdamConfig::new(p.learning_rate as f32)?.eps(p.adam_eps as f32),
            &q,
        );
        let hi = if p.hi {
            Some(ConceptBelief::new(
                p.hi_params(),
                if p.concept_features { head_in } else { obs_dim },
                n_actions,
                seed ^ super::KMEANS_STREAM,
            )?)
        } else {
            None
        };
        let smoothing = if p.hi {
            p.smoothing_op()?
        } else {
            Smoothing::Greedy
        };
        smoothing.validate(n_actions)?;
        Ok(Self {
            total_steps,
            n_actions,
            obs_dim,
            q_target: nn::target_copy(&q),
            q,
            opt,
            rng: ChaCha8Rng::seed_from_u64(seed.wrapping_add(super::EXPLORATION_STREAM)),
            hi,
            smoothing,
            updates: 0,
            metrics: Metrics::new(METRICS),
            dev,
            p,
        })
    }

    /// Epsilon at env step `step`: linear from initial to final over
    /// `exploration_fraction * total_steps` steps.
    fn epsilon(&self, step: u64) -> f64 {
        let horizon = self.p.exploration_fraction * self.total_steps as f64;
        let frac = if horizon > 0.0 {
            (step as f64 / horizon).min(1.0)
        } else {
            1.0
        };
        self.p.exploration_initial_eps
            + frac * (self.p.exploration_final_eps - self.p.exploration_initial_eps)
    }

    /// The TD target of each transition of `batch`:
    /// `y = r + gamma (1 - terminated) V(s')`, with `V(s')` DQN's max, Double
    /// DQN's `Q_target(s', argmax Q)` or HI-Q's expectation under `B`
    /// ([`Self::hi_next_value`]).
    fn td_target(&mut self, batch: &Batch) -> Result<Vec<f32>, AgentError> {
        let (n, na) = (batch.len, self.n_actions);
        let gamma = self.p.gamma as f32;
        let q_next_target = self.q_target.values(&self.dev, &batch.next_obs, n)?;
        let next_value = if self.hi.is_some() {
            self.hi_next_value(batch, &q_next_target)?
        } else if self.p.double {
            let q_next_online = self.q.values(&self.dev, &batch.next_obs, n)?;
            let a_star = nn::argmax_rows(&q_next_online, na)?;
            (0..n).map(|i| q_next_target[i * na + a_star[i]]).collect()
        } else {
            q_next_target
                .chunks_exact(na)
                .map(|row| row.iter().cloned().fold(f32::NEG_INFINITY, f32::max))
                .collect()
        };
        // Terminated transitions do not bootstrap; truncated ones were stored with terminated = 0.
        Ok((0..n)
            .map(|i| batch.rewards[i] + gamma * (1.0 - batch.terminated[i]) * next_value[i])
            .collect())
    }

    /// HI-Q's bootstrap value (eq. 4-7) of each `s'` of `batch`:
    /// `sum_a B(a|s') Q_target(s', a)` with
    /// `B = (1 - beta_t) q_t(.|s') + beta_t b(.|c(s'))`, `q_t` the smoothing
    /// of `Q_target(s', .)` (of the online `Q(s', .)` under `double`) at
    /// temperature `1 / inv_temp_t`, and `beta_t`, `inv_temp_t` at the update count.
    fn hi_next_value(
        &mut self,
        batch: &Batch,
        q_next_target: &[f32],
    ) -> Result<Vec<f32>, AgentError> {
        let (n, na) = (batch.len, self.n_actions);
        let hi = self.hi.as_mut().expect("hi_next_value needs HI");
        let t = self.updates;
        let inv_temp =
            (self.p.inv_temp_start + self.p.inv_temp_slope * t as f64).min(self.p.inv_temp_max);
        let beta = self.p.beta().value(t) as f32;
        self.metrics.set("inv_temp", inv_temp);
        self.metrics.set("beta", f64::from(beta));
        let mut belief = vec![0.0f32; n * na];
        let input = concept_input(&batch.next_obs, self.p.concept_features, |o| {
            self.q.features(o, n)
        })?;
        hi.belief_batch(&input, &mut belief)?;
        let q_online;
        let q_smooth: &[f32] = if self.p.double {
            q_online = self.q.values(&self.dev, &batch.next_obs, n)?;
            &q_online
        } else {
            q_next_target
        };
        let (mut z, mut fused) = (vec![0.0f32; na], vec![0.0f32; na]);
        let mut next_value = vec![0.0f32; n];
        for (i, v) in next_value.iter_mut().enumerate() {
            let rows = i * na..(i + 1) * na;
            self.smoothing
                .apply(&q_smooth[rows.clone()], (1.0 / inv_temp) as f32, &mut z)?;
            fuse_into(&z, &belief[rows.clone()], beta, &mut fused)?;
            *v = crate::fusion::expectation(&fused, &q_next_target[rows]);
        }
        Ok(next_value)
    }
}

impl Policy for Dqn {
    fn act(
        &mut self,
        obs: &[f32],
        n: usize,
        explore: bool,
        step: u64,
    ) -> Result<Actions, AgentError> {
        // XuanCe: one draw per iteration decides whether every env acts randomly.
        if explore {
            let eps = self.epsilon(step);
            self.metrics.set("epsilon", eps);
            if self.rng.gen::<f64>() < eps {
                return Ok(Actions::Discrete(
                    (0..n)
                        .map(|_| self.rng.gen_range(0..self.n_actions))
                        .collect(),
                ));
            }
        }
        let q = self.q.values(&self.dev, obs, n)?;
        Ok(Actions::Discrete(nn::argmax_rows(&q, self.n_actions)?))
    }

    fn metrics(&self) -> &Metrics {
        &self.metrics
    }
}

impl OffPolicyAgent for Dqn {
    fn schedule(&self) -> OffPolicySchedule {
        OffPolicySchedule {
            n_envs: self.p.n_envs,
            buffer_size: self.p.buffer_size,
            batch_size: self.p.batch_size,
            learning_starts: self.p.learning_starts,
            train_freq: self.p.train_freq,
            gradient_steps: self.p.gradient_steps,
        }
    }

    fn observe(&mut self, obs: &[f32], actions: &Actions, _step: u64) -> Result<(), AgentError> {
        // HI: counts N(c(s), a) on every env step (eq. 3).
        if let (Some(hi), Actions::Discrete(a)) = (self.hi.as_mut(), actions) {
            let n = obs.len() / self.obs_dim;
            let input = concept_input(obs, self.p.concept_features, |o| self.q.features(o, n))?;
            hi.observe(&input, a)?;
        }
        Ok(())
    }

    fn update(&mut self, batch: &Batch, step: u64) -> Result<(), AgentError> {
        let n = batch.len;
        let target = self.td_target(batch)?;

        // ---- TD regression on Q(s, a) ----
        let obs = nn::tensor2(&self.dev, &batch.obs, n, self.obs_dim)?;
        let q_all = self.q.forward(obs.leaky_trace())?;
        let q_sa = nn::gather(q_all, &batch.actions_discrete)?;
        let q_mean = q_sa.as_vec().iter().map(|&x| f64::from(x)).sum::<f64>() / n as f64;
        let loss = nn::mse_to_target(q_sa, &target)?;
        let loss_value = ensure_finite(loss.array(), "DQN loss", step)?;
        let mut grads = loss.backward();
        if self.p.max_grad_norm > 0.0 {
            nn::clip_grad_norm(&self.q, &mut grads, self.p.max_grad_norm as f32)?;
        }
        self.opt.step(&mut self.q, &mut grads)?;
        self.updates += 1;
        if self.updates.is_multiple_of(self.p.target_update_interval) {
            nn::hard_update(&mut self.q_target, &self.q)?;
        }
        self.metrics.set("loss", f64::from(loss_value));
        self.metrics.set("q_mean", q_mean);
        self.metrics.set("updates", self.updates as f64);
        Ok(())
    }
}

impl super::Learner for Dqn {
    fn persist_networks(
        &mut self,
        ar: &mut crate::checkpoint::Archive,
    ) -> Result<(), crate::checkpoint::CheckpointError> {
        crate::nn::persist_params(ar, "q", &mut self.q)?;
        crate::nn::persist_params(ar, "q_target", &mut self.q_target)
    }

    fn networks(&mut self) -> Vec<(&'static str, &mut dyn nn::Exportable)> {
        vec![("q", &mut self.q), ("q_target", &mut self.q_target)]
    }

    fn persist_state(
        &mut self,
        ar: &mut crate::checkpoint::Archive,
    ) -> Result<(), crate::checkpoint::CheckpointError> {
        self.persist_networks(ar)?;
        ar.section("opt", &mut self.opt)?;
        ar.section("rng", &mut self.rng)?;
        ar.part("hi", &mut self.hi)?;
        ar.val("updates", &mut self.updates)?;
        ar.section("metrics", &mut self.metrics)
    }

    fn fit_concepts(&mut self, states: &[f32]) -> Result<(), AgentError> {
        let n = states.len() / self.obs_dim;
        let input = concept_input(states, self.p.concept_features, |o| self.q.features(o, n))?;
        match self.hi.as_mut() {
            Some(hi) => hi.fit_now(&input),
            None => Err(AgentError::Other(
                "DQN without HI has no concepts to fit".into(),
            )),
        }
    }
}

mod q_net;
use q_net::QNet;

#[cfg(test)]
mod hi_target_tests;
