//! The actor-critic that PPO, HI-PPO and A2C share, for discrete actions
//! (categorical over logits) and continuous ones (Gaussian with a
//! state-independent log-std, XuanCe's and SB3's default): acting, rollout
//! sampling with log-probabilities and values, value estimates, the
//! log-probability and entropy of stored actions, and the rollout schedule
//! and normalisation of the keys both agents have ([`RolloutKeys`]). The
//! losses live in `ppo.rs` and `a2c.rs`.
//!
//! The network is XuanCe's `Categorical_AC`: a representation MLP shared by
//! actor and critic (`representation_hidden_size`, activation on its
//! output), then an actor head (`actor_hidden_size` -> logits) and a critic
//! head (`critic_hidden_size` -> V). For pixels a CNN encoder reads the
//! image first and the representation reads its features (XuanCe's
//! `AC_CNN_Atari`: convs, flatten, `fc_hidden_sizes`; `Basic_CNN`: convs,
//! max-pool, no fc), the representation's layers then initialised with the
//! encoder's gain.

use super::continuous::{normal, ActionScale};
use super::{Actions, AgentError, Normalization, OnPolicySchedule, RolloutStep};
use crate::buffer::{AdvNorm, RolloutBatch};
use crate::env::Space;
use crate::nn::{
    self, Activation, Cnn, CnnSpec, EncoderInput, HasParams, ImageShape, Mlp, NetSpec, ParamMut,
    ParamRef, Rows, Tp, T1, T2,
};
use dfdx::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// The rollout and normalisation keys PPO and A2C share (the same names in
/// both hyperparameter structs; read them with [`rollout_keys!`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RolloutKeys {
    /// Parallel environments.
    pub n_envs: usize,
    /// Steps per environment per rollout.
    pub n_steps: usize,
    /// Discount.
    pub gamma: f64,
    /// GAE lambda.
    pub gae_lambda: f64,
    /// Normalise advantages (`(A - mean) / (std + 1e-8)`).
    pub normalize_advantage: bool,
    /// Over what `normalize_advantage` takes the mean and std.
    pub adv_norm_scope: AdvNormScope,
    /// Running observation normalisation.
    pub normalize_obs: bool,
    /// Running return-based reward scaling.
    pub normalize_reward: bool,
    /// Clip of normalised observations and rewards.
    pub norm_clip: f64,
}

impl RolloutKeys {
    /// How the on-policy loop drives the agent.
    pub fn schedule(&self) -> OnPolicySchedule {
        OnPolicySchedule {
            n_envs: self.n_envs,
            n_steps: self.n_steps,
            gamma: self.gamma as f32,
            gae_lambda: self.gae_lambda as f32,
            adv_norm: match (self.normalize_advantage, self.adv_norm_scope) {
                (false, _) => AdvNorm::None,
                (true, AdvNormScope::Rollout) => AdvNorm::Buffer,
                (true, AdvNormScope::Minibatch) => AdvNorm::Minibatch,
            },
        }
    }

    /// The loop's running normalisation of observations and rewards.
    pub fn normalization(&self) -> Normalization {
        Normalization {
            obs: self.normalize_obs,
            reward: self.normalize_reward,
            clip: self.norm_clip,
            gamma: self.gamma,
        }
    }
}

/// Over what PPO and A2C normalise advantages (key `adv_norm_scope`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum AdvNormScope {
    /// The whole rollout's mean and population std (this suite's default).
    #[default]
    Rollout,
    /// Each minibatch's mean and population std (XuanCe 1.4.4).
    Minibatch,
}

/// What the Gaussian head's mean goes through (key `mean_activation`,
/// continuous actions only).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum MeanActivation {
    /// The actor's output is the mean, in the env's units (this suite's
    /// default, SB3's).
    #[default]
    Identity,
    /// `tanh(output)`: the Gaussian lives in `[-1, 1]` units (XuanCe
    /// 1.4.4's `activation_action: tanh`), and its samples reach the env
    /// through the affine map onto the bounds (DESIGN.md section 3.10; up
    /// to rounding the identity where the bounds are +-1).
    Tanh,
}

