//! The five classic-control environments of Gymnasium 1.4.0
//! (`gymnasium/envs/classic_control/`), each split into a physics type that
//! implements [`Dynamics`] and the generic [`Classic`] env that adds seeding,
//! action checks and the reset/step order rules.
//!
//! The arithmetic follows `docs/environments.md` to the bit: the same
//! grouping of operations, libm `pow(x, 2.0)` where NumPy calls `pow`
//! ([`pow2`]), float32 where NumPy 2 computes in float32, and no fused
//! multiply-add.

mod acrobot;
mod cartpole;
mod mountain_car;
mod mountain_car_continuous;
mod pendulum;

pub use acrobot::{Acrobot, AcrobotDynamics};
pub use cartpole::{CartPole, CartPoleIntegrator};
pub use mountain_car::MountainCar;
pub use mountain_car_continuous::MountainCarContinuous;
pub use pendulum::Pendulum;

use crate::env::Pcg64;
use crate::env::{check_buffer, Action, Env, EnvError, Space, StepOutcome};

/// CartPole-v1 without time limit.
pub type CartPoleEnv = Classic<CartPole>;
/// Acrobot-v1 without time limit.
pub type AcrobotEnv = Classic<Acrobot>;
/// MountainCar-v0 without time limit.
pub type MountainCarEnv = Classic<MountainCar>;
/// MountainCarContinuous-v0 without time limit.
pub type MountainCarContinuousEnv = Classic<MountainCarContinuous>;
/// Pendulum-v1 without time limit.
pub type PendulumEnv = Classic<Pendulum>;

/// C `pow(x, 2.0)`, which is what NumPy's float64 scalar `x**2` calls.
///
/// It differs from `x * x` by 1 ulp for about 0.09% of inputs on glibc 2.36.
/// The exponent goes through `black_box` because LLVM rewrites `pow(x, 2.0)`
/// with a visible constant into `x * x`.
#[inline]
#[must_use]
pub fn pow2(x: f64) -> f64 {
    x.powf(std::hint::black_box(2.0))
}

/// C `powf(x, 2.0f)`, NumPy's float32 scalar `x**2` (see [`pow2`]).
#[inline]
#[must_use]
pub fn powf2(x: f32) -> f32 {
    x.powf(std::hint::black_box(2.0f32))
}

/// Physics of one classic-control task: state, initial distribution,
/// transition, reward, termination and observation.
pub trait Dynamics: Send + Clone {
    /// Gymnasium id.
    const ID: &'static str;
    /// Length of the internal state (`env.unwrapped.state`).
    const STATE_DIM: usize;
    /// Observation space.
    fn observation_space(&self) -> Space;
    /// Action space.
    fn action_space(&self) -> Space;
    /// Draws the initial state from `rng` exactly as the Gymnasium `reset`.
    fn sample_initial(&mut self, rng: &mut Pcg64);
    /// Applies an action already checked against the action space; returns
    /// `(reward, terminated)`.
    fn advance(&mut self, action: Action<'_>) -> (f64, bool);
    /// Writes the observation of the current state.
    fn write_obs(&self, obs: &mut [f32]);
    /// The internal state as float64 values.
    fn state(&self) -> Vec<f64>;
    /// Sets the internal state (length [`Dynamics::STATE_DIM`], checked by
    /// the caller), as it would be right after `reset`.
    fn set_state(&mut self, state: &[f64]);
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Phase {
    NeedsReset,
    Running,
    /// The last step terminated (a raw env never truncates).
    Ended,
}

/// A classic-control environment without time limit: Gymnasium's
/// `env.unwrapped` plus the order checks of `OrderEnforcing`.
///
/// After a terminating step, `step` is an error until `reset` (Gymnasium
/// warns and keeps integrating, with CartPole's reward dropping to 0; that
/// behaviour is not reproduced).
///
/// Use [`crate::env::make`] for the registered version with its time limit.
#[derive(Debug, Clone)]
pub struct Classic<D: Dynamics> {
    dynamics: D,
    observation_space: Space,
    action_space: Space,
    rng: Option<Pcg64>,
    phase: Phase,
}

impl<D: Dynamics + Default> Default for Classic<D> {
    fn default() -> Self {
        Self::with_dynamics(D::default())
    }
}

impl<D: Dynamics + Default> Classic<D> {
    /// The environment with Gymnasium's default parameters.
    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }
}

impl<D: Dynamics> Classic<D> {
    /// The environment with the given physics (for non-default parameters).
    #[must_use]
    pub fn with_dynamics(dynamics: D) -> Self {
        let observation_space = dynamics.observation_space();
        let action_space = dynamics.action_space();
        Self {
            dynamics,
            observation_space,
            action_space,
            rng: None,
            phase: Phase::NeedsReset,
        }
    }

