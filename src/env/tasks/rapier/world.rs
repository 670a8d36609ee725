//! A small articulated-body layer on rapier3d for the MuJoCo-style tasks.
//!
//! A [`ModelSpec`] is a MuJoCo-like body tree written as Rust constants (the
//! numbers of Gymnasium 1.4.0's `envs/mujoco/assets/*.xml`): bodies with an
//! offset in their parent frame, hinge / slide / free joints, capsule and
//! sphere geoms with a density, torque motors (`gear * ctrl`, `ctrl` clipped to
//! `ctrlrange`) and a timestep / frame skip. [`World`] builds it as one rapier
//! multibody (reduced coordinates) rooted at a fixed anchor body and exposes
//! MuJoCo's `qpos` / `qvel` layout.
//!
//! Mapping from MuJoCo to rapier:
//! - every MuJoCo body that has joints becomes one rapier multibody link; a
//!   body without joints is welded onto its parent link (its geoms are added to
//!   the parent's rigid body, so its mass is merged there);
//! - the joints of one body become one rapier generic joint: a single hinge or
//!   slide (any axis: the joint frame's X axis is turned onto the MuJoCo axis),
//!   several joints along coordinate axes (the planar roots `rootx, rootz,
//!   rooty`, the swimmer's `slider1, slider2, free_body_rot`, Pusher's object
//!   slides; MuJoCo's joint order is mapped onto rapier's x, y, z order), or a
//!   free joint (MuJoCo's `qvel` angular part is in the body frame, rapier's in
//!   the world frame: converted both ways); a body with several hinges
//!   (Humanoid) becomes a chain of one-hinge links at the body frame, the
//!   intermediate ones with a tiny mass (1e-6 kg), as MuJoCo composes a
//!   body's joints in order;
//! - joint `damping` and `armature` map onto rapier's per-DoF multibody damping
//!   (implicit, as in MuJoCo) and armature; joint `stiffness` onto rapier's
//!   implicit per-DoF joint spring (rest position = `qpos0`, MuJoCo's default
//!   `springref`); joint ranges onto rapier joint limits (hard, where
//!   MuJoCo's are soft);
//! - actuators apply `gear * clip(ctrl)` as an equal and opposite torque
//!   (hinge) or force (slide) on the child link and its parent;
//! - masses come from the geom volumes times density (MuJoCo's
//!   `inertiafromgeom`), scaled to a total mass where the XML says
//!   `settotalmass`;
//! - contacts: robot geoms collide with a ground half-space only (MuJoCo's
//!   `contype/conaffinity` in these models allow little else; Pusher's wrist
//!   and object form a second class, see [`Contact`]), with friction
//!   combined by `max` as MuJoCo does; rapier's contact model is its own (no
//!   `solref`/`solimp`, no `margin`), and robot self-collisions are off;
//! - the integrator is rapier's (semi-implicit, with its solver substeps),
//!   stepped once per MuJoCo timestep (`frame_skip` steps per env step), where
//!   several XMLs ask MuJoCo for RK4;
//! - the optional fluid (Swimmer) follows MuJoCo's inertia-box model: Stokes
//!   drag from `viscosity` and quadratic drag from `density`, from each
//!   link's equivalent inertia box, applied as a user force each substep.

use rapier3d::prelude::*;

pub use super::model::{Body, Contact, Fluid, Geom, Joint, JointKind, ModelSpec, Motor, Shape};

/// How one link's rapier generic joint maps onto MuJoCo's joints.
#[derive(Debug, Clone)]
struct LinkMap {
    handle: RigidBodyHandle,
    /// Multibody link id.
    link_id: usize,
    /// Rapier handle of the parent link (`None` = anchor).
    parent: Option<usize>,
    /// Index into `qpos` of this link's first coordinate.
    qpos_at: usize,
    /// Index into `qvel` of this link's first DoF.
    qvel_at: usize,
    /// For each of the link's MuJoCo joints (non-free): the rapier spatial
    /// axis (0..6) that carries it and the `ref` offset.
    axes: Vec<(usize, f64)>,
    free: bool,
    /// Joint frame rotation in the parent link (to turn DoF axes into world).
    frame1_rot: Rotation,
    /// An intermediate link of a multi-hinge body (no geoms, tiny mass).
    virtual_link: bool,
}

/// A built model: the rapier world plus the MuJoCo state layout.
pub struct World {
    phys: PhysicsWorld,
    spec: ModelSpec,
    links: Vec<LinkMap>,
    /// For each MuJoCo body: (link index or `None` for world, offset in link frame).
    body_link: Vec<(Option<usize>, Vector)>,
    /// Robot colliders' MuJoCo body index.
    ground: Option<ColliderHandle>,
    mb: MultibodyIndex,
    qpos: Vec<f64>,
    qvel: Vec<f64>,
    ctrl: Vec<f64>,
    /// Equivalent inertia boxes per link (fluid model).
    fluid_boxes: Vec<[f64; 3]>,
    /// Mass properties of each MuJoCo body's own geoms, in its link's frame.
    body_mprops: Vec<MassProperties>,
}

