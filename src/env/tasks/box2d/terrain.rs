//! Terrain generation of the two Box2D tasks, with the same random draws in
//! the same order as Gymnasium 1.4.0:
//!
//! - `box2d/lunar_lander.py::reset`: 11 chunks over the 20 m wide viewport,
//!   12 heights `uniform(0, H/2)`, chunks 3..=7 flattened to the helipad
//!   height `H/4`, then smoothed with `0.33 * (h[i-1] + h[i] + h[i+1])`
//!   (`h[-1]` wraps to the last height, as Python indexing does);
//! - `box2d/bipedal_walker.py::_generate_terrain` (normal, not hardcore):
//!   200 points 14/30 m apart, a damped random walk around `TERRAIN_HEIGHT`
//!   after a 20-point flat start pad, a new grass segment every
//!   `integers(5, 10)` points (whose first point keeps the height), followed
//!   by `_generate_clouds`, whose draws only shift the RNG stream.
//!
//! `integers(low, high)` follows NumPy's 32-bit Lemire draw (the buffered
//! `next_uint32` of PCG64); this was written from NumPy's algorithm and has not
//! been checked against a Gymnasium run.

use crate::env::Pcg64;
use rand::RngCore;

/// LunarLander viewport width in metres (`VIEWPORT_W / SCALE = 600 / 30`).
pub(crate) const LANDER_W: f64 = 600.0 / 30.0;
/// LunarLander viewport height in metres (`VIEWPORT_H / SCALE = 400 / 30`).
pub(crate) const LANDER_H: f64 = 400.0 / 30.0;
/// Number of terrain chunks (`CHUNKS = 11`).
pub(crate) const CHUNKS: usize = 11;

/// The LunarLander moon surface.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct MoonTerrain {
    /// x of each chunk point, `W / (CHUNKS - 1) * i`.
    pub chunk_x: [f64; CHUNKS],
    /// Smoothed height of each chunk point.
    pub smooth_y: [f64; CHUNKS],
    /// Left flag (`chunk_x[CHUNKS / 2 - 1]` = 8).
    pub helipad_x1: f64,
    /// Right flag (`chunk_x[CHUNKS / 2 + 1]` = 12).
    pub helipad_x2: f64,
    /// Helipad height `H / 4`.
    pub helipad_y: f64,
}

/// Draws the moon surface (12 uniforms).
pub(crate) fn moon(rng: &mut Pcg64) -> MoonTerrain {
    let mut height = [0.0f64; CHUNKS + 1];
    for h in &mut height {
        *h = rng.uniform(0.0, LANDER_H / 2.0);
    }
    let mut chunk_x = [0.0f64; CHUNKS];
    for (i, x) in chunk_x.iter_mut().enumerate() {
        *x = LANDER_W / (CHUNKS as f64 - 1.0) * i as f64;
    }
    let helipad_y = LANDER_H / 4.0;
    for h in &mut height[CHUNKS / 2 - 2..=CHUNKS / 2 + 2] {
        *h = helipad_y;
    }
    let mut smooth_y = [0.0f64; CHUNKS];
    for (i, y) in smooth_y.iter_mut().enumerate() {
        let prev = if i == 0 {
            height[CHUNKS]
        } else {
            height[i - 1]
        };
        *y = 0.33 * (prev + height[i] + height[i + 1]);
    }
    MoonTerrain {
        chunk_x,
        smooth_y,
        helipad_x1: chunk_x[CHUNKS / 2 - 1],
        helipad_x2: chunk_x[CHUNKS / 2 + 1],
        helipad_y,
    }
}

/// BipedalWalker `TERRAIN_STEP = 14 / SCALE`.
pub(crate) const TERRAIN_STEP: f64 = 14.0 / 30.0;
/// BipedalWalker `TERRAIN_LENGTH` (points).
pub(crate) const TERRAIN_LENGTH: usize = 200;
/// BipedalWalker `TERRAIN_HEIGHT = VIEWPORT_H / SCALE / 4`.
pub(crate) const TERRAIN_HEIGHT: f64 = 400.0 / 30.0 / 4.0;
/// BipedalWalker `TERRAIN_GRASS`.
pub(crate) const TERRAIN_GRASS: usize = 10;
/// BipedalWalker `TERRAIN_STARTPAD` (points).
pub(crate) const TERRAIN_STARTPAD: usize = 20;

/// NumPy `np.sign`: -1, 0 or 1.
pub(crate) fn np_sign(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}

/// NumPy `Generator.integers(low, high)` for a range below 2^32: Lemire's
/// multiply-shift rejection on the buffered 32-bit output.
pub(crate) fn integers(rng: &mut Pcg64, low: u64, high: u64) -> u64 {
    let rng_excl = (high - low) as u32;
    if rng_excl <= 1 {
        return low;
    }
    let draw = |rng: &mut Pcg64| u64::from(RngCore::next_u32(rng)) * u64::from(rng_excl);
    let mut m = draw(rng);
    let mut leftover = m as u32;
    if leftover < rng_excl {
        let threshold = (u32::MAX - (rng_excl - 1)) % rng_excl;
        while leftover < threshold {
            m = draw(rng);
            leftover = m as u32;
        }
    }
    low + (m >> 32)
}

/// The BipedalWalker terrain heights (normal version, grass only) at
/// `x = i * TERRAIN_STEP`, followed by the draws of the cosmetic clouds.
pub(crate) fn walker_terrain(rng: &mut Pcg64) -> Vec<f64> {
    let mut y = TERRAIN_HEIGHT;
    let mut velocity = 0.0f64;
    let mut counter = TERRAIN_STARTPAD as u64;
    let mut oneshot = false;
    let mut ys = Vec::with_capacity(TERRAIN_LENGTH);
    for i in 0..TERRAIN_LENGTH {
        if !oneshot {
            velocity = 0.8 * velocity + 0.01 * np_sign(TERRAIN_HEIGHT - y);
            if i > TERRAIN_STARTPAD {
                velocity += rng.uniform(-1.0, 1.0) / 30.0;
            }
            y += velocity;
        }
        oneshot = false;
        ys.push(y);
        counter -= 1;
        if counter == 0 {
            counter = integers(rng, (TERRAIN_GRASS / 2) as u64, TERRAIN_GRASS as u64);
            oneshot = true;
        }
    }
    // `_generate_clouds`: TERRAIN_LENGTH // 20 clouds, each one x draw and
    // five pairs of vertex jitters.
    for _ in 0..TERRAIN_LENGTH / 20 {
        let _ = rng.uniform(0.0, TERRAIN_LENGTH as f64);
        for _ in 0..5 {
            let _ = rng.uniform(0.0, 5.0 * TERRAIN_STEP);
            let _ = rng.uniform(0.0, 5.0 * TERRAIN_STEP);
        }
    }
    ys
}
