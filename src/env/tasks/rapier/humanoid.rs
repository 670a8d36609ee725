//! `Humanoid-rapier`: Gymnasium 1.4.0 `humanoid_v5.py` with
//! `assets/humanoid.xml` (timestep 0.003, frame skip 5, per-joint damping,
//! armature and stiffness below, gears 100 / 300 / 200 / 25, ctrlrange
//! [-0.4, 0.4], geom density 1000, floor friction 1).
//!
//! Observation (348, v5's defaults): qpos without the root x and y (22), qvel
//! (23), `cinert[1:]` (13 x 10), `cvel[1:]` (13 x 6), `qfrc_actuator[6:]`
//! (17) and `cfrc_ext[1:]` (13 x 6), the com-based quantities taken about the
//! robot's centre of mass (MuJoCo's root-subtree com). Reward `1.25 * x
//! velocity of the centre of mass + 5 (healthy) - 0.1 * sum(ctrl^2) -
//! min(5e-7 * sum(cfrc_ext^2), 10)`; healthy while 1 < z < 2; terminated when
//! unhealthy. Reset noise uniform +-0.01 on qpos (quaternion renormalised)
//! and qvel.
//!
//! Differs: the bodies with two or three hinges become chains of one-hinge
//! rapier links (tiny intermediate masses); the `lwaist` / `pelvis` body
//! rotations of the XML (0.23 degrees about y) are left out; the fixed
//! tendons (no stiffness, damping or limits in the XML, so passive no-ops)
//! are left out; no self-collisions (MuJoCo lets non-adjacent limbs touch);
//! `cfrc_ext` from rapier's normal contact impulses as in `Ant-rapier`;
//! `data.ctrl` is the clipped action (Gymnasium's control cost squares the
//! unclipped `data.ctrl`; here the action as passed is used, the same thing);
//! rapier contacts and integrator instead of MuJoCo's PGS and RK4.

use super::world::{Body, Geom, Joint, ModelSpec, Motor, World};
use super::{add_uniform, sum_sq, RewardTerms, Task};
use crate::env::tasks::mujoco::gymnasium::humanoid::{
    CONTACT_COST_MAX, CONTACT_COST_WEIGHT, CTRL_COST_WEIGHT, FORWARD_WEIGHT, FRAME_SKIP,
    HEALTHY_REWARD, RESET_NOISE, STANDUP_IMPACT_WEIGHT,
};
use crate::env::tasks::mujoco::rules;
use crate::env::Pcg64;

/// `<option timestep="0.003">`.
pub const TIMESTEP: f64 = 0.003;
const DENSITY: f64 = 1000.0;
const FRICTION: f64 = 1.0;
const NBODY: usize = 13;

fn deg(lo: f64, hi: f64) -> Option<(f64, f64)> {
    Some((lo.to_radians(), hi.to_radians()))
}

fn hinge(
    axis: [f64; 3],
    pos: [f64; 3],
    range: (f64, f64),
    damping: f64,
    armature: f64,
    k: f64,
) -> Joint {
    Joint::hinge(axis, pos, deg(range.0, range.1), damping, armature).with_stiffness(k)
}

fn cap(a: [f64; 3], b: [f64; 3], r: f64) -> Geom {
    Geom::fromto(a, b, r, DENSITY, FRICTION)
}

fn ball(c: [f64; 3], r: f64) -> Geom {
    Geom::sphere(c, r, DENSITY, FRICTION)
}

