//! rapier2d helpers shared by the Box2D-task ports: the world with its
//! integration parameters, collision groups, contact tests that mimic Box2D's
//! "touching" rule, Box2D's sleep rule, and unwrapped body angles.
//!
//! Gymnasium 1.4.0 steps Box2D 2.3 with `world.Step(1/50, 6*30, 2*30)`
//! (`box2d/lunar_lander.py`, `box2d/bipedal_walker.py`). rapier2d has a
//! different solver (soft-constraint TGS with substeps), so the trajectories
//! differ. How Box2D maps onto rapier here:
//!
//! - one env step is one rapier step of dt = 1/50 s with
//!   [`SOLVER_SUBSTEPS`] = 8 substeps, joints warm-started, contact recycling
//!   off; CCD on for the robot bodies (Box2D runs time of impact for dynamic
//!   versus static bodies);
//! - Box2D revolute joints (anchors, limits, motor speed, max motor torque)
//!   become rapier *multibody* revolute joints with the same anchors and
//!   limits and a velocity motor (force-based, damping [`MOTOR_DAMPING`],
//!   max force = max torque). Impulse joints came apart at touchdown (the
//!   0.07 kg lander legs against the 4.8 kg body) and their motors slipped
//!   under a load below their torque bound; the multibody motor holds;
//! - Box2D's `ApplyLinearImpulse` / `ApplyForceToCenter` before a step become
//!   a force for that step (`impulse * 50`), cleared after it: the same
//!   velocity change, and forces are what drive a multibody root;
//! - friction mixes as Box2D's `sqrt(f1 * f2)` (rapier `GeometricMean`),
//!   restitution 0; collision filtering by the same category/mask pairs;
//! - "touching" is a contact point within Box2D's 0.01 m polygon skin;
//! - "asleep" is Box2D's sleep rule on the motion over a 0.5 s window
//!   (see [`SleepTimer`]).

use rapier2d::prelude::*;

/// Simulation rate of both tasks (Gymnasium `FPS = 50`).
pub(crate) const FPS: f32 = 50.0;
/// Gymnasium `SCALE = 30.0` (pixels per metre); positions are in metres.
pub(crate) const SCALE: f32 = 30.0;

/// rapier solver substeps per 50 Hz step (Box2D uses 180 velocity and 60
/// position iterations of a sequential-impulse solver instead).
pub(crate) const SOLVER_SUBSTEPS: usize = 8;

/// Box2D reports a contact as touching once the shapes are closer than the
/// sum of their polygon skins, `2 * b2_polygonRadius = 2 * 0.005` m.
pub(crate) const TOUCH_DISTANCE: f32 = 0.01;

/// Box2D 2.3 sleep rule (`b2_linearSleepTolerance`, `b2_angularSleepTolerance`,
/// `b2_timeToSleep`): an island sleeps after all its bodies moved slower than
/// these for 0.5 s.
pub(crate) const LINEAR_SLEEP_TOLERANCE: f32 = 0.01;
/// 2 degrees per second.
pub(crate) const ANGULAR_SLEEP_TOLERANCE: f32 = 2.0 / 180.0 * std::f32::consts::PI;
/// Seconds under the tolerances before an island sleeps.
pub(crate) const TIME_TO_SLEEP: f32 = 0.5;

/// Damping of the velocity motors: large enough that the motor is a hard
/// velocity constraint bounded by its maximum torque, as Box2D's joint motor.
pub(crate) const MOTOR_DAMPING: f32 = 1.0e6;

/// Collision category of the terrain (Box2D `categoryBits = 0x0001`).
pub(crate) const GROUND_GROUP: Group = Group::GROUP_1;
/// Collision category of every robot part (lander `0x0010`, legs `0x0020`,
/// walker parts `0x0020`); they all have `maskBits = 0x001`.
pub(crate) const ROBOT_GROUP: Group = Group::GROUP_2;

/// Interaction groups of the terrain: collides with everything.
pub(crate) fn ground_groups() -> InteractionGroups {
    InteractionGroups::new(GROUND_GROUP, Group::ALL, InteractionTestMode::And)
}

/// Interaction groups of a robot part: collides with the terrain only.
pub(crate) fn robot_groups() -> InteractionGroups {
    InteractionGroups::new(ROBOT_GROUP, GROUND_GROUP, InteractionTestMode::And)
}