impl LinkMap {
    /// Position of MuJoCo joint `k` of this link among the link's rapier DoFs
    /// (rapier orders free axes as x, y, z, then rotations; MuJoCo keeps the
    /// XML order, e.g. Pusher's `obj_slidey` before `obj_slidex`).
    fn slot(&self, k: usize) -> usize {
        if self.free {
            return k;
        }
        let a = self.axes[k].0;
        self.axes.iter().filter(|(b, _)| *b < a).count()
    }
}

impl std::fmt::Debug for World {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("World")
            .field("qpos", &self.qpos)
            .field("qvel", &self.qvel)
            .finish()
    }
}

impl Clone for World {
    fn clone(&self) -> Self {
        let mut w = World::new(self.spec.clone());
        w.set_state(&self.qpos, &self.qvel);
        w.ctrl.clone_from(&self.ctrl);
        w
    }
}

fn v3(a: [f64; 3]) -> Vector {
    Vector::new(a[0] as Real, a[1] as Real, a[2] as Real)
}

/// Rapier spatial axis index of a coordinate-aligned MuJoCo axis.
fn axis_index(axis: [f64; 3]) -> Option<usize> {
    match axis {
        [x, y, z] if x == 1.0 && y == 0.0 && z == 0.0 => Some(0),
        [x, y, z] if x == 0.0 && y == 1.0 && z == 0.0 => Some(1),
        [x, y, z] if x == 0.0 && y == 0.0 && z == 1.0 => Some(2),
        _ => None,
    }
}

/// Rapier solver substeps per MuJoCo timestep. MuJoCo takes one step per
/// `timestep`; rapier's default is 4 substeps. One keeps the tasks at or above
/// MuJoCo's speed, and the models' timesteps (2 to 20 ms) are small enough for
/// it (zero-action behaviour is the same as with 4, see tests/env_mujoco.rs).
pub const SOLVER_ITERATIONS: usize = 1;

const ROBOT_GROUP: Group = Group::GROUP_2;
const GROUND_GROUP: Group = Group::GROUP_3;
const TOOL_GROUP: Group = Group::GROUP_4;
const OBJECT_GROUP: Group = Group::GROUP_5;

impl World {
    /// Builds the model in its XML pose (`qpos0`, zero velocity).
    ///
    /// # Panics
    /// On a malformed spec (the specs are constants of this crate).
    pub fn new(spec: ModelSpec) -> Self {
        let mut phys = physics_world(&spec);
        let scale = mass_scale(&spec);
        let anchor = phys
            .bodies
            .insert(RigidBodyBuilder::fixed().can_sleep(false).build());
        let ground = add_ground(&mut phys, &spec);
        let mut asm = Assembly::new(spec.bodies.len());
        for (bi, body) in spec.bodies.iter().enumerate() {
            asm.add_body(&mut phys, anchor, body, bi, scale);
        }
        let mb = asm.configure_multibody(&mut phys);
        let fluid_boxes = fluid_boxes(&phys, &asm.links);

        let nq = spec.nq();
        let nv = spec.nv();
        let nu = spec.motors.len();
        let mut w = World {
            phys,
            links: asm.links,
            body_link: asm.body_link,
            ground,
            mb,
            qpos: vec![0.0; nq],
            qvel: vec![0.0; nv],
            ctrl: vec![0.0; nu],
            fluid_boxes,
            body_mprops: asm.body_mprops,
            spec,
        };
        let q0 = w.spec.qpos0();
        let v0 = vec![0.0; nv];
        w.set_state(&q0, &v0);
        w
    }

    /// The model.
    pub fn spec(&self) -> &ModelSpec {
        &self.spec
    }

    /// MuJoCo `data.qpos`.
    pub fn qpos(&self) -> &[f64] {
        &self.qpos
    }

    /// MuJoCo `data.qvel`.
    pub fn qvel(&self) -> &[f64] {
        &self.qvel
    }

    /// Env-step duration `timestep * frame_skip` (Gymnasium's `dt`).
    pub fn dt(&self) -> f64 {
        self.spec.timestep * self.spec.frame_skip as f64
    }

