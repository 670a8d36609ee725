//! Running experiments: hyperparameter resolution, the shared training loops,
//! evaluation, CSV logging and progress.

pub mod config;
pub mod csv_log;
pub mod eval;
mod progress;
pub mod train;

pub use config::{ConfigError, Validate};
pub use train::{train, RunConfig, RunError, Summary};
