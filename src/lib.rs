//! `hirl`: a research-reproduction suite for Conceptual Belief-Informed
//! Reinforcement Learning (HI-RL).
//!
//! Layers, bottom to top (a module uses only modules earlier in this list;
//! `tests/layering.rs` checks it on the sources, and that no two modules
//! import each other):
//!
//! - [`checkpoint`], [`fusion`], [`concept`], [`belief`], [`tabular`]: the
//!   HI-RL layer, re-exported from the `hirl-core` crate
//!   (`crates/hirl-core`), which depends on no network, environment or agent:
//!   the `Archive`/`Persist` checkpoint format; plain `&[f32]` / `&[f64]`
//!   slices in, distributions out; finite MDPs and (smoothed) Bellman
//!   operators, used to check the paper's claims.
//! - [`env`]: environments with Gymnasium semantics and their registry.
//! - [`nn`], [`buffer`]: dfdx networks, replay and rollout buffers.
//! - [`config`]: hyperparameter resolution and validation.
//! - [`agent`]: DQN, PPO, A2C, SAC, TD3, DDPG and their HI-RL variants, and
//!   the algorithm registry.
//! - [`run`]: the run set-up, the training loops, evaluation, CSV logging,
//!   checkpoints, experiment specs and `reproduce`.
//! - [`report`]: CSV aggregation, AUC, verdicts and figures.
//!
//! The design notes (the HI-RL equations and every decision where the paper
//! is ambiguous, environment fidelity, evaluation) are in `docs/`.
//!
//! The HI-RL layer on its own, with an agent written elsewhere:
//!
//! ```
//! use hirl::belief::DiscreteBelief;
//! use hirl::concept::{ConceptMap, KMeansConceptParams};
//! use hirl::fusion::{fuse, smoothing};
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! // 100 states of dimension 4 from the agent's own warm-up behaviour.
//! let states: Vec<f32> = (0..400).map(|i| (i as f32 * 0.37).sin()).collect();
//! let concepts = KMeansConceptParams::new(10).seed(123).fit(&states, 4)?;
//! let mut belief = DiscreteBelief::new(10, 2)?;
//! let k = concepts.assign(&states[0..4])?;
//! belief.update(k, 1)?; // eq. 3: count the action taken in concept k
//! let mut q = [0.0f32; 2];
//! smoothing::top_k_softmax(&[1.0f32, 2.0], 2, 0.5, &mut q)?; // eq. 6
//! let b = [belief.prob(k, 0) as f32, belief.prob(k, 1) as f32];
//! let fused = fuse(&q, &b, 0.25)?; // eq. 2
//! assert!((fused.iter().sum::<f32>() - 1.0).abs() < 1e-6);
//! # Ok(())
//! # }
//! ```

pub use hirl_core::{belief, checkpoint, concept, fusion, tabular};

pub mod agent;
pub mod buffer;
pub mod config;
pub mod env;
pub mod nn;
pub mod report;
pub mod run;
