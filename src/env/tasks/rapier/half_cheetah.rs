//! `HalfCheetah-rapier`: Gymnasium 1.4.0 `half_cheetah_v5.py` with
//! `assets/half_cheetah.xml` (timestep 0.01, frame skip 5, `settotalmass=14`,
//! friction 0.4, per-joint damping / stiffness / ranges below, armature 0.1,
//! gears 120 90 60 120 60 30, ctrlrange [-1, 1]).
//!
//! Observation (17): qpos without the root x, then qvel (not clipped).
//! Reward `x velocity - 0.1 * sum(action^2)`, never terminated. Reset: qpos
//! uniform +-0.1, qvel `0.1 * N(0, 1)`. Differs: rapier contacts (MuJoCo's
//! `solref`/`solimp` and soft joint limits are not modelled), joint springs
//! are rapier's implicit ones with rest position 0 (MuJoCo's `springref`).

use super::hopper::{planar_motors, planar_obs, planar_root};
use super::world::{Body, Geom, Joint, ModelSpec, World};
use super::{add_normal, add_uniform, sum_sq, RewardTerms, Task};
use crate::env::tasks::mujoco::gymnasium::half_cheetah::{
    CTRL_COST_WEIGHT, FRAME_SKIP, RESET_NOISE,
};
use crate::env::tasks::mujoco::rules;
use crate::env::Pcg64;

/// `<option timestep="0.01">`.
pub const TIMESTEP: f64 = 0.01;
/// `<compiler settotalmass="14">`.
pub const TOTAL_MASS: f64 = 14.0;
const FRICTION: f64 = 0.4;
const R: f64 = 0.046;
const DENSITY: f64 = 1000.0;
const ARMATURE: f64 = 0.1;

/// Task state of `HalfCheetah-rapier`.
#[derive(Debug, Clone, Default)]
pub struct HalfCheetah;

/// One leg segment: (name, parent, pos, range, damping, stiffness, geom pos,
/// geom axisangle about y, geom half-length).
type Seg = (
    &'static str,
    usize,
    [f64; 3],
    (f64, f64),
    f64,
    f64,
    [f64; 3],
    f64,
    f64,
);

const SEGMENTS: [Seg; 6] = [
    (
        "bthigh",
        0,
        [-0.5, 0.0, 0.0],
        (-0.52, 1.05),
        6.0,
        240.0,
        [0.1, 0.0, -0.13],
        -3.8,
        0.145,
    ),
    (
        "bshin",
        1,
        [0.16, 0.0, -0.25],
        (-0.785, 0.785),
        4.5,
        180.0,
        [-0.14, 0.0, -0.07],
        -2.03,
        0.15,
    ),
    (
        "bfoot",
        2,
        [-0.28, 0.0, -0.14],
        (-0.4, 0.785),
        3.0,
        120.0,
        [0.03, 0.0, -0.097],
        -0.27,
        0.094,
    ),
    (
        "fthigh",
        0,
        [0.5, 0.0, 0.0],
        (-1.0, 0.7),
        4.5,
        180.0,
        [-0.07, 0.0, -0.12],
        0.52,
        0.133,
    ),
    (
        "fshin",
        4,
        [-0.14, 0.0, -0.24],
        (-1.2, 0.87),
        3.0,
        120.0,
        [0.065, 0.0, -0.09],
        -0.6,
        0.106,
    ),
    (
        "ffoot",
        5,
        [0.13, 0.0, -0.18],
        (-0.5, 0.5),
        1.5,
        60.0,
        [0.045, 0.0, -0.07],
        -0.6,
        0.07,
    ),
];

impl Task for HalfCheetah {
    const ID: &'static str = "HalfCheetah-rapier";
    const OBS_DIM: usize = 17;

    fn model() -> ModelSpec {
        let mut bodies = vec![Body {
            name: "torso",
            parent: None,
            pos: [0.0, 0.0, 0.7],
            joints: planar_root(0.0), // rootz has no `ref` here: qpos[1] is the displacement
            geoms: vec![
                Geom::fromto([-0.5, 0.0, 0.0], [0.5, 0.0, 0.0], R, DENSITY, FRICTION),
                Geom::axisangle_y([0.6, 0.0, 0.1], 0.87, 0.15, R, DENSITY, FRICTION),
            ],
        }];
        for (name, parent, pos, range, damping, stiffness, gpos, angle, half) in SEGMENTS {
            bodies.push(Body {
                name,
                parent: Some(parent),
                pos,
                joints: vec![Joint::hinge(
                    [0.0, 1.0, 0.0],
                    [0.0; 3],
                    Some(range),
                    damping,
                    ARMATURE,
                )
                .with_stiffness(stiffness)],
                geoms: vec![Geom::axisangle_y(gpos, angle, half, R, DENSITY, FRICTION)],
            });
        }
        let mut motors = planar_motors(6, 1.0);
        for (m, gear) in motors
            .iter_mut()
            .zip([120.0, 90.0, 60.0, 120.0, 60.0, 30.0])
        {
            m.gear = gear;
        }
        ModelSpec {
            timestep: TIMESTEP,
            frame_skip: FRAME_SKIP,
            gravity: [0.0, 0.0, -9.81],
            bodies,
            motors,
            ground_friction: Some(FRICTION),
            total_mass: Some(TOTAL_MASS),
            fluid: None,
        }
    }

    fn reset_noise(&mut self, rng: &mut Pcg64, qpos: &mut [f64], qvel: &mut [f64]) {
        add_uniform(rng, qpos, RESET_NOISE);
        add_normal(rng, qvel, RESET_NOISE);
    }

    fn write_obs(&self, world: &World, obs: &mut [f32]) {
        planar_obs(world, obs, false);
    }

    fn evaluate(&mut self, world: &World, before: &[f64], action: &[f32]) -> (RewardTerms, bool) {
        let terms = RewardTerms {
            forward: rules::velocity(before[0], world.qpos()[0], world.dt()),
            ctrl: -CTRL_COST_WEIGHT * sum_sq(action),
            ..RewardTerms::default()
        };
        (terms, false)
    }
}
