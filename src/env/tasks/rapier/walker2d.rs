//! `Walker2d-rapier`: Gymnasium 1.4.0 `walker2d_v5.py` with
//! `assets/walker2d_v5.xml` (timestep 0.002, frame skip 4, leg joints damping
//! 0.1 and armature 0.01, gears 100, ctrlrange [-1, 1], geom friction 0.9,
//! both feet 1.9, floor 0.7).
//!
//! Observation (17): qpos without the root x, then `clip(qvel, -10, 10)`.
//! Reward `x velocity + 1 (healthy) - 1e-3 * sum(action^2)`; healthy while
//! 0.8 < z < 2 and -1 < angle < 1; terminated when unhealthy. Reset noise
//! uniform +-5e-3. Differs as Hopper-rapier (contacts, limits, integrator).

use super::hopper::{leg, planar_motors, planar_obs, torso};
use super::world::{ModelSpec, World};
use super::{add_uniform, sum_sq, RewardTerms, Task};
use crate::env::tasks::mujoco::gymnasium::walker2d::{
    CTRL_COST_WEIGHT, FRAME_SKIP, HEALTHY_REWARD, RESET_NOISE,
};
use crate::env::tasks::mujoco::rules;
use crate::env::Pcg64;

/// `<option timestep="0.002">`.
pub const TIMESTEP: f64 = 0.002;

/// Task state of `Walker2d-rapier`.
#[derive(Debug, Clone, Default)]
pub struct Walker2d;

impl Task for Walker2d {
    const ID: &'static str = "Walker2d-rapier";
    const OBS_DIM: usize = 17;

    fn model() -> ModelSpec {
        let mut bodies = vec![torso()];
        bodies.extend(leg(["thigh", "leg", "foot"], 1, 0.2, 0.1, 1.9, 0.1, 0.01));
        bodies.extend(leg(
            ["thigh_left", "leg_left", "foot_left"],
            4,
            0.2,
            0.1,
            1.9,
            0.1,
            0.01,
        ));
        ModelSpec {
            timestep: TIMESTEP,
            frame_skip: FRAME_SKIP,
            gravity: [0.0, 0.0, -9.81],
            bodies,
            motors: planar_motors(6, 100.0),
            ground_friction: Some(0.7),
            total_mass: None,
            fluid: None,
        }
    }

    fn reset_noise(&mut self, rng: &mut Pcg64, qpos: &mut [f64], qvel: &mut [f64]) {
        add_uniform(rng, qpos, RESET_NOISE);
        add_uniform(rng, qvel, RESET_NOISE);
    }

    fn write_obs(&self, world: &World, obs: &mut [f32]) {
        planar_obs(world, obs, true);
    }

    fn evaluate(&mut self, world: &World, before: &[f64], action: &[f32]) -> (RewardTerms, bool) {
        let healthy = rules::walker_healthy(world.qpos());
        let terms = RewardTerms {
            forward: rules::velocity(before[0], world.qpos()[0], world.dt()),
            survive: if healthy { HEALTHY_REWARD } else { 0.0 },
            ctrl: -CTRL_COST_WEIGHT * sum_sq(action),
            ..RewardTerms::default()
        };
        (terms, !healthy)
    }
}
