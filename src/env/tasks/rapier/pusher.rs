//! `Pusher-rapier`: Gymnasium 1.4.0 `pusher_v5.py` with
//! `assets/pusher_v5.xml` (timestep 0.01, frame skip 5, no gravity, geom
//! density 300, joint armature 0.04, damping 1 on the shoulder and 0.1 on the
//! other arm joints, 0.5 on the object and goal slides; motor gear 1 and
//! ctrlrange [-2, 2] on the seven arm joints).
//!
//! Observation (23): arm qpos (7), arm qvel (7), and the centres of mass of
//! `tips_arm`, `object` and `goal`. Reward `-0.5 |object - tips| - |object -
//! goal| - 0.1 sum(action^2)`, never terminated, 100-step limit. Reset: arm at
//! `qpos0`, goal at the origin of its slides, object position drawn as
//! Gymnasium does (`[U(-0.3, 0), U(-0.2, 0.2)]` into `obj_slidey, obj_slidex`,
//! redrawn until it is more than 0.17 from the goal), qvel uniform +-0.005 with
//! the object's and goal's set to 0. Only the wrist capsules touch the object
//! (the XML's `contype`/`conaffinity`; `condim="1"`, so frictionless); the
//! object's contact with the table carries no load without gravity and is
//! left out. Differs: rapier contacts, semi-implicit Euler as the XML's Euler.

use super::world::{Body, Contact, Geom, Joint, ModelSpec, Motor, World};
use super::{add_uniform, sum_sq, RewardTerms, Task};
use crate::env::tasks::mujoco::gymnasium::pusher::{
    CTRL_WEIGHT, DIST_WEIGHT, FRAME_SKIP, NEAR_WEIGHT,
};
use crate::env::Pcg64;

/// `<option timestep="0.01">`.
pub const TIMESTEP: f64 = 0.01;
const DENSITY: f64 = 300.0;
const ARMATURE: f64 = 0.04;
const WRIST_ROLL: usize = 8;
const OBJECT: usize = 10;
const GOAL: usize = 11;

/// Task state of `Pusher-rapier`.
#[derive(Debug, Clone, Default)]
pub struct Pusher {
    /// Object start `(obj_slidey, obj_slidex)` of the episode.
    pub cylinder_pos: [f64; 2],
}

fn hinge(axis: [f64; 3], range: (f64, f64), damping: f64) -> Vec<Joint> {
    vec![Joint::hinge(axis, [0.0; 3], Some(range), damping, ARMATURE)]
}

fn cap(a: [f64; 3], b: [f64; 3], r: f64) -> Geom {
    Geom::fromto(a, b, r, DENSITY, 0.8).no_contact()
}

fn slides() -> Vec<Joint> {
    let range = Some((-10.3213, 10.3));
    vec![
        Joint::slide([0.0, 1.0, 0.0], range, 0.5, ARMATURE),
        Joint::slide([1.0, 0.0, 0.0], range, 0.5, ARMATURE),
    ]
}

impl Task for Pusher {
    const ID: &'static str = "Pusher-rapier";
    const OBS_DIM: usize = 23;