/// An empty world with gravity `(0, gravity_y)` and this crate's integration
/// parameters (dt = 1/50 s, [`SOLVER_SUBSTEPS`] substeps, warm-started joints,
/// no contact recycling so that contact distances are fresh every step).
pub(crate) fn new_world(gravity_y: f32) -> PhysicsWorld {
    let mut world = PhysicsWorld::new();
    world.gravity = Vector::new(0.0, gravity_y);
    let p = &mut world.integration_parameters;
    p.dt = 1.0 / FPS;
    p.num_solver_iterations = SOLVER_SUBSTEPS;
    p.warmstart_joints = true;
    p.contact_recycling = false;
    p.length_unit = 1.0;
    world
}

/// A dynamic body at `pos` with angle `angle` and continuous collision
/// detection on (Box2D runs time-of-impact for dynamic versus static bodies).
pub(crate) fn dynamic_body(pos: Vector, angle: f32) -> RigidBodyBuilder {
    RigidBodyBuilder::dynamic()
        .translation(pos)
        .rotation(angle)
        .ccd_enabled(true)
        .can_sleep(false)
}

/// A robot collider: density, Box2D-mixed friction with the ground
/// (`sqrt(f1 * f2)`, rapier's `GeometricMean`), restitution 0.
pub(crate) fn robot_collider(
    shape: ColliderBuilder,
    density: f32,
    friction: f32,
) -> ColliderBuilder {
    shape
        .density(density)
        .friction(friction)
        .friction_combine_rule(CoefficientCombineRule::GeometricMean)
        .restitution(0.0)
        .collision_groups(robot_groups())
}

/// A terrain collider with the given friction.
pub(crate) fn ground_collider(shape: ColliderBuilder, friction: f32) -> ColliderBuilder {
    shape
        .friction(friction)
        .friction_combine_rule(CoefficientCombineRule::GeometricMean)
        .restitution(0.0)
        .collision_groups(ground_groups())
}

/// A convex polygon collider from Gymnasium pixel coordinates divided by
/// [`SCALE`].
pub(crate) fn polygon_px(points: &[(f32, f32)]) -> ColliderBuilder {
    let pts: Vec<Vector> = points
        .iter()
        .map(|&(x, y)| Vector::new(x / SCALE, y / SCALE))
        .collect();
    // The polygons are constants of the task, convex by construction.
    ColliderBuilder::convex_hull(&pts).expect("constant convex polygon")
}

/// Whether `collider` touches another collider (Box2D `BeginContact` until
/// `EndContact`): some contact point closer than [`TOUCH_DISTANCE`].
pub(crate) fn touching(world: &PhysicsWorld, collider: ColliderHandle) -> bool {
    world.narrow_phase.contact_pairs_with(collider).any(|pair| {
        pair.manifolds()
            .iter()
            .any(|m| m.points.iter().any(|p| p.dist <= TOUCH_DISTANCE))
    })
}

/// Box2D's sleep rule over a set of bodies (one island): asleep once every
/// body has moved slower than the tolerances for [`TIME_TO_SLEEP`].
///
/// Box2D compares each body's instantaneous velocity with the tolerances.
/// rapier's resting contacts against motor-loaded joint limits keep a small
/// jitter (about 1e-3 rad per step on the legs) that goes nowhere, so here
/// "slower than the tolerances for 0.5 s" means: during the last 0.5 s no body
/// left the pose it had at the start of that window by more than
/// `tolerance * 0.5 s` (5 mm, 1 degree).
#[derive(Debug, Clone, Default)]
pub(crate) struct SleepTimer {
    time: f32,
    anchor: Vec<(Vector, Rotation)>,
}

