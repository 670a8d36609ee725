//! `hirl`: a research-reproduction suite for Conceptual Belief-Informed
//! Reinforcement Learning (HI-RL).
//!
//! Layers, bottom to top (a layer uses only those above it in this list):
//!
//! - [`concept`], [`belief`], [`fusion`]: the HI-RL layer. Plain `&[f32]` /
//!   `&[f64]` slices in, distributions out; no networks, no environments.
//! - [`tabular`]: finite MDPs and (smoothed) Bellman operators, used to check
//!   the paper's claims.
//! - [`env`]: environments with Gymnasium semantics.
//! - [`nn`], [`buffer`]: dfdx networks, replay and rollout buffers.
//! - [`agent`]: DQN, PPO, SAC, TD3 and their HI-RL variants.
//! - [`run`]: configs, the training loops, evaluation, CSV logging.

pub mod agent;
pub mod belief;
pub mod buffer;
pub mod concept;
pub mod env;
pub mod fusion;
pub mod nn;
pub mod report;
pub mod run;
pub mod tabular;
