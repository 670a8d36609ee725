//! `InvertedDoublePendulum-rapier`: Gymnasium 1.4.0
//! `inverted_double_pendulum_v5.py` with `assets/inverted_double_pendulum.xml`
//! (timestep 0.01, frame skip 5, joint damping 0.05, motor gear 500,
//! ctrlrange [-1, 1], gravity `1e-5 0 -9.81`).
//!
//! Observation (9): cart x, `sin` of the two hinge angles, their `cos`,
//! `clip(qvel, -10, 10)` and `clip(qfrc_constraint[0], -10, 10)`. Reward
//! `10 * alive - (0.01 x^2 + (y - 2)^2) - (1e-3 v1^2 + 5e-3 v2^2)` with `(x, y)`
//! the tip site; terminated when `y <= 1`. Reset: qpos uniform +-0.1, qvel
//! `0.1 * N(0, 1)`. Differs: rapier does not expose the slider's constraint
//! force, so the last observation entry is the joint-limit force estimate 0
//! (it is non-zero in MuJoCo only while the cart presses on its +-1 range);
//! semi-implicit integration instead of RK4.

use super::world::{Body, Geom, Joint, ModelSpec, Motor, World};
use super::{add_normal, add_uniform, RewardTerms, Task};
use crate::env::tasks::mujoco::gymnasium::inverted_double_pendulum::{
    FRAME_SKIP, HEALTHY_REWARD, RESET_NOISE,
};
use crate::env::tasks::mujoco::rules;
use crate::env::Pcg64;

/// `<option timestep="0.01">`.
pub const TIMESTEP: f64 = 0.01;
const DENSITY: f64 = 1000.0;
const DAMPING: f64 = 0.05;
/// Body index of `pole2`, and the tip site in its frame (`pos="0 0 .6"`).
const POLE2: usize = 2;
const TIP: [f64; 3] = [0.0, 0.0, 0.6];

/// Task state of `InvertedDoublePendulum-rapier`.
#[derive(Debug, Clone, Default)]
pub struct InvertedDoublePendulum;

impl Task for InvertedDoublePendulum {
    const ID: &'static str = "InvertedDoublePendulum-rapier";
    const OBS_DIM: usize = 9;

    fn model() -> ModelSpec {
        let pole = |parent, pos| Body {
            name: "pole",
            parent: Some(parent),
            pos,
            joints: vec![Joint::hinge([0.0, 1.0, 0.0], [0.0; 3], None, DAMPING, 0.0)],
            geoms: vec![Geom::fromto([0.0; 3], [0.0, 0.0, 0.6], 0.045, DENSITY, 1.0).no_contact()],
        };
        ModelSpec {
            timestep: TIMESTEP,
            frame_skip: FRAME_SKIP,
            gravity: [1e-5, 0.0, -9.81],
            bodies: vec![
                Body {
                    name: "cart",
                    parent: None,
                    pos: [0.0; 3],
                    joints: vec![Joint::slide(
                        [1.0, 0.0, 0.0],
                        Some((-1.0, 1.0)),
                        DAMPING,
                        0.0,
                    )],
                    geoms: vec![
                        Geom::along([0.0; 3], [1.0, 0.0, 0.0], 0.1, 0.1, DENSITY, 1.0).no_contact(),
                    ],
                },
                pole(0, [0.0; 3]),
                Body {
                    name: "pole2",
                    ..pole(1, [0.0, 0.0, 0.6])
                },
            ],
            motors: vec![Motor {
                dof: 0,
                gear: 500.0,
                ctrlrange: (-1.0, 1.0),
            }],
            ground_friction: None,
            total_mass: None,
            fluid: None,
        }
    }

    fn reset_noise(&mut self, rng: &mut Pcg64, qpos: &mut [f64], qvel: &mut [f64]) {
        add_uniform(rng, qpos, RESET_NOISE);
        add_normal(rng, qvel, RESET_NOISE);
    }

    fn write_obs(&self, world: &World, obs: &mut [f32]) {
        let (q, v) = (world.qpos(), world.qvel());
        obs[0] = q[0] as f32;
        obs[1] = q[1].sin() as f32;
        obs[2] = q[2].sin() as f32;
        obs[3] = q[1].cos() as f32;
        obs[4] = q[2].cos() as f32;
        for k in 0..3 {
            obs[5 + k] = v[k].clamp(-10.0, 10.0) as f32;
        }
        obs[8] = 0.0;
    }

    fn evaluate(&mut self, world: &World, _before: &[f64], _action: &[f32]) -> (RewardTerms, bool) {
        let [x, _, y] = world.body_point(POLE2, TIP);
        let terminated = rules::double_pendulum_terminated(y);
        let v = world.qvel();
        let terms = RewardTerms {
            survive: if terminated { 0.0 } else { HEALTHY_REWARD },
            distance: -(0.01 * x * x + (y - 2.0) * (y - 2.0)),
            velocity: -(1e-3 * v[1] * v[1] + 5e-3 * v[2] * v[2]),
            ..RewardTerms::default()
        };
        (terms, terminated)
    }
}