    /// Sets `qpos` / `qvel` (MuJoCo `set_state`); quaternions are normalised.
    pub fn set_state(&mut self, qpos: &[f64], qvel: &[f64]) {
        let m = self
            .phys
            .multibody_joints
            .get_multibody_mut(self.mb)
            .expect("multibody exists");
        let ndofs = m.ndofs();
        let mut disp = vec![0.0; ndofs + 6];
        for l in &self.links {
            let link = m.link(l.link_id).expect("link");
            let c = link.joint().coords();
            if l.free {
                for k in 0..3 {
                    disp[l.qvel_at + k] = (qpos[l.qpos_at + k] - l.axes[k].1) as Real - c[k];
                }
                let q = &qpos[l.qpos_at + 3..l.qpos_at + 7];
                let target =
                    Rotation::from_xyzw(q[1] as Real, q[2] as Real, q[3] as Real, q[0] as Real)
                        .normalize();
                let cur = link.joint().joint_rot();
                let d = (target * cur.inverse()).to_scaled_axis();
                disp[l.qvel_at + 3] = d.x;
                disp[l.qvel_at + 4] = d.y;
                disp[l.qvel_at + 5] = d.z;
            } else {
                for (k, &(axis, reference)) in l.axes.iter().enumerate() {
                    disp[l.qvel_at + l.slot(k)] =
                        (qpos[l.qpos_at + k] - reference) as Real - c[axis];
                }
            }
        }
        m.apply_displacements(&disp);
        {
            let mut gv = m.generalized_velocity_mut();
            for l in &self.links {
                if l.free {
                    for k in 0..3 {
                        gv[l.qvel_at + k] = qvel[l.qvel_at + k] as Real;
                    }
                    // MuJoCo: local-frame angular velocity; rapier: world frame
                    let q = &qpos[l.qpos_at + 3..l.qpos_at + 7];
                    let r =
                        Rotation::from_xyzw(q[1] as Real, q[2] as Real, q[3] as Real, q[0] as Real)
                            .normalize();
                    let wl = Vector::new(
                        qvel[l.qvel_at + 3] as Real,
                        qvel[l.qvel_at + 4] as Real,
                        qvel[l.qvel_at + 5] as Real,
                    );
                    let ww = r * wl;
                    gv[l.qvel_at + 3] = ww.x;
                    gv[l.qvel_at + 4] = ww.y;
                    gv[l.qvel_at + 5] = ww.z;
                } else {
                    for k in 0..l.axes.len() {
                        gv[l.qvel_at + l.slot(k)] = qvel[l.qvel_at + k] as Real;
                    }
                }
            }
        }
        m.forward_kinematics(&self.phys.bodies, false);
        m.update_rigid_bodies(&mut self.phys.bodies, true);
        // rigid-body velocities from the body jacobians
        let gv = m.generalized_velocity().clone_owned();
        for l in &self.links {
            let j = m.body_jacobian(l.link_id);
            let v = j * &gv;
            if let Some(rb) = self.phys.bodies.get_mut(l.handle) {
                rb.set_linvel(Vector::new(v[0], v[1], v[2]), false);
                rb.set_angvel(Vector::new(v[3], v[4], v[5]), false);
            }
        }
        self.read_state();
    }

    fn read_state(&mut self) {
        let m = self
            .phys
            .multibody_joints
            .get_multibody(self.mb)
            .expect("multibody exists");
        let gv = m.generalized_velocity();
        for l in &self.links {
            let link = m.link(l.link_id).expect("link");
            let c = link.joint().coords();
            if l.free {
                for k in 0..3 {
                    self.qpos[l.qpos_at + k] = f64::from(c[k]) + l.axes[k].1;
                    self.qvel[l.qvel_at + k] = f64::from(gv[l.qvel_at + k]);
                }
                let r = link.joint().joint_rot();
                self.qpos[l.qpos_at + 3] = f64::from(r.w);
                self.qpos[l.qpos_at + 4] = f64::from(r.x);
                self.qpos[l.qpos_at + 5] = f64::from(r.y);
                self.qpos[l.qpos_at + 6] = f64::from(r.z);
                let ww = Vector::new(gv[l.qvel_at + 3], gv[l.qvel_at + 4], gv[l.qvel_at + 5]);
                let wl = r.inverse() * ww;
                self.qvel[l.qvel_at + 3] = f64::from(wl.x);
                self.qvel[l.qvel_at + 4] = f64::from(wl.y);
                self.qvel[l.qvel_at + 5] = f64::from(wl.z);
            } else {
                for (k, &(axis, reference)) in l.axes.iter().enumerate() {
                    self.qpos[l.qpos_at + k] = f64::from(c[axis]) + reference;
                    self.qvel[l.qvel_at + k] = f64::from(gv[l.qvel_at + l.slot(k)]);
                }
            }
        }
    }

    /// Sets the controls (clipped to each motor's `ctrlrange`, as MuJoCo does
    /// for `ctrllimited` actuators).
    pub fn set_ctrl(&mut self, ctrl: &[f32]) {
        for (i, (c, m)) in ctrl.iter().zip(&self.spec.motors).enumerate() {
            self.ctrl[i] = f64::from(*c).clamp(m.ctrlrange.0, m.ctrlrange.1);
        }
    }

    /// The clipped controls in use.
    pub fn ctrl(&self) -> &[f64] {
        &self.ctrl
    }

