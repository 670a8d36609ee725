//! Agents: DQN (+ double, dueling, HI), PPO (+ HI), A2C, SAC (+ HI), TD3
//! (+ HI) and DDPG, and the registry that names them ([`algorithms`]).
//!
//! Each agent file reads top to bottom like a CleanRL script: one documented
//! hyperparameter struct with defaults (XuanCe's, the paper's code base), the
//! networks, then the update in plain view, with metrics set by their
//! declared names ([`MetricSet`]). The environment loop is not in the agent:
//! `run::train` drives off-policy agents through [`OffPolicyAgent`] and
//! on-policy ones through [`OnPolicyAgent`], so there is one loop of each
//! kind.

pub mod a2c;
mod actor_critic;
pub mod beta;
pub mod concepts;
pub mod continuous;
pub mod ddpg;
pub mod dqn;
pub mod env_presets;
mod family;
pub mod hi_discrete;
#[cfg(test)]
mod hi_fixtures;
mod hi_option;
mod metrics;
pub mod pixels;
pub mod ppo;
mod preset;
pub mod provenance;
mod registry;
pub mod sac;
pub mod td3;

pub use family::{no_env_check, AnyAgent, BuildError, Family, FamilyOps};
pub(crate) use metrics::metric_set;
pub use metrics::{AgentMetrics, MetricSet, Metrics};
pub use preset::Preset;
pub use registry::{algorithm, algorithms, build, check, hi_pairs, ActionSupport, Algorithm};

use crate::buffer::{AdvNorm, Batch as ReplayBatch, RolloutBuffer};
use crate::checkpoint::{Archive, CheckpointError};
use crate::config::ConfigError;

/// Seed offsets of the independent random streams derived from a run seed,
/// so that adding the HI layer (K-means) never shifts the baseline's streams.
pub(crate) const EXPLORATION_STREAM: u64 = 0x9E37_79B9;
pub(crate) const SHUFFLE_STREAM: u64 = 0x7F4A_7C15;
pub(crate) const KMEANS_STREAM: u64 = 0x5851_F42D_4C95_7F2D;

/// A list of layer sizes that may be empty (no layers), every size >= 1.
pub fn validate_layer_sizes(field: &'static str, arch: &[usize]) -> Result<(), ConfigError> {
    crate::config::check(
        arch.iter().all(|&h| h >= 1),
        field,
        format!("{arch:?}"),
        "a list of sizes >= 1 (empty: none)",
    )
}

/// A hidden-layer list: at least one layer, every size >= 1.
pub fn validate_net_arch(field: &'static str, arch: &[usize]) -> Result<(), ConfigError> {
    crate::config::check(
        !arch.is_empty() && arch.iter().all(|&h| h >= 1),
        field,
        format!("{arch:?}"),
        "a non-empty list of sizes >= 1",
    )
}

