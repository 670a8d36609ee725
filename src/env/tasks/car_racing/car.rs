//! The car of Gymnasium 1.4.0's `car_dynamics.py` and the world it drives
//! in, on Box2D 2.3.1 itself (the `wrapped2d` crate builds Box2D's C++;
//! Gymnasium's `Box2D` 2.3.10 wheel is pybox2d on the same engine).
//!
//! The hull (four polygons, density 1), four wheels (density 0.1, category
//! 0x20, mask 0x1) on revolute joints with a motor that steers the front
//! pair and limits of +-0.4 rad, the road tiles as static sensors, and the
//! per-wheel friction model that `Car.step` computes in float64 and hands to
//! Box2D as a force. Every float64 expression keeps Python's operation
//! order, and the float32 values Box2D returns are widened exactly as
//! pybox2d does, so a step here is the same arithmetic as Gymnasium's
//! (checked against the bridge in `tests/carracing_native.rs`).
//!
//! Contacts: Gymnasium's listener reacts inside `world.Step`; here the
//! listener records (begin or end, tile, wheel) in call order and
//! [`World::step`] returns them. Nothing inside a Box2D step reads what the
//! listener changes, so applying them after the step in the same order is
//! the same.

use std::sync::{Arc, Mutex};

use wrapped2d::b2;
use wrapped2d::user_data::UserData;

use super::render::{Pose, HULL_SHAPES, SIZE, WHEEL_R, WHEEL_SHAPE};
use super::track::{sign, PolyKind, Track};

const ENGINE_POWER: f64 = 100000000.0 * SIZE * SIZE;
const WHEEL_MOMENT_OF_INERTIA: f64 = 4000.0 * SIZE * SIZE;
const FRICTION_LIMIT: f64 = 1000000.0 * SIZE * SIZE;
const WHEELPOS: [(f64, f64); 4] = [(-55.0, 80.0), (55.0, 80.0), (-55.0, -82.0), (55.0, -82.0)];
/// Box2D's solver iterations per step, `world.Step(1/FPS, 6*30, 2*30)`.
const VELOCITY_ITERATIONS: i32 = 6 * 30;
const POSITION_ITERATIONS: i32 = 2 * 30;

/// What a Box2D body is, as its user data.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Part {
    Tile(usize),
    Wheel(usize),
    Hull,
}

struct Data;
impl wrapped2d::user_data::UserDataTypes for Data {
    type BodyData = Part;
    type JointData = ();
    type FixtureData = ();
}

/// A contact the listener saw: a body touched (or stopped touching) tile
/// `tile`; `wheel` is the wheel, `None` for the hull.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct TileContact {
    pub begin: bool,
    pub tile: usize,
    pub wheel: Option<usize>,
}

/// Records tile contacts in Box2D's call order.
struct Listener(Arc<Mutex<Vec<TileContact>>>);

impl Listener {
    fn record(&mut self, begin: bool, a: Part, b: Part) {
        let (tile, other) = match (a, b) {
            (Part::Tile(t), o) | (o, Part::Tile(t)) => (t, o),
            _ => return,
        };
        let wheel = match other {
            Part::Wheel(w) => Some(w),
            _ => None,
        };
        self.0
            .lock()
            .expect("contact log")
            .push(TileContact { begin, tile, wheel });
    }
}

impl b2::ContactListener<Data> for Listener {
    fn begin_contact(&mut self, c: wrapped2d::dynamics::world::callbacks::ContactAccess<Data>) {
        self.record(true, *c.body_a.user_data(), *c.body_b.user_data());
    }
    fn end_contact(&mut self, c: wrapped2d::dynamics::world::callbacks::ContactAccess<Data>) {
        self.record(false, *c.body_a.user_data(), *c.body_b.user_data());
    }
}

/// One wheel's state beside its Box2D body (`w.gas`, `w.omega`, ...).
#[derive(Debug, Clone, Copy, Default)]
struct WheelState {
    gas: f64,
    brake: f64,
    steer: f64,
    phase: f64,
    omega: f64,
    /// `len(w.tiles)`: road tiles this wheel touches.
    tiles: usize,
}

/// The Box2D world of one episode: road tiles and the car.
pub(crate) struct World {
    world: b2::World<Data>,
    hull: b2::BodyHandle,
    wheels: [b2::BodyHandle; 4],
    joints: [b2::JointHandle; 4],
    state: [WheelState; 4],
    contacts: Arc<Mutex<Vec<TileContact>>>,
}

// SAFETY: the Box2D world is owned by this struct alone (no handle or
// pointer to it escapes), Box2D has no thread affinity, and the listener's
// log is behind a mutex; moving the whole world to another thread is sound.
unsafe impl Send for World {}

fn vec2(x: f64, y: f64) -> b2::Vec2 {
    b2::Vec2 {
        x: x as f32,
        y: y as f32,
    }
}

