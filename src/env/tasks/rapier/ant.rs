//! `Ant-rapier`: Gymnasium 1.4.0 `ant_v5.py` with `assets/ant.xml` (timestep
//! 0.01, frame skip 5, geom density 5 and friction 1, hip range +-30 degrees,
//! ankle ranges 30..70 / -70..-30 degrees, joint damping 1 and armature 1,
//! gears 150, ctrlrange [-1, 1]).
//!
//! Observation (105, v5's default `include_cfrc_ext_in_observation=True`):
//! qpos without the root x and y (13), qvel (14), and `clip(cfrc_ext[1:], -1,
//! 1)` (13 bodies x 6). Reward `x velocity + 1 (healthy)
//! -0.5 * sum(action^2) -5e-4 * sum(clip(cfrc_ext)^2)`; healthy while the state is finite and
//! 0.2 <= z <= 1; terminated when unhealthy. Reset: qpos uniform +-0.1
//! (quaternion renormalised), qvel `0.1 * N(0, 1)`. Differs: `cfrc_ext` is
//! rebuilt from rapier's ground-contact normal impulses (see
//! [`super::world::World::contact_wrenches`]), without friction forces; the
//! ankle `qpos0 = 0` lies outside the ankle ranges as in the XML, and rapier's
//! hard limits push it in over the first steps (MuJoCo's soft limits do so
//! more gently); rapier contacts and integrator.

use super::world::{Body, Geom, Joint, ModelSpec, Motor, World};
use super::{add_normal, add_uniform, sum_sq, RewardTerms, Task};
use crate::env::tasks::mujoco::gymnasium::ant::{
    CONTACT_COST_WEIGHT, CONTACT_FORCE_RANGE, CTRL_COST_WEIGHT, FRAME_SKIP, HEALTHY_REWARD,
    RESET_NOISE,
};
use crate::env::tasks::mujoco::rules;
use crate::env::Pcg64;

/// `<option timestep="0.01">`.
pub const TIMESTEP: f64 = 0.01;
const DENSITY: f64 = 5.0;
const FRICTION: f64 = 1.0;
const R: f64 = 0.08;
/// Bodies 1..14 of MuJoCo's model (everything but the world body).
const NBODY: usize = 13;

/// Task state of `Ant-rapier`.
#[derive(Debug, Clone, Default)]
pub struct Ant {
    forces: [[f64; 6]; NBODY],
}

impl Ant {
    /// Clipped contact wrenches of the last step (`contact_forces[1:]`).
    #[must_use]
    pub fn contact_forces(&self) -> &[[f64; 6]; NBODY] {
        &self.forces
    }
}

/// One leg: (welded body name, hip body name, direction (x, y) signs, ankle
/// axis, ankle range in degrees).
type Leg = (&'static str, &'static str, [f64; 2], [f64; 3], (f64, f64));

const LEGS: [Leg; 4] = [
    (
        "front_left_leg",
        "aux_1",
        [1.0, 1.0],
        [-1.0, 1.0, 0.0],
        (30.0, 70.0),
    ),
    (
        "front_right_leg",
        "aux_2",
        [-1.0, 1.0],
        [1.0, 1.0, 0.0],
        (-70.0, -30.0),
    ),
    (
        "back_leg",
        "aux_3",
        [-1.0, -1.0],
        [-1.0, 1.0, 0.0],
        (-70.0, -30.0),
    ),
    (
        "right_back_leg",
        "aux_4",
        [1.0, -1.0],
        [1.0, 1.0, 0.0],
        (30.0, 70.0),
    ),
];

impl Task for Ant {
    const ID: &'static str = "Ant-rapier";
    const OBS_DIM: usize = 105;