/// The Gaussian head's keys PPO and A2C share (continuous actions only;
/// read them with [`gaussian_keys!`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GaussianKeys {
    /// Initial log-std (state-independent, learned).
    pub init_log_std: f32,
    /// What the mean goes through.
    pub mean_activation: MeanActivation,
    /// Whether sampled actions are clipped to the bounds before the env
    /// gets them (SB3's convention; XuanCe passes them unclipped). The
    /// rollout stores the unclipped sample either way.
    pub clip_actions: bool,
}

/// The [`GaussianKeys`] of a hyperparameter struct with the three same-named fields.
macro_rules! gaussian_keys {
    ($p:expr) => {
        $crate::agent::actor_critic::GaussianKeys {
            init_log_std: $p.init_log_std as f32,
            mean_activation: $p.mean_activation,
            clip_actions: $p.clip_actions,
        }
    };
}
pub(crate) use gaussian_keys;

/// The [`RolloutKeys`] of a hyperparameter struct with the nine same-named fields.
macro_rules! rollout_keys {
    ($p:expr) => {
        $crate::agent::actor_critic::RolloutKeys {
            n_envs: $p.n_envs,
            n_steps: $p.n_steps,
            gamma: $p.gamma,
            gae_lambda: $p.gae_lambda,
            normalize_advantage: $p.normalize_advantage,
            adv_norm_scope: $p.adv_norm_scope,
            normalize_obs: $p.normalize_obs,
            normalize_reward: $p.normalize_reward,
            norm_clip: $p.norm_clip,
        }
    };
}
pub(crate) use rollout_keys;

/// Shared representation, actor head and critic head.
#[derive(Debug, Clone)]
pub struct SharedActorCritic {
    /// `image -> features` for pixel observations (None: vectors).
    pub encoder: Option<Cnn>,
    /// `obs or features -> representation` (None: the heads read the observation).
    pub trunk: Option<Mlp>,
    /// `representation -> logits`.
    pub actor: Mlp,
    /// `representation -> V`.
    pub critic: Mlp,
    /// Log-std of the Gaussian policy (continuous actions only), `(action_dim,)`.
    pub log_std: Option<T1>,
    /// What the actor's output goes through to be the Gaussian mean.
    pub mean: MeanActivation,
}

impl SharedActorCritic {
    fn features<T: Tp>(&self, obs: impl EncoderInput<T>) -> nn::Result<T2<T>> {
        let x = obs.encoded(self.encoder.as_ref())?;
        match &self.trunk {
            Some(t) => t.forward(x),
            None => Ok(x),
        }
    }

    /// Width of the representation the heads read: the trunk's output, else
    /// the encoder's, else the observation.
    pub fn representation_dim(&self) -> usize {
        match (&self.trunk, &self.encoder) {
            (Some(t), _) => t.out_dim(),
            (None, Some(c)) => c.out_dim(),
            (None, None) => self.actor.in_dim(),
        }
    }

    /// Logits `(n, n_actions)`, or the Gaussian means `(n, action_dim)`.
    pub fn logits<T: Tp>(&self, obs: impl EncoderInput<T>) -> nn::Result<T2<T>> {
        Ok(self.mean_of(self.actor.forward(self.features(obs)?)?))
    }

    /// The actor's output rows through [`SharedActorCritic::mean`], on its tape.
    fn mean_of<T: Tp>(&self, out: T2<T>) -> T2<T> {
        match self.mean {
            MeanActivation::Identity => out,
            MeanActivation::Tanh => out.tanh(),
        }
    }

    /// Values `(n,)`.
    pub fn value<T: Tp>(&self, obs: impl EncoderInput<T>) -> nn::Result<T1<T>> {
        let v = self.critic.forward(self.features(obs)?)?;
        let n = v.shape().0;
        Ok(v.reshape_like(&(n,)))
    }

    /// Logits and values from one pass through the shared representation.
    pub fn logits_and_value<T: Tp>(&self, obs: impl EncoderInput<T>) -> nn::Result<(T2<T>, T1<T>)> {
        let f = self.features(obs)?;
        let logits = self.mean_of(self.actor.forward(f.with_empty_tape())?);
        let v = self.critic.forward(f)?;
        let n = v.shape().0;
        Ok((logits, v.reshape_like(&(n,))))
    }
}

