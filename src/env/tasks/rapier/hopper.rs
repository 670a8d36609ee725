//! `Hopper-rapier`: Gymnasium 1.4.0 `hopper_v5.py` with `assets/hopper.xml`
//! (timestep 0.002, frame skip 4, leg joints damping 1 and armature 1, gears
//! 200, ctrlrange [-1, 1], geom density 1000, friction 0.9 / foot 2.0, floor 1).
//!
//! Observation (11): qpos without the root x, then `clip(qvel, -10, 10)`.
//! Reward `x velocity + 1 (healthy) - 1e-3 * sum(action^2)`; healthy while
//! `state_vector()[2:]` is within (-100, 100), z > 0.7 and the torso angle is
//! within (-0.2, 0.2); terminated when unhealthy. Reset noise uniform +-5e-3.
//! Differs: rapier contacts (no `solref`/`solimp`/`margin`, no self
//! collisions), hard joint limits, semi-implicit integration instead of RK4.

use super::world::{Body, Geom, Joint, ModelSpec, Motor, World};
use super::{add_uniform, sum_sq, RewardTerms, Task};
use crate::env::tasks::mujoco::gymnasium::hopper::{
    CTRL_COST_WEIGHT, FRAME_SKIP, HEALTHY_REWARD, RESET_NOISE,
};
use crate::env::tasks::mujoco::rules;
use crate::env::Pcg64;

/// `<option timestep="0.002">`.
pub const TIMESTEP: f64 = 0.002;
const DENSITY: f64 = 1000.0;

/// The planar root of hopper / walker / cheetah: `rootx`, `rootz` (with
/// the given `ref`: hopper and walker use the body height 1.25, the cheetah
/// none), `rooty`, no damping or armature.
pub(crate) fn planar_root(z: f64) -> Vec<Joint> {
    vec![
        Joint::slide([1.0, 0.0, 0.0], None, 0.0, 0.0),
        Joint::slide([0.0, 0.0, 1.0], None, 0.0, 0.0).with_ref(z),
        Joint::hinge([0.0, 1.0, 0.0], [0.0; 3], None, 0.0, 0.0),
    ]
}

/// One hopper / walker leg (`thigh`, `leg`, `foot`), as in `hopper.xml` /
/// `walker2d_v5.xml`.
pub(crate) fn leg(
    names: [&'static str; 3],
    first: usize,
    foot_x: f64,
    foot_half: f64,
    foot_friction: f64,
    damping: f64,
    armature: f64,
) -> Vec<Body> {
    let axis = [0.0, -1.0, 0.0];
    let knee_range = Some((-150f64.to_radians(), 0.0));
    vec![
        Body {
            name: names[0],
            parent: Some(0),
            pos: [0.0, 0.0, -0.2],
            joints: vec![Joint::hinge(axis, [0.0; 3], knee_range, damping, armature)],
            geoms: vec![Geom::along(
                [0.0, 0.0, -0.225],
                [0.0, 0.0, 1.0],
                0.225,
                0.05,
                DENSITY,
                0.9,
            )],
        },
        Body {
            name: names[1],
            parent: Some(first),
            pos: [0.0, 0.0, -0.7],
            joints: vec![Joint::hinge(
                axis,
                [0.0, 0.0, 0.25],
                knee_range,
                damping,
                armature,
            )],
            geoms: vec![Geom::along(
                [0.0; 3],
                [0.0, 0.0, 1.0],
                0.25,
                0.04,
                DENSITY,
                0.9,
            )],
        },
        Body {
            name: names[2],
            parent: Some(first + 1),
            pos: [foot_x, 0.0, -0.35],
            joints: vec![Joint::hinge(
                axis,
                [-foot_x, 0.0, 0.1],
                Some((-45f64.to_radians(), 45f64.to_radians())),
                damping,
                armature,
            )],
            // capsule turned onto x by quat (0.7071 0 -0.7071 0)
            geoms: vec![Geom::along(
                [-foot_x / 2.0, 0.0, 0.1],
                [1.0, 0.0, 0.0],
                foot_half,
                0.06,
                DENSITY,
                foot_friction,
            )],
        },
    ]
}

/// The torso shared by hopper and walker.
pub(crate) fn torso() -> Body {
    Body {
        name: "torso",
        parent: None,
        pos: [0.0, 0.0, 1.25],
        joints: planar_root(1.25),
        geoms: vec![Geom::along(
            [0.0; 3],
            [0.0, 0.0, 1.0],
            0.2,
            0.05,
            DENSITY,
            0.9,
        )],
    }
}

/// Writes `[qpos[1:], clip(qvel, -10, 10)]`.
pub(crate) fn planar_obs(world: &World, obs: &mut [f32], clip: bool) {
    rules::state_obs(world.qpos(), world.qvel(), 1, clip.then_some(10.0), obs);
}

pub(crate) fn planar_motors(n: usize, gear: f64) -> Vec<Motor> {
    (0..n)
        .map(|k| Motor {
            dof: 3 + k,
            gear,
            ctrlrange: (-1.0, 1.0),
        })
        .collect()
}

/// Task state of `Hopper-rapier`.
#[derive(Debug, Clone, Default)]
pub struct Hopper;

impl Hopper {
    /// Gymnasium's `is_healthy` on a `[qpos, qvel]` state.
    #[must_use]
    pub fn is_healthy(qpos: &[f64], qvel: &[f64]) -> bool {
        rules::hopper_healthy(qpos, qvel)
    }
}

impl Task for Hopper {
    const ID: &'static str = "Hopper-rapier";
    const OBS_DIM: usize = 11;

    fn model() -> ModelSpec {
        let mut bodies = vec![torso()];
        bodies.extend(leg(["thigh", "leg", "foot"], 1, 0.13, 0.195, 2.0, 1.0, 1.0));
        ModelSpec {
            timestep: TIMESTEP,
            frame_skip: FRAME_SKIP,
            gravity: [0.0, 0.0, -9.81],
            bodies,
            motors: planar_motors(3, 200.0),
            ground_friction: Some(1.0),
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
        let healthy = Self::is_healthy(world.qpos(), world.qvel());
        let terms = RewardTerms {
            forward: rules::velocity(before[0], world.qpos()[0], world.dt()),
            survive: if healthy { HEALTHY_REWARD } else { 0.0 },
            ctrl: -CTRL_COST_WEIGHT * sum_sq(action),
            ..RewardTerms::default()
        };
        (terms, !healthy)
    }
}
