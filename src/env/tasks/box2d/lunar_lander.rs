//! `LunarLander-rapier` and `LunarLanderContinuous-rapier`: Gymnasium's
//! LunarLander-v3 and LunarLanderContinuous-v3 on rapier2d, mirroring
//! Gymnasium 1.4.0 `envs/box2d/lunar_lander.py` (docs/environments.md §9).
//!
//! Same as Gymnasium: the constants below, the terrain and its random draws
//! (`terrain::moon`), the lander polygon (density 5, friction 0.1),
//! the two legs (boxes 2x8 px half-extents, density 1) on revolute joints with
//! Gymnasium's limits and a 40 N m motor at +-0.3 rad/s that holds them
//! spread, the random initial force, the two dispersion draws per step, the
//! engine impulses and their application points (including the 17/SCALE
//! side-engine height of the original), the observation, the shaped reward,
//! the fuel costs, and the termination rules (body contact or `|s0| >= 1`:
//! -100; body at rest under Box2D's sleep rule: +100). `reset` performs one
//! no-op step and returns its observation, as Gymnasium does.
//!
//! What differs:
//! - the solver is rapier2d's (see `world.rs`); trajectories differ;
//! - Box2D creates each leg at angle `+-0.05` with its joint anchors 0.6 m
//!   apart and lets the first step snap it into place; here each leg starts
//!   where its joint puts it, at the limit its motor pushes against;
//! - "asleep" is Box2D's rule (0.01 m/s, 2 deg/s, 0.5 s) evaluated by this
//!   crate on the motion of the three bodies over a 0.5 s window (rapier's
//!   resting legs keep a velocity jitter that goes nowhere);
//! - the engine impulses are applied as forces during the step (same velocity
//!   change); the legs hang on multibody joints (see `world.rs`);
//! - no wind or turbulence (Gymnasium's default is off), no rendering.

use rapier2d::prelude::*;

use super::terrain::{moon, MoonTerrain, CHUNKS, LANDER_H, LANDER_W};
use super::world::{
    dynamic_body, ground_collider, insert_joint, new_world, polygon_px, revolute, robot_collider,
    touching, SleepTimer, UnwrappedAngle, FPS, SCALE,
};
use super::{check_phase, f32_box, Phase};
use crate::env::Pcg64;
use crate::env::{check_buffer, Action, Env, EnvError, Space, StepOutcome};

/// `MAIN_ENGINE_POWER`.
pub const MAIN_ENGINE_POWER: f64 = 13.0;
/// `SIDE_ENGINE_POWER`.
pub const SIDE_ENGINE_POWER: f64 = 0.6;
/// `INITIAL_RANDOM`: bound of the random initial force (N).
pub const INITIAL_RANDOM: f64 = 1000.0;
/// `LANDER_POLY` in pixels.
pub const LANDER_POLY: [(f32, f32); 6] = [
    (-14.0, 17.0),
    (-17.0, 0.0),
    (-17.0, -10.0),
    (17.0, -10.0),
    (17.0, 0.0),
    (14.0, 17.0),
];
/// `LEG_AWAY` (px).
pub const LEG_AWAY: f32 = 20.0;
/// `LEG_DOWN` (px).
pub const LEG_DOWN: f32 = 18.0;
/// `LEG_W`, `LEG_H` (px, half-extents of the leg box).
pub const LEG_W: f32 = 2.0;
/// See [`LEG_W`].
pub const LEG_H: f32 = 8.0;
/// `LEG_SPRING_TORQUE`: maximum torque of the leg motors.
pub const LEG_SPRING_TORQUE: f32 = 40.0;
/// `SIDE_ENGINE_HEIGHT` (px).
pub const SIDE_ENGINE_HEIGHT: f64 = 14.0;
/// `SIDE_ENGINE_AWAY` (px).
pub const SIDE_ENGINE_AWAY: f64 = 12.0;
/// `MAIN_ENGINE_Y_LOCATION` (px).
pub const MAIN_ENGINE_Y_LOCATION: f64 = 4.0;
/// Default gravity (`gravity = -10.0`).
pub const DEFAULT_GRAVITY: f64 = -10.0;

