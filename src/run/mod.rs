//! Running experiments: hyperparameter resolution, the shared training loops,
//! evaluation (and `hirl eval` of saved networks, with videos), CSV logging
//! and progress.

pub mod allocator;
pub mod csv_log;
pub mod eval;
pub mod evaluate;
pub mod experiment;
pub mod launch;
pub mod lock;
pub mod manifest;
pub mod networks;
pub mod plan;
pub mod progress;
pub mod reproduce;
pub mod resume;
pub mod setup;
pub mod signal;
pub mod slurm;
pub mod tensorboard;
mod tracker;
pub mod train;
pub mod video;

pub use crate::config::{ConfigError, ParamGuard};
pub use progress::ProgressMode;
pub use setup::{CheckpointOptions, RunConfig, RunError, Summary, WarmStart};
pub use train::train;
