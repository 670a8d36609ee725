//! [`GymEnv`]: one Gymnasium environment in a Python worker, behind the
//! crate's [`Env`] trait (Gymnasium 1.4.0 `core.py::Env` semantics with the
//! crate's order rules: `ResetNeeded`, `EpisodeEnded`).

use std::cell::RefCell;

use super::{GymBatch, GymConfig};
use crate::env::{
    check_buffer, Action, Env, EnvError, Frame, Pcg64, Space, StepOutcome, VecActions, DEFAULT_SEED,
};

/// One bridged environment (see the module doc of [`crate::env::gym`]).
pub struct GymEnv {
    /// `RefCell`: `Env::rng_state` takes `&self` but asks the worker.
    batch: RefCell<GymBatch>,
    observation_space: Space,
    action_space: Space,
    name: String,
    reset_done: bool,
    ended: Option<(bool, bool)>,
    seeded: bool,
}

impl std::fmt::Debug for GymEnv {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("GymEnv").field("id", &self.name).finish()
    }
}

impl GymEnv {
    /// `gym.make(id, **kwargs)` in a new worker (see [`GymConfig::new`]).
    pub fn new(id: &str, kwargs: Option<&serde_json::Value>) -> Result<Self, EnvError> {
        GymConfig::new(id, kwargs)?.make()
    }

    pub(crate) fn start(cfg: &GymConfig) -> Result<Self, EnvError> {
        let batch = GymBatch::start(cfg, 1)?;
        Ok(Self {
            observation_space: batch.observation_space().clone(),
            action_space: batch.action_space().clone(),
            name: batch.name().to_string(),
            batch: RefCell::new(batch),
            reset_done: false,
            ended: None,
            seeded: false,
        })
    }

    /// Shape of an observation as Gymnasium gives it (e.g. `[4, 84, 84]`);
    /// observations here are that array flattened in C order.
    #[must_use]
    pub fn observation_shape(&self) -> Vec<usize> {
        self.batch.borrow().obs_shape().to_vec()
    }

    /// Whether observations are uint8 images (values 0..=255 as f32).
    #[must_use]
    pub fn observation_is_u8(&self) -> bool {
        self.batch.borrow().obs_is_u8()
    }

    /// Package versions the worker runs (python, numpy, gymnasium, ...).
    #[must_use]
    pub fn versions(&self) -> serde_json::Map<String, serde_json::Value> {
        self.batch.borrow().versions().clone()
    }

    /// OS process id of the worker.
    #[must_use]
    pub fn worker_pid(&self) -> u32 {
        self.batch.borrow().worker_pids()[0]
    }

    /// Test hook: makes the worker exit at once (status 3), as a crashing
    /// simulator would.
    #[doc(hidden)]
    pub fn debug_crash_worker(&mut self) {
        self.batch.get_mut().debug_crash();
    }
}

impl Env for GymEnv {
    fn id(&self) -> &str {
        &self.name
    }

    fn observation_space(&self) -> &Space {
        &self.observation_space
    }

    fn action_space(&self) -> &Space {
        &self.action_space
    }

    fn observation_shape(&self) -> Vec<usize> {
        GymEnv::observation_shape(self)
    }
    fn observation_is_u8(&self) -> bool {
        GymEnv::observation_is_u8(self)
    }

    fn reset_into(&mut self, seed: Option<u64>, obs: &mut [f32]) -> Result<(), EnvError> {
        check_buffer(obs, self.observation_space.dim())?;
        let seed = match (seed, self.seeded) {
            (None, false) => Some(DEFAULT_SEED),
            (s, _) => s,
        };
        self.reset_done = false;
        self.batch.get_mut().reset(&[seed], obs)?;
        self.seeded = true;
        self.reset_done = true;
        self.ended = None;
        Ok(())
    }

    fn step_into(&mut self, action: Action<'_>, obs: &mut [f32]) -> Result<StepOutcome, EnvError> {
        check_buffer(obs, self.observation_space.dim())?;
        if !self.reset_done {
            return Err(EnvError::ResetNeeded {
                env: self.name.clone(),
            });
        }
        if let Some((terminated, truncated)) = self.ended {
            return Err(EnvError::EpisodeEnded {
                env: self.name.clone(),
                terminated,
                truncated,
            });
        }
        self.action_space.check_action(&self.name, action)?;
        let discrete;
        let actions = match action {
            Action::Discrete(a) => {
                discrete = [a];
                VecActions::Discrete(&discrete)
            }
            Action::Continuous(a) => VecActions::Continuous(a),
        };
        let out = match self.batch.get_mut().step(actions, false, obs) {
            Ok(o) => o,
            Err(e) => {
                self.reset_done = false;
                return Err(e);
            }
        };
        let o = StepOutcome {
            reward: out.rewards[0],
            terminated: out.terminated[0],
            truncated: out.truncated[0],
        };
        if o.done() {
            self.ended = Some((o.terminated, o.truncated));
        }
        Ok(o)
    }

    fn max_episode_steps(&self) -> Option<usize> {
        self.batch.borrow().max_episode_steps()
    }

    fn rng_state(&self) -> Result<Option<Pcg64>, EnvError> {
        let mut b = self.batch.borrow_mut();
        if !b.checkpoints() {
            return Err(EnvError::Unsupported {
                env: self.name.clone(),
                what: "checkpoints",
            });
        }
        if !self.seeded {
            return Ok(None);
        }
        b.rng_states()?.remove(0)
    }

    fn set_rng_state(&mut self, rng: Option<Pcg64>) -> Result<(), EnvError> {
        self.batch
            .get_mut()
            .set_rng_states(std::slice::from_ref(&rng))?;
        self.seeded = rng.is_some();
        Ok(())
    }

    /// Gymnasium's `env.render()`: the env must be made with the kwarg
    /// `render_mode="rgb_array"` (the worker's error says so otherwise).
    fn render_rgb(&mut self) -> Result<Frame, EnvError> {
        if !self.reset_done {
            return Err(EnvError::ResetNeeded {
                env: self.name.clone(),
            });
        }
        let mut frames = self.batch.get_mut().frames()?;
        Ok(frames.remove(0))
    }
}
