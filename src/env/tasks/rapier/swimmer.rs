//! `Swimmer-rapier`: Gymnasium 1.4.0 `swimmer_v5.py` with `assets/swimmer.xml`
//! (timestep 0.01, frame skip 4, fluid density 4000 and viscosity 0.1, joint
//! armature 0.1, rotor range +-100 degrees, gears 150, ctrlrange [-1, 1]).
//!
//! Observation (8): qpos without the root x and y, then qvel. Reward
//! `x velocity - 1e-4 * sum(action^2)`, never terminated. Reset noise uniform
//! +-0.1 on qpos and qvel. The fluid follows MuJoCo's inertia-box model (see
//! [`super::world`]). Differs: semi-implicit integration instead of RK4.

use super::world::{Body, Fluid, Geom, Joint, ModelSpec, Motor, World};
use super::{add_uniform, sum_sq, RewardTerms, Task};
use crate::env::tasks::mujoco::gymnasium::swimmer::{CTRL_COST_WEIGHT, FRAME_SKIP, RESET_NOISE};
use crate::env::tasks::mujoco::rules;
use crate::env::Pcg64;

/// `<option timestep="0.01">`.
pub const TIMESTEP: f64 = 0.01;
const DENSITY: f64 = 1000.0;
const ARMATURE: f64 = 0.1;

/// Task state of `Swimmer-rapier`.
#[derive(Debug, Clone, Default)]
pub struct Swimmer;

impl Task for Swimmer {
    const ID: &'static str = "Swimmer-rapier";
    const OBS_DIM: usize = 8;

    fn model() -> ModelSpec {
        let rotor = Some((-100f64.to_radians(), 100f64.to_radians()));
        let segment = Geom::fromto([0.0; 3], [-1.0, 0.0, 0.0], 0.1, DENSITY, 1.0).no_contact();
        ModelSpec {
            timestep: TIMESTEP,
            frame_skip: FRAME_SKIP,
            gravity: [0.0, 0.0, -9.81],
            bodies: vec![
                Body {
                    name: "torso",
                    parent: None,
                    pos: [0.0; 3],
                    joints: vec![
                        Joint::slide([1.0, 0.0, 0.0], None, 0.0, ARMATURE),
                        Joint::slide([0.0, 1.0, 0.0], None, 0.0, ARMATURE),
                        Joint::hinge([0.0, 0.0, 1.0], [0.0; 3], None, 0.0, ARMATURE),
                    ],
                    geoms: vec![
                        Geom::fromto([1.5, 0.0, 0.0], [0.5, 0.0, 0.0], 0.1, DENSITY, 1.0)
                            .no_contact(),
                    ],
                },
                Body {
                    name: "mid",
                    parent: Some(0),
                    pos: [0.5, 0.0, 0.0],
                    joints: vec![Joint::hinge(
                        [0.0, 0.0, 1.0],
                        [0.0; 3],
                        rotor,
                        0.0,
                        ARMATURE,
                    )],
                    geoms: vec![segment],
                },
                Body {
                    name: "back",
                    parent: Some(1),
                    pos: [-1.0, 0.0, 0.0],
                    joints: vec![Joint::hinge(
                        [0.0, 0.0, 1.0],
                        [0.0; 3],
                        rotor,
                        0.0,
                        ARMATURE,
                    )],
                    geoms: vec![segment],
                },
            ],
            motors: vec![
                Motor {
                    dof: 3,
                    gear: 150.0,
                    ctrlrange: (-1.0, 1.0),
                },
                Motor {
                    dof: 4,
                    gear: 150.0,
                    ctrlrange: (-1.0, 1.0),
                },
            ],
            ground_friction: None,
            total_mass: None,
            fluid: Some(Fluid {
                density: 4000.0,
                viscosity: 0.1,
            }),
        }
    }

    fn reset_noise(&mut self, rng: &mut Pcg64, qpos: &mut [f64], qvel: &mut [f64]) {
        add_uniform(rng, qpos, RESET_NOISE);
        add_uniform(rng, qvel, RESET_NOISE);
    }

    fn write_obs(&self, world: &World, obs: &mut [f32]) {
        rules::state_obs(world.qpos(), world.qvel(), 2, None, obs);
    }

    fn evaluate(&mut self, world: &World, before: &[f64], action: &[f32]) -> (RewardTerms, bool) {
        let vx = rules::velocity(before[0], world.qpos()[0], world.dt());
        let terms = RewardTerms {
            forward: vx,
            ctrl: -CTRL_COST_WEIGHT * sum_sq(action),
            ..RewardTerms::default()
        };
        (terms, false)
    }
}