const SCALE64: f64 = SCALE as f64;

/// Box2D `ApplyLinearImpulse(impulse, point)` before a step, applied as the
/// force `impulse * FPS` at `point` during that step (the same velocity change
/// under the semi-implicit Euler step; the lander is the root of a rapier
/// multibody, whose velocities are driven by forces).
fn push(body: &mut RigidBody, impulse: (f64, f64), point: Vector) {
    let f = Vector::new((impulse.0 * FPS64) as f32, (impulse.1 * FPS64) as f32);
    body.add_force_at_point(f, point, true);
}
const FPS64: f64 = FPS as f64;

/// The simulated world of one episode.
struct Sim {
    world: PhysicsWorld,
    lander: RigidBodyHandle,
    lander_collider: ColliderHandle,
    legs: [RigidBodyHandle; 2],
    leg_colliders: [ColliderHandle; 2],
    terrain: MoonTerrain,
    angle: UnwrappedAngle,
    sleep: SleepTimer,
    game_over: bool,
    leg_contact: [bool; 2],
    prev_shaping: Option<f64>,
}

/// LunarLander on rapier2d, without time limit (see the module doc for what
/// differs from Gymnasium). Use [`crate::env::make`] with `"LunarLander-rapier"`
/// or `"LunarLanderContinuous-rapier"` for the registered version with its
/// 1000-step limit.
pub struct LunarLander {
    continuous: bool,
    gravity: f64,
    observation_space: Space,
    action_space: Space,
    rng: Option<Pcg64>,
    phase: Phase,
    sim: Option<Sim>,
}

impl std::fmt::Debug for LunarLander {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LunarLander")
            .field("id", &self.id())
            .field("gravity", &self.gravity)
            .field("phase", &self.phase)
            .finish_non_exhaustive()
    }
}

/// What the engines did in one step.
#[derive(Debug, Clone, Copy, Default)]
struct Engines {
    m_power: f64,
    s_power: f64,
}

impl LunarLander {
    /// Gymnasium id of the discrete version.
    pub const ID_DISCRETE: &'static str = "LunarLander-rapier";
    /// Gymnasium id of the continuous version.
    pub const ID_CONTINUOUS: &'static str = "LunarLanderContinuous-rapier";

    /// The discrete (`continuous = false`) or continuous task with default
    /// gravity.
    #[must_use]
    pub fn new(continuous: bool) -> Self {
        let observation_space = f32_box(
            &[
                -2.5,
                -2.5,
                -10.0,
                -10.0,
                -2.0 * std::f64::consts::PI,
                -10.0,
                -0.0,
                -0.0,
            ],
            &[
                2.5,
                2.5,
                10.0,
                10.0,
                2.0 * std::f64::consts::PI,
                10.0,
                1.0,
                1.0,
            ],
        );
        let action_space = if continuous {
            f32_box(&[-1.0, -1.0], &[1.0, 1.0])
        } else {
            Space::Discrete { n: 4 }
        };
        Self {
            continuous,
            gravity: DEFAULT_GRAVITY,
            observation_space,
            action_space,
            rng: None,
            phase: Phase::NeedsReset,
            sim: None,
        }
    }

    /// Gymnasium's `gravity` make-argument; it must lie in (-12, 0).
    pub fn with_gravity(mut self, gravity: f64) -> Result<Self, EnvError> {
        if !(gravity > -12.0 && gravity < 0.0) {
            return Err(EnvError::InvalidConfig {
                field: "gravity",
                value: gravity.to_string(),
                allowed: "-12 < gravity < 0",
            });
        }
        self.gravity = gravity;
        Ok(self)
    }

    /// Whether this is the continuous version.
    #[must_use]
    pub fn is_continuous(&self) -> bool {
        self.continuous
    }

    /// The helipad flags `(x1, x2)` and height of the current episode.
    #[must_use]
    pub fn helipad(&self) -> Option<(f64, f64, f64)> {
        self.sim.as_ref().map(|s| {
            (
                s.terrain.helipad_x1,
                s.terrain.helipad_x2,
                s.terrain.helipad_y,
            )
        })
    }

