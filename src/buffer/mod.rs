//! Replay buffer (off-policy: DQN, SAC, TD3, DDPG) and rollout buffer with
//! GAE (on-policy: PPO, A2C). Storage is flat `f32`, samples are written
//! into reusable batch structs of contiguous arrays.

mod error;
mod replay;
mod rollout;

pub use error::{BufferError, Result};
pub use replay::{ActionKind, Batch, ReplayBuffer};
pub use rollout::{AdvNorm, RolloutBatch, RolloutBuffer, StepData};
