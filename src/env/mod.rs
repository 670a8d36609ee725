//! Environments with Gymnasium 1.4.0 semantics.
//!
//! - [`Env`]: the interface (`reset(seed) -> obs`, `step(action) -> Step`),
//!   mirroring `gymnasium/core.py::Env`, with the order checks of
//!   `wrappers/common.py::OrderEnforcing` built in: stepping before `reset`
//!   or after `terminated`/`truncated` is an [`EnvError`].
//! - [`make`]: the registry by Gymnasium id; each env comes wrapped in its
//!   registered [`TimeLimit`].
//! - [`classic`]: CartPole-v1, Acrobot-v1, MountainCar-v0,
//!   MountainCarContinuous-v0 and Pendulum-v1, matching Gymnasium step for step
//!   (see `docs/environments.md`).
//! - [`VecEnv`]: N synchronous copies with same-step autoreset; [`VecNormalize`]:
//!   SB3-style observation and reward normalisation on top of it.
//! - [`seeding`]: NumPy `SeedSequence` + `PCG64`, so `reset(Some(s))` gives the
//!   same initial state as Gymnasium's `reset(seed=s)`.
//!
//! Typical agent use:
//!
//! ```
//! use hirl::env::{VecEnv, VecNormalize, NormalizeConfig, VecActions};
//! let venv = VecEnv::make("CartPole-v1", 4).unwrap();
//! let mut env = VecNormalize::new(venv, NormalizeConfig::default()).unwrap();
//! let obs = env.reset(Some(123)).unwrap(); // 4 x 4 f32, row-major
//! assert_eq!(obs.len(), 16);
//! let out = env.step(VecActions::Discrete(&[0, 1, 0, 1])).unwrap();
//! assert_eq!(out.rewards.len(), 4);
//! ```

pub mod backends;
pub mod box2d;
pub mod car_racing;
pub mod classic;
mod error;
mod frame;
pub mod mujoco;
mod normalize;
mod registration;
mod registry;
pub mod seeding;
mod space;
mod time_limit;
mod vec_env;
pub mod ziggurat;

pub use backends::gym;
pub use classic::{
    Acrobot, AcrobotEnv, CartPole, CartPoleEnv, Classic, Dynamics, MountainCar,
    MountainCarContinuous, MountainCarContinuousEnv, MountainCarEnv, Pendulum, PendulumEnv,
};
pub use error::EnvError;
pub use frame::Frame;
pub use normalize::{NormalizeConfig, NormalizeStats, RunningMeanStd, VecNormalize};
pub use registration::{Maker, Physics, Registration};
pub use registry::{
    check as check_env, ids, make, make_vec, make_with, missing_setup, registration, registrations,
    setup_script, spec, spec_with, specs, EnvOptions, EnvSpec,
};
pub use seeding::{Pcg64, SeedSequence, DEFAULT_SEED};
pub use space::Space;
pub use time_limit::TimeLimit;
pub use vec_env::{EpisodeRecord, Ledger, ReplayTape, VecActions, VecBackend, VecEnv, VecStep};
pub use ziggurat::standard_normal;

/// An action passed to [`Env::step`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Action<'a> {
    /// An index into a `Discrete` space.
    Discrete(usize),
    /// A vector for a `Box` space (float32 like Gymnasium's action dtype).
    Continuous(&'a [f32]),
}

impl Action<'_> {
    /// `"discrete"` or `"continuous"`.
    #[must_use]
    pub fn kind(&self) -> &'static str {
        match self {
            Action::Discrete(_) => "discrete",
            Action::Continuous(_) => "continuous",
        }
    }
}

/// Reward and end flags of one step (the allocation-free part of [`Step`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepOutcome {
    /// Reward of the step.
    pub reward: f64,
    /// The MDP reached a terminal state (do not bootstrap).
    pub terminated: bool,
    /// The episode was cut by a time limit (bootstrap from the final obs).
    pub truncated: bool,
}

impl StepOutcome {
    /// `terminated || truncated`.
    #[must_use]
    pub fn done(&self) -> bool {
        self.terminated || self.truncated
    }
}

/// Result of [`Env::step`]: Gymnasium's `(obs, reward, terminated, truncated)`.
#[derive(Debug, Clone, PartialEq)]
pub struct Step {
    /// Observation after the step.
    pub obs: Vec<f32>,
    /// Reward of the step.
    pub reward: f64,
    /// The MDP reached a terminal state.
    pub terminated: bool,
    /// The episode was cut by a time limit.
    pub truncated: bool,
}

impl Step {
    /// `terminated || truncated`.
    #[must_use]
    pub fn done(&self) -> bool {
        self.terminated || self.truncated
    }
}

/// A Gymnasium-style environment.
///
/// Implementors provide the allocation-free [`Env::reset_into`] and
/// [`Env::step_into`]; [`Env::reset`] and [`Env::step`] allocate the obs.
///
/// Order rules (Gymnasium's `OrderEnforcing`, made stricter): `step` before
/// the first `reset` is [`EnvError::ResetNeeded`]; `step` after a step that
/// returned `terminated` or `truncated` is [`EnvError::EpisodeEnded`]
/// (Gymnasium only warns there).
pub trait Env: Send {
    /// Gymnasium id, e.g. `"CartPole-v1"`.
    fn id(&self) -> &str;
    /// Observation space.
    fn observation_space(&self) -> &Space;
    /// Action space.
    fn action_space(&self) -> &Space;

    /// Gymnasium's shape of one observation (default: a flat vector;
    /// images such as `[96, 96, 3]` from bridged envs), row-major in the
    /// observation buffer.
    fn observation_shape(&self) -> Vec<usize> {
        vec![self.observation_space().dim()]
    }