/// The `humanoid.xml` body tree (MuJoCo's body order 1..14); `standup`
/// gives `humanoidstandup.xml`'s, the same model laid along +x with the
/// torso at z = 0.105 (joint axes unchanged, `left_hip_y` range -120..20).
pub(crate) fn bodies(standup: bool) -> Vec<Body> {
    let lying = |stand: [f64; 3], lie: [f64; 3]| if standup { lie } else { stand };
    let b = |name, parent: usize, pos, joints, geoms| Body {
        name,
        parent: Some(parent),
        pos,
        joints,
        geoms,
    };
    let leg = |side: f64, thigh: usize| -> Vec<Body> {
        // right leg: side = -1 (y < 0); the left leg mirrors hip_x and hip_z
        let s = -side;
        vec![
            b(
                if side < 0.0 {
                    "right_thigh"
                } else {
                    "left_thigh"
                },
                2,
                lying([0.0, 0.1 * side, -0.04], [0.0, 0.1 * side, 0.0]),
                vec![
                    hinge([s, 0.0, 0.0], [0.0; 3], (-25.0, 5.0), 5.0, 0.01, 10.0),
                    hinge([0.0, 0.0, s], [0.0; 3], (-60.0, 35.0), 5.0, 0.01, 10.0),
                    hinge(
                        [0.0, 1.0, 0.0],
                        [0.0; 3],
                        if standup && side > 0.0 {
                            (-120.0, 20.0)
                        } else {
                            (-110.0, 20.0)
                        },
                        5.0,
                        if side < 0.0 { 0.008 } else { 0.01 },
                        20.0,
                    ),
                ],
                vec![cap(
                    [0.0; 3],
                    lying([0.0, -0.01 * side, -0.34], [0.34, -0.01 * side, 0.0]),
                    0.06,
                )],
            ),
            b(
                if side < 0.0 {
                    "right_shin"
                } else {
                    "left_shin"
                },
                thigh,
                lying([0.0, -0.01 * side, -0.403], [0.403, -0.01 * side, 0.0]),
                vec![hinge(
                    [0.0, -1.0, 0.0],
                    [0.0, 0.0, 0.02],
                    (-160.0, -2.0),
                    1.0,
                    0.006,
                    if side < 0.0 { 0.0 } else { 1.0 },
                )],
                vec![cap(
                    [0.0; 3],
                    lying([0.0, 0.0, -0.3], [0.3, 0.0, 0.0]),
                    0.049,
                )],
            ),
            b(
                if side < 0.0 {
                    "right_foot"
                } else {
                    "left_foot"
                },
                thigh + 1,
                lying([0.0, 0.0, -0.45], [0.35, 0.0, -0.1]),
                vec![],
                vec![ball([0.0, 0.0, 0.1], 0.075)],
            ),
        ]
    };
    let arm = |side: f64, upper: usize| -> Vec<Body> {
        // right arm: side = -1
        let (r, n) = if side < 0.0 {
            ((-85.0, 60.0), ["right_upper_arm", "right_lower_arm"])
        } else {
            ((-60.0, 85.0), ["left_upper_arm", "left_lower_arm"])
        };
        vec![
            b(
                n[0],
                0,
                [0.0, 0.17 * side, 0.06],
                vec![
                    hinge(normalize([2.0, -side, 1.0]), [0.0; 3], r, 1.0, 0.0068, 1.0),
                    hinge(normalize([0.0, side, 1.0]), [0.0; 3], r, 1.0, 0.0051, 1.0),
                ],
                vec![Geom::fromto(
                    [0.0; 3],
                    [0.16, 0.16 * side, -0.16],
                    0.04,
                    DENSITY,
                    FRICTION,
                )],
            ),
            b(
                n[1],
                upper,
                [0.18, 0.18 * side, -0.18],
                vec![hinge(
                    normalize([0.0, -1.0, -side]),
                    [0.0; 3],
                    (-90.0, 50.0),
                    1.0,
                    0.0028,
                    0.0,
                )],
                vec![
                    cap(
                        [0.01, -0.01 * side, 0.01],
                        [0.17, -0.17 * side, 0.17],
                        0.031,
                    ),
                    ball([0.18, -0.18 * side, 0.18], 0.04),
                ],
            ),
        ]
    };
    let mut out = vec![
        Body {
            name: "torso",
            parent: None,
            pos: lying([0.0, 0.0, 1.4], [0.0, 0.0, 0.105]),
            joints: vec![Joint::free()],
            geoms: vec![
                cap([0.0, -0.07, 0.0], [0.0, 0.07, 0.0], 0.07),
                ball(lying([0.0, 0.0, 0.19], [-0.15, 0.0, 0.0]), 0.09),
                cap(
                    lying([-0.01, -0.06, -0.12], [0.11, -0.06, 0.0]),
                    lying([-0.01, 0.06, -0.12], [0.11, 0.06, 0.0]),
                    0.06,
                ),
            ],
        },
        b(
            "lwaist",
            0,
            lying([-0.01, 0.0, -0.26], [0.21, 0.0, 0.0]),
            vec![
                hinge(
                    [0.0, 0.0, 1.0],
                    [0.0, 0.0, 0.065],
                    (-45.0, 45.0),
                    5.0,
                    0.02,
                    20.0,
                ),
                hinge(
                    [0.0, 1.0, 0.0],
                    [0.0, 0.0, 0.065],
                    (-75.0, 30.0),
                    5.0,
                    0.02,
                    10.0,
                ),
            ],
            vec![cap([0.0, -0.06, 0.0], [0.0, 0.06, 0.0], 0.06)],
        ),
        b(
            "pelvis",
            1,
            lying([0.0, 0.0, -0.165], [0.165, 0.0, 0.0]),
            vec![hinge(
                [1.0, 0.0, 0.0],
                [0.0, 0.0, 0.1],
                (-35.0, 35.0),
                5.0,
                0.02,
                10.0,
            )],
            vec![cap([-0.02, -0.07, 0.0], [-0.02, 0.07, 0.0], 0.09)],
        ),
    ];
    out.extend(leg(-1.0, 3));
    out.extend(leg(1.0, 6));
    out.extend(arm(-1.0, 9));
    out.extend(arm(1.0, 11));
    out
}