    /// Runs `frame_skip` physics steps with the current controls.
    pub fn do_simulation(&mut self) {
        for _ in 0..self.spec.frame_skip {
            self.apply_forces();
            self.phys.step();
        }
        self.read_state();
    }

    fn apply_forces(&mut self) {
        for l in &self.links {
            if let Some(rb) = self.phys.bodies.get_mut(l.handle) {
                rb.reset_forces(false);
                rb.reset_torques(false);
            }
        }
        for (mi, motor) in self.spec.motors.iter().enumerate() {
            let tau = (motor.gear * self.ctrl[mi]) as Real;
            if tau == 0.0 {
                continue;
            }
            // find the link carrying this DoF
            let Some(l) = self
                .links
                .iter()
                .find(|l| motor.dof >= l.qvel_at && motor.dof < l.qvel_at + l.axes.len())
            else {
                continue;
            };
            let axis = l.axes[motor.dof - l.qvel_at].0;
            let parent_rot = l.parent.map_or(Rotation::IDENTITY, |p| {
                *self.phys.bodies[self.links[p].handle].rotation()
            });
            let mut unit = Vector::ZERO;
            unit[axis % 3] = 1.0;
            let world_axis = parent_rot * (l.frame1_rot * unit);
            let parent_handle = l.parent.map(|p| self.links[p].handle);
            if axis >= 3 {
                if let Some(rb) = self.phys.bodies.get_mut(l.handle) {
                    rb.add_torque(world_axis * tau, false);
                }
                if let Some(ph) = parent_handle {
                    if let Some(rb) = self.phys.bodies.get_mut(ph) {
                        rb.add_torque(-world_axis * tau, false);
                    }
                }
            } else {
                let point = self.phys.bodies[l.handle].center_of_mass();
                if let Some(rb) = self.phys.bodies.get_mut(l.handle) {
                    rb.add_force(world_axis * tau, false);
                }
                if let Some(ph) = parent_handle {
                    if let Some(rb) = self.phys.bodies.get_mut(ph) {
                        rb.add_force_at_point(-world_axis * tau, point, false);
                    }
                }
            }
        }
        if let Some(fluid) = self.spec.fluid {
            for (l, bx) in self.links.iter().zip(&self.fluid_boxes) {
                let Some(rb) = self.phys.bodies.get_mut(l.handle) else {
                    continue;
                };
                let mp = rb.mass_properties().local_mprops;
                // inertia frame in world
                let rot = rb.rotation() * mp.principal_inertia_local_frame;
                let v = rot.inverse() * rb.linvel();
                let w = rot.inverse() * rb.angvel();
                let (rho, mu) = (fluid.density, fluid.viscosity);
                let d = (bx[0] + bx[1] + bx[2]) / 3.0;
                let pi = std::f64::consts::PI;
                let mut f = [0.0f64; 3];
                let mut t = [0.0f64; 3];
                for i in 0..3 {
                    let (j, k) = ((i + 1) % 3, (i + 2) % 3);
                    let vi = f64::from(v[i]);
                    let wi = f64::from(w[i]);
                    f[i] = -3.0 * pi * d * mu * vi - 0.5 * rho * bx[j] * bx[k] * vi.abs() * vi;
                    t[i] = -pi * d * d * d * mu * wi
                        - rho * bx[i] * (bx[j].powi(4) + bx[k].powi(4)) / 64.0 * wi.abs() * wi;
                }
                let fw = rot * v3(f);
                let tw = rot * v3(t);
                rb.add_force(fw, false);
                rb.add_torque(tw, false);
            }
        }
    }

    /// World position of a point given in a MuJoCo body's frame.
    pub fn body_point(&self, body: usize, local: [f64; 3]) -> [f64; 3] {
        let (link, off) = self.body_link[body];
        let p = off + v3(local);
        let w = match link {
            None => p,
            Some(l) => self.phys.bodies[self.links[l].handle]
                .position()
                .transform_point(p),
        };
        [f64::from(w.x), f64::from(w.y), f64::from(w.z)]
    }

    /// MuJoCo's `cinert` of a body: its inertia about the point `c` (MuJoCo
    /// uses the root subtree's centre of mass) in world axes, as `[xx, yy, zz,
    /// xy, xz, yz, m dx, m dy, m dz, m]` with `d` = body centre of mass - `c`.
    pub fn body_cinert(&self, body: usize, c: Vector) -> [f64; 10] {
        let mp = &self.body_mprops[body];
        let Some(l) = self.body_link[body].0 else {
            return [0.0; 10];
        };
        let pose = self.phys.bodies[self.links[l].handle].position();
        let m = f64::from(mp.mass());
        let com = pose.transform_point(mp.local_com);
        let rot = Matrix::from_quat(pose.rotation * mp.principal_inertia_local_frame);
        let pi = mp.principal_inertia();
        let inertia = rot * Matrix::from_diagonal(pi) * rot.transpose();
        let d = com - c;
        let (dx, dy, dz) = (f64::from(d.x), f64::from(d.y), f64::from(d.z));
        let e = |i: usize, j: usize| f64::from(inertia.col(j)[i]);
        [
            e(0, 0) + m * (dy * dy + dz * dz),
            e(1, 1) + m * (dx * dx + dz * dz),
            e(2, 2) + m * (dx * dx + dy * dy),
            e(0, 1) - m * dx * dy,
            e(0, 2) - m * dx * dz,
            e(1, 2) - m * dy * dz,
            m * dx,
            m * dy,
            m * dz,
            m,
        ]
    }

