//! TD3 with the HI-RL option (HI-TD3); DDPG is this file's agent with its
//! three tricks off (see `ddpg.rs`).
//!
//! Paper appendix "HI-TD3" and algorithm HI-TD3; docs/method.md §3.8 and §3.10.
//! Defaults are XuanCe's MuJoCo TD3; the HI defaults are the authors'
//! (K = 40, eta = 0.05, c = 0.05).
//!
//! Critic (TD3, unchanged by HI): `a' = clip(pi_target(s') + clip(N(0, 0.2), -0.5, 0.5), -1, 1)`,
//! `y = r + gamma (1 - terminated) min(Q1_target, Q2_target)(s', a')`.
//!
//! Actor, every `policy_delay` critic updates. The paper writes TD3's actor
//! objective with `Q_min` (appendix eq. for TD3), so both TD3 and HI-TD3 use
//! `Q_min` by default (`actor_q = "q1"` gives Fujimoto et al.'s choice).
//! - TD3: minimise `-Q_min(s, pi(s))`.
//! - HI-TD3: with `g = grad_a Q_min(s, pi(s))`, `g_hat = g / |g|` and `b`
//!   the unit belief direction of `c(s)`: `beta = clamp(b . g_hat, 0, 1)`,
//!   `B = c normalise((1 - beta) g_hat + beta b)`, and the actor minimises
//!   `-Q_min(s, clamp(pi(s) + B, -1, 1))` with `B` held constant. Then each
//!   concept's direction takes one EMA step towards the mean `g_hat` of its
//!   batch states (the batch analogue of the per-sample EMA, as for HI-SAC).
//!
//! Targets are Polyak-updated only on actor steps (XuanCe).

use super::concepts::WarmupConcepts;
use super::continuous::{normal, uniform, ActionScale};
use super::family::{no_env_check, AnyAgent, Family};
use super::{
    ensure_finite, metric_set, off_policy_schedule, Actions, AgentError, AgentMetrics, Metrics,
    OffPolicyAgent, OffPolicySchedule, Policy,
};
use crate::belief::DirectionalBelief;
use crate::buffer::Batch;
use crate::config::{
    check, check_count, check_positive, check_range, Checked, ConfigError, ParamGuard,
};
use crate::env::Space;
use crate::fusion::directional::{directional_step, normalise_in_place};
use crate::nn::ActivationName;
use crate::nn::{self, Adam, AdamConfig, DeterministicActor, NetSpec, TwinQ, T1, T2};
use dfdx::prelude::*;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// TD3 hyperparameters. Defaults: XuanCe's MuJoCo TD3.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Td3Params {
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
    /// Polyak coefficient of the targets.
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
    /// Critic updates per actor (and target) update.
    pub policy_delay: u64,
    /// Std of the Gaussian exploration noise at the start (in [-1, 1] action units).
    pub exploration_noise_start: f64,
    /// Std of the exploration noise at the end of its decay.
    pub exploration_noise_end: f64,
    /// Env steps over which the noise decays linearly from start to end
    /// (0: the whole run). XuanCe reaches `end_noise` after
    /// `running_steps / parallels` env steps.
    pub exploration_noise_steps: u64,
    /// Std of the target-policy smoothing noise (0: none).
    pub target_policy_noise: f64,
    /// Clip of the smoothing noise.
    pub target_noise_clip: f64,
    /// Two critics and the min in the target (false: one critic, DDPG).
    pub twin_critic: bool,
    /// Critic value in the actor loss: "min" (paper) or "q1" (Fujimoto et al.).
    pub actor_q: ActorQ,
    /// HI-TD3 (`hi-td3`): its keys exist on the HI variant only.
    #[serde(flatten, with = "crate::agent::hi_option")]
    pub hi: Option<HiTd3Params>,
}

/// HI-TD3's keys: the concepts and their directional belief. Defaults: the
/// authors' (K = 40, eta = 0.05, c = 0.05).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HiTd3Params {
    /// HI: number of concepts K.
    pub n_concepts: usize,
    /// HI: env steps before K-means is fitted.
    pub concept_warmup: u64,
    /// HI: EMA rate eta of the directional belief.
    pub eta: f64,
    /// HI: length c of the belief-informed action perturbation.
    pub perturbation: f64,
}