    /// The physics (state and parameters).
    #[must_use]
    pub fn dynamics(&self) -> &D {
        &self.dynamics
    }

    /// The environment RNG (`env.unwrapped.np_random`), once seeded.
    #[must_use]
    pub fn rng(&self) -> Option<&Pcg64> {
        self.rng.as_ref()
    }

    fn check_action(&self, action: Action<'_>) -> Result<(), EnvError> {
        self.action_space.check_action(D::ID, action)
    }
}

impl<D: Dynamics> Env for Classic<D> {
    fn id(&self) -> &str {
        D::ID
    }

    fn observation_space(&self) -> &Space {
        &self.observation_space
    }

    fn action_space(&self) -> &Space {
        &self.action_space
    }

    fn reset_into(&mut self, seed: Option<u64>, obs: &mut [f32]) -> Result<(), EnvError> {
        check_buffer(obs, self.observation_space.dim())?;
        let rng = Pcg64::for_reset(self.rng.take(), seed);
        let rng = self.rng.insert(rng);
        self.dynamics.sample_initial(rng);
        self.dynamics.write_obs(obs);
        self.phase = Phase::Running;
        Ok(())
    }

    #[inline]
    fn step_into(&mut self, action: Action<'_>, obs: &mut [f32]) -> Result<StepOutcome, EnvError> {
        match self.phase {
            Phase::NeedsReset => {
                return Err(EnvError::ResetNeeded {
                    env: D::ID.to_string(),
                })
            }
            Phase::Ended => {
                return Err(EnvError::EpisodeEnded {
                    env: D::ID.to_string(),
                    terminated: true,
                    truncated: false,
                })
            }
            Phase::Running => {}
        }
        check_buffer(obs, self.observation_space.dim())?;
        self.check_action(action)?;
        let (reward, terminated) = self.dynamics.advance(action);
        self.dynamics.write_obs(obs);
        if terminated {
            self.phase = Phase::Ended;
        }
        Ok(StepOutcome {
            reward,
            terminated,
            truncated: false,
        })
    }

    fn state(&self) -> Option<Vec<f64>> {
        Some(self.dynamics.state())
    }

    fn set_state(&mut self, state: &[f64]) -> Result<Vec<f32>, EnvError> {
        if state.len() != D::STATE_DIM {
            return Err(EnvError::InvalidState {
                env: D::ID.to_string(),
                reason: format!("length {}, expected {}", state.len(), D::STATE_DIM),
            });
        }
        if let Some(i) = state.iter().position(|v| v.is_nan()) {
            return Err(EnvError::InvalidState {
                env: D::ID.to_string(),
                reason: format!("state[{i}] is NaN"),
            });
        }
        self.dynamics.set_state(state);
        self.phase = Phase::Running;
        let mut obs = vec![0.0; self.observation_space.dim()];
        self.dynamics.write_obs(&mut obs);
        Ok(obs)
    }

    fn rng_state(&self) -> Result<Option<Pcg64>, EnvError> {
        Ok(self.rng.clone())
    }

    fn set_rng_state(&mut self, rng: Option<Pcg64>) -> Result<(), EnvError> {
        self.rng = rng;
        Ok(())
    }
}

/// `Box(low, high, dtype=float32)`: float64 bounds rounded to float32.
pub(crate) fn f32_box(low: &[f64], high: &[f64]) -> Space {
    Space::Box {
        low: low.iter().map(|&v| v as f32).collect(),
        high: high.iter().map(|&v| v as f32).collect(),
    }
}