    /// MuJoCo's `cvel` of a body: `[angular, linear]` velocity in world axes,
    /// the linear part of the body-fixed point at `c`.
    pub fn body_cvel(&self, body: usize, c: Vector) -> [f64; 6] {
        let Some(l) = self.body_link[body].0 else {
            return [0.0; 6];
        };
        let rb = &self.phys.bodies[self.links[l].handle];
        let w = rb.angvel();
        let v = rb.linvel() + w.cross(c - rb.center_of_mass());
        [w.x, w.y, w.z, v.x, v.y, v.z].map(f64::from)
    }

    /// Centre of mass of the whole robot.
    pub fn robot_com(&self) -> Vector {
        let mut m = 0.0;
        let mut c = Vector::ZERO;
        for l in self.links.iter().filter(|l| !l.virtual_link) {
            let rb = &self.phys.bodies[l.handle];
            m += rb.mass();
            c += rb.center_of_mass() * rb.mass();
        }
        if m > 0.0 {
            c / m
        } else {
            c
        }
    }

    /// Mass of each MuJoCo body's geoms merged per link, summed (total mass).
    pub fn total_mass(&self) -> f64 {
        self.links
            .iter()
            .filter(|l| !l.virtual_link)
            .map(|l| f64::from(self.phys.bodies[l.handle].mass()))
            .sum()
    }

    /// Mass of the link that carries MuJoCo body `body` (welded bodies merged).
    pub fn link_mass(&self, body: usize) -> Option<f64> {
        let l = self.body_link[body].0?;
        Some(f64::from(self.phys.bodies[self.links[l].handle].mass()))
    }

    /// MuJoCo-style `cfrc_ext` from ground contacts: for each MuJoCo body,
    /// `[torque (3), force (3)]` in world axes, the torque taken about the
    /// robot's centre of mass. Rapier reports the normal impulse of each
    /// contact pair; the force is that impulse over the substep, along the
    /// ground normal, applied at the deepest contact point.
    pub fn contact_wrenches(&self, out: &mut [[f64; 6]]) {
        for w in out.iter_mut() {
            *w = [0.0; 6];
        }
        let Some(ground) = self.ground else {
            return;
        };
        let com = self.robot_com();
        let dt = self.phys.integration_parameters.dt;
        for pair in self.phys.narrow_phase.contact_pairs_with(ground) {
            let other = if pair.collider1 == ground {
                pair.collider2
            } else {
                pair.collider1
            };
            let Some(col) = self.phys.colliders.get(other) else {
                continue;
            };
            let body = col.user_data as usize;
            if body >= out.len() {
                continue;
            }
            let imp = pair.total_impulse().length();
            if imp == 0.0 {
                continue;
            }
            let f = Vector::new(0.0, 0.0, imp / dt);
            let point = match pair.find_deepest_contact() {
                Some((_, c)) => {
                    if pair.collider1 == other {
                        col.position().transform_point(c.local_p1)
                    } else {
                        col.position().transform_point(c.local_p2)
                    }
                }
                None => col.position().translation,
            };
            let t = (point - com).cross(f);
            let w = &mut out[body];
            for k in 0..3 {
                w[k] += f64::from(t[k]);
                w[3 + k] += f64::from(f[k]);
            }
        }
    }
}

/// The rapier world of a spec: gravity, timestep, solver iterations.
fn physics_world(spec: &ModelSpec) -> PhysicsWorld {
    let mut phys = PhysicsWorld::new();
    phys.gravity = v3(spec.gravity);
    phys.integration_parameters.dt = spec.timestep as Real;
    phys.integration_parameters.num_solver_iterations = SOLVER_ITERATIONS;
    phys
}

/// The mass scale of `settotalmass` (1 when the XML does not set it).
fn mass_scale(spec: &ModelSpec) -> f64 {
    match spec.total_mass {
        Some(total) => {
            let raw: f64 = spec
                .bodies
                .iter()
                .flat_map(|b| b.geoms.iter())
                .map(|g| f64::from(shape_of(g).mass_properties(g.density as Real).mass()))
                .sum();
            total / raw
        }
        None => 1.0,
    }
}

