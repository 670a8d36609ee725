//! `hirl-core`: the HI-RL layer of `hirl` on plain slices, usable without any
//! agent, network or environment (the paper's method section; the equations
//! and every decision where the paper is ambiguous are in `docs/method.md`).
//!
//! Layers, bottom to top (a module uses only modules earlier in this list;
//! the top-level `tests/layering.rs` checks it on the sources):
//!
//! - [`checkpoint`]: the `Archive`/`Persist` checkpoint format (each type's
//!   `impl Persist` lives beside the type).
//! - [`fusion`]: the fused distribution B = (1 - beta) Z + beta b (eq. 2),
//!   its Gaussian and directional forms, the beta schedules and the
//!   smoothing operators of the HI-DQN target.
//! - [`concept`]: K-means concepts (linfa-clustering) on states.
//! - [`belief`]: per-concept beliefs: action frequencies, a Gaussian, a
//!   gradient direction.
//! - [`tabular`]: finite MDPs and (smoothed) Bellman operators, used to check
//!   the paper's claims (`proofs-tests/`).
//!
//! The `hirl` crate re-exports these modules under the same names
//! (`hirl::fusion`, ...), so either path works.
//!
//! ```
//! use hirl_core::belief::DiscreteBelief;
//! use hirl_core::concept::{ConceptMap, KMeansConceptParams};
//! use hirl_core::fusion::{fuse, smoothing};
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

pub mod belief;
pub mod checkpoint;
pub mod concept;
pub mod fusion;
pub mod tabular;
