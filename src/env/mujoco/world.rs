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

/// Shape of one geom, in the body frame (MuJoCo's `fromto` / `pos` + `size`).
#[derive(Debug, Clone, Copy)]
pub enum Shape {
    /// Capsule between two points with a radius.
    Capsule { a: [f64; 3], b: [f64; 3], r: f64 },
    /// Sphere with a centre and radius.
    Sphere { c: [f64; 3], r: f64 },
    /// Cylinder along the body z axis: centre, radius, half-height.
    Cylinder { c: [f64; 3], r: f64, h: f64 },
}

/// Which contacts a geom takes part in (the models' `contype`/`conaffinity`
/// pairs that matter).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Contact {
    /// None (`contype="0"` and nothing to touch).
    None,
    /// With the ground plane.
    Ground,
    /// A pushing tool (Pusher's wrist capsules): touches [`Contact::Object`].
    Tool,
    /// A pushed object (Pusher's cylinder): touches [`Contact::Tool`].
    Object,
}

/// A geom: shape, density (kg/m^3), friction, and what it touches.
#[derive(Debug, Clone, Copy)]
pub struct Geom {
    pub shape: Shape,
    pub density: f64,
    pub friction: f64,
    pub contact: Contact,
}

impl Geom {
    /// Capsule from `fromto` (MuJoCo `fromto="a b"`, `size="r"`).
    pub const fn fromto(a: [f64; 3], b: [f64; 3], r: f64, density: f64, friction: f64) -> Self {
        Geom {
            shape: Shape::Capsule { a, b, r },
            density,
            friction,
            contact: Contact::Ground,
        }
    }

    /// Capsule centred at `pos`, half-length `h` along the unit `dir`
    /// (MuJoCo's capsule along the geom's z axis after `quat`/`axisangle`).
    pub fn along(
        pos: [f64; 3],
        dir: [f64; 3],
        h: f64,
        r: f64,
        density: f64,
        friction: f64,
    ) -> Self {
        let a = [
            pos[0] - h * dir[0],
            pos[1] - h * dir[1],
            pos[2] - h * dir[2],
        ];
        let b = [
            pos[0] + h * dir[0],
            pos[1] + h * dir[1],
            pos[2] + h * dir[2],
        ];
        Geom::fromto(a, b, r, density, friction)
    }

    /// Capsule along the y-rotated z axis (MuJoCo `axisangle="0 1 0 theta"`).
    pub fn axisangle_y(
        pos: [f64; 3],
        theta: f64,
        h: f64,
        r: f64,
        density: f64,
        friction: f64,
    ) -> Self {
        Geom::along(
            pos,
            [theta.sin(), 0.0, theta.cos()],
            h,
            r,
            density,
            friction,
        )
    }

    /// Sphere.
    pub const fn sphere(c: [f64; 3], r: f64, density: f64, friction: f64) -> Self {
        Geom {
            shape: Shape::Sphere { c, r },
            density,
            friction,
            contact: Contact::Ground,
        }
    }

    /// Cylinder along z (MuJoCo `type="cylinder" size="r h"`).
    pub const fn cylinder(c: [f64; 3], r: f64, h: f64, density: f64, friction: f64) -> Self {
        Geom {
            shape: Shape::Cylinder { c, r, h },
            density,
            friction,
            contact: Contact::Ground,
        }
    }

    /// The same geom without contacts (MuJoCo `contype="0"`).
    pub const fn no_contact(self) -> Self {
        self.with_contact(Contact::None)
    }

    /// The same geom with another contact class.
    pub const fn with_contact(mut self, contact: Contact) -> Self {
        self.contact = contact;
        self
    }
}

/// Joint kinds of the models (MuJoCo `type="hinge" | "slide" | "free"`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum JointKind {
    Hinge,
    Slide,
    Free,
}

