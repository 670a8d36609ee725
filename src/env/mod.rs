//! Environments with Gymnasium 1.4.0 semantics, in three rooms and a
//! registry that joins them:
//!
//! - [`core`]: what every environment shares. [`Env`] is the interface
//!   (`reset(seed) -> obs`, `step(action) -> Step`), mirroring
//!   `gymnasium/core.py::Env`, with the order checks of
//!   `wrappers/common.py::OrderEnforcing` built in: stepping before `reset`
//!   or after `terminated`/`truncated` is an [`EnvError`]. [`VecEnv`]: N
//!   synchronous copies with same-step autoreset; [`VecNormalize`]: SB3-style
//!   observation and reward normalisation on top of it;
//!   [`seeding`](core::seeding): NumPy `SeedSequence` + `PCG64`, so
//!   `reset(Some(s))` gives the same initial state as Gymnasium's
//!   `reset(seed=s)`.
//! - [`tasks`]: the task families. [`classic`] (CartPole-v1, Acrobot-v1,
//!   MountainCar-v0, MountainCarContinuous-v0, Pendulum-v1, matching
//!   Gymnasium step for step, see `docs/environments.md`);
//!   [`tasks::mujoco`], the paper's `*-v5` MuJoCo tasks; [`car_racing`]
//!   (`CarRacing-box2d`); [`box2d`] (rapier2d); and [`tasks::rapier`], the
//!   `*-rapier` stand-ins for the MuJoCo tasks, comparable only within this
//!   suite.
//! - [`backends`]: simulators the crate does not implement: the Gymnasium
//!   bridge ([`gym`]) and the MuJoCo library ([`backends::mujoco`]).
//! - [`make`]: the registry by Gymnasium id; each env comes wrapped in its
//!   registered [`TimeLimit`].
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
pub mod core;
mod registry;
pub mod tasks;

pub(crate) use self::core::check_buffer;
pub use self::core::{
    standard_normal, Action, Env, EnvError, EpisodeRecord, Frame, Ledger, Maker, NormalizeConfig,
    NormalizeStats, Pcg64, Physics, Registration, ReplayTape, RunningMeanStd, SeedSequence, Space,
    Step, StepOutcome, TimeLimit, VecActions, VecBackend, VecEnv, VecNormalize, VecStep,
    DEFAULT_SEED,
};
pub use backends::gym;
pub use classic::{
    Acrobot, AcrobotEnv, CartPole, CartPoleEnv, Classic, Dynamics, MountainCar,
    MountainCarContinuous, MountainCarContinuousEnv, MountainCarEnv, Pendulum, PendulumEnv,
};
pub use registry::{
    check as check_env, ids, make, make_vec, make_with, missing_setup, registration, registrations,
    setup_script, spec, spec_with, specs, EnvOptions, EnvSpec,
};
pub use tasks::{box2d, car_racing, classic};
