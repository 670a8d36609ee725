//! Replay buffer (off-policy: DQN, SAC, TD3, DDPG) and rollout buffer with
//! GAE (on-policy: PPO, A2C). Storage is flat (`f32`, or one byte per value
//! for pixel observations: [`ObsEncoding`]); samples are written into
//! reusable batch structs of contiguous `f32` arrays.

mod error;
mod obs_store;
mod replay;
mod rollout;

pub use error::{BufferError, Result};
pub use obs_store::ObsEncoding;
pub use replay::{ActionKind, Batch, ReplayBuffer};
pub use rollout::{AdvNorm, RolloutBatch, RolloutBuffer, StepData};