    fn model() -> ModelSpec {
        let mut bodies = vec![Body {
            name: "torso",
            parent: None,
            pos: [0.0, 0.0, 0.75],
            joints: vec![Joint::free()],
            geoms: vec![Geom::sphere([0.0; 3], 0.25, DENSITY, FRICTION)],
        }];
        for (welded, hip, [sx, sy], ankle_axis, (lo, hi)) in LEGS {
            let d = |s: f64| [s * sx, s * sy, 0.0];
            let at = bodies.len();
            bodies.push(Body {
                name: welded,
                parent: Some(0),
                pos: [0.0; 3],
                joints: vec![],
                geoms: vec![Geom::fromto([0.0; 3], d(0.2), R, DENSITY, FRICTION)],
            });
            bodies.push(Body {
                name: hip,
                parent: Some(at),
                pos: d(0.2),
                joints: vec![Joint::hinge(
                    [0.0, 0.0, 1.0],
                    [0.0; 3],
                    Some((-30f64.to_radians(), 30f64.to_radians())),
                    1.0,
                    1.0,
                )],
                geoms: vec![Geom::fromto([0.0; 3], d(0.2), R, DENSITY, FRICTION)],
            });
            bodies.push(Body {
                name: "ankle",
                parent: Some(at + 1),
                pos: d(0.2),
                joints: vec![Joint::hinge(
                    ankle_axis,
                    [0.0; 3],
                    Some((lo.to_radians(), hi.to_radians())),
                    1.0,
                    1.0,
                )],
                geoms: vec![Geom::fromto([0.0; 3], d(0.4), R, DENSITY, FRICTION)],
            });
        }
        // actuator order of ant.xml: hip_4, ankle_4, hip_1, ankle_1, hip_2,
        // ankle_2, hip_3, ankle_3 (qvel: root 0..6, then hip_k / ankle_k)
        let motors = [12, 13, 6, 7, 8, 9, 10, 11]
            .into_iter()
            .map(|dof| Motor {
                dof,
                gear: 150.0,
                ctrlrange: (-1.0, 1.0),
            })
            .collect();
        ModelSpec {
            timestep: TIMESTEP,
            frame_skip: FRAME_SKIP,
            gravity: [0.0, 0.0, -9.81],
            bodies,
            motors,
            ground_friction: Some(FRICTION),
            total_mass: None,
            fluid: None,
        }
    }

    fn reset_noise(&mut self, rng: &mut Pcg64, qpos: &mut [f64], qvel: &mut [f64]) {
        add_uniform(rng, qpos, RESET_NOISE);
        let n = qpos[3..7].iter().map(|x| x * x).sum::<f64>().sqrt();
        for x in &mut qpos[3..7] {
            *x /= n;
        }
        add_normal(rng, qvel, RESET_NOISE);
        self.forces = [[0.0; 6]; NBODY];
    }

    fn write_obs(&self, world: &World, obs: &mut [f32]) {
        let mut i = rules::state_obs(world.qpos(), world.qvel(), 2, None, obs);
        for w in &self.forces {
            for x in w {
                obs[i] = *x as f32;
                i += 1;
            }
        }
    }

    fn evaluate(&mut self, world: &World, before: &[f64], action: &[f32]) -> (RewardTerms, bool) {
        world.contact_wrenches(&mut self.forces);
        let mut contact = 0.0;
        for w in &mut self.forces {
            for x in w.iter_mut() {
                *x = x.clamp(CONTACT_FORCE_RANGE.0, CONTACT_FORCE_RANGE.1);
                contact += *x * *x;
            }
        }
        let (q, v) = (world.qpos(), world.qvel());
        let healthy = rules::ant_healthy(q, v);
        let terms = RewardTerms {
            forward: rules::velocity(before[0], q[0], world.dt()),
            survive: if healthy { HEALTHY_REWARD } else { 0.0 },
            ctrl: -CTRL_COST_WEIGHT * sum_sq(action),
            contact: -CONTACT_COST_WEIGHT * contact,
            ..RewardTerms::default()
        };
        (terms, !healthy)
    }
}
