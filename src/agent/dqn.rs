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

use super::beta::BetaRamp;
use super::family::{AnyAgent, Family};
use super::hi_discrete::{check_concept_features, concept_input, ConceptBelief, HiDiscreteParams};
use super::pixels::CnnParams;
use super::{
    ensure_finite, metric_set, off_policy_schedule, Actions, AgentError, AgentMetrics, Metrics,
    OffPolicyAgent, OffPolicySchedule, Policy,
};
use crate::buffer::Batch;
use crate::config::{
    check, check_count, check_positive, check_range, Checked, ConfigError, ParamGuard,
};
use crate::fusion::{fuse_into, Smoothing};
use crate::nn::ActivationName;
use crate::nn::{self, Adam, AdamConfig, Cnn, NetSpec};
use dfdx::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// DQN hyperparameters. Defaults: XuanCe's DQN for CartPole-v1 / Acrobot-v1.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct DqnParams {
    /// Hidden layer sizes of the Q network.
    pub net_arch: Vec<usize>,
    /// Hidden activation: relu, tanh, leaky_relu, sigmoid.
    pub activation: ActivationName,
    /// Pixels only: the CNN encoder, the `cnn_*` keys (XuanCe's `Basic_CNN`
    /// of `configs/dqn/box2d/CarRacing-v3.yaml`: `nn.init.orthogonal_`, gain 1).
    #[serde(flatten)]
    pub cnn: CnnParams,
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
    /// HI-Q target (`hi-dqn`): its keys exist on the HI variant only.
    #[serde(flatten, with = "crate::agent::hi_option")]
    pub hi: Option<HiDqnParams>,
}

impl Default for DqnParams {
    fn default() -> Self {
        Self {
            net_arch: vec![128, 128],
            activation: ActivationName::Relu,
            cnn: CnnParams {
                filters: vec![16, 16, 32],
                kernels: vec![8, 4, 3],
                strides: vec![4, 2, 1],
                paddings: vec![2, 1, 1],
                pool: true,
                input_scale: 1.0 / 255.0,
                init_gain: 1.0,
            },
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
            hi: None,
        }
    }
}

/// HI-DQN's keys: the concepts and belief, the beta ramp and the smoothing
/// of the target. Defaults: the authors'.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HiDqnParams {
    /// HI: concepts and their belief (K, warm-up, pseudo-count, forgetting).
    #[serde(flatten)]
    pub concepts: HiDiscreteParams,
    /// HI, pixels only: concepts on the CNN encoder's features instead of
    /// the raw frame (default false, the authors' raw pixels; see
    /// [`CONCEPT_FEATURES_DOC`](super::hi_discrete::CONCEPT_FEATURES_DOC)).
    pub concept_features: bool,
    /// HI: beta at update 0, after `beta_steps` updates (the limit
    /// beta_star), and the updates of the linear ramp (authors: 0.25 * 199000).
    #[serde(flatten)]
    pub beta: BetaRamp,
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
}

