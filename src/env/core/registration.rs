//! One row of the environment registry ([`Registration`]) and what
//! simulates it ([`Physics`]). Families with many tasks (the MuJoCo v5 and
//! rapier3d tasks) keep their rows beside their task files; the registry
//! lists every row and adds the constructors that need the Gymnasium bridge
//! ([`Registration::make_unlimited`], [`Registration::bridge_config`]).

use super::{Env, EnvError};

/// What simulates a registered environment, and so what its returns can be
/// compared with.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Physics {
    /// Gymnasium's own equations in Rust, bit for bit (classic control).
    Native,
    /// Gymnasium's MuJoCo task in Rust on the MuJoCo 3.17.0 library, bit
    /// for bit (needs `scripts/setup-mujoco.sh`).
    Mujoco,
    /// Gymnasium itself in a Python worker (needs
    /// `scripts/setup-python-envs.sh`): Box2D, MetaDrive or ALE.
    Gymnasium(&'static str),
    /// Gymnasium's Box2D task in Rust on Box2D 2.3.1 itself (needs the
    /// `box2d` feature: `scripts/setup-box2d.sh`).
    Box2d,
    /// Gymnasium's Box2D task on rapier2d: comparable only within this suite.
    Rapier2d,
    /// Gymnasium's MuJoCo task on rapier3d: comparable only within this suite.
    Rapier3d,
}

impl Physics {
    /// A short name for listings.
    #[must_use]
    pub fn describe(self) -> String {
        match self {
            Physics::Native => "native Rust, bit-exact with Gymnasium".into(),
            Physics::Mujoco => "MuJoCo 3.17.0, bit-exact with Gymnasium".into(),
            Physics::Gymnasium(family) => format!("Gymnasium bridge ({family})"),
            Physics::Box2d => "Box2D 2.3.1, checked against Gymnasium".into(),
            Physics::Rapier2d => "rapier2d, not Box2D: suite-internal".into(),
            Physics::Rapier3d => "rapier3d, not MuJoCo: suite-internal".into(),
        }
    }

    /// True when the env runs the simulator the paper ran.
    #[must_use]
    pub fn is_paper_simulator(self) -> bool {
        !matches!(self, Physics::Rapier2d | Physics::Rapier3d)
    }

    /// The set-up script this simulator needs on any machine (`None`: it
    /// is built in: native Rust and rapier).
    #[must_use]
    pub fn setup_script(self) -> Option<&'static str> {
        match self {
            Physics::Gymnasium(_) => Some("scripts/setup-python-envs.sh"),
            Physics::Mujoco => Some("scripts/setup-mujoco.sh"),
            Physics::Box2d => Some("scripts/setup-box2d.sh and build with --features box2d"),
            Physics::Native | Physics::Rapier2d | Physics::Rapier3d => None,
        }
    }
}

/// How a registered environment is built.
#[derive(Debug, Clone, Copy)]
pub enum Maker {
    /// A Rust constructor of the unwrapped env; the registry adds the time
    /// limit.
    Rust(fn() -> Result<Box<dyn Env>, EnvError>),
    /// By the Gymnasium bridge from the id's preset
    /// ([`paper_config`](crate::env::gym::paper_config)); Gymnasium applies
    /// the time limit in the worker.
    Bridge,
}

/// One registered environment.
#[derive(Debug, Clone, Copy)]
pub struct Registration {
    /// The id (`--env`), the env type's own constant where there is one.
    pub id: &'static str,
    /// The time limit (`None`: the simulator's own only).
    pub max_episode_steps: Option<usize>,
    /// Average return at which the task counts as solved (Gymnasium's).
    pub reward_threshold: Option<f64>,
    /// What simulates it.
    pub physics: Physics,
    /// How it is built.
    pub make: Maker,
}

impl Registration {
    /// A row built by a Rust constructor.
    #[must_use]
    pub const fn rust(
        id: &'static str,
        max_episode_steps: usize,
        reward_threshold: Option<f64>,
        physics: Physics,
        make: fn() -> Result<Box<dyn Env>, EnvError>,
    ) -> Self {
        Self {
            id,
            max_episode_steps: Some(max_episode_steps),
            reward_threshold,
            physics,
            make: Maker::Rust(make),
        }
    }
}