impl Default for HiTd3Params {
    fn default() -> Self {
        Self {
            n_concepts: 40,
            concept_warmup: 25_000,
            eta: 0.05,
            perturbation: 0.05,
        }
    }
}

/// The critic value the actor maximises, by name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ActorQ {
    /// min(Q1, Q2), as the paper writes it.
    Min,
    /// Q1, Fujimoto et al.'s choice.
    Q1,
}

impl Default for Td3Params {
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
            batch_size: 256,
            learning_starts: 25_000,
            train_freq: 1,
            gradient_steps: 1,
            policy_delay: 2,
            exploration_noise_start: 0.1,
            exploration_noise_end: 0.1,
            exploration_noise_steps: 0,
            target_policy_noise: 0.2,
            target_noise_clip: 0.5,
            twin_critic: true,
            actor_q: ActorQ::Min,
            hi: None,
        }
    }
}

impl ParamGuard for Td3Params {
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
        check(
            self.policy_delay >= 1,
            "policy_delay",
            self.policy_delay,
            ">= 1",
        )?;
        check(
            self.exploration_noise_start >= 0.0,
            "exploration_noise_start",
            self.exploration_noise_start,
            ">= 0",
        )?;
        check(
            self.exploration_noise_end >= 0.0,
            "exploration_noise_end",
            self.exploration_noise_end,
            ">= 0",
        )?;
        check(
            self.target_policy_noise >= 0.0,
            "target_policy_noise",
            self.target_policy_noise,
            ">= 0",
        )?;
        check(
            self.target_noise_clip >= 0.0,
            "target_noise_clip",
            self.target_noise_clip,
            ">= 0",
        )?;
        if let Some(hi) = &self.hi {
            super::concepts::validate_concept_keys(hi.n_concepts, hi.concept_warmup)?;
            check(hi.eta > 0.0 && hi.eta <= 1.0, "eta", hi.eta, "(0, 1]")?;
            check(
                hi.perturbation >= 0.0,
                "perturbation",
                hi.perturbation,
                ">= 0",
            )?;
        }
        Ok(())
    }
}

/// The TD3 family in the registry: `td3`, `hi-td3`.
pub(super) const FAMILY: Family<Td3Params> = Family {
    name: "td3",
    flags: &["hi", "twin_critic"],
    hi: Some(|p| p.hi = Some(HiTd3Params::default())),
    check_env: no_env_check,
    build: |p, env, total_steps, seed| {
        let obs = env.observation_space.dim();
        let agent = Td3::new(p, obs, &env.action_space, total_steps, seed)?;
        Ok(AnyAgent::Off(Box::new(agent)))
    },
};

/// The critic value the actor maximises, `min(Q1, Q2)` or `Q1`, on the
/// action's tape, with the critic held fixed (its backward pass gives the
/// action's gradient and no critic weight gradient). (CRUCIAL:
/// `TwinQ::forward_frozen` puts the action's tape on Q2 only, so `Q1` alone
/// must come from `forward_q1_frozen` or the actor gets no gradient.)
fn actor_value<T: nn::Tp>(
    critic: &TwinQ,
    use_min: bool,
    obs: T2<T>,
    act: T2<T>,
) -> nn::Result<T1<T>> {
    if use_min {
        let (q1, q2) = critic.forward_frozen(obs, act)?;
        Ok(q1.minimum(q2))
    } else {
        critic.forward_q1_frozen(obs, act)
    }
}

/// HI-TD3's blended action `a_blend = clamp(pi(s) + B, -1, 1)`, with the
/// perturbation `B` held constant (no gradient through it).
fn hi_blend<T: nn::Tp>(a: T2<T>, perturbation: T2) -> T2<T> {
    (a + perturbation).clamp(-1.0, 1.0)
}

/// HI-TD3 state: concepts and their unit directions.
struct HiTd3 {
    concepts: WarmupConcepts,
    belief: DirectionalBelief,
    labels: Vec<usize>,
}