impl Default for HiDqnParams {
    fn default() -> Self {
        Self {
            concepts: HiDiscreteParams {
                n_concepts: 10,
                concept_warmup: 1_000,
                concept_standardise: true,
                concept_precision: crate::concept::FitPrecision::F64,
                pseudo_count: 0.0,
                forgetting: 1.0,
            },
            concept_features: false,
            beta: BetaRamp {
                beta_start: 0.0,
                beta_end: 0.25,
                beta_steps: 49_750,
            },
            smoothing: SmoothingName::TopK,
            top_k: 2,
            inv_temp_start: 0.1,
            inv_temp_slope: 1e-4,
            inv_temp_max: 10.0,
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

impl HiDqnParams {
    fn smoothing_op(&self) -> Smoothing {
        match self.smoothing {
            SmoothingName::Greedy => Smoothing::Greedy,
            SmoothingName::Softmax => Smoothing::Softmax,
            SmoothingName::TopK => Smoothing::TopKSoftmax { k: self.top_k },
            SmoothingName::ClippedMax => Smoothing::ClippedMax,
        }
    }

    /// Range checks of the HI keys.
    fn check_ref(&self) -> Result<(), ConfigError> {
        self.concepts.check_ref()?;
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
        self.beta.check_ref()
    }
}

impl DqnParams {
    /// Whether the HI concepts read the encoder's features.
    fn concept_features(&self) -> bool {
        self.hi.as_ref().is_some_and(|h| h.concept_features)
    }
}

impl ParamGuard for DqnParams {
    fn check_ref(&self) -> Result<(), ConfigError> {
        super::validate_net_arch("net_arch", &self.net_arch)?;
        self.cnn.spec(self.activation.into())?;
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
        match &self.hi {
            Some(hi) => hi.check_ref(),
            None => Ok(()),
        }
    }
}

/// What the environment adds to the checks: `top_k` at most the number of
/// actions, and `concept_features` only on images (where there is an encoder).
fn check_env(p: &DqnParams, obs_shape: &[usize], n_actions: usize) -> Result<(), ConfigError> {
    let Some(hi) = &p.hi else { return Ok(()) };
    check(
        hi.top_k <= n_actions,
        "top_k",
        hi.top_k,
        &format!("1..={n_actions} (the number of actions)"),
    )?;
    check_concept_features(hi.concept_features, obs_shape.len() > 1)
}

/// The DQN family in the registry: `dqn`, `ddqn`, `dueling-dqn`, `hi-dqn`
/// (and any combination of the three flags).
pub(super) const FAMILY: Family<DqnParams> = Family {
    name: "dqn",
    flags: &["hi", "double", "dueling"],
    hi: Some(|p| p.hi = Some(HiDqnParams::default())),
    check_env: |p, env| {
        let n = env.action_space.n().unwrap_or(0);
        check_env(p, &env.observation_shape, n)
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

metric_set! {
    /// DQN's metrics, in CSV column order.
    enum DqnMetric {
        Loss => "loss",
        QMean => "q_mean",
        Epsilon => "epsilon",
        Beta => "beta",
        InvTemp => "inv_temp",
        Updates => "updates",
    }
}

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
    metrics: AgentMetrics<DqnMetric>,
}

impl Dqn {
    /// Builds the agent for observations of shape `obs_shape` (a vector, or
    /// an image read through the CNN encoder) and `n_actions` actions;
    /// `total_steps` sets the epsilon decay; `seed` decides init and
    /// exploration.
    pub fn new(
        p: Checked<DqnParams>,
        obs_shape: &[usize],
        n_actions: usize,
        total_steps: u64,
        seed: u64,
    ) -> Result<Self, AgentError> {
        check_env(&p, obs_shape, n_actions)?;
        let p = p.into_inner();
        let obs_dim: usize = obs_shape.iter().product();
        let image = super::pixels::image_shape(obs_shape)?;
        let dev = Cpu::seed_from_u64(seed);
        let mut init_rng = ChaCha8Rng::seed_from_u64(seed);
        let act = crate::nn::Activation::from(p.activation);
        let spec = NetSpec::new(p.net_arch.clone()).activation(act);
        let encoder = match image {
            Some(shape) => Some(Cnn::new(&dev, shape, &p.cnn.spec(act)?, &mut init_rng)?),
            None => None,
        };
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
        let hi = match &p.hi {
            Some(hp) => Some(ConceptBelief::new(
                hp.concepts,
                if hp.concept_features {
                    head_in
                } else {
                    obs_dim
                },
                n_actions,
                seed ^ super::KMEANS_STREAM,
            )?),
            None => None,
        };
        let smoothing =
            p.hi.as_ref()
                .map_or(Smoothing::Greedy, HiDqnParams::smoothing_op);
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
            metrics: AgentMetrics::new(),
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
        let hp = self.p.hi.as_ref().expect("hi_next_value needs HI");
        let t = self.updates;
        let inv_temp = (hp.inv_temp_start + hp.inv_temp_slope * t as f64).min(hp.inv_temp_max);
        let beta = hp.beta.value(t) as f32;
        self.metrics.set(DqnMetric::InvTemp, inv_temp);
        self.metrics.set(DqnMetric::Beta, f64::from(beta));
        let mut belief = vec![0.0f32; n * na];
        if hp.concept_features {
            // The encoder learns: concepts of its features are taken now.
            let input = concept_input(&batch.next_obs, true, |o| self.q.features(o, n))?;
            hi.belief_batch(&input, &mut belief)?;
        } else {
            // b(.|c(s')): each stored s' assigned once, when first replayed.
            hi.belief_batch_replayed(&batch.next_obs, &batch.indices, &batch.ids, &mut belief)?;
        }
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
            self.metrics.set(DqnMetric::Epsilon, eps);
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
        off_policy_schedule!(self.p)
    }

    fn observe(&mut self, obs: &[f32], actions: &Actions, _step: u64) -> Result<(), AgentError> {
        // HI: counts N(c(s), a) on every env step (eq. 3).
        if let (Some(hi), Actions::Discrete(a)) = (self.hi.as_mut(), actions) {
            let n = obs.len() / self.obs_dim;
            let features = self.p.concept_features();
            let input = concept_input(obs, features, |o| self.q.features(o, n))?;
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
        self.metrics.set(DqnMetric::Loss, f64::from(loss_value));
        self.metrics.set(DqnMetric::QMean, q_mean);
        self.metrics.set(DqnMetric::Updates, self.updates as f64);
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
        let input = concept_input(states, self.p.concept_features(), |o| self.q.features(o, n))?;
        match self.hi.as_mut() {
            Some(hi) => hi.fit_now(&input),
            None => Err(AgentError::NoConcepts {
                agent: "DQN without HI",
            }),
        }
    }
}

mod q_net;
use q_net::QNet;

#[cfg(test)]
mod hi_target_tests;
