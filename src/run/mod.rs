//! Running experiments: hyperparameter resolution, the shared training loops,
//! evaluation, CSV logging and progress.

pub mod config;
pub mod csv_log;

pub use config::{ConfigError, Validate};