impl HiTd3 {
    /// The perturbations `B` of a batch (rows of `obs`, actions `a = pi(s)`
    /// with the concepts in `labels`) and their mean `beta`, then one EMA
    /// step of each concept of the batch (appendix "HI-TD3"): with
    /// `g = grad_a Q(s, a)` and `g_hat = g / |g|`,
    /// `beta = clamp(b_{c(s)} . g_hat, 0, 1)`,
    /// `B = c normalise((1 - beta) g_hat + beta b_{c(s)})`, and
    /// `b_k <- normalise((1 - eta) b_k + eta g_k)` with `g_k` the normalised
    /// sum of the `g_hat` of concept `k`'s rows.
    fn perturbation(
        &mut self,
        critic: &TwinQ,
        use_min: bool,
        c: f32,
        obs: &T2,
        a: &[f32],
    ) -> Result<(Vec<f32>, f64), AgentError> {
        let (n, d) = (obs.shape().0, self.belief.dim());
        // g = grad_a Q_min(s, a) at a = pi(s).
        let a0 = obs.device().tensor_from_vec(a.to_vec(), (n, d));
        let a_leaf = a0.leaky_trace();
        let q_sum = actor_value(critic, use_min, obs.clone().retaped(), a_leaf)?.sum();
        let grads = q_sum.backward();
        let g = grads.get(&a0).as_vec();
        let (mut step_b, mut betas) = (vec![0.0f32; n * d], 0.0f64);
        let k = self.belief.n_concepts();
        let mut g_sum = vec![0.0f32; k * d];
        for (i, &concept) in self.labels.iter().enumerate() {
            let gi = &g[i * d..(i + 1) * d];
            betas += f64::from(directional_step(
                gi,
                self.belief.direction(concept),
                c,
                &mut step_b[i * d..(i + 1) * d],
            ));
            let mut g_hat = gi.to_vec();
            normalise_in_place(&mut g_hat);
            g_sum[concept * d..][..d]
                .iter_mut()
                .zip(&g_hat)
                .for_each(|(s, x)| *s += x);
        }
        // One EMA step per concept towards its batch's summed gradient
        // directions (a concept absent from the batch sums to zero, which
        // the belief's update leaves unchanged).
        for (concept, g) in g_sum.chunks_exact(d).enumerate() {
            self.belief.update(concept, g)?;
        }
        Ok((step_b, betas / n as f64))
    }
}

metric_set! {
    /// TD3's (and DDPG's) metrics, in CSV column order.
    enum Td3Metric {
        CriticLoss => "critic_loss",
        ActorLoss => "actor_loss",
        QMean => "q_mean",
        NoiseStd => "noise_std",
        BetaMean => "beta_mean",
        Updates => "updates",
    }
}

/// A TD3 / HI-TD3 / DDPG agent.
pub struct Td3 {
    p: Td3Params,
    total_steps: u64,
    dev: Cpu,
    obs_dim: usize,
    scale: ActionScale,
    actor: DeterministicActor,
    actor_target: DeterministicActor,
    critic: TwinQ,
    critic_target: TwinQ,
    actor_opt: Adam,
    critic_opt: Adam,
    rng: ChaCha8Rng,
    hi: Option<HiTd3>,
    updates: u64,
    metrics: AgentMetrics<Td3Metric>,
}