    /// Position `(x, y)` of the lander body in metres.
    #[must_use]
    pub fn lander_position(&self) -> Option<(f64, f64)> {
        let s = self.sim.as_ref()?;
        let b = s.world.bodies.get(s.lander)?;
        let t = b.translation();
        Some((f64::from(t.x), f64::from(t.y)))
    }

    /// Whether the lander body has touched the ground (Gymnasium's
    /// `game_over`).
    #[must_use]
    pub fn game_over(&self) -> bool {
        self.sim.as_ref().is_some_and(|s| s.game_over)
    }

    fn build(&self, rng: &mut Pcg64) -> Option<Sim> {
        let terrain = moon(rng);
        let mut world = new_world(self.gravity as f32);

        // The moon: the floor edge (0, 0)-(W, 0) and one edge per chunk.
        let ground = world.bodies.insert(RigidBodyBuilder::fixed());
        let floor = ground_collider(
            ColliderBuilder::segment(Vector::new(0.0, 0.0), Vector::new(LANDER_W as f32, 0.0)),
            0.1,
        );
        world
            .colliders
            .insert_with_parent(floor, ground, &mut world.bodies);
        let points: Vec<Vector> = (0..CHUNKS)
            .map(|i| Vector::new(terrain.chunk_x[i] as f32, terrain.smooth_y[i] as f32))
            .collect();
        let surface = ground_collider(ColliderBuilder::polyline(points, None), 0.1);
        world
            .colliders
            .insert_with_parent(surface, ground, &mut world.bodies);

        let initial_x = (LANDER_W / 2.0) as f32;
        let initial_y = LANDER_H as f32;
        let lander = world
            .bodies
            .insert(dynamic_body(Vector::new(initial_x, initial_y), 0.0));
        let lander_collider = world.colliders.insert_with_parent(
            robot_collider(polygon_px(&LANDER_POLY), 5.0, 0.1),
            lander,
            &mut world.bodies,
        );
        // ApplyForceToCenter: acts during the first world step (the one of
        // `reset`); forces are cleared after every step.
        let fx = rng.uniform(-INITIAL_RANDOM, INITIAL_RANDOM);
        let fy = rng.uniform(-INITIAL_RANDOM, INITIAL_RANDOM);
        if let Some(b) = world.bodies.get_mut(lander) {
            b.add_force(Vector::new(fx as f32, fy as f32), true);
        }

        let mut legs = [lander; 2];
        let mut leg_colliders = [lander_collider; 2];
        for (k, i) in [-1.0f32, 1.0].into_iter().enumerate() {
            let anchor2 = Vector::new(i * LEG_AWAY / SCALE, LEG_DOWN / SCALE);
            // Gymnasium: i = -1 gets [0.4, 0.9], i = +1 gets [-0.9, -0.4];
            // the motor (speed 0.3 i) pushes against 0.4 resp. -0.4.
            let limits = if i < 0.0 {
                [0.9 - 0.5, 0.9]
            } else {
                [-0.9, -0.9 + 0.5]
            };
            let angle = -i * 0.4;
            let pos = Vector::new(initial_x, initial_y) - Rotation::new(angle) * anchor2;
            let leg = world.bodies.insert(dynamic_body(pos, angle));
            let c = world.colliders.insert_with_parent(
                robot_collider(
                    ColliderBuilder::cuboid(LEG_W / SCALE, LEG_H / SCALE),
                    1.0,
                    0.2,
                ),
                leg,
                &mut world.bodies,
            );
            let joint = revolute(Vector::ZERO, anchor2, limits, 0.3 * i, LEG_SPRING_TORQUE);
            insert_joint(&mut world, lander, leg, joint)?;
            legs[k] = leg;
            leg_colliders[k] = c;
        }
        Some(Sim {
            world,
            lander,
            lander_collider,
            legs,
            leg_colliders,
            terrain,
            angle: UnwrappedAngle::new(0.0),
            sleep: SleepTimer::default(),
            game_over: false,
            leg_contact: [false; 2],
            prev_shaping: None,
        })
    }

