//! `BipedalWalker-rapier`: Gymnasium's BipedalWalker-v3 on rapier2d, mirroring Gymnasium 1.4.0
//! `envs/box2d/bipedal_walker.py` (normal terrain; docs/environments.md §10).
//!
//! Same as Gymnasium: the constants below, the terrain and cloud draws
//! (`terrain::walker_terrain`), the hull polygon (density 5, friction
//! 0.1), the legs (upper 8x34 px, lower 6.4x34 px, density 1) on revolute
//! joints with limits hip [-0.8, 1.1] and knee [-1.6, -0.1], the motor rule
//! (speed `SPEED * sign(a)`, maximum torque `80 * clip(|a|, 0, 1)`), the random
//! initial push, the 24-dim observation with 10 lidar rays that only see the
//! terrain, the reward (forward progress `130 x / SCALE`, hull-angle shaping,
//! torque cost `0.00035 * 80 * |a|`), and the terminations (hull contact or
//! `x < 0`: -100; `x` past the course end: terminated with the normal reward).
//! `reset` performs one zero-action step and returns its observation.
//!
//! What differs:
//! - the solver is rapier2d's (see `world.rs`); trajectories differ;
//! - Box2D creates the legs 0.53 m above where their hip joints hold them and
//!   with the knees straight (outside the knee limit) and lets the first step
//!   snap them into place; here they start where the joints put them, with
//!   the hips at `+-0.05` rad and the knees at their -0.1 limit;
//! - the terrain is one polyline collider instead of 199 edge bodies;
//! - the joints are rapier multibody joints and the initial push a force for
//!   one step (see `world.rs`);
//! - random-policy returns come out lower than Gymnasium's (about -120 over
//!   20 episodes against -100 +- 10: the walker tips further before its hull
//!   touches); `tests/env_box2d.rs` holds them within 2 Gymnasium stds;
//! - no hardcore terrain (stumps, stairs, pits), no rendering.

use rapier2d::prelude::*;

use super::terrain::{
    np_sign, walker_terrain, TERRAIN_GRASS, TERRAIN_HEIGHT, TERRAIN_LENGTH, TERRAIN_STARTPAD,
    TERRAIN_STEP,
};
use super::world::{
    dynamic_body, ground_collider, insert_joint, joint_angle_speed, new_world, polygon_px,
    revolute, robot_collider, set_motor, touching, UnwrappedAngle, FPS, GROUND_GROUP, SCALE,
};
use super::{check_phase, f32_box, Phase};
use crate::env::Pcg64;
use crate::env::{check_buffer, Action, Env, EnvError, Space, StepOutcome};

/// `MOTORS_TORQUE`.
pub const MOTORS_TORQUE: f32 = 80.0;
/// `SPEED_HIP` (rad/s).
pub const SPEED_HIP: f32 = 4.0;
/// `SPEED_KNEE` (rad/s).
pub const SPEED_KNEE: f32 = 6.0;
/// `LIDAR_RANGE = 160 / SCALE`.
pub const LIDAR_RANGE: f32 = 160.0 / SCALE;
/// `INITIAL_RANDOM`: bound of the random horizontal push (N).
pub const INITIAL_RANDOM: f64 = 5.0;
/// `HULL_POLY` in pixels.
pub const HULL_POLY: [(f32, f32); 5] = [
    (-30.0, 9.0),
    (6.0, 9.0),
    (34.0, 1.0),
    (34.0, -8.0),
    (-30.0, -8.0),
];
/// `LEG_DOWN = -8 / SCALE`: hip anchor below the hull origin.
pub const LEG_DOWN: f32 = -8.0 / SCALE;
/// `LEG_W = 8 / SCALE`.
pub const LEG_W: f32 = 8.0 / SCALE;
/// `LEG_H = 34 / SCALE`.
pub const LEG_H: f32 = 34.0 / SCALE;
/// Terrain friction `FRICTION`.
pub const FRICTION: f32 = 2.5;
/// Number of lidar rays.
pub const LIDAR_RAYS: usize = 10;

/// x past which the course is finished, `(TERRAIN_LENGTH - TERRAIN_GRASS) * TERRAIN_STEP`.
pub const COURSE_END: f64 = (TERRAIN_LENGTH - TERRAIN_GRASS) as f64 * TERRAIN_STEP;