/// MuJoCo's floor plane as a fixed half-space z <= 0, if the model has one.
fn add_ground(phys: &mut PhysicsWorld, spec: &ModelSpec) -> Option<ColliderHandle> {
    spec.ground_friction.map(|mu| {
        let h = phys.bodies.insert(RigidBodyBuilder::fixed().build());
        let c = ColliderBuilder::new(SharedShape::halfspace(Vector::Z))
            .friction(mu as Real)
            .friction_combine_rule(CoefficientCombineRule::Max)
            .collision_groups(InteractionGroups::new(
                GROUND_GROUP,
                ROBOT_GROUP,
                InteractionTestMode::And,
            ))
            .build();
        phys.colliders.insert_with_parent(c, h, &mut phys.bodies)
    })
}

/// Equivalent inertia boxes of the links (the fluid model's sizes).
fn fluid_boxes(phys: &PhysicsWorld, links: &[LinkMap]) -> Vec<[f64; 3]> {
    links
        .iter()
        .map(|l| {
            let mp = phys.bodies[l.handle].mass_properties().local_mprops;
            let m = f64::from(mp.mass()).max(1e-12);
            let i = mp.principal_inertia();
            let (i0, i1, i2) = (f64::from(i.x), f64::from(i.y), f64::from(i.z));
            let side = |a: f64, b: f64, c: f64| ((b + c - a).max(1e-15) / m * 6.0).sqrt();
            [side(i0, i1, i2), side(i1, i2, i0), side(i2, i0, i1)]
        })
        .collect()
}

/// The links of a model while it is being built, with the per-DoF joint
/// properties that are set on the multibody once it is complete.
struct Assembly {
    links: Vec<LinkMap>,
    /// For each MuJoCo body: (link index or `None` for world, offset in link frame).
    body_link: Vec<(Option<usize>, Vector)>,
    link_handles: Vec<RigidBodyHandle>,
    qpos_at: usize,
    qvel_at: usize,
    damping: Vec<f64>,
    armature: Vec<f64>,
    /// (link, axis, stiffness).
    springs: Vec<(usize, usize, f64)>,
    body_mprops: Vec<MassProperties>,
}

impl Assembly {
    fn new(nbody: usize) -> Self {
        Self {
            links: Vec::new(),
            body_link: Vec::new(),
            link_handles: Vec::new(),
            qpos_at: 0,
            qvel_at: 0,
            damping: Vec::new(),
            armature: Vec::new(),
            springs: Vec::new(),
            body_mprops: vec![MassProperties::default(); nbody],
        }
    }

    /// Adds MuJoCo body `bi`: welded onto its parent link when it has no
    /// joints, else as one link, or as a chain of one-hinge links when the
    /// body carries several hinges (Humanoid): MuJoCo composes a body's
    /// joints in order, as a chain does; the links before the last have only
    /// a tiny mass and sit at the body's frame.
    fn add_body(
        &mut self,
        phys: &mut PhysicsWorld,
        anchor: RigidBodyHandle,
        body: &Body,
        bi: usize,
        scale: f64,
    ) {
        let (parent_link, parent_off) = match body.parent {
            None => (None, Vector::ZERO),
            Some(p) => self.body_link[p],
        };
        let offset = parent_off + v3(body.pos);
        if body.joints.is_empty() {
            self.body_link.push((parent_link, offset));
            if let Some(l) = parent_link {
                self.body_mprops[bi] =
                    add_geoms(phys, self.link_handles[l], body, offset, scale, bi);
            }
            return;
        }
        let world_pos = match parent_link {
            None => offset,
            Some(l) => phys.bodies[self.link_handles[l]].position().translation + offset,
        };
        let segments: Vec<Vec<Joint>> = if needs_chain(&body.joints) {
            body.joints.iter().map(|j| vec![*j]).collect()
        } else {
            vec![body.joints.clone()]
        };
        let nseg = segments.len();
        let mut parent_seg = parent_link;
        for (si, seg_joints) in segments.into_iter().enumerate() {
            let last = si + 1 == nseg;
            let mut rb = RigidBodyBuilder::dynamic()
                .translation(world_pos)
                .can_sleep(false);
            if !last {
                rb = rb.additional_mass_properties(MassProperties::new(
                    Vector::ZERO,
                    VIRTUAL_MASS,
                    Vector::splat(VIRTUAL_INERTIA),
                ));
            }
            let h = phys.bodies.insert(rb.build());
            if last {
                self.body_mprops[bi] = add_geoms(phys, h, body, Vector::ZERO, scale, bi);
            }
            let seg = Body {
                name: body.name,
                parent: body.parent,
                pos: body.pos,
                joints: seg_joints,
                geoms: Vec::new(),
            };
            let seg_offset = if si == 0 { offset } else { Vector::ZERO };
            let parent_handle = parent_seg.map_or(anchor, |l| self.link_handles[l]);
            self.add_link(phys, parent_handle, parent_seg, h, &seg, seg_offset, !last);
            parent_seg = Some(self.links.len() - 1);
        }
        self.body_link.push((parent_seg, Vector::ZERO));
    }

