//! What every environment shares, whatever simulates it: the interface
//! ([`Env`], with [`Action`], [`Step`] and [`StepOutcome`]), [`Space`],
//! [`EnvError`], [`Frame`], the NumPy-exact RNG ([`seeding`], [`ziggurat`]),
//! the [`TimeLimit`] wrapper, the vector env ([`VecEnv`] behind
//! [`VecBackend`]), [`VecNormalize`], and the row type of the registry
//! ([`Registration`], [`Physics`]).
//!
//! Nothing here names a task or a backend: the task families
//! ([`tasks`](crate::env::tasks)) and the backends
//! ([`backends`](crate::env::backends)) build on this, and the registry
//! joins them.

pub mod seeding;
pub mod ziggurat;

mod error;
mod frame;
mod interface;
mod normalize;
mod registration;
mod space;
mod step;
mod time_limit;
mod vec_env;

pub use error::EnvError;
pub use frame::Frame;
pub(crate) use interface::check_buffer;
pub use interface::Env;
pub use normalize::{NormalizeConfig, NormalizeStats, RunningMeanStd, VecNormalize};
pub use registration::{Maker, Physics, Registration};
pub use seeding::{Pcg64, SeedSequence, DEFAULT_SEED};
pub use space::Space;
pub use step::{Action, Step, StepOutcome};
pub use time_limit::TimeLimit;
pub use vec_env::{EpisodeRecord, Ledger, ReplayTape, VecActions, VecBackend, VecEnv, VecStep};
pub use ziggurat::standard_normal;