impl SleepTimer {
    /// Advances the timer by one step; returns `true` once the bodies have
    /// been at rest for [`TIME_TO_SLEEP`] (the island would be asleep).
    pub(crate) fn update(&mut self, world: &PhysicsWorld, bodies: &[RigidBodyHandle]) -> bool {
        let poses: Vec<(Vector, Rotation)> = bodies
            .iter()
            .filter_map(|&h| world.bodies.get(h))
            .map(|b| (b.translation(), *b.rotation()))
            .collect();
        let still = poses.len() == self.anchor.len()
            && poses.iter().zip(&self.anchor).all(|((p, r), (p0, r0))| {
                (*p - *p0).length() <= LINEAR_SLEEP_TOLERANCE * TIME_TO_SLEEP
                    && (r0.inverse() * *r).angle().abs() <= ANGULAR_SLEEP_TOLERANCE * TIME_TO_SLEEP
            });
        if still {
            self.time += 1.0 / FPS;
        } else {
            self.time = 0.0;
            self.anchor = poses;
        }
        self.time >= TIME_TO_SLEEP - 0.5 / FPS
    }
}

/// Unwrapped angle of a body (Box2D's `body.angle` keeps counting past pi;
/// rapier's rotation is a unit complex number).
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct UnwrappedAngle {
    last: f32,
    total: f64,
}

impl UnwrappedAngle {
    /// Starts at `angle`.
    pub(crate) fn new(angle: f32) -> Self {
        Self {
            last: angle,
            total: f64::from(angle),
        }
    }

    /// Follows the body to its new wrapped angle (it turns less than pi per
    /// step) and returns the unwrapped angle.
    pub(crate) fn update(&mut self, wrapped: f32) -> f64 {
        let mut d = wrapped - self.last;
        let pi = std::f32::consts::PI;
        if d > pi {
            d -= 2.0 * pi;
        } else if d < -pi {
            d += 2.0 * pi;
        }
        self.last = wrapped;
        self.total += f64::from(d);
        self.total
    }

    /// The current unwrapped angle.
    pub(crate) fn get(&self) -> f64 {
        self.total
    }
}

/// Angle and angular speed of the revolute joint between `b1` and `b2`
/// (Box2D `joint.angle = angleB - angleA`, `joint.speed = wB - wA`).
pub(crate) fn joint_angle_speed(
    world: &PhysicsWorld,
    b1: RigidBodyHandle,
    b2: RigidBodyHandle,
) -> (f32, f32) {
    match (world.bodies.get(b1), world.bodies.get(b2)) {
        (Some(a), Some(b)) => {
            let rel = a.rotation().inverse() * *b.rotation();
            (rel.angle(), b.angvel() - a.angvel())
        }
        _ => (0.0, 0.0),
    }
}

/// A Box2D-style revolute joint: anchors in the two body frames, angle limits
/// and a velocity motor bounded by `max_torque`.
pub(crate) fn revolute(
    anchor1: Vector,
    anchor2: Vector,
    limits: [f32; 2],
    motor_speed: f32,
    max_torque: f32,
) -> RevoluteJointBuilder {
    RevoluteJointBuilder::new()
        .local_anchor1(anchor1)
        .local_anchor2(anchor2)
        .limits(limits)
        .contacts_enabled(false)
        .motor_model(MotorModel::ForceBased)
        .motor_velocity(motor_speed, MOTOR_DAMPING)
        .motor_max_force(max_torque)
}

/// Joins `b1` (parent) and `b2` (child) with `joint` as a multibody
/// (reduced-coordinate) joint, so that the joint cannot come apart under the
/// large mass ratios of these robots (the 0.07 kg lander legs on a 4.8 kg
/// body) and the velocity motor holds its speed exactly while its torque bound
/// allows, as Box2D's motor does. `None` if the joint would close a loop.
pub(crate) fn insert_joint(
    world: &mut PhysicsWorld,
    b1: RigidBodyHandle,
    b2: RigidBodyHandle,
    joint: RevoluteJointBuilder,
) -> Option<MultibodyJointHandle> {
    world.multibody_joints.insert(b1, b2, joint, true)
}

/// Sets the motor of a revolute joint (Box2D `joint.motorSpeed`,
/// `joint.maxMotorTorque`).
pub(crate) fn set_motor(
    world: &mut PhysicsWorld,
    joint: MultibodyJointHandle,
    motor_speed: f32,
    max_torque: f32,
) {
    if let Some((mb, link)) = world.multibody_joints.get_mut(joint) {
        if let Some(l) = mb.link_mut(link) {
            l.joint
                .data
                .set_motor_velocity(JointAxis::AngX, motor_speed, MOTOR_DAMPING)
                .set_motor_max_force(JointAxis::AngX, max_torque);
        }
    }
}