const SCALE64: f64 = SCALE as f64;
const FPS64: f64 = FPS as f64;

struct Sim {
    world: PhysicsWorld,
    hull: RigidBodyHandle,
    hull_collider: ColliderHandle,
    /// `[upper 1, lower 1, upper 2, lower 2]`, Gymnasium's `self.legs`.
    legs: [RigidBodyHandle; 4],
    lower_colliders: [ColliderHandle; 2],
    /// `[hip 1, knee 1, hip 2, knee 2]`, Gymnasium's `self.joints`.
    joints: [MultibodyJointHandle; 4],
    angle: UnwrappedAngle,
    game_over: bool,
    prev_shaping: Option<f64>,
}

/// BipedalWalker on rapier2d, without time limit (see the module doc for what
/// differs from Gymnasium). Use [`crate::env::make`] with
/// `"BipedalWalker-rapier"` for the registered version with its 1600-step limit.
pub struct BipedalWalker {
    observation_space: Space,
    action_space: Space,
    rng: Option<Pcg64>,
    phase: Phase,
    sim: Option<Sim>,
}

impl std::fmt::Debug for BipedalWalker {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("BipedalWalker")
            .field("phase", &self.phase)
            .finish_non_exhaustive()
    }
}

impl Default for BipedalWalker {
    fn default() -> Self {
        Self::new()
    }
}

impl BipedalWalker {
    /// Gymnasium id.
    pub const ID: &'static str = "BipedalWalker-rapier";

    /// The normal (not hardcore) task.
    #[must_use]
    pub fn new() -> Self {
        let pi = std::f64::consts::PI;
        let mut low = vec![
            -pi, -5.0, -5.0, -5.0, -pi, -5.0, -pi, -5.0, -0.0, -pi, -5.0, -pi, -5.0, -0.0,
        ];
        let mut high = vec![
            pi, 5.0, 5.0, 5.0, pi, 5.0, pi, 5.0, 5.0, pi, 5.0, pi, 5.0, 5.0,
        ];
        low.extend([-1.0; LIDAR_RAYS]);
        high.extend([1.0; LIDAR_RAYS]);
        Self {
            observation_space: f32_box(&low, &high),
            action_space: f32_box(&[-1.0; 4], &[1.0; 4]),
            rng: None,
            phase: Phase::NeedsReset,
            sim: None,
        }
    }

    /// Position `(x, y)` of the hull in metres.
    #[must_use]
    pub fn hull_position(&self) -> Option<(f64, f64)> {
        let s = self.sim.as_ref()?;
        let t = s.world.bodies.get(s.hull)?.translation();
        Some((f64::from(t.x), f64::from(t.y)))
    }

    /// Whether the hull has touched the ground (Gymnasium's `game_over`).
    #[must_use]
    pub fn game_over(&self) -> bool {
        self.sim.as_ref().is_some_and(|s| s.game_over)
    }