fn normalize(a: [f64; 3]) -> [f64; 3] {
    let n = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
    [a[0] / n, a[1] / n, a[2] / n]
}

/// Actuators of `humanoid.xml` in order: (qvel index, gear).
pub(crate) const MOTORS: [(usize, f64); 17] = [
    (7, 100.0),
    (6, 100.0),
    (8, 100.0),
    (9, 100.0),
    (10, 100.0),
    (11, 300.0),
    (12, 200.0),
    (13, 100.0),
    (14, 100.0),
    (15, 300.0),
    (16, 200.0),
    (17, 25.0),
    (18, 25.0),
    (19, 25.0),
    (20, 25.0),
    (21, 25.0),
    (22, 25.0),
];

pub(crate) fn model(standup: bool) -> ModelSpec {
    ModelSpec {
        timestep: TIMESTEP,
        frame_skip: FRAME_SKIP,
        gravity: [0.0, 0.0, -9.81],
        bodies: bodies(standup),
        motors: MOTORS
            .iter()
            .map(|&(dof, gear)| Motor {
                dof,
                gear,
                ctrlrange: (-0.4, 0.4),
            })
            .collect(),
        ground_friction: Some(FRICTION),
        total_mass: None,
        fluid: None,
    }
}

/// Writes the 348-long observation and returns the contact wrenches
/// (`cfrc_ext[1:]`) used for it.
pub(crate) fn write_humanoid_obs(world: &World, forces: &[[f64; 6]; NBODY], obs: &mut [f32]) {
    let (q, v) = (world.qpos(), world.qvel());
    let mut i = 0;
    let mut put = |x: f64, i: &mut usize| {
        obs[*i] = x as f32;
        *i += 1;
    };
    for x in q[2..].iter().chain(v) {
        put(*x, &mut i);
    }
    let c = world.robot_com();
    for b in 0..NBODY {
        for x in world.body_cinert(b, c) {
            put(x, &mut i);
        }
    }
    for b in 0..NBODY {
        for x in world.body_cvel(b, c) {
            put(x, &mut i);
        }
    }
    // qfrc_actuator[6:]: gear * ctrl on each actuated DoF
    let mut qfrc = [0.0; 17];
    for (m, u) in world.spec().motors.iter().zip(world.ctrl()) {
        qfrc[m.dof - 6] += m.gear * u;
    }
    for x in qfrc {
        put(x, &mut i);
    }
    for w in forces {
        for x in w {
            put(*x, &mut i);
        }
    }
}