/// A Box2D polygon of f32 vertices (the shapes of [`HULL_SHAPES`] and
/// [`WHEEL_SHAPE`] are `car_dynamics.py`'s times `SIZE`, in the order
/// `b2PolygonShape::Set` gives them, which it gives again).
fn polygon(points: &[[f32; 2]]) -> b2::PolygonShape {
    let v: Vec<b2::Vec2> = points.iter().map(|&[x, y]| b2::Vec2 { x, y }).collect();
    b2::PolygonShape::new_with(&v)
}

impl World {
    /// The road of `track` and the car at the track's first point, as
    /// `reset` builds them (`Car(world, *track[0][1:4])`).
    pub(crate) fn new(track: &Track) -> Self {
        let contacts = Arc::new(Mutex::new(Vec::new()));
        let mut world = b2::World::<Data>::new(&b2::Vec2 { x: 0.0, y: 0.0 });
        world.set_contact_listener(Box::new(Listener(Arc::clone(&contacts))));
        for (i, poly) in track
            .polys
            .iter()
            .filter(|p| matches!(p.kind, PolyKind::Tile { .. }))
            .map(|p| p.vertices)
            .enumerate()
        {
            let shape = b2::PolygonShape::new_with(&poly.map(|[x, y]| vec2(x, y)));
            let handle = world.create_body_with(&b2::BodyDef::new(), Part::Tile(i));
            let mut def = b2::FixtureDef::new();
            def.is_sensor = true;
            world.body_mut(handle).create_fixture(&shape, &mut def);
        }
        let start = &track.points[0];
        let mut def = b2::BodyDef::new();
        def.body_type = b2::BodyType::Dynamic;
        def.position = vec2(start.x, start.y);
        def.angle = start.beta as f32;
        let hull = world.create_body_with(&def, Part::Hull);
        for poly in HULL_SHAPES {
            let mut fixture = b2::FixtureDef::new();
            fixture.density = 1.0;
            world
                .body_mut(hull)
                .create_fixture(&polygon(poly), &mut fixture);
        }
        let mut wheels = Vec::with_capacity(4);
        let mut joints = Vec::with_capacity(4);
        for (i, &(wx, wy)) in WHEELPOS.iter().enumerate() {
            let mut def = b2::BodyDef::new();
            def.body_type = b2::BodyType::Dynamic;
            def.position = vec2(start.x + wx * SIZE, start.y + wy * SIZE);
            def.angle = start.beta as f32;
            let w = world.create_body_with(&def, Part::Wheel(i));
            let mut fixture = b2::FixtureDef::new();
            fixture.density = 0.1;
            fixture.filter.category_bits = 0x0020;
            fixture.filter.mask_bits = 0x001;
            fixture.restitution = 0.0;
            world
                .body_mut(w)
                .create_fixture(&polygon(&WHEEL_SHAPE), &mut fixture);
            let mut rjd = b2::RevoluteJointDef::new(hull, w);
            rjd.local_anchor_a = vec2(wx * SIZE, wy * SIZE);
            rjd.local_anchor_b = vec2(0.0, 0.0);
            rjd.enable_motor = true;
            rjd.enable_limit = true;
            rjd.max_motor_torque = (180.0 * 900.0 * SIZE * SIZE) as f32;
            rjd.motor_speed = 0.0;
            rjd.lower_angle = -0.4;
            rjd.upper_angle = 0.4;
            joints.push(world.create_joint(&rjd));
            wheels.push(w);
        }
        Self {
            world,
            hull,
            wheels: wheels.try_into().expect("four wheels"),
            joints: joints.try_into().expect("four joints"),
            state: [WheelState::default(); 4],
            contacts,
        }
    }

    /// `Car.steer(s)`: the front wheels' target.
    pub(crate) fn steer(&mut self, s: f64) {
        self.state[0].steer = s;
        self.state[1].steer = s;
    }

    /// `Car.gas(g)`: rear-wheel drive, rising by at most 0.1 per call.
    pub(crate) fn gas(&mut self, gas: f64) {
        let gas = gas.clamp(0.0, 1.0);
        for w in &mut self.state[2..4] {
            let mut diff = gas - w.gas;
            if diff > 0.1 {
                diff = 0.1;
            }
            w.gas += diff;
        }
    }

    /// `Car.brake(b)`.
    pub(crate) fn brake(&mut self, b: f64) {
        for w in &mut self.state {
            w.brake = b;
        }
    }

    fn joint_angle(&self, i: usize) -> f64 {
        match &**self.world.joint(self.joints[i]) {
            b2::UnknownJoint::Revolute(j) => f64::from(j.joint_angle()),
            _ => unreachable!("wheel joints are revolute"),
        }
    }

    fn set_motor_speed(&mut self, i: usize, speed: f64) {
        if let b2::UnknownJoint::Revolute(j) = &mut **self.world.joint_mut(self.joints[i]) {
            j.set_motor_speed(speed as f32);
        }
    }