impl HasParams for SharedActorCritic {
    fn params(&self) -> Vec<ParamRef<'_>> {
        let mut p = self.encoder.as_ref().map(Cnn::params).unwrap_or_default();
        p.extend(self.trunk.as_ref().map(|t| t.params()).unwrap_or_default());
        p.extend(self.actor.params());
        p.extend(self.critic.params());
        if let Some(l) = &self.log_std {
            p.push(ParamRef::Vector(l));
        }
        p
    }
    fn params_mut(&mut self) -> Vec<ParamMut<'_>> {
        let mut p = self
            .encoder
            .as_mut()
            .map(HasParams::params_mut)
            .unwrap_or_default();
        p.extend(
            self.trunk
                .as_mut()
                .map(|t| t.params_mut())
                .unwrap_or_default(),
        );
        p.extend(self.actor.params_mut());
        p.extend(self.critic.params_mut());
        if let Some(l) = &mut self.log_std {
            p.push(ParamMut::Vector(l));
        }
        p
    }
}

/// `{"kind": "shared_actor_critic", "encoder": cnn or null, "trunk": mlp or
/// null, "actor": mlp, "critic": mlp, "log_std": "log_std" or null, "mean":
/// "identity" or "tanh"}`: the trunk reads the encoder's features (or the
/// observation), actor and critic read the trunk's; output per row: the
/// logits, or the Gaussian mean (`tanh(actor)` with "tanh", in `[-1, 1]`
/// units: the env gets `low + (a + 1) (high - low) / 2`), then V.
impl nn::Exportable for SharedActorCritic {
    fn param_names(&self) -> Vec<String> {
        let mut n = self
            .encoder
            .as_ref()
            .map(|c| nn::cnn_names(c, "encoder"))
            .unwrap_or_default();
        n.extend(
            self.trunk
                .as_ref()
                .map(|t| nn::mlp_names(t, "trunk"))
                .unwrap_or_default(),
        );
        n.extend(nn::mlp_names(&self.actor, "actor"));
        n.extend(nn::mlp_names(&self.critic, "critic"));
        if self.log_std.is_some() {
            n.push("log_std".into());
        }
        n
    }
    fn architecture(&self) -> serde_json::Value {
        serde_json::json!({
            "kind": "shared_actor_critic",
            "encoder": self.encoder.as_ref().map(|c| nn::cnn_architecture(c, "encoder")),
            "trunk": self.trunk.as_ref().map(|t| nn::mlp_architecture(t, "trunk")),
            "actor": nn::mlp_architecture(&self.actor, "actor"),
            "critic": nn::mlp_architecture(&self.critic, "critic"),
            "log_std": self.log_std.as_ref().map(|_| "log_std"),
            "mean": self.mean,
        })
    }
    fn infer(&self, input: &[f32], batch: usize) -> nn::Result<Vec<f32>> {
        let in_dim = match (&self.encoder, &self.trunk) {
            (Some(c), _) => c.in_dim(),
            (None, Some(t)) => t.in_dim(),
            (None, None) => self.actor.in_dim(),
        };
        let dev = self.critic.layers[0].weight().device().clone();
        let x = nn::tensor2(&dev, input, batch, in_dim)?;
        let (out, v) = self.logits_and_value(x)?;
        let (out, v) = (out.as_vec(), v.as_vec());
        let width = out.len() / batch.max(1);
        Ok(out
            .chunks(width.max(1))
            .zip(v)
            .flat_map(|(row, v)| row.iter().copied().chain([v]))
            .collect())
    }
    fn layouts(&self) -> Vec<nn::TensorLayout> {
        let mut l = self
            .encoder
            .as_ref()
            .map(nn::cnn_layouts)
            .unwrap_or_default();
        let rest: Vec<_> = self
            .params()
            .iter()
            .skip(l.len())
            .map(nn::TensorLayout::of)
            .collect();
        l.extend(rest);
        l
    }
}

