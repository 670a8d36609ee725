//! CarRacing-v3 of Gymnasium 1.4.0 (`gymnasium/envs/box2d/car_racing.py`,
//! `car_dynamics.py`), native:
//!
//! - [`track`]: the track from the seed, bit-exact (NumPy's PCG64 draws);
//! - [`render`]: the 96x96 top-down frame, without pygame;
//! - `car`: the car and the road tiles on Box2D 2.3.1 itself (behind the
//!   `box2d` cargo feature: its C++ builds with cmake,
//!   `scripts/setup-box2d.sh`);
//! - [`CarRacing`]: the environment, `CarRacing-box2d` (5 discrete actions,
//!   the paper's `continuous=False`) and `CarRacingContinuous-box2d`
//!   (steer, gas, brake).
//!
//! How close to Gymnasium's CarRacing-v3 through the bridge it is, and how
//! that is checked: `tests/carracing_track.rs` (tracks), `tests/carracing_render.rs`
//! (frames) and `tests/carracing_native.rs` (trajectories, rewards, frames).

#[cfg(feature = "box2d")]
mod car;
#[cfg(feature = "box2d")]
mod env;
pub mod render;
mod text;
pub mod track;

#[cfg(feature = "box2d")]
pub use env::{CarRacing, CarState};

use crate::env::{Env, EnvError};

/// The discrete task's id.
pub const ID_DISCRETE: &str = "CarRacing-box2d";
/// The continuous task's id.
pub const ID_CONTINUOUS: &str = "CarRacingContinuous-box2d";

/// The registry's constructor: the env, or the error that names the set-up
/// script when this build has no Box2D.
pub(crate) fn make(continuous: bool) -> Result<Box<dyn Env>, EnvError> {
    #[cfg(feature = "box2d")]
    {
        Ok(Box::new(CarRacing::new(continuous)))
    }
    #[cfg(not(feature = "box2d"))]
    {
        let env = if continuous {
            ID_CONTINUOUS
        } else {
            ID_DISCRETE
        };
        Err(EnvError::Box2dUnavailable { env: env.into() })
    }
}
