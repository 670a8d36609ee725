//! Running experiments: hyperparameter resolution, the shared training loops,
//! evaluation, CSV logging and progress.

pub mod config;
pub mod csv_log;
pub mod eval;
pub mod experiment;
pub mod progress;
pub mod reproduce;
pub mod resume;
mod tracker;
pub mod train;

pub use config::{ConfigError, Validate};
pub use progress::ProgressMode;
pub use resume::{CheckpointOptions, WarmStart};
pub use train::{train, RunConfig, RunError, Summary};