    /// Whether observations are uint8 images (values 0..=255 as f32), which
    /// replay buffers may keep as bytes.
    fn observation_is_u8(&self) -> bool {
        false
    }

    /// Starts an episode and writes the initial observation into `obs`
    /// (length `observation_space().dim()`).
    ///
    /// `Some(seed)` re-creates the RNG exactly as Gymnasium's
    /// `reset(seed=seed)`; `None` continues the current RNG stream, or, on an
    /// env that was never seeded, seeds it with [`DEFAULT_SEED`].
    fn reset_into(&mut self, seed: Option<u64>, obs: &mut [f32]) -> Result<(), EnvError>;

    /// Applies `action` and writes the next observation into `obs`.
    fn step_into(&mut self, action: Action<'_>, obs: &mut [f32]) -> Result<StepOutcome, EnvError>;

    /// [`Env::reset_into`] returning a fresh vector.
    fn reset(&mut self, seed: Option<u64>) -> Result<Vec<f32>, EnvError> {
        let mut obs = vec![0.0; self.observation_space().dim()];
        self.reset_into(seed, &mut obs)?;
        Ok(obs)
    }

    /// [`Env::step_into`] returning a [`Step`].
    fn step(&mut self, action: Action<'_>) -> Result<Step, EnvError> {
        let mut obs = vec![0.0; self.observation_space().dim()];
        let o = self.step_into(action, &mut obs)?;
        Ok(Step {
            obs,
            reward: o.reward,
            terminated: o.terminated,
            truncated: o.truncated,
        })
    }

    /// The internal (unwrapped) state as float64 values, Gymnasium's
    /// `env.unwrapped.state`, if the environment exposes one.
    fn state(&self) -> Option<Vec<f64>> {
        None
    }

    /// Starts an episode from `state` instead of a random one, as if `reset`
    /// had produced it (the RNG is untouched, a time limit restarts its count)
    /// and returns the observation of that state.
    fn set_state(&mut self, state: &[f64]) -> Result<Vec<f32>, EnvError> {
        let _ = state;
        Err(EnvError::Unsupported {
            env: self.id().to_string(),
            what: "set_state",
        })
    }

    /// The time limit applied by a [`TimeLimit`] wrapper, if any.
    fn max_episode_steps(&self) -> Option<usize> {
        None
    }

    /// The RNG for checkpoints: `Ok(None)` on an env never reset. An env's
    /// state is its RNG before the episode's reset plus the episode's
    /// actions, which [`VecEnv`] records and replays; envs that cannot be
    /// restored that way keep this default error.
    fn rng_state(&self) -> Result<Option<Pcg64>, EnvError> {
        Err(EnvError::Unsupported {
            env: self.id().to_string(),
            what: "checkpoints",
        })
    }

    /// Replaces the RNG (see [`Env::rng_state`]); the next `reset(None)`
    /// continues from it.
    fn set_rng_state(&mut self, rng: Option<Pcg64>) -> Result<(), EnvError> {
        let _ = rng;
        Err(EnvError::Unsupported {
            env: self.id().to_string(),
            what: "checkpoints",
        })
    }

    /// The current picture of the environment as RGB (Gymnasium's
    /// `render()` with `render_mode="rgb_array"`), after a reset. Envs that
    /// draw nothing keep this default error.
    fn render_rgb(&mut self) -> Result<Frame, EnvError> {
        Err(EnvError::Unsupported {
            env: self.id().to_string(),
            what: "rendering",
        })
    }
}

impl std::fmt::Debug for dyn Env + '_ {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Env({})", self.id())
    }
}

impl<E: Env + ?Sized> Env for Box<E> {
    fn id(&self) -> &str {
        (**self).id()
    }
    fn observation_space(&self) -> &Space {
        (**self).observation_space()
    }
    fn action_space(&self) -> &Space {
        (**self).action_space()
    }
    fn observation_shape(&self) -> Vec<usize> {
        (**self).observation_shape()
    }
    fn observation_is_u8(&self) -> bool {
        (**self).observation_is_u8()
    }
    fn reset_into(&mut self, seed: Option<u64>, obs: &mut [f32]) -> Result<(), EnvError> {
        (**self).reset_into(seed, obs)
    }
    fn step_into(&mut self, action: Action<'_>, obs: &mut [f32]) -> Result<StepOutcome, EnvError> {
        (**self).step_into(action, obs)
    }
    fn reset(&mut self, seed: Option<u64>) -> Result<Vec<f32>, EnvError> {
        (**self).reset(seed)
    }
    fn step(&mut self, action: Action<'_>) -> Result<Step, EnvError> {
        (**self).step(action)
    }
    fn state(&self) -> Option<Vec<f64>> {
        (**self).state()
    }
    fn set_state(&mut self, state: &[f64]) -> Result<Vec<f32>, EnvError> {
        (**self).set_state(state)
    }
    fn max_episode_steps(&self) -> Option<usize> {
        (**self).max_episode_steps()
    }
    fn rng_state(&self) -> Result<Option<Pcg64>, EnvError> {
        (**self).rng_state()
    }
    fn set_rng_state(&mut self, rng: Option<Pcg64>) -> Result<(), EnvError> {
        (**self).set_rng_state(rng)
    }
    fn render_rgb(&mut self) -> Result<Frame, EnvError> {
        (**self).render_rgb()
    }
}

/// Checks that an output buffer has the observation length.
pub(crate) fn check_buffer(obs: &[f32], expected: usize) -> Result<(), EnvError> {
    if obs.len() == expected {
        Ok(())
    } else {
        Err(EnvError::BufferLength {
            what: "observation",
            got: obs.len(),
            expected,
        })
    }
}