    /// `Car.step(dt)`: steering motors and each wheel's friction force.
    fn car_step(&mut self, dt: f64) {
        for i in 0..4 {
            let angle = self.joint_angle(i);
            let w = self.state[i];
            let diff = w.steer - angle;
            let dir = sign(diff);
            self.set_motor_speed(i, dir * (50.0 * diff.abs()).min(3.0));
            let friction_limit = if w.tiles > 0 {
                // max(FRICTION_LIMIT * 0.6, FRICTION_LIMIT * road_friction 1.0)
                FRICTION_LIMIT * 1.0
            } else {
                FRICTION_LIMIT * 0.6
            };
            let mut body = self.world.body_mut(self.wheels[i]);
            let rot = body.transform().rot;
            // GetWorldVector((0, 1)) and ((1, 0)) in float32.
            let forw = [f64::from(-rot.sin), f64::from(rot.cos)];
            let side = [f64::from(rot.cos), f64::from(rot.sin)];
            let v = *body.linear_velocity();
            let (vx, vy) = (f64::from(v.x), f64::from(v.y));
            let vf = forw[0] * vx + forw[1] * vy;
            let vs = side[0] * vx + side[1] * vy;
            let w = &mut self.state[i];
            w.omega += dt * ENGINE_POWER * w.gas / WHEEL_MOMENT_OF_INERTIA / (w.omega.abs() + 5.0);
            if w.brake >= 0.9 {
                w.omega = 0.0;
            } else if w.brake > 0.0 {
                let dir = -sign(w.omega);
                let mut val = 15.0 * w.brake;
                if val.abs() > w.omega.abs() {
                    val = w.omega.abs();
                }
                w.omega += dir * val;
            }
            w.phase += w.omega * dt;
            let wheel_rad = 1.0 * WHEEL_R * SIZE;
            let vr = w.omega * wheel_rad;
            let mut f_force = -vf + vr;
            let mut p_force = -vs;
            f_force *= 205000.0 * SIZE * SIZE;
            p_force *= 205000.0 * SIZE * SIZE;
            let force = (f_force * f_force + p_force * p_force).sqrt();
            if force.abs() > friction_limit {
                f_force /= force;
                p_force /= force;
                f_force *= friction_limit;
                p_force *= friction_limit;
            }
            w.omega -= dt * f_force * wheel_rad / WHEEL_MOMENT_OF_INERTIA;
            body.apply_force_to_center(
                &vec2(
                    p_force * side[0] + f_force * forw[0],
                    p_force * side[1] + f_force * forw[1],
                ),
                true,
            );
        }
    }

    /// `car.step(dt)` then `world.Step(dt, 180, 60)`: returns the tile
    /// contacts of the step in the listener's order, with each wheel's
    /// touched-tile count already updated.
    pub(crate) fn step(&mut self, dt: f64) -> Vec<TileContact> {
        self.car_step(dt);
        self.world
            .step(dt as f32, VELOCITY_ITERATIONS, POSITION_ITERATIONS);
        let contacts = std::mem::take(&mut *self.contacts.lock().expect("contact log"));
        for c in &contacts {
            if let Some(w) = c.wheel {
                let tiles = &mut self.state[w].tiles;
                if c.begin {
                    *tiles += 1;
                } else {
                    *tiles = tiles.saturating_sub(1);
                }
            }
        }
        contacts
    }

    fn pose(&self, body: b2::BodyHandle) -> Pose {
        let b = self.world.body(body);
        let t = b.transform();
        Pose {
            x: t.pos.x,
            y: t.pos.y,
            s: t.rot.sin,
            c: t.rot.cos,
        }
    }

    /// The hull's transform.
    pub(crate) fn hull_pose(&self) -> Pose {
        self.pose(self.hull)
    }

    /// The hull's angle (Box2D's sweep angle, not wrapped).
    pub(crate) fn hull_angle(&self) -> f32 {
        self.world.body(self.hull).angle()
    }

    /// The hull's linear velocity and angular velocity.
    pub(crate) fn hull_velocity(&self) -> ([f32; 2], f32) {
        let b = self.world.body(self.hull);
        let v = b.linear_velocity();
        ([v.x, v.y], b.angular_velocity())
    }

    /// The wheels' transforms, in `Car.wheels` order.
    pub(crate) fn wheel_poses(&self) -> [Pose; 4] {
        std::array::from_fn(|i| self.pose(self.wheels[i]))
    }

    /// Each wheel's `phase` and `omega`.
    pub(crate) fn wheel_spin(&self) -> ([f64; 4], [f64; 4]) {
        (
            std::array::from_fn(|i| self.state[i].phase),
            std::array::from_fn(|i| self.state[i].omega),
        )
    }

    /// `wheels[0].joint.angle`, the steering indicator.
    pub(crate) fn steering_angle(&self) -> f64 {
        self.joint_angle(0)
    }
}