    /// The engine powers of an (already checked) action.
    fn engines(&self, action: Action<'_>) -> (f64, f64, f64) {
        // (m_power, s_power, direction)
        match action {
            Action::Discrete(a) => match a {
                2 => (1.0, 0.0, 0.0),
                1 => (0.0, 1.0, -1.0),
                3 => (0.0, 1.0, 1.0),
                _ => (0.0, 0.0, 0.0),
            },
            Action::Continuous(x) => {
                let a0 = f64::from(x[0]).clamp(-1.0, 1.0);
                let a1 = f64::from(x[1]).clamp(-1.0, 1.0);
                let m = if a0 > 0.0 {
                    (a0.clamp(0.0, 1.0) + 1.0) * 0.5
                } else {
                    0.0
                };
                let (s, dir) = if a1.abs() > 0.5 {
                    (a1.abs().clamp(0.5, 1.0), a1.signum())
                } else {
                    (0.0, 0.0)
                };
                (m, s, dir)
            }
        }
    }

    /// One Gymnasium `step`: engines, world step, observation, reward.
    fn advance(&mut self, action: Action<'_>, obs: &mut [f32]) -> StepOutcome {
        let (m_power, s_power, direction) = self.engines(action);
        let (Some(rng), Some(sim)) = (self.rng.as_mut(), self.sim.as_mut()) else {
            return StepOutcome {
                reward: 0.0,
                terminated: true,
                truncated: false,
            };
        };
        let angle = sim.angle.get();
        let tip = (angle.sin(), angle.cos());
        let side = (-tip.1, tip.0);
        let d0 = rng.uniform(-1.0, 1.0) / SCALE64;
        let d1 = rng.uniform(-1.0, 1.0) / SCALE64;

        let mut used = Engines::default();
        if let Some(body) = sim.world.bodies.get_mut(sim.lander) {
            let p = body.translation();
            let (px, py) = (f64::from(p.x), f64::from(p.y));
            if m_power > 0.0 {
                let r = MAIN_ENGINE_Y_LOCATION / SCALE64 + 2.0 * d0;
                let ox = tip.0 * r + side.0 * d1;
                let oy = -tip.1 * r - side.1 * d1;
                let at = Vector::new((px + ox) as f32, (py + oy) as f32);
                let k = MAIN_ENGINE_POWER * m_power;
                push(body, (-ox * k, -oy * k), at);
                used.m_power = m_power;
            }
            if s_power > 0.0 {
                let r = 3.0 * d1 + direction * SIDE_ENGINE_AWAY / SCALE64;
                let ox = tip.0 * d0 + side.0 * r;
                let oy = -tip.1 * d0 - side.1 * r;
                // Gymnasium's application point uses 17/SCALE along x (a
                // known quirk) and SIDE_ENGINE_HEIGHT along y.
                let at = Vector::new(
                    (px + ox - tip.0 * 17.0 / SCALE64) as f32,
                    (py + oy + tip.1 * SIDE_ENGINE_HEIGHT / SCALE64) as f32,
                );
                let k = SIDE_ENGINE_POWER * s_power;
                push(body, (-ox * k, -oy * k), at);
                used.s_power = s_power;
            }
        }

        sim.world.step();
        if let Some(body) = sim.world.bodies.get_mut(sim.lander) {
            body.reset_forces(false);
            body.reset_torques(false);
        }

        sim.game_over |= touching(&sim.world, sim.lander_collider);
        for k in 0..2 {
            sim.leg_contact[k] = touching(&sim.world, sim.leg_colliders[k]);
        }
        let bodies = [sim.lander, sim.legs[0], sim.legs[1]];
        let asleep = sim.sleep.update(&sim.world, &bodies);

        let (pos, vel, w) = match sim.world.bodies.get(sim.lander) {
            Some(b) => (b.translation(), b.linvel(), b.angvel()),
            None => (Vector::ZERO, Vector::ZERO, 0.0),
        };
        let wrapped = sim
            .world
            .bodies
            .get(sim.lander)
            .map_or(0.0, |b| b.rotation().angle());
        let angle = sim.angle.update(wrapped);

        let half_w = LANDER_W / 2.0;
        let half_h = LANDER_H / 2.0;
        let state = [
            (f64::from(pos.x) - half_w) / half_w,
            (f64::from(pos.y) - (sim.terrain.helipad_y + f64::from(LEG_DOWN) / SCALE64)) / half_h,
            f64::from(vel.x) * half_w / FPS64,
            f64::from(vel.y) * half_h / FPS64,
            angle,
            20.0 * f64::from(w) / FPS64,
            if sim.leg_contact[0] { 1.0 } else { 0.0 },
            if sim.leg_contact[1] { 1.0 } else { 0.0 },
        ];
        for (o, s) in obs.iter_mut().zip(state) {
            *o = s as f32;
        }

        let shaping = -100.0 * (state[0] * state[0] + state[1] * state[1]).sqrt()
            - 100.0 * (state[2] * state[2] + state[3] * state[3]).sqrt()
            - 100.0 * state[4].abs()
            + 10.0 * state[6]
            + 10.0 * state[7];
        let mut reward = match sim.prev_shaping {
            Some(prev) => shaping - prev,
            None => 0.0,
        };
        sim.prev_shaping = Some(shaping);
        reward -= used.m_power * 0.30;
        reward -= used.s_power * 0.03;

        let mut terminated = false;
        if sim.game_over || state[0].abs() >= 1.0 {
            terminated = true;
            reward = -100.0;
        }
        if asleep {
            terminated = true;
            reward = 100.0;
        }
        StepOutcome {
            reward,
            terminated,
            truncated: false,
        }
    }
}

