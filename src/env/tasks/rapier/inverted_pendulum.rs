//! `InvertedPendulum-rapier`: Gymnasium 1.4.0 `inverted_pendulum_v5.py` with
//! `assets/inverted_pendulum.xml` (timestep 0.02, frame skip 2, slider damping
//! 1, hinge damping 1, motor gear 100, ctrlrange [-3, 3]).
//!
//! Observation `[qpos (cart x, pole angle), qvel]` (4); reward 1 per step
//! while `|angle| <= 0.2`; terminated when the angle leaves that band or the
//! observation is not finite; reset noise uniform +-0.01 on qpos and qvel.
//! Differs: rapier's semi-implicit integrator instead of the XML's RK4; the
//! worldbody rail (no contact, no mass) is left out.

use super::world::{Body, Geom, Joint, ModelSpec, Motor, World};
use super::{add_uniform, RewardTerms, Task};
use crate::env::tasks::mujoco::gymnasium::inverted_pendulum::{FRAME_SKIP, RESET_NOISE};
use crate::env::tasks::mujoco::rules;
use crate::env::Pcg64;

/// `inverted_pendulum.xml`: `<option timestep="0.02">`.
pub const TIMESTEP: f64 = 0.02;
const DENSITY: f64 = 1000.0; // MuJoCo's default geom density

/// Task state of `InvertedPendulum-rapier`.
#[derive(Debug, Clone, Default)]
pub struct InvertedPendulum;

impl Task for InvertedPendulum {
    const ID: &'static str = "InvertedPendulum-rapier";
    const OBS_DIM: usize = 4;

    fn model() -> ModelSpec {
        ModelSpec {
            timestep: TIMESTEP,
            frame_skip: FRAME_SKIP,
            gravity: [0.0, 0.0, -9.81],
            bodies: vec![
                Body {
                    name: "cart",
                    parent: None,
                    pos: [0.0; 3],
                    joints: vec![Joint::slide([1.0, 0.0, 0.0], Some((-1.0, 1.0)), 1.0, 0.0)],
                    // capsule size "0.1 0.1" turned onto x by quat (0.707 0 0.707 0)
                    geoms: vec![
                        Geom::along([0.0; 3], [1.0, 0.0, 0.0], 0.1, 0.1, DENSITY, 1.0).no_contact(),
                    ],
                },
                Body {
                    name: "pole",
                    parent: Some(0),
                    pos: [0.0; 3],
                    joints: vec![Joint::hinge(
                        [0.0, 1.0, 0.0],
                        [0.0; 3],
                        Some((-90f64.to_radians(), 90f64.to_radians())),
                        1.0,
                        0.0,
                    )],
                    geoms: vec![
                        Geom::fromto([0.0; 3], [0.001, 0.0, 0.6], 0.049, DENSITY, 1.0).no_contact(),
                    ],
                },
            ],
            motors: vec![Motor {
                dof: 0,
                gear: 100.0,
                ctrlrange: (-3.0, 3.0),
            }],
            ground_friction: None,
            total_mass: None,
            fluid: None,
        }
    }

    fn reset_noise(&mut self, rng: &mut Pcg64, qpos: &mut [f64], qvel: &mut [f64]) {
        add_uniform(rng, qpos, RESET_NOISE);
        add_uniform(rng, qvel, RESET_NOISE);
    }

    fn write_obs(&self, world: &World, obs: &mut [f32]) {
        let (q, v) = (world.qpos(), world.qvel());
        obs[0] = q[0] as f32;
        obs[1] = q[1] as f32;
        obs[2] = v[0] as f32;
        obs[3] = v[1] as f32;
    }

    fn evaluate(&mut self, world: &World, _before: &[f64], _action: &[f32]) -> (RewardTerms, bool) {
        let terminated = rules::pendulum_terminated(world.qpos(), world.qvel());
        let terms = RewardTerms {
            survive: if terminated { 0.0 } else { 1.0 },
            ..RewardTerms::default()
        };
        (terms, terminated)
    }
}