    /// Joins link `h` to its parent with the joint of `seg` and records its
    /// DoF layout, damping, armature and springs.
    #[allow(clippy::too_many_arguments)]
    fn add_link(
        &mut self,
        phys: &mut PhysicsWorld,
        parent_handle: RigidBodyHandle,
        parent: Option<usize>,
        h: RigidBodyHandle,
        seg: &Body,
        offset: Vector,
        virtual_link: bool,
    ) {
        let (joint, axes, free, frame1_rot) = build_joint(seg, offset);
        phys.multibody_joints
            .insert(parent_handle, h, joint, true)
            .expect("multibody joint insertion");
        let nq: usize = seg.joints.iter().map(Joint::nq).sum();
        let nv: usize = seg.joints.iter().map(Joint::nv).sum();
        self.damping.resize(self.qvel_at + nv, 0.0);
        self.armature.resize(self.qvel_at + nv, 0.0);
        for (k, j) in seg.joints.iter().enumerate() {
            if j.kind == JointKind::Free {
                continue; // MuJoCo's free joint here has no damping / armature
            }
            let slot = axes.iter().filter(|(b, _)| *b < axes[k].0).count();
            self.damping[self.qvel_at + slot] = j.damping;
            self.armature[self.qvel_at + slot] = j.armature;
        }
        for (k, j) in seg.joints.iter().enumerate() {
            if j.stiffness != 0.0 {
                self.springs
                    .push((self.links.len(), axes[k].0, j.stiffness));
            }
        }
        self.links.push(LinkMap {
            handle: h,
            link_id: 0,
            parent,
            qpos_at: self.qpos_at,
            qvel_at: self.qvel_at,
            axes,
            free,
            frame1_rot,
            virtual_link,
        });
        self.link_handles.push(h);
        self.qpos_at += nq;
        self.qvel_at += nv;
    }

    /// Resolves the multibody link ids, checks the DoF layout, and sets the
    /// per-DoF damping, armature and springs.
    fn configure_multibody(&mut self, phys: &mut PhysicsWorld) -> MultibodyIndex {
        let mb = phys
            .multibody_joints
            .rigid_body_link(self.link_handles[0])
            .expect("first link is in a multibody")
            .multibody;
        for l in &mut self.links {
            l.link_id = phys
                .multibody_joints
                .rigid_body_link(l.handle)
                .expect("link in multibody")
                .id;
        }
        let m = phys
            .multibody_joints
            .get_multibody_mut(mb)
            .expect("multibody exists");
        // the fixed anchor root only loses its 6 DoFs here
        m.forward_kinematics(&phys.bodies, true);
        // assembly ids follow insertion order; check our DoF layout agrees
        for l in &self.links {
            let link = m.link(l.link_id).expect("link");
            assert_eq!(link.assembly_id(), l.qvel_at, "DoF layout");
        }
        for (i, (d, a)) in self.damping.iter().zip(&self.armature).enumerate() {
            m.damping_mut()[i] = *d as Real;
            m.armature_mut()[i] = *a as Real;
        }
        for &(li, axis, k) in &self.springs {
            if let Some(link) = m.link_mut(self.links[li].link_id) {
                link.joint.set_spring(axis, k as Real, 0.0);
            }
        }
        mb
    }
}

fn shape_of(g: &Geom) -> SharedShape {
    match g.shape {
        Shape::Capsule { a, b, r } => SharedShape::capsule(v3(a), v3(b), r as Real),
        Shape::Sphere { r, .. } => SharedShape::ball(r as Real),
        Shape::Cylinder { r, h, .. } => SharedShape::cylinder(h as Real, r as Real),
    }
}

fn add_geoms(
    phys: &mut PhysicsWorld,
    h: RigidBodyHandle,
    body: &Body,
    offset: Vector,
    scale: f64,
    bi: usize,
) -> MassProperties {
    let mut total = MassProperties::default();
    for g in &body.geoms {
        let (builder, at, rot) = match g.shape {
            Shape::Capsule { a, b, r } => (
                ColliderBuilder::capsule_from_endpoints(v3(a) + offset, v3(b) + offset, r as Real),
                Vector::ZERO,
                Rotation::IDENTITY,
            ),
            Shape::Sphere { c, r } => (
                ColliderBuilder::ball(r as Real),
                v3(c) + offset,
                Rotation::IDENTITY,
            ),
            // rapier's cylinder axis is y: turn it onto z
            Shape::Cylinder { c, r, h } => (
                ColliderBuilder::cylinder(h as Real, r as Real),
                v3(c) + offset,
                Rotation::from_rotation_x(std::f32::consts::FRAC_PI_2),
            ),
        };
        let mode = InteractionTestMode::And;
        let groups = match g.contact {
            Contact::None => InteractionGroups::none(),
            Contact::Ground => InteractionGroups::new(ROBOT_GROUP, GROUND_GROUP, mode),
            Contact::Tool => InteractionGroups::new(TOOL_GROUP, OBJECT_GROUP, mode),
            Contact::Object => InteractionGroups::new(OBJECT_GROUP, TOOL_GROUP, mode),
        };
        let c = builder
            .position(Pose::from_parts(at, rot))
            .density((g.density * scale) as Real)
            .friction(g.friction as Real)
            .friction_combine_rule(CoefficientCombineRule::Max)
            .collision_groups(groups)
            .user_data(bi as u128)
            .build();
        total += c.mass_properties().transform_by(&Pose::from_parts(at, rot));
        phys.colliders.insert_with_parent(c, h, &mut phys.bodies);
    }
    total
}

