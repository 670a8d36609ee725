//! The model data of the rapier MuJoCo-style tasks: a MuJoCo-like body tree
//! ([`ModelSpec`]: bodies, joints, geoms, motors, fluid) written as Rust
//! constants from Gymnasium 1.4.0's `envs/mujoco/assets/*.xml`, which
//! [`super::world::World`] builds on rapier3d (the mapping is described there).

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

    pub(crate) fn nq(&self) -> usize {
        if self.kind == JointKind::Free {
            7
        } else {
            1
        }
    }

    pub(crate) fn nv(&self) -> usize {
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