impl Td3 {
    /// Builds the agent for a `Box` action space; `total_steps` sets the
    /// noise decay. `p` is TD3's parameters, or those of an algorithm that
    /// is TD3 with other settings and is checked as them (DDPG's).
    pub fn new<P: ParamGuard + Into<Td3Params>>(
        p: Checked<P>,
        obs_dim: usize,
        action_space: &Space,
        total_steps: u64,
        seed: u64,
    ) -> Result<Self, AgentError> {
        let p: Td3Params = p.into_inner().into();
        let scale = ActionScale::from_space(action_space)?;
        let d = scale.dim();
        let dev = Cpu::seed_from_u64(seed);
        let mut init = ChaCha8Rng::seed_from_u64(seed);
        let act = crate::nn::Activation::from(p.activation);
        let actor = DeterministicActor::new(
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
            Some(hp) => Some(HiTd3 {
                concepts: WarmupConcepts::new(
                    hp.n_concepts,
                    hp.concept_warmup,
                    obs_dim,
                    seed ^ super::KMEANS_STREAM,
                ),
                belief: DirectionalBelief::new(hp.n_concepts, d, hp.eta as f32)?,
                labels: Vec::new(),
            }),
            None => None,
        };
        Ok(Self {
            total_steps,
            actor_target: nn::target_copy(&actor),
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

    fn noise_std(&self, step: u64) -> f64 {
        let horizon = match self.p.exploration_noise_steps {
            0 => self.total_steps,
            n => n,
        };
        let frac = (step as f64 / horizon.max(1) as f64).min(1.0);
        self.p.exploration_noise_start
            + frac * (self.p.exploration_noise_end - self.p.exploration_noise_start)
    }

    /// Whether the actor's critic value is `min(Q1, Q2)` (else `Q1`; always `Q1` with one critic).
    fn actor_uses_min(&self) -> bool {
        self.p.twin_critic && self.p.actor_q == ActorQ::Min
    }
}

impl Policy for Td3 {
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
            let mut a = self
                .actor
                .forward(nn::tensor2(&self.dev, obs, n, self.obs_dim)?)?
                .as_vec();
            if explore {
                let std = self.noise_std(step) as f32;
                self.metrics.set(Td3Metric::NoiseStd, f64::from(std));
                for (x, e) in a.iter_mut().zip(normal(&mut self.rng, n * d)) {
                    *x = (*x + std * e).clamp(-1.0, 1.0);
                }
            }
            a
        };
        self.scale.to_env(&mut a);
        Ok(Actions::Continuous(a))
    }

    fn metrics(&self) -> &Metrics {
        &self.metrics
    }
}

impl OffPolicyAgent for Td3 {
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
        let gamma = self.p.gamma as f32;
        let mut actions = b.actions.clone();
        self.scale.from_env(&mut actions);

        // ---- critic: y = r + gamma (1 - d) min Q_target(s', smoothed pi_target(s')) ----
        let next_obs = nn::tensor2(&self.dev, &b.next_obs, n, self.obs_dim)?;
        let mut a_next = self.actor_target.forward(next_obs.clone())?.as_vec();
        if self.p.target_policy_noise > 0.0 {
            let (std, clip) = (
                self.p.target_policy_noise as f32,
                self.p.target_noise_clip as f32,
            );
            for (x, e) in a_next.iter_mut().zip(normal(&mut self.rng, n * d)) {
                *x = (*x + (std * e).clamp(-clip, clip)).clamp(-1.0, 1.0);
            }
        }
        let (q1_t, q2_t) = self.critic_target.values(&b.next_obs, &a_next, n)?;
        let y: Vec<f32> = (0..n)
            .map(|i| {
                let q = if self.p.twin_critic {
                    q1_t[i].min(q2_t[i])
                } else {
                    q1_t[i]
                };
                b.rewards[i] + gamma * (1.0 - b.terminated[i]) * q
            })
            .collect();
        let obs = nn::tensor2(&self.dev, &b.obs, n, self.obs_dim)?;
        let act_t = self.dev.tensor_from_vec(actions, (n, d));
        // mean((Q1 - y)^2) (+ mean((Q2 - y)^2) with twin critics; DDPG's
        // Q2 is neither evaluated nor trained).
        let critic_step = self
            .critic
            .regression(&obs, &act_t, &y, self.p.twin_critic)?;
        let q_mean = critic_step.q1.iter().map(|&x| f64::from(x)).sum::<f64>() / n as f64;
        let cl = ensure_finite(critic_step.loss, "TD3 critic loss", step)?;
        let mut grads = critic_step.grads;
        self.critic_opt.step(&mut self.critic, &mut grads)?;
        self.updates += 1;
        self.metrics.set(Td3Metric::CriticLoss, f64::from(cl));
        self.metrics.set(Td3Metric::QMean, q_mean);
        self.metrics.set(Td3Metric::Updates, self.updates as f64);
        if !self.updates.is_multiple_of(self.p.policy_delay) {
            return Ok(());
        }