/// A taped vector (one value per minibatch row).
pub type Taped1 = nn::T1<OwnedTape<f32, Cpu>>;

/// The action head's kind.
#[derive(Debug, Clone, PartialEq)]
pub enum Head {
    /// Categorical over `n` actions.
    Discrete { n: usize },
    /// Gaussian over `low.len()` dimensions, in the env's units, or with
    /// `scale` in `[-1, 1]` units mapped onto the bounds for the env; with
    /// `clip`, the env gets actions clipped to the bounds (SB3's
    /// convention). The rollout stores the sample as drawn.
    Continuous {
        low: Vec<f32>,
        high: Vec<f32>,
        scale: Option<ActionScale>,
        clip: bool,
    },
}

/// Actor and critic networks plus the sampling RNG.
pub struct PgPolicy {
    pub dev: Cpu,
    pub net: SharedActorCritic,
    pub obs_dim: usize,
    pub head: Head,
    rng: ChaCha8Rng,
}

impl PgPolicy {
    /// Builds the encoder (for `encoder = Some((image, spec))`),
    /// representation `[obs or features -> rep_arch]`, actor
    /// `[-> actor_arch -> logits or mean]` and critic `[-> critic_arch -> 1]`;
    /// `gaussian` sets the Gaussian head (continuous actions). A `tanh`
    /// mean needs finite bounds.
    pub fn new(
        obs_dim: usize,
        encoder: Option<(ImageShape, CnnSpec)>,
        action_space: &Space,
        arch: [&[usize]; 3],
        activation: Activation,
        gaussian: GaussianKeys,
        seed: u64,
    ) -> Result<Self, AgentError> {
        let [rep_arch, actor_arch, critic_arch] = arch;
        let (head, mean) = match action_space {
            Space::Discrete { n } => (Head::Discrete { n: *n }, MeanActivation::Identity),
            Space::Box { low, high } => {
                let scale = match gaussian.mean_activation {
                    MeanActivation::Identity => None,
                    MeanActivation::Tanh => {
                        Some(ActionScale::from_space(action_space).map_err(|_| {
                            AgentError::UnsupportedActionSpace {
                                agent: "PPO/A2C with mean_activation = \"tanh\"",
                                needed: "a Box with finite bounds",
                                got: action_space.to_string(),
                            }
                        })?)
                    }
                };
                let head = Head::Continuous {
                    low: low.clone(),
                    high: high.clone(),
                    scale,
                    clip: gaussian.clip_actions,
                };
                (head, gaussian.mean_activation)
            }
        };
        let out = match &head {
            Head::Discrete { n } => *n,
            Head::Continuous { low, .. } => low.len(),
        };
        let dev = Cpu::seed_from_u64(seed);
        let mut init_rng = ChaCha8Rng::seed_from_u64(seed);
        let (encoder, trunk_init) = match encoder {
            Some((image, spec)) => (
                Some(Cnn::new(&dev, image, &spec, &mut init_rng)?),
                spec.init,
            ),
            None => (None, nn::Init::default()),
        };
        let trunk_in = encoder.as_ref().map_or(obs_dim, Cnn::out_dim);
        let (trunk, feat) = match rep_arch.split_last() {
            None => (None, trunk_in),
            Some((&width, hidden)) => {
                let spec = NetSpec::new(hidden.to_vec())
                    .activation(activation)
                    .init(trunk_init);
                (
                    Some(Mlp::new(
                        &dev,
                        trunk_in,
                        width,
                        &spec,
                        activation,
                        &mut init_rng,
                    )?),
                    width,
                )
            }
        };
        let actor = NetSpec::new(actor_arch.to_vec()).activation(activation);
        let critic = NetSpec::new(critic_arch.to_vec()).activation(activation);
        let log_std = matches!(head, Head::Continuous { .. })
            .then(|| dev.tensor_from_vec(vec![gaussian.init_log_std; out], (out,)));
        let net = SharedActorCritic {
            encoder,
            trunk,
            actor: Mlp::new(&dev, feat, out, &actor, Activation::Identity, &mut init_rng)?,
            critic: Mlp::new(&dev, feat, 1, &critic, Activation::Identity, &mut init_rng)?,
            log_std,
            mean,
        };
        Ok(Self {
            dev,
            net,
            obs_dim,
            head,
            rng: ChaCha8Rng::seed_from_u64(seed.wrapping_add(super::EXPLORATION_STREAM)),
        })
    }