/// Tiny mass and inertia of the intermediate links of a multi-hinge body
/// (the DoFs keep their armature, so the mass matrix stays well posed).
const VIRTUAL_MASS: Real = 1e-6;
const VIRTUAL_INERTIA: Real = 1e-9;

/// Whether a body's joints need a chain of one-joint links: rapier's generic
/// joint takes several coordinate-aligned translations plus at most one
/// rotation at the body origin (the planar roots); anything else with more
/// than one joint is chained.
fn needs_chain(js: &[Joint]) -> bool {
    if js.len() < 2 {
        return false;
    }
    let hinges = js.iter().filter(|j| j.kind == JointKind::Hinge).count();
    let aligned = js.iter().all(|j| {
        j.kind != JointKind::Free
            && axis_index(j.axis).is_some()
            && (j.kind == JointKind::Slide || j.pos == [0.0; 3])
    });
    hinges > 1 || !aligned
}

/// Builds the rapier generic joint of one body; returns it with, for each
/// MuJoCo joint, the rapier spatial axis and `ref`, the free flag and the
/// joint frame rotation.
fn build_joint(body: &Body, offset: Vector) -> (GenericJoint, Vec<(usize, f64)>, bool, Rotation) {
    let js = &body.joints;
    if js.len() == 1 && js[0].kind == JointKind::Free {
        let joint = GenericJointBuilder::new(JointAxesMask::empty())
            .local_frame1(Pose::from_translation(offset))
            .local_frame2(Pose::IDENTITY)
            .contacts_enabled(false)
            .build();
        // qpos of a free joint is the world position: the offset is added back
        let axes = vec![
            (0, f64::from(offset.x)),
            (1, f64::from(offset.y)),
            (2, f64::from(offset.z)),
        ];
        return (joint, axes, true, Rotation::IDENTITY);
    }
    if js.len() == 1 {
        let j = js[0];
        let axis = v3(j.axis).normalize();
        let rot = Rotation::from_rotation_arc(Vector::X, axis);
        let anchor = v3(j.pos);
        let (locked, spatial) = match j.kind {
            JointKind::Hinge => (JointAxesMask::LOCKED_REVOLUTE_AXES, 3),
            _ => (JointAxesMask::LOCKED_PRISMATIC_AXES, 0),
        };
        let mut b = GenericJointBuilder::new(locked)
            .local_frame1(Pose::from_parts(offset + anchor, rot))
            .local_frame2(Pose::from_parts(anchor, rot))
            .contacts_enabled(false);
        if let Some((lo, hi)) = j.range {
            let ax = if spatial == 3 {
                JointAxis::AngX
            } else {
                JointAxis::LinX
            };
            b = b.limits(ax, [(lo - j.reference) as Real, (hi - j.reference) as Real]);
        }
        return (b.build(), vec![(spatial, j.reference)], false, rot);
    }
    // several coordinate-aligned joints at the body origin
    let mut free_mask = 0u8;
    let mut axes = Vec::new();
    for j in js {
        let k = axis_index(j.axis).expect("multi-joint bodies use coordinate axes");
        let spatial = match j.kind {
            JointKind::Slide => k,
            JointKind::Hinge => 3 + k,
            JointKind::Free => panic!("free joint with other joints"),
        };
        free_mask |= 1 << spatial;
        axes.push((spatial, j.reference));
    }
    let locked = JointAxesMask::from_bits_truncate(!free_mask & 0b11_1111);
    let mut b = GenericJointBuilder::new(locked)
        .local_frame1(Pose::from_translation(offset))
        .local_frame2(Pose::IDENTITY)
        .contacts_enabled(false);
    let all = [
        JointAxis::LinX,
        JointAxis::LinY,
        JointAxis::LinZ,
        JointAxis::AngX,
        JointAxis::AngY,
        JointAxis::AngZ,
    ];
    for (j, &(spatial, reference)) in js.iter().zip(&axes) {
        if let Some((lo, hi)) = j.range {
            b = b.limits(
                all[spatial],
                [(lo - reference) as Real, (hi - reference) as Real],
            );
        }
    }
    (b.build(), axes, false, Rotation::IDENTITY)
}