/// One MuJoCo joint.
#[derive(Debug, Clone, Copy)]
pub struct Joint {
    pub kind: JointKind,
    /// Axis in the body frame (unit length; unused for `Free`).
    pub axis: [f64; 3],
    /// Anchor in the body frame (hinges only; slides ignore it like MuJoCo).
    pub pos: [f64; 3],
    /// `range` in qpos units (radians / metres), `None` = unlimited.
    pub range: Option<(f64, f64)>,
    pub damping: f64,
    pub armature: f64,
    pub stiffness: f64,
    /// `ref` (the qpos of the XML pose; slides only here).
    pub reference: f64,
}

impl Joint {
    /// A hinge with the given axis, anchor, range (radians), damping, armature.
    pub const fn hinge(
        axis: [f64; 3],
        pos: [f64; 3],
        range: Option<(f64, f64)>,
        damping: f64,
        armature: f64,
    ) -> Self {
        Joint {
            kind: JointKind::Hinge,
            axis,
            pos,
            range,
            damping,
            armature,
            stiffness: 0.0,
            reference: 0.0,
        }
    }

    /// A slide with the given axis and range.
    pub const fn slide(
        axis: [f64; 3],
        range: Option<(f64, f64)>,
        damping: f64,
        armature: f64,
    ) -> Self {
        Joint {
            kind: JointKind::Slide,
            axis,
            pos: [0.0; 3],
            range,
            damping,
            armature,
            stiffness: 0.0,
            reference: 0.0,
        }
    }

    /// A free joint (3 translations, 3 rotations).
    pub const fn free() -> Self {
        Joint {
            kind: JointKind::Free,
            axis: [0.0; 3],
            pos: [0.0; 3],
            range: None,
            damping: 0.0,
            armature: 0.0,
            stiffness: 0.0,
            reference: 0.0,
        }
    }

    /// Sets the joint stiffness (spring towards qpos0).
    pub const fn with_stiffness(mut self, k: f64) -> Self {
        self.stiffness = k;
        self
    }

    /// Sets the joint `ref`.
    pub const fn with_ref(mut self, r: f64) -> Self {
        self.reference = r;
        self
    }

    fn nq(&self) -> usize {
        if self.kind == JointKind::Free {
            7
        } else {
            1
        }
    }

    fn nv(&self) -> usize {
        if self.kind == JointKind::Free {
            6
        } else {
            1
        }
    }
}

/// One MuJoCo body (no body rotations occur in these models).
#[derive(Debug, Clone)]
pub struct Body {
    pub name: &'static str,
    /// Index of the parent in [`ModelSpec::bodies`]; `None` = world.
    pub parent: Option<usize>,
    /// Position in the parent frame.
    pub pos: [f64; 3],
    pub joints: Vec<Joint>,
    pub geoms: Vec<Geom>,
}

/// A motor on one joint (MuJoCo `<motor joint=... gear=... ctrlrange=...>`).
#[derive(Debug, Clone, Copy)]
pub struct Motor {
    /// Index of the joint's first DoF in `qvel`.
    pub dof: usize,
    pub gear: f64,
    pub ctrlrange: (f64, f64),
}

/// MuJoCo's fluid medium (`<option density=... viscosity=...>`).
#[derive(Debug, Clone, Copy)]
pub struct Fluid {
    pub density: f64,
    pub viscosity: f64,
}

/// A whole model.
#[derive(Debug, Clone)]
pub struct ModelSpec {
    /// MuJoCo `<option timestep>`.
    pub timestep: f64,
    /// Gymnasium's `frame_skip`.
    pub frame_skip: usize,
    pub gravity: [f64; 3],
    /// Bodies in MuJoCo's depth-first order (parents before children).
    pub bodies: Vec<Body>,
    pub motors: Vec<Motor>,
    /// Friction of the ground geom (`None` = no ground).
    pub ground_friction: Option<f64>,
    /// MuJoCo `settotalmass`.
    pub total_mass: Option<f64>,
    pub fluid: Option<Fluid>,
}

impl ModelSpec {
    /// Number of generalized coordinates (MuJoCo `nq`).
    pub fn nq(&self) -> usize {
        self.bodies
            .iter()
            .flat_map(|b| b.joints.iter())
            .map(Joint::nq)
            .sum()
    }