    fn build(rng: &mut Pcg64) -> Option<Sim> {
        let ys = walker_terrain(rng);
        let mut world = new_world(-10.0);
        let ground = world.bodies.insert(RigidBodyBuilder::fixed());
        let points: Vec<Vector> = ys
            .iter()
            .enumerate()
            .map(|(i, &y)| Vector::new((i as f64 * TERRAIN_STEP) as f32, y as f32))
            .collect();
        world.colliders.insert_with_parent(
            ground_collider(ColliderBuilder::polyline(points, None), FRICTION),
            ground,
            &mut world.bodies,
        );

        let init_x = (TERRAIN_STEP * TERRAIN_STARTPAD as f64 / 2.0) as f32;
        let init_y = TERRAIN_HEIGHT as f32 + 2.0 * LEG_H;
        let hull_pos = Vector::new(init_x, init_y);
        let hull = world.bodies.insert(dynamic_body(hull_pos, 0.0));
        let hull_collider = world.colliders.insert_with_parent(
            robot_collider(polygon_px(&HULL_POLY), 5.0, 0.1),
            hull,
            &mut world.bodies,
        );
        // ApplyForceToCenter((uniform(-5, 5), 0)): acts during the first
        // world step (the one of `reset`), then is cleared.
        let fx = rng.uniform(-INITIAL_RANDOM, INITIAL_RANDOM);
        if let Some(b) = world.bodies.get_mut(hull) {
            b.add_force(Vector::new(fx as f32, 0.0), true);
        }

        let half = Vector::new(0.0, LEG_H / 2.0);
        let mut legs = [hull; 4];
        let mut lower_colliders = [hull_collider; 2];
        let mut joints = Vec::with_capacity(4);
        for (k, i) in [-1.0f32, 1.0].into_iter().enumerate() {
            let hip_angle = i * 0.05;
            let hip = hull_pos + Vector::new(0.0, LEG_DOWN);
            let upper_pos = hip - Rotation::new(hip_angle) * half;
            let upper = world.bodies.insert(dynamic_body(upper_pos, hip_angle));
            world.colliders.insert_with_parent(
                robot_collider(ColliderBuilder::cuboid(LEG_W / 2.0, LEG_H / 2.0), 1.0, 0.2),
                upper,
                &mut world.bodies,
            );
            let hip_joint = revolute(
                Vector::new(0.0, LEG_DOWN),
                half,
                [-0.8, 1.1],
                i,
                MOTORS_TORQUE,
            );
            joints.push(insert_joint(&mut world, hull, upper, hip_joint)?);

            let lower_angle = hip_angle - 0.1;
            let knee = upper_pos - Rotation::new(hip_angle) * half;
            let lower_pos = knee - Rotation::new(lower_angle) * half;
            let lower = world.bodies.insert(dynamic_body(lower_pos, lower_angle));
            let c = world.colliders.insert_with_parent(
                robot_collider(
                    ColliderBuilder::cuboid(0.8 * LEG_W / 2.0, LEG_H / 2.0),
                    1.0,
                    0.2,
                ),
                lower,
                &mut world.bodies,
            );
            let knee_joint = revolute(-half, half, [-1.6, -0.1], 1.0, MOTORS_TORQUE);
            joints.push(insert_joint(&mut world, upper, lower, knee_joint)?);
            legs[2 * k] = upper;
            legs[2 * k + 1] = lower;
            lower_colliders[k] = c;
        }
        let joints = [joints[0], joints[1], joints[2], joints[3]];
        Some(Sim {
            world,
            hull,
            hull_collider,
            legs,
            lower_colliders,
            joints,
            angle: UnwrappedAngle::new(0.0),
            game_over: false,
            prev_shaping: None,
        })
    }

