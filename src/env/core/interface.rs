//! The environment interface, [`Env`]: `reset(seed) -> obs`,
//! `step(action) -> Step`, mirroring Gymnasium 1.4.0's
//! `gymnasium/core.py::Env`, with the order checks of
//! `wrappers/common.py::OrderEnforcing` built in.

use super::{Action, EnvError, Frame, Pcg64, Space, Step, StepOutcome};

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
    /// env that was never seeded, seeds it with [`DEFAULT_SEED`](super::DEFAULT_SEED).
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

    /// The time limit applied by a [`TimeLimit`](super::TimeLimit) wrapper, if any.
    fn max_episode_steps(&self) -> Option<usize> {
        None
    }

    /// The RNG for checkpoints: `Ok(None)` on an env never reset. An env's
    /// state is its RNG before the episode's reset plus the episode's
    /// actions, which [`VecEnv`](super::VecEnv) records and replays; envs that cannot be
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