    /// Number of DoFs (MuJoCo `nv`).
    pub fn nv(&self) -> usize {
        self.bodies
            .iter()
            .flat_map(|b| b.joints.iter())
            .map(Joint::nv)
            .sum()
    }

    /// MuJoCo's `qpos0`: joint `ref`s, identity quaternions.
    pub fn qpos0(&self) -> Vec<f64> {
        let mut q = Vec::with_capacity(self.nq());
        for j in self.bodies.iter().flat_map(|b| b.joints.iter()) {
            match j.kind {
                JointKind::Free => {
                    // position of the body in the world, identity rotation
                    q.extend_from_slice(&[0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0]);
                }
                _ => q.push(j.reference),
            }
        }
        // the free joint's position is the body's world position
        let mut qi = 0;
        for (bi, b) in self.bodies.iter().enumerate() {
            for j in &b.joints {
                if j.kind == JointKind::Free {
                    let p = self.world_pos(bi);
                    q[qi..qi + 3].copy_from_slice(&p);
                }
                qi += j.nq();
            }
        }
        q
    }

    /// World position of a body's frame in the XML pose.
    pub fn world_pos(&self, body: usize) -> [f64; 3] {
        let mut p = [0.0; 3];
        let mut cur = Some(body);
        while let Some(b) = cur {
            for (pk, bk) in p.iter_mut().zip(self.bodies[b].pos) {
                *pk += bk;
            }
            cur = self.bodies[b].parent;
        }
        p
    }
}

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
        let mut phys = PhysicsWorld::new();
        phys.gravity = v3(spec.gravity);
        phys.integration_parameters.dt = spec.timestep as Real;
        phys.integration_parameters.num_solver_iterations = SOLVER_ITERATIONS;

        // mass scale for settotalmass
        let mut scale = 1.0;
        if let Some(total) = spec.total_mass {
            let raw: f64 = spec
                .bodies
                .iter()
                .flat_map(|b| b.geoms.iter())
                .map(|g| f64::from(shape_of(g).mass_properties(g.density as Real).mass()))
                .sum();
            scale = total / raw;
        }

        let anchor = phys
            .bodies
            .insert(RigidBodyBuilder::fixed().can_sleep(false).build());
        let ground = spec.ground_friction.map(|mu| {
            let h = phys.bodies.insert(RigidBodyBuilder::fixed().build());
            // MuJoCo's floor plane: a half-space z <= 0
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
        });

        let mut links: Vec<LinkMap> = Vec::new();
        let mut body_link: Vec<(Option<usize>, Vector)> = Vec::new();
        let mut link_handles: Vec<RigidBodyHandle> = Vec::new();
        let mut qpos_at = 0;
        let mut qvel_at = 0;
        let mut damping = Vec::new();
        let mut armature = Vec::new();
        let mut springs: Vec<(usize, usize, f64)> = Vec::new(); // (link, axis, k)
        let mut body_mprops = vec![MassProperties::default(); spec.bodies.len()];

        for (bi, body) in spec.bodies.iter().enumerate() {
            let (parent_link, parent_off) = match body.parent {
                None => (None, Vector::ZERO),
                Some(p) => body_link[p],
            };
            let offset = parent_off + v3(body.pos);
            if body.joints.is_empty() {
                // welded onto the parent link (or the world)
                body_link.push((parent_link, offset));
                if let Some(l) = parent_link {
                    body_mprops[bi] =
                        add_geoms(&mut phys, link_handles[l], body, offset, scale, bi);
                }
                continue;
            }
            let world_pos = match parent_link {
                None => offset,
                Some(l) => phys.bodies[link_handles[l]].position().translation + offset,
            };
            // one rapier joint for the body, or a chain of one-hinge links when
            // the body carries several hinges (Humanoid): MuJoCo composes a
            // body's joints in order, as a chain does; the links before the
            // last have only a tiny mass and sit at the body's frame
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
                    body_mprops[bi] = add_geoms(&mut phys, h, body, Vector::ZERO, scale, bi);
                }
                let seg = Body {
                    name: body.name,
                    parent: body.parent,
                    pos: body.pos,
                    joints: seg_joints,
                    geoms: Vec::new(),
                };
                let seg_offset = if si == 0 { offset } else { Vector::ZERO };
                let (joint, axes, free, frame1_rot) = build_joint(&seg, seg_offset);
                let parent_handle = parent_seg.map_or(anchor, |l| link_handles[l]);
                phys.multibody_joints
                    .insert(parent_handle, h, joint, true)
                    .expect("multibody joint insertion");
                let nq: usize = seg.joints.iter().map(Joint::nq).sum();
                let nv: usize = seg.joints.iter().map(Joint::nv).sum();
                damping.resize(qvel_at + nv, 0.0);
                armature.resize(qvel_at + nv, 0.0);
                for (k, j) in seg.joints.iter().enumerate() {
                    if j.kind == JointKind::Free {
                        continue; // MuJoCo's free joint here has no damping / armature
                    }
                    let slot = axes.iter().filter(|(b, _)| *b < axes[k].0).count();
                    damping[qvel_at + slot] = j.damping;
                    armature[qvel_at + slot] = j.armature;
                }
                for (k, j) in seg.joints.iter().enumerate() {
                    if j.stiffness != 0.0 {
                        springs.push((links.len(), axes[k].0, j.stiffness));
                    }
                }
                links.push(LinkMap {
                    handle: h,
                    link_id: 0,
                    parent: parent_seg,
                    qpos_at,
                    qvel_at,
                    axes,
                    free,
                    frame1_rot,
                    virtual_link: !last,
                });
                link_handles.push(h);
                parent_seg = Some(links.len() - 1);
                qpos_at += nq;
                qvel_at += nv;
            }
            body_link.push((parent_seg, Vector::ZERO));
        }

        let mb = phys
            .multibody_joints
            .rigid_body_link(link_handles[0])
            .expect("first link is in a multibody")
            .multibody;
        for l in &mut links {
            l.link_id = phys
                .multibody_joints
                .rigid_body_link(l.handle)
                .expect("link in multibody")
                .id;
        }
        {
            let m = phys
                .multibody_joints
                .get_multibody_mut(mb)
                .expect("multibody exists");
            // the fixed anchor root only loses its 6 DoFs here
            m.forward_kinematics(&phys.bodies, true);
            // assembly ids follow insertion order; check our DoF layout agrees
            for l in &links {
                let link = m.link(l.link_id).expect("link");
                assert_eq!(link.assembly_id(), l.qvel_at, "DoF layout");
            }
            for (i, (d, a)) in damping.iter().zip(&armature).enumerate() {
                m.damping_mut()[i] = *d as Real;
                m.armature_mut()[i] = *a as Real;
            }
            for &(li, axis, k) in &springs {
                if let Some(link) = m.link_mut(links[li].link_id) {
                    link.joint.set_spring(axis, k as Real, 0.0);
                }
            }
        }

        let fluid_boxes = links
            .iter()
            .map(|l| {
                let mp = phys.bodies[l.handle].mass_properties().local_mprops;
                let m = f64::from(mp.mass()).max(1e-12);
                let i = mp.principal_inertia();
                let (i0, i1, i2) = (f64::from(i.x), f64::from(i.y), f64::from(i.z));
                let side = |a: f64, b: f64, c: f64| ((b + c - a).max(1e-15) / m * 6.0).sqrt();
                [side(i0, i1, i2), side(i1, i2, i0), side(i2, i0, i1)]
            })
            .collect();

        let nq = spec.nq();
        let nv = spec.nv();
        let nu = spec.motors.len();
        let mut w = World {
            phys,
            links,
            body_link,
            ground,
            mb,
            qpos: vec![0.0; nq],
            qvel: vec![0.0; nv],
            ctrl: vec![0.0; nu],
            fluid_boxes,
            body_mprops,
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