/// Task state of `Humanoid-rapier`.
#[derive(Debug, Clone, Default)]
pub struct Humanoid {
    forces: [[f64; 6]; NBODY],
    com_before: f64,
}

impl Task for Humanoid {
    const ID: &'static str = "Humanoid-rapier";
    const OBS_DIM: usize = 348;

    fn model() -> ModelSpec {
        model(false)
    }

    fn reset_noise(&mut self, rng: &mut Pcg64, qpos: &mut [f64], qvel: &mut [f64]) {
        add_uniform(rng, qpos, RESET_NOISE);
        let n = qpos[3..7].iter().map(|x| x * x).sum::<f64>().sqrt();
        for x in &mut qpos[3..7] {
            *x /= n;
        }
        add_uniform(rng, qvel, RESET_NOISE);
        self.forces = [[0.0; 6]; NBODY];
    }

    fn before_step(&mut self, world: &World) {
        self.com_before = f64::from(world.robot_com().x);
    }

    fn write_obs(&self, world: &World, obs: &mut [f32]) {
        write_humanoid_obs(world, &self.forces, obs);
    }

    fn evaluate(&mut self, world: &World, _before: &[f64], action: &[f32]) -> (RewardTerms, bool) {
        world.contact_wrenches(&mut self.forces);
        let contact: f64 = self.forces.iter().flatten().map(|x| x * x).sum();
        let healthy = rules::humanoid_healthy(world.qpos());
        let vx = (f64::from(world.robot_com().x) - self.com_before) / world.dt();
        let terms = RewardTerms {
            forward: FORWARD_WEIGHT * vx,
            survive: if healthy { HEALTHY_REWARD } else { 0.0 },
            ctrl: -CTRL_COST_WEIGHT * sum_sq(action),
            contact: -(CONTACT_COST_WEIGHT * contact).min(CONTACT_COST_MAX),
            ..RewardTerms::default()
        };
        (terms, !healthy)
    }
}

/// `HumanoidStandup-rapier`: Gymnasium 1.4.0 `humanoidstandup_v5.py` with
/// `assets/humanoidstandup.xml` (the humanoid above, lying along +x).
///
/// Observation as `Humanoid-rapier` (348). Reward `qpos[2] / timestep - 0.1 *
/// sum(ctrl^2) - min(0.5e-6 * sum(cfrc_ext^2), 10) + 1` (Gymnasium divides the
/// torso height by the MuJoCo timestep 0.003, not by `dt`); never terminated.
/// Reset noise uniform +-0.01. Differs as `Humanoid-rapier`.
#[derive(Debug, Clone, Default)]
pub struct HumanoidStandup {
    forces: [[f64; 6]; NBODY],
}

impl Task for HumanoidStandup {
    const ID: &'static str = "HumanoidStandup-rapier";
    const OBS_DIM: usize = 348;

    fn model() -> ModelSpec {
        model(true)
    }

    fn reset_noise(&mut self, rng: &mut Pcg64, qpos: &mut [f64], qvel: &mut [f64]) {
        Humanoid::default().reset_noise(rng, qpos, qvel);
        self.forces = [[0.0; 6]; NBODY];
    }

    fn write_obs(&self, world: &World, obs: &mut [f32]) {
        write_humanoid_obs(world, &self.forces, obs);
    }

    fn evaluate(&mut self, world: &World, _before: &[f64], action: &[f32]) -> (RewardTerms, bool) {
        world.contact_wrenches(&mut self.forces);
        let impact: f64 = self.forces.iter().flatten().map(|x| x * x).sum();
        let terms = RewardTerms {
            forward: world.qpos()[2] / TIMESTEP,
            survive: 1.0,
            ctrl: -CTRL_COST_WEIGHT * sum_sq(action),
            contact: -(STANDUP_IMPACT_WEIGHT * impact).min(CONTACT_COST_MAX),
            ..RewardTerms::default()
        };
        (terms, false)
    }
}