impl Env for LunarLander {
    fn id(&self) -> &str {
        if self.continuous {
            Self::ID_CONTINUOUS
        } else {
            Self::ID_DISCRETE
        }
    }

    fn observation_space(&self) -> &Space {
        &self.observation_space
    }

    fn action_space(&self) -> &Space {
        &self.action_space
    }

    fn reset_into(&mut self, seed: Option<u64>, obs: &mut [f32]) -> Result<(), EnvError> {
        check_buffer(obs, self.observation_space.dim())?;
        let mut rng = Pcg64::for_reset(self.rng.take(), seed);
        let sim = self.build(&mut rng).ok_or_else(|| EnvError::Unsupported {
            env: self.id().to_string(),
            what: "building the lander's joint tree",
        })?;
        self.rng = Some(rng);
        self.sim = Some(sim);
        // Gymnasium's reset ends with `self.step(no-op)` and returns its obs.
        let noop = [0.0f32; 2];
        let a = if self.continuous {
            Action::Continuous(&noop)
        } else {
            Action::Discrete(0)
        };
        let _ = self.advance(a, obs);
        self.phase = Phase::Running;
        Ok(())
    }

    fn step_into(&mut self, action: Action<'_>, obs: &mut [f32]) -> Result<StepOutcome, EnvError> {
        check_phase(self.id(), self.phase)?;
        check_buffer(obs, self.observation_space.dim())?;
        self.action_space.check_action(self.id(), action)?;
        let out = self.advance(action, obs);
        if out.terminated {
            self.phase = Phase::Ended;
        }
        Ok(out)
    }

    /// `[x, y, vx, vy, angle, angular velocity]` of the lander body (a
    /// summary of the rapier world; `set_state` is not supported).
    fn state(&self) -> Option<Vec<f64>> {
        let s = self.sim.as_ref()?;
        let b = s.world.bodies.get(s.lander)?;
        let (t, v) = (b.translation(), b.linvel());
        Some(vec![
            f64::from(t.x),
            f64::from(t.y),
            f64::from(v.x),
            f64::from(v.y),
            s.angle.get(),
            f64::from(b.angvel()),
        ])
    }

    fn rng_state(&self) -> Result<Option<Pcg64>, EnvError> {
        Ok(self.rng.clone())
    }

    fn set_rng_state(&mut self, rng: Option<Pcg64>) -> Result<(), EnvError> {
        self.rng = rng;
        Ok(())
    }
}