    // the XML's literal ranges (-0.5236 is written out, not pi / 6)
    #[allow(clippy::approx_constant)]
    fn model() -> ModelSpec {
        let (x, y, z) = ([1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]);
        let sphere = |c, r| Geom::sphere(c, r, DENSITY, 0.8).no_contact();
        let tool = |a, b| Geom::fromto(a, b, 0.02, DENSITY, 0.0).with_contact(Contact::Tool);
        let body = |name, parent, pos, joints, geoms| Body {
            name,
            parent,
            pos,
            joints,
            geoms,
        };
        let bodies = vec![
            body(
                "r_shoulder_pan_link",
                None,
                [0.0, -0.6, 0.0],
                hinge(z, (-2.2854, 1.714602), 1.0),
                vec![
                    sphere([-0.06, 0.05, 0.2], 0.05),
                    sphere([0.06, 0.05, 0.2], 0.05),
                    sphere([-0.06, 0.09, 0.2], 0.03),
                    sphere([0.06, 0.09, 0.2], 0.03),
                    cap([0.0, 0.0, -0.4], [0.0, 0.0, 0.2], 0.1),
                ],
            ),
            body(
                "r_shoulder_lift_link",
                Some(0),
                [0.1, 0.0, 0.0],
                hinge(y, (-0.5236, 1.3963), 1.0),
                vec![cap([0.0, -0.1, 0.0], [0.0, 0.1, 0.0], 0.1)],
            ),
            body(
                "r_upper_arm_roll_link",
                Some(1),
                [0.0; 3],
                hinge(x, (-1.5, 1.7), 0.1),
                vec![cap([-0.1, 0.0, 0.0], [0.1, 0.0, 0.0], 0.02)],
            ),
            body(
                "r_upper_arm_link",
                Some(2),
                [0.0; 3],
                vec![],
                vec![cap([0.0; 3], [0.4, 0.0, 0.0], 0.06)],
            ),
            body(
                "r_elbow_flex_link",
                Some(3),
                [0.4, 0.0, 0.0],
                hinge(y, (-2.3213, 0.0), 0.1),
                vec![cap([0.0, -0.02, 0.0], [0.0, 0.02, 0.0], 0.06)],
            ),
            body(
                "r_forearm_roll_link",
                Some(4),
                [0.0; 3],
                hinge(x, (-1.5, 1.5), 0.1),
                vec![cap([-0.1, 0.0, 0.0], [0.1, 0.0, 0.0], 0.02)],
            ),
            body(
                "r_forearm_link",
                Some(5),
                [0.0; 3],
                vec![],
                vec![cap([0.0; 3], [0.291, 0.0, 0.0], 0.05)],
            ),
            body(
                "r_wrist_flex_link",
                Some(6),
                [0.321, 0.0, 0.0],
                hinge(y, (-1.094, 0.0), 0.1),
                vec![cap([0.0, -0.02, 0.0], [0.0, 0.02, 0.0], 0.01)],
            ),
            body(
                "r_wrist_roll_link",
                Some(7),
                [0.0; 3],
                hinge(x, (-1.5, 1.5), 0.1),
                vec![
                    tool([0.0, -0.1, 0.0], [0.0, 0.1, 0.0]),
                    tool([0.0, -0.1, 0.0], [0.1, -0.1, 0.0]),
                    tool([0.0, 0.1, 0.0], [0.1, 0.1, 0.0]),
                ],
            ),
            body(
                "tips_arm",
                Some(WRIST_ROLL),
                [0.0; 3],
                vec![],
                vec![
                    sphere([0.1, -0.1, 0.0], 0.01),
                    sphere([0.1, 0.1, 0.0], 0.01),
                ],
            ),
            body(
                "object",
                None,
                [0.45, -0.05, -0.275],
                slides(),
                vec![Geom::cylinder([0.0; 3], 0.05, 0.05, 0.01, 0.0).with_contact(Contact::Object)],
            ),
            body(
                "goal",
                None,
                [0.45, -0.05, -0.323],
                slides(),
                vec![Geom::cylinder([0.0; 3], 0.08, 0.001, 1e-5, 0.0).no_contact()],
            ),
        ];
        let motors = (0..7)
            .map(|dof| Motor {
                dof,
                gear: 1.0,
                ctrlrange: (-2.0, 2.0),
            })
            .collect();
        ModelSpec {
            timestep: TIMESTEP,
            frame_skip: FRAME_SKIP,
            gravity: [0.0; 3],
            bodies,
            motors,
            ground_friction: None,
            total_mass: None,
            fluid: None,
        }
    }

    fn reset_noise(&mut self, rng: &mut Pcg64, qpos: &mut [f64], qvel: &mut [f64]) {
        loop {
            let c = [rng.uniform(-0.3, 0.0), rng.uniform(-0.2, 0.2)];
            if (c[0] * c[0] + c[1] * c[1]).sqrt() > 0.17 {
                self.cylinder_pos = c;
                break;
            }
        }
        let n = qpos.len();
        qpos[n - 4] = self.cylinder_pos[0];
        qpos[n - 3] = self.cylinder_pos[1];
        qpos[n - 2] = 0.0;
        qpos[n - 1] = 0.0;
        add_uniform(rng, qvel, 0.005);
        let n = qvel.len();
        for v in &mut qvel[n - 4..] {
            *v = 0.0;
        }
    }

    fn write_obs(&self, world: &World, obs: &mut [f32]) {
        let (q, v) = (world.qpos(), world.qvel());
        for k in 0..7 {
            obs[k] = q[k] as f32;
            obs[7 + k] = v[k] as f32;
        }
        let points = [
            tips(world),
            world.body_point(OBJECT, [0.0; 3]),
            world.body_point(GOAL, [0.0; 3]),
        ];
        for (i, p) in points.iter().enumerate() {
            for k in 0..3 {
                obs[14 + 3 * i + k] = p[k] as f32;
            }
        }
    }

    fn evaluate(&mut self, world: &World, _before: &[f64], action: &[f32]) -> (RewardTerms, bool) {
        let t = tips(world);
        let o = world.body_point(OBJECT, [0.0; 3]);
        let g = world.body_point(GOAL, [0.0; 3]);
        let norm = |a: [f64; 3], b: [f64; 3]| {
            ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
        };
        let terms = RewardTerms {
            near: -NEAR_WEIGHT * norm(o, t),
            distance: -DIST_WEIGHT * norm(o, g),
            ctrl: -CTRL_WEIGHT * sum_sq(action),
            ..RewardTerms::default()
        };
        (terms, false)
    }
}

/// `get_body_com("tips_arm")`: the midpoint of its two fingertip spheres.
fn tips(world: &World) -> [f64; 3] {
    world.body_point(WRIST_ROLL, [0.1, 0.0, 0.0])
}