/// Errors an agent can raise while acting or learning.
#[derive(Debug, thiserror::Error)]
pub enum AgentError {
    /// A network error (shapes, parameters).
    #[error("network: {0}")]
    Nn(#[from] crate::nn::NnError),
    /// Concept formation failed (e.g. K larger than the warm-up sample).
    #[error("concepts: {0}")]
    Concept(#[from] crate::concept::ConceptError),
    /// A belief update failed.
    #[error("belief: {0}")]
    Belief(#[from] crate::belief::BeliefError),
    /// A buffer error.
    #[error("buffer: {0}")]
    Buffer(#[from] crate::buffer::BufferError),
    /// A fusion or smoothing error.
    #[error("fusion: {0}")]
    Fusion(#[from] crate::fusion::FusionError),
    /// A loss or value became NaN or infinite: the run stops here.
    #[error("{what} is not finite at env step {step}")]
    Diverged { what: &'static str, step: u64 },
    /// The hyperparameters do not fit the environment (an agent's
    /// constructor checks its [`Checked`](crate::config::Checked)
    /// parameters against the observation and action shapes it is given;
    /// [`check`] does the same before a run).
    #[error("configuration: {0}")]
    Config(#[from] ConfigError),
    /// Concepts were to be fitted (`concept_source = "expert"`) on an
    /// agent that forms none.
    #[error(
        "{agent} has no concepts to fit: only the HI algorithms (hi-dqn, hi-ppo, hi-sac, \
         hi-td3) form concepts"
    )]
    NoConcepts {
        /// The agent, e.g. "DQN without HI".
        agent: &'static str,
    },
    /// The environment's action space is not one the agent acts in.
    #[error("{agent} needs {needed} action space, got {got}")]
    UnsupportedActionSpace {
        /// The agent, e.g. "a continuous agent".
        agent: &'static str,
        /// The kind of space it needs, e.g. "a Discrete".
        needed: &'static str,
        /// The environment's action space.
        got: String,
    },
    /// An observation shape that is neither a vector nor an image.
    #[error(
        "observation shape {shape:?} is neither a vector nor an image ([height, width, channels] \
         or [channels, height, width], at most 4 channels)"
    )]
    UnsupportedObservationShape {
        /// The environment's observation shape.
        shape: Vec<usize>,
    },
}

/// Actions for a batch of environments.
#[derive(Debug, Clone, PartialEq)]
pub enum Actions {
    /// One index per environment.
    Discrete(Vec<usize>),
    /// `n_envs * action_dim` values, row-major, in the env's own bounds.
    Continuous(Vec<f32>),
}

/// Running normalisation the loop applies for an agent.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Normalization {
    /// Normalise observations.
    pub obs: bool,
    /// Scale rewards by the running std of the discounted return.
    pub reward: bool,
    /// Clip of normalised values.
    pub clip: f64,
    /// Discount of the return used for reward scaling.
    pub gamma: f64,
}

impl Default for Normalization {
    fn default() -> Self {
        Self {
            obs: false,
            reward: false,
            clip: 10.0,
            gamma: 0.99,
        }
    }
}

/// Returns `Diverged` unless `x` is finite.
pub fn ensure_finite(x: f32, what: &'static str, step: u64) -> Result<f32, AgentError> {
    if x.is_finite() {
        Ok(x)
    } else {
        Err(AgentError::Diverged { what, step })
    }
}

/// What every agent can do: act on a batch of (normalised) observations.
pub trait Policy {
    /// Actions for `obs` (`n * obs_dim`, row-major). `explore = false` is the
    /// deterministic evaluation policy (greedy, or the mean action).
    fn act(
        &mut self,
        obs: &[f32],
        n: usize,
        explore: bool,
        step: u64,
    ) -> Result<Actions, AgentError>;

    /// The latest training metrics.
    fn metrics(&self) -> &Metrics;

    /// Whether and how the loop normalises observations and rewards with
    /// running statistics (SB3's VecNormalize). Default: not at all.
    fn normalization(&self) -> Normalization {
        Normalization::default()
    }
}

/// What training needs of an agent beyond acting: checkpoints and warm starts.
pub trait Learner {
    /// The networks only (online and target, in a fixed order): what a warm
    /// start copies from a pretrained agent. Networks of another shape are a
    /// named mismatch.
    fn persist_networks(&mut self, ar: &mut Archive) -> Result<(), CheckpointError>;

    /// The same networks by name (`q`, `q_target`, `actor`, `critic`, ...),
    /// in the order of [`Learner::persist_networks`], for export to and
    /// import from `.safetensors` ([`crate::nn::safetensors`]).
    fn networks(&mut self) -> Vec<(&'static str, &mut dyn crate::nn::Exportable)>;

    /// Everything that evolves during training, for an exact resume:
    /// networks, optimiser states, RNG streams, the HI layer (warm-up sample,
    /// concepts, beliefs), counters and the latest metrics.
    fn persist_state(&mut self, ar: &mut Archive) -> Result<(), CheckpointError>;

    /// Fits the HI concepts now on `states` (`n * obs_dim`) instead of the
    /// agent's own warm-up states (`concept_source = "expert"`). Agents
    /// without a concept layer return an error.
    fn fit_concepts(&mut self, states: &[f32]) -> Result<(), AgentError> {
        let _ = states;
        Err(AgentError::NoConcepts {
            agent: "this algorithm",
        })
    }
}

/// How an off-policy agent wants to be driven (XuanCe semantics, docs/method.md §3.10).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OffPolicySchedule {
    /// Parallel environments; one loop iteration steps each once.
    pub n_envs: usize,
    /// Replay capacity in transitions.
    pub buffer_size: usize,
    /// Minibatch size.
    pub batch_size: usize,
    /// Env steps (over all envs) before the first update.
    pub learning_starts: u64,
    /// Loop iterations between training phases.
    pub train_freq: u64,
    /// Gradient steps per training phase.
    pub gradient_steps: usize,
}

/// The [`OffPolicySchedule`] of a hyperparameter struct with the six
/// same-named fields (`n_envs`, `buffer_size`, `batch_size`,
/// `learning_starts`, `train_freq`, `gradient_steps`).
macro_rules! off_policy_schedule {
    ($p:expr) => {
        $crate::agent::OffPolicySchedule {
            n_envs: $p.n_envs,
            buffer_size: $p.buffer_size,
            batch_size: $p.batch_size,
            learning_starts: $p.learning_starts,
            train_freq: $p.train_freq,
            gradient_steps: $p.gradient_steps,
        }
    };
}
pub(crate) use off_policy_schedule;

/// An off-policy agent: the loop owns the replay buffer and calls
/// [`observe`](Self::observe) after every vector step and
/// [`update`](Self::update) on the schedule.
pub trait OffPolicyAgent: Policy + Learner + Send {
    /// The driving schedule.
    fn schedule(&self) -> OffPolicySchedule;

    /// Sees the transitions of one vector step: `obs` are the states acted
    /// on, `actions` what was done (HI agents update their beliefs here).
    fn observe(&mut self, _obs: &[f32], _actions: &Actions, _step: u64) -> Result<(), AgentError> {
        Ok(())
    }

    /// One gradient step on a sampled minibatch.
    fn update(&mut self, batch: &ReplayBatch, step: u64) -> Result<(), AgentError>;
}

/// How an on-policy agent wants to be driven.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OnPolicySchedule {
    /// Parallel environments.
    pub n_envs: usize,
    /// Steps per environment per rollout (the horizon).
    pub n_steps: usize,
    /// Discount.
    pub gamma: f32,
    /// GAE lambda.
    pub gae_lambda: f32,
    /// Advantage normalisation.
    pub adv_norm: AdvNorm,
}

/// One step of a rollout as the agent computed it.
#[derive(Debug, Clone, PartialEq)]
pub struct RolloutStep {
    /// The actions sampled (stored in the rollout buffer).
    pub actions: Actions,
    /// The actions as the env takes them, when they differ (clipped to the
    /// bounds, or mapped onto them from `[-1, 1]` units).
    pub env_actions: Option<Actions>,
    /// Log-probability of each env's action under the rollout policy.
    pub log_probs: Vec<f32>,
    /// Value estimate of each env's state.
    pub values: Vec<f32>,
}

/// An on-policy agent: the loop owns the rollout buffer.
pub trait OnPolicyAgent: Policy + Learner + Send {
    /// The driving schedule.
    fn schedule(&self) -> OnPolicySchedule;

    /// Samples actions for a rollout step with their log-probabilities and values.
    fn act_rollout(&mut self, obs: &[f32], n: usize, step: u64) -> Result<RolloutStep, AgentError>;

    /// Value estimates of `obs` (bootstrap of truncated episodes and of the last step).
    fn values(&mut self, obs: &[f32], n: usize) -> Result<Vec<f32>, AgentError>;

    /// Sees the (state, action) pairs of one vector step (HI belief counts).
    fn observe(&mut self, _obs: &[f32], _actions: &Actions, _step: u64) -> Result<(), AgentError> {
        Ok(())
    }

    /// Learns from a full rollout whose advantages and returns are computed.
    fn update(&mut self, rollout: &RolloutBuffer, step: u64) -> Result<(), AgentError>;
}