    fn advance(&mut self, action: &[f32], obs: &mut [f32]) -> StepOutcome {
        let Some(sim) = self.sim.as_mut() else {
            return StepOutcome {
                reward: 0.0,
                terminated: true,
                truncated: false,
            };
        };
        for (j, &a) in action.iter().enumerate().take(4) {
            let speed = if j % 2 == 0 { SPEED_HIP } else { SPEED_KNEE };
            let a = f64::from(a);
            let motor_speed = (f64::from(speed) * np_sign(a)) as f32;
            let torque = (f64::from(MOTORS_TORQUE) * a.abs().clamp(0.0, 1.0)) as f32;
            set_motor(&mut sim.world, sim.joints[j], motor_speed, torque);
        }

        sim.world.step();
        if let Some(body) = sim.world.bodies.get_mut(sim.hull) {
            body.reset_forces(false);
        }

        sim.game_over |= touching(&sim.world, sim.hull_collider);
        let contact = [
            touching(&sim.world, sim.lower_colliders[0]),
            touching(&sim.world, sim.lower_colliders[1]),
        ];
        let (pos, vel, w, wrapped) = match sim.world.bodies.get(sim.hull) {
            Some(b) => (
                b.translation(),
                b.linvel(),
                b.angvel(),
                b.rotation().angle(),
            ),
            None => (Vector::ZERO, Vector::ZERO, 0.0, 0.0),
        };
        let angle = sim.angle.update(wrapped);

        let joint_pairs = [
            (sim.hull, sim.legs[0]),
            (sim.legs[0], sim.legs[1]),
            (sim.hull, sim.legs[2]),
            (sim.legs[2], sim.legs[3]),
        ];
        let mut js = [(0.0f32, 0.0f32); 4];
        for (o, (a, b)) in js.iter_mut().zip(joint_pairs) {
            *o = joint_angle_speed(&sim.world, a, b);
        }
        let speed_hip = f64::from(SPEED_HIP);
        let speed_knee = f64::from(SPEED_KNEE);
        let s = [
            angle,
            2.0 * f64::from(w) / FPS64,
            0.3 * f64::from(vel.x) * (600.0 / SCALE64) / FPS64,
            0.3 * f64::from(vel.y) * (400.0 / SCALE64) / FPS64,
            f64::from(js[0].0),
            f64::from(js[0].1) / speed_hip,
            f64::from(js[1].0) + 1.0,
            f64::from(js[1].1) / speed_knee,
            if contact[0] { 1.0 } else { 0.0 },
            f64::from(js[2].0),
            f64::from(js[2].1) / speed_hip,
            f64::from(js[3].0) + 1.0,
            f64::from(js[3].1) / speed_knee,
            if contact[1] { 1.0 } else { 0.0 },
        ];
        for (o, v) in obs.iter_mut().zip(s) {
            *o = v as f32;
        }

        // Lidar: the closest terrain hit along each ray, as a fraction.
        let filter = QueryFilter::default().groups(InteractionGroups::new(
            Group::ALL,
            GROUND_GROUP,
            InteractionTestMode::And,
        ));
        let query = sim.world.query_pipeline_with_filter(filter);
        for i in 0..LIDAR_RAYS {
            let a = 1.5 * i as f32 / 10.0;
            let dir = Vector::new(a.sin() * LIDAR_RANGE, -a.cos() * LIDAR_RANGE);
            let ray = Ray::new(pos, dir);
            let fraction = query.cast_ray(&ray, 1.0, true).map_or(1.0, |(_, toi)| toi);
            obs[14 + i] = fraction;
        }

        let mut shaping = 130.0 * f64::from(pos.x) / SCALE64;
        shaping -= 5.0 * s[0].abs();
        let mut reward = match sim.prev_shaping {
            Some(prev) => shaping - prev,
            None => 0.0,
        };
        sim.prev_shaping = Some(shaping);
        for &a in action.iter().take(4) {
            reward -= 0.00035 * f64::from(MOTORS_TORQUE) * f64::from(a).abs().clamp(0.0, 1.0);
        }
        let x = f64::from(pos.x);
        let mut terminated = false;
        if sim.game_over || x < 0.0 {
            reward = -100.0;
            terminated = true;
        }
        if x > COURSE_END {
            terminated = true;
        }
        StepOutcome {
            reward,
            terminated,
            truncated: false,
        }
    }
}

impl Env for BipedalWalker {
    fn id(&self) -> &str {
        Self::ID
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
        let sim = Self::build(&mut rng).ok_or_else(|| EnvError::Unsupported {
            env: Self::ID.to_string(),
            what: "building the walker's joint tree",
        })?;
        self.sim = Some(sim);
        self.rng = Some(rng);
        // Gymnasium's reset ends with `self.step(np.array([0, 0, 0, 0]))`.
        let _ = self.advance(&[0.0; 4], obs);
        self.phase = Phase::Running;
        Ok(())
    }

    fn step_into(&mut self, action: Action<'_>, obs: &mut [f32]) -> Result<StepOutcome, EnvError> {
        check_phase(Self::ID, self.phase)?;
        check_buffer(obs, self.observation_space.dim())?;
        self.action_space.check_action(Self::ID, action)?;
        let Action::Continuous(a) = action else {
            return Err(EnvError::ActionKind {
                env: Self::ID.to_string(),
                expected: "continuous",
                got: action.kind(),
            });
        };
        let out = self.advance(a, obs);
        if out.terminated {
            self.phase = Phase::Ended;
        }
        Ok(out)
    }

    /// `[x, y, vx, vy, angle, angular velocity]` of the hull (a summary of
    /// the rapier world; `set_state` is not supported).
    fn state(&self) -> Option<Vec<f64>> {
        let s = self.sim.as_ref()?;
        let b = s.world.bodies.get(s.hull)?;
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