        // ---- actor (HI: blend the action with the belief direction, eq. for HI-TD3) ----
        let use_min = self.actor_uses_min();
        let fitted = match self.hi.as_mut() {
            Some(hi) => hi.concepts.assign(&b.obs, &mut hi.labels)?,
            None => false,
        };
        // pi(s) on the actor's tape; HI reads its values too (one actor pass).
        let a = self.actor.forward(obs.clone().leaky_trace())?;
        let perturbation = match (self.hi.as_mut(), &self.p.hi) {
            (Some(hi), Some(hp)) if fitted => {
                let c = hp.perturbation as f32;
                let (step_b, beta_mean) =
                    hi.perturbation(&self.critic, use_min, c, &obs, &a.as_vec())?;
                self.metrics.set(Td3Metric::BetaMean, beta_mean);
                Some(self.dev.tensor_from_vec(step_b, (n, d)))
            }
            _ => None,
        };
        let a = match perturbation {
            Some(bt) => hi_blend(a, bt),
            None => a,
        };
        let actor_loss = actor_value(&self.critic, use_min, obs.retaped(), a)?
            .mean()
            .negate();
        let al = ensure_finite(actor_loss.array(), "TD3 actor loss", step)?;
        let mut grads = actor_loss.backward();
        self.actor_opt.step(&mut self.actor, &mut grads)?;
        nn::polyak_update(&mut self.actor_target, &self.actor, self.p.tau as f32)?;
        nn::polyak_update(&mut self.critic_target, &self.critic, self.p.tau as f32)?;
        self.metrics.set(Td3Metric::ActorLoss, f64::from(al));
        Ok(())
    }
}

impl crate::checkpoint::Persist for HiTd3 {
    fn persist(
        &mut self,
        ar: &mut crate::checkpoint::Archive,
    ) -> Result<(), crate::checkpoint::CheckpointError> {
        ar.section("concepts", &mut self.concepts)?;
        ar.section("belief", &mut self.belief)
    }
}

impl super::Learner for Td3 {
    fn persist_networks(
        &mut self,
        ar: &mut crate::checkpoint::Archive,
    ) -> Result<(), crate::checkpoint::CheckpointError> {
        crate::nn::persist_params(ar, "actor", &mut self.actor)?;
        crate::nn::persist_params(ar, "actor_target", &mut self.actor_target)?;
        crate::nn::persist_params(ar, "critic", &mut self.critic)?;
        crate::nn::persist_params(ar, "critic_target", &mut self.critic_target)
    }

    fn networks(&mut self) -> Vec<(&'static str, &mut dyn crate::nn::Exportable)> {
        vec![
            ("actor", &mut self.actor),
            ("actor_target", &mut self.actor_target),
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
        ar.section("rng", &mut self.rng)?;
        ar.part("hi", &mut self.hi)?;
        ar.val("updates", &mut self.updates)?;
        ar.section("metrics", &mut self.metrics)
    }

    fn fit_concepts(&mut self, states: &[f32]) -> Result<(), AgentError> {
        match self.hi.as_mut() {
            Some(hi) => hi.concepts.fit_now(states),
            None => Err(AgentError::NoConcepts {
                agent: "TD3 without HI",
            }),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn agent(noise_steps: u64, total_steps: u64) -> Td3 {
        let p = Td3Params {
            net_arch: vec![4],
            critic_arch: vec![4],
            exploration_noise_start: 0.25,
            exploration_noise_end: 0.05,
            exploration_noise_steps: noise_steps,
            ..Td3Params::default()
        };
        let space = Space::Box {
            low: vec![-1.0; 2],
            high: vec![1.0; 2],
        };
        Td3::new(p.check().unwrap(), 3, &space, total_steps, 1).unwrap()
    }

    #[test]
    fn exploration_noise_decays_over_its_horizon_then_holds() {
        // XuanCe: start - step * (start - end) / horizon, held at end after.
        let direct = |step: f64, horizon: f64| 0.25 - (step / horizon).min(1.0) * 0.2;
        let short = agent(200_000, 1_000_000);
        let whole = agent(0, 1_000_000);
        for step in [0_u64, 50_000, 100_000, 200_000, 600_000, 1_000_000] {
            let s = step as f64;
            assert!(
                (short.noise_std(step) - direct(s, 2e5)).abs() < 1e-12,
                "{step}"
            );
            assert!(
                (whole.noise_std(step) - direct(s, 1e6)).abs() < 1e-12,
                "{step}"
            );
        }
        assert!((short.noise_std(100_000) - 0.15).abs() < 1e-12);
        assert!((whole.noise_std(100_000) - 0.23).abs() < 1e-12);
    }
}

#[cfg(test)]
mod hi_td3_tests;
