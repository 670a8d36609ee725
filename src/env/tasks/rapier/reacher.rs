//! `Reacher-rapier`: Gymnasium 1.4.0 `reacher_v5.py` with `assets/reacher.xml`
//! (timestep 0.01, frame skip 2, arm joints damping 1 and armature 1, motor
//! gears 200, ctrlrange [-1, 1]; the target is a body on two slides with
//! `ref` 0.1 / -0.1 and range +-0.27).
//!
//! Observation (10): `cos` and `sin` of the two arm angles, the target
//! position (qpos[2..4]), the arm velocities, and `(fingertip - target)[:2]`.
//! Reward `-|fingertip - target| - sum(action^2)`, never terminated, 50-step
//! limit. Reset: qpos uniform +-0.1, goal uniform in [-0.2, 0.2]^2 redrawn until
//! its norm is below 0.2, qvel uniform +-0.005 with the target's set to 0.
//! Differs: no contacts exist in the XML either; semi-implicit integration.

use super::world::{Body, Geom, Joint, ModelSpec, Motor, World};
use super::{add_uniform, sum_sq, RewardTerms, Task};
use crate::env::tasks::mujoco::gymnasium::reacher::FRAME_SKIP;
use crate::env::Pcg64;

/// `<option timestep="0.01">`.
pub const TIMESTEP: f64 = 0.01;
const DENSITY: f64 = 1000.0;
const FINGERTIP: usize = 2;
const TARGET: usize = 3;

/// Task state of `Reacher-rapier`: the goal of the episode.
#[derive(Debug, Clone, Default)]
pub struct Reacher {
    /// Goal `(x, y)` drawn at reset.
    pub goal: [f64; 2],
}

impl Task for Reacher {
    const ID: &'static str = "Reacher-rapier";
    const OBS_DIM: usize = 10;

    fn model() -> ModelSpec {
        ModelSpec {
            timestep: TIMESTEP,
            frame_skip: FRAME_SKIP,
            gravity: [0.0, 0.0, -9.81],
            bodies: vec![
                Body {
                    name: "body0",
                    parent: None,
                    pos: [0.0, 0.0, 0.01],
                    joints: vec![Joint::hinge([0.0, 0.0, 1.0], [0.0; 3], None, 1.0, 1.0)],
                    geoms: vec![
                        Geom::fromto([0.0; 3], [0.1, 0.0, 0.0], 0.01, DENSITY, 1.0).no_contact()
                    ],
                },
                Body {
                    name: "body1",
                    parent: Some(0),
                    pos: [0.1, 0.0, 0.0],
                    joints: vec![Joint::hinge(
                        [0.0, 0.0, 1.0],
                        [0.0; 3],
                        Some((-3.0, 3.0)),
                        1.0,
                        1.0,
                    )],
                    geoms: vec![
                        Geom::fromto([0.0; 3], [0.1, 0.0, 0.0], 0.01, DENSITY, 1.0).no_contact()
                    ],
                },
                Body {
                    name: "fingertip",
                    parent: Some(1),
                    pos: [0.11, 0.0, 0.0],
                    joints: vec![],
                    geoms: vec![Geom::sphere([0.0; 3], 0.01, DENSITY, 1.0).no_contact()],
                },
                Body {
                    name: "target",
                    parent: None,
                    pos: [0.1, -0.1, 0.01],
                    joints: vec![
                        Joint::slide([1.0, 0.0, 0.0], Some((-0.27, 0.27)), 0.0, 0.0).with_ref(0.1),
                        Joint::slide([0.0, 1.0, 0.0], Some((-0.27, 0.27)), 0.0, 0.0).with_ref(-0.1),
                    ],
                    geoms: vec![Geom::sphere([0.0; 3], 0.009, DENSITY, 1.0).no_contact()],
                },
            ],
            motors: vec![
                Motor {
                    dof: 0,
                    gear: 200.0,
                    ctrlrange: (-1.0, 1.0),
                },
                Motor {
                    dof: 1,
                    gear: 200.0,
                    ctrlrange: (-1.0, 1.0),
                },
            ],
            ground_friction: None,
            total_mass: None,
            fluid: None,
        }
    }

    fn reset_noise(&mut self, rng: &mut Pcg64, qpos: &mut [f64], qvel: &mut [f64]) {
        let q0: Vec<f64> = qpos.to_vec();
        for (q, base) in qpos.iter_mut().zip(&q0) {
            *q = rng.uniform(-0.1, 0.1) + base;
        }
        loop {
            let g = [rng.uniform(-0.2, 0.2), rng.uniform(-0.2, 0.2)];
            if (g[0] * g[0] + g[1] * g[1]).sqrt() < 0.2 {
                self.goal = g;
                break;
            }
        }
        let n = qpos.len();
        qpos[n - 2] = self.goal[0];
        qpos[n - 1] = self.goal[1];
        add_uniform(rng, qvel, 0.005);
        let n = qvel.len();
        qvel[n - 2] = 0.0;
        qvel[n - 1] = 0.0;
    }

    fn write_obs(&self, world: &World, obs: &mut [f32]) {
        let (q, v) = (world.qpos(), world.qvel());
        obs[0] = q[0].cos() as f32;
        obs[1] = q[1].cos() as f32;
        obs[2] = q[0].sin() as f32;
        obs[3] = q[1].sin() as f32;
        obs[4] = q[2] as f32;
        obs[5] = q[3] as f32;
        obs[6] = v[0] as f32;
        obs[7] = v[1] as f32;
        let d = delta(world);
        obs[8] = d[0] as f32;
        obs[9] = d[1] as f32;
    }

    fn evaluate(&mut self, world: &World, _before: &[f64], action: &[f32]) -> (RewardTerms, bool) {
        let d = delta(world);
        let terms = RewardTerms {
            distance: -(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt(),
            ctrl: -sum_sq(action),
            ..RewardTerms::default()
        };
        (terms, false)
    }
}

/// `get_body_com("fingertip") - get_body_com("target")` (both bodies are
/// spheres centred on their frames).
fn delta(world: &World) -> [f64; 3] {
    let f = world.body_point(FINGERTIP, [0.0; 3]);
    let t = world.body_point(TARGET, [0.0; 3]);
    [f[0] - t[0], f[1] - t[1], f[2] - t[2]]
}
