//! The Box2D tasks of Gymnasium 1.4.0 (`gymnasium/envs/box2d/`), rebuilt on
//! rapier2d instead of Box2D 2.3:
//!
//! - [`LunarLander`]: `LunarLander-rapier` (`Discrete(4)`) and
//!   `LunarLanderContinuous-rapier` (`Box(-1, 1, (2,))`), from `lunar_lander.py`;
//! - [`BipedalWalker`]: `BipedalWalker-rapier` (`Box(-1, 1, (4,))`, normal terrain),
//!   from `bipedal_walker.py`.
//!
//! **The physics differs from Gymnasium's.** The world geometry, masses,
//! joints, motors, engine impulses, random draws, observations, rewards,
//! termination rules, action semantics and time limits are Gymnasium's, but the
//! rigid-body solver is rapier2d's, so trajectories and returns are not the
//! same number for number; returns are comparable within this suite (the
//! random-policy returns agree with Gymnasium's within their spread, see
//! `tests/env_box2d.rs`). Their ids end in `-rapier` (docs/environments.md
//! §1): the Gymnasium ids run Box2D itself through the Gymnasium bridge.
//!
//! Not reproduced: rendering (and the engine particles that only exist for
//! it), LunarLander's optional wind and turbulence, and BipedalWalker's
//! hardcore terrain.

mod bipedal_walker;
mod lunar_lander;
mod terrain;
mod world;

pub use bipedal_walker::BipedalWalker;
pub use lunar_lander::LunarLander;

use crate::env::{EnvError, Space};

/// Episode phase, for Gymnasium's order rules (see [`crate::env::Env`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Phase {
    NeedsReset,
    Running,
    /// The last step terminated.
    Ended,
}

/// Checks the reset/step order.
pub(crate) fn check_phase(id: &str, phase: Phase) -> Result<(), EnvError> {
    match phase {
        Phase::NeedsReset => Err(EnvError::ResetNeeded {
            env: id.to_string(),
        }),
        Phase::Ended => Err(EnvError::EpisodeEnded {
            env: id.to_string(),
            terminated: true,
            truncated: false,
        }),
        Phase::Running => Ok(()),
    }
}

/// `Box(low, high, dtype=float32)` from float64 bounds.
pub(crate) fn f32_box(low: &[f64], high: &[f64]) -> Space {
    Space::Box {
        low: low.iter().map(|&v| v as f32).collect(),
        high: high.iter().map(|&v| v as f32).collect(),
    }
}