    /// Number of discrete actions (None for continuous actions).
    pub fn n_actions(&self) -> Option<usize> {
        match self.head {
            Head::Discrete { n } => Some(n),
            Head::Continuous { .. } => None,
        }
    }

    /// `n` observation rows as the network reads them, recording on `tape`
    /// (a pixel encoder reads the rows in place: no tensor of frames).
    pub fn obs_rows<'a, T: Tp>(
        &'a self,
        obs: &'a [f32],
        n: usize,
        tape: T,
    ) -> Result<Rows<'a, T>, AgentError> {
        if obs.len() != n * self.obs_dim {
            return Err(nn::NnError::shape(
                "observation rows",
                format!("{n} * {}", self.obs_dim),
                obs.len(),
            )
            .into());
        }
        Ok(Rows {
            dev: &self.dev,
            rows: obs,
            n,
            tape,
        })
    }

    /// The representation the heads read for `n` observations, without a
    /// tape: `n` rows of [`SharedActorCritic::representation_dim`] values.
    pub fn representation(&self, obs: &[f32], n: usize) -> Result<Vec<f32>, AgentError> {
        Ok(self
            .net
            .features(self.obs_rows(obs, n, NoneTape)?)?
            .as_vec())
    }

    fn std(&self) -> Vec<f32> {
        self.net
            .log_std
            .as_ref()
            .map(|l| l.as_vec().iter().map(|x| x.exp()).collect())
            .unwrap_or_default()
    }

    /// Actions (and log-probabilities when sampled) from the actor head's output rows.
    fn actions_from(&mut self, out: &[f32], explore: bool) -> (Actions, Option<Actions>, Vec<f32>) {
        match &self.head {
            Head::Discrete { n } => {
                let n = *n;
                let mut actions = Vec::with_capacity(out.len() / n);
                let mut log_probs = Vec::with_capacity(out.len() / n);
                let mut p = vec![0.0f32; n];
                for row in out.chunks_exact(n) {
                    // `row` holds log-probabilities.
                    p.iter_mut().zip(row).for_each(|(pi, &lp)| *pi = lp.exp());
                    let a = if explore {
                        sample(&p, &mut self.rng)
                    } else {
                        crate::fusion::smoothing::argmax(row)
                    };
                    actions.push(a);
                    log_probs.push(row[a]);
                }
                (Actions::Discrete(actions), None, log_probs)
            }
            Head::Continuous {
                low,
                high,
                scale,
                clip,
            } => {
                let d = low.len();
                let std = self.std();
                let mut a = out.to_vec();
                let mut log_probs = vec![0.0f32; out.len() / d];
                if explore {
                    let eps = normal(&mut self.rng, out.len());
                    let half_log_2pi = 0.5 * (2.0 * std::f32::consts::PI).ln();
                    for (i, (x, e)) in a.iter_mut().zip(&eps).enumerate() {
                        *x += std[i % d] * e;
                        log_probs[i / d] += -0.5 * e * e - std[i % d].ln() - half_log_2pi;
                    }
                }
                let env_actions = match scale {
                    Some(scale) => {
                        let mut env = a.clone();
                        scale.to_env_with(&mut env, *clip);
                        Some(Actions::Continuous(env))
                    }
                    None => clip.then(|| {
                        let bounded = |(i, &x): (usize, &f32)| x.clamp(low[i % d], high[i % d]);
                        Actions::Continuous(a.iter().enumerate().map(bounded).collect())
                    }),
                };
                (Actions::Continuous(a), env_actions, log_probs)
            }
        }
    }

    /// The actor head's output for acting: log-probabilities (discrete) or the mean (continuous).
    fn head_output(&self, x: Rows<'_, NoneTape>) -> Result<Vec<f32>, AgentError> {
        let out = self.net.logits(x)?;
        Ok(match self.head {
            Head::Discrete { .. } => nn::log_softmax(out).as_vec(),
            Head::Continuous { .. } => out.as_vec(),
        })
    }

    /// Greedy / mean (explore = false) or sampled actions, as the env takes them.
    pub fn act(&mut self, obs: &[f32], n: usize, explore: bool) -> Result<Actions, AgentError> {
        let out = self.head_output(self.obs_rows(obs, n, NoneTape)?)?;
        let (actions, env_actions, _) = self.actions_from(&out, explore);
        Ok(env_actions.unwrap_or(actions))
    }

    /// Sampled actions with `log pi(a|s)` and `V(s)`.
    pub fn act_rollout(&mut self, obs: &[f32], n: usize) -> Result<RolloutStep, AgentError> {
        let (out, values) = self
            .net
            .logits_and_value(self.obs_rows(obs, n, NoneTape)?)?;
        let out = match self.head {
            Head::Discrete { .. } => nn::log_softmax(out).as_vec(),
            Head::Continuous { .. } => out.as_vec(),
        };
        let (actions, env_actions, log_probs) = self.actions_from(&out, true);
        Ok(RolloutStep {
            actions,
            env_actions,
            log_probs,
            values: values.as_vec(),
        })
    }

    /// `V(s)` for each row of `obs`.
    pub fn values(&self, obs: &[f32], n: usize) -> Result<Vec<f32>, AgentError> {
        Ok(self.net.value(self.obs_rows(obs, n, NoneTape)?)?.as_vec())
    }

    /// `(log pi(a|s), H[pi(.|s)], V(s))` of a minibatch's stored actions, on a
    /// new tape (one pass through the shared representation).
    pub fn evaluate(&self, b: &RolloutBatch) -> Result<(Taped1, Taped1, Taped1), AgentError> {
        let obs = self.obs_rows(&b.obs, b.len, OwnedTape::default())?;
        let (out, values) = self.net.logits_and_value(obs)?;
        let (logp, entropy) = match &self.head {
            Head::Discrete { .. } => {
                let entropy = nn::entropy(out.with_empty_tape());
                (
                    nn::gather(nn::log_softmax(out), &b.actions_discrete)?,
                    entropy,
                )
            }
            Head::Continuous { low, .. } => {
                let (n, d) = (b.len, low.len());
                let log_std = self
                    .net
                    .log_std
                    .as_ref()
                    .expect("continuous head has a log-std")
                    .retaped::<OwnedTape<f32, Cpu>>();
                let log_std = log_std.broadcast_like::<_, Axis<0>>(&(n, d));
                let half_log_2pi = 0.5 * (2.0 * std::f32::consts::PI).ln();
                let actions = self.dev.tensor_from_vec(b.actions.clone(), (n, d));
                let inv_std = log_std.with_empty_tape().negate().exp();
                let z = (out.negate() + actions) * inv_std;
                let logp = (z.square() * -0.5 - log_std.with_empty_tape() - half_log_2pi)
                    .sum::<(usize,), Axis<1>>();
                let entropy = (log_std + (0.5 + half_log_2pi)).sum::<(usize,), Axis<1>>();
                (logp, entropy)
            }
        };
        Ok((logp, entropy, values))
    }
}

/// Samples an index from the probability vector `p` (inverse CDF).
fn sample<R: Rng>(p: &[f32], rng: &mut R) -> usize {
    let u: f32 = rng.gen();
    let mut acc = 0.0;
    for (i, &pi) in p.iter().enumerate() {
        acc += pi;
        if u < acc {
            return i;
        }
    }
    p.iter().rposition(|&x| x > 0.0).unwrap_or(0)
}

impl crate::checkpoint::Persist for PgPolicy {
    /// The shared network and the sampling RNG.
    fn persist(
        &mut self,
        ar: &mut crate::checkpoint::Archive,
    ) -> Result<(), crate::checkpoint::CheckpointError> {
        crate::nn::persist_params(ar, "net", &mut self.net)?;
        ar.section("rng", &mut self.rng)
    }
}

#[cfg(test)]
mod gaussian_tests;
