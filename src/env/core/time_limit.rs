//! `TimeLimit` wrapper, mirroring Gymnasium 1.4.0
//! `wrappers/common.py::TimeLimit`: after the inner step, `truncated` is set
//! when the number of steps since `reset` reaches `max_episode_steps`;
//! `terminated` is left alone, so both can be true on the last step.

use super::{check_buffer, Action, Env, EnvError, Space, StepOutcome};

/// Truncates episodes after `max_episode_steps` steps.
#[derive(Debug, Clone)]
pub struct TimeLimit<E: Env> {
    inner: E,
    max_episode_steps: usize,
    elapsed: usize,
    /// `Some(terminated)` once the episode has ended through this wrapper.
    ended: Option<bool>,
}

impl<E: Env> TimeLimit<E> {
    /// Wraps `inner`; the `max_episode_steps`-th step returns
    /// `truncated = true`. Errors if `max_episode_steps` is 0.
    pub fn new(inner: E, max_episode_steps: usize) -> Result<Self, EnvError> {
        if max_episode_steps == 0 {
            return Err(EnvError::InvalidConfig {
                field: "max_episode_steps",
                value: "0".into(),
                allowed: ">= 1",
            });
        }
        Ok(Self {
            inner,
            max_episode_steps,
            elapsed: 0,
            ended: None,
        })
    }

    /// Steps taken since the last reset.
    #[must_use]
    pub fn elapsed_steps(&self) -> usize {
        self.elapsed
    }

    /// The wrapped environment.
    #[must_use]
    pub fn inner(&self) -> &E {
        &self.inner
    }

    /// Unwraps.
    #[must_use]
    pub fn into_inner(self) -> E {
        self.inner
    }
}

impl<E: Env> Env for TimeLimit<E> {
    fn id(&self) -> &str {
        self.inner.id()
    }

    fn observation_space(&self) -> &Space {
        self.inner.observation_space()
    }

    fn observation_shape(&self) -> Vec<usize> {
        self.inner.observation_shape()
    }
    fn observation_is_u8(&self) -> bool {
        self.inner.observation_is_u8()
    }

    fn action_space(&self) -> &Space {
        self.inner.action_space()
    }

    fn reset_into(&mut self, seed: Option<u64>, obs: &mut [f32]) -> Result<(), EnvError> {
        self.inner.reset_into(seed, obs)?;
        self.elapsed = 0;
        self.ended = None;
        Ok(())
    }

    #[inline]
    fn step_into(&mut self, action: Action<'_>, obs: &mut [f32]) -> Result<StepOutcome, EnvError> {
        if let Some(terminated) = self.ended {
            return Err(EnvError::EpisodeEnded {
                env: self.inner.id().to_string(),
                terminated,
                truncated: true,
            });
        }
        check_buffer(obs, self.inner.observation_space().dim())?;
        let mut out = self.inner.step_into(action, obs)?;
        self.elapsed += 1;
        if self.elapsed >= self.max_episode_steps {
            out.truncated = true;
            self.ended = Some(out.terminated);
        }
        Ok(out)
    }

    fn state(&self) -> Option<Vec<f64>> {
        self.inner.state()
    }

    fn set_state(&mut self, state: &[f64]) -> Result<Vec<f32>, EnvError> {
        let obs = self.inner.set_state(state)?;
        self.elapsed = 0;
        self.ended = None;
        Ok(obs)
    }

    fn max_episode_steps(&self) -> Option<usize> {
        Some(self.max_episode_steps)
    }

    fn rng_state(&self) -> Result<Option<super::Pcg64>, EnvError> {
        self.inner.rng_state()
    }

    fn set_rng_state(&mut self, rng: Option<super::Pcg64>) -> Result<(), EnvError> {
        self.inner.set_rng_state(rng)
    }

    fn render_rgb(&mut self) -> Result<super::Frame, EnvError> {
        self.inner.render_rgb()
    }
}
