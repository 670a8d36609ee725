//! The registry of environments by id, mirroring Gymnasium 1.4.0's
//! `register(...)` calls: one [`Registration`] row per environment (id,
//! time limit, reward threshold, the physics behind it, constructor).
//! [`make`] is `gym.make`: the unwrapped env in its registered
//! [`TimeLimit`] (a bridged env has Gymnasium's own, in the worker).
//!
//! Rows: classic control, CarRacing and the rapier2d Box2D tasks here; the
//! MuJoCo v5 tasks and the rapier3d stand-ins beside their task files
//! ([`mujoco::REGISTRATIONS`], [`rapier::REGISTRATIONS`]); the bridged paper
//! environments from the bridge's table ([`paper_envs`]). Any other
//! installed Gymnasium id runs as `gym:<id>`. Adding an environment: its
//! file and one row.

use super::backends::gym::{paper_config, paper_envs, GymConfig};
use super::core::{Maker, Physics, Registration};
use super::tasks::box2d::{BipedalWalker, LunarLander};
use super::tasks::car_racing;
use super::tasks::classic::{
    Acrobot, AcrobotEnv, CartPole, CartPoleEnv, Dynamics, MountainCar, MountainCarContinuous,
    MountainCarContinuousEnv, MountainCarEnv, Pendulum, PendulumEnv,
};
use super::tasks::{mujoco, rapier};
use super::{Env, EnvError, Space, TimeLimit, VecEnv};
use std::sync::LazyLock;

fn boxed<E: Env + 'static>(env: E) -> Result<Box<dyn Env>, EnvError> {
    Ok(Box::new(env))
}

/// Classic control (bit-exact), CarRacing on Box2D and the Box2D tasks on
/// rapier2d.
const RUST_ROWS: [Registration; 10] = [
    Registration::rust(CartPole::ID, 500, Some(475.0), Physics::Native, || {
        boxed(CartPoleEnv::new())
    }),
    Registration::rust(Acrobot::ID, 500, Some(-100.0), Physics::Native, || {
        boxed(AcrobotEnv::new())
    }),
    Registration::rust(MountainCar::ID, 200, Some(-110.0), Physics::Native, || {
        boxed(MountainCarEnv::new())
    }),
    Registration::rust(
        MountainCarContinuous::ID,
        999,
        Some(90.0),
        Physics::Native,
        || boxed(MountainCarContinuousEnv::new()),
    ),
    Registration::rust(Pendulum::ID, 200, None, Physics::Native, || {
        boxed(PendulumEnv::new())
    }),
    Registration::rust(
        LunarLander::ID_DISCRETE,
        1000,
        Some(200.0),
        Physics::Rapier2d,
        || boxed(LunarLander::new(false)),
    ),
    Registration::rust(
        LunarLander::ID_CONTINUOUS,
        1000,
        Some(200.0),
        Physics::Rapier2d,
        || boxed(LunarLander::new(true)),
    ),
    Registration::rust(
        BipedalWalker::ID,
        1600,
        Some(300.0),
        Physics::Rapier2d,
        || boxed(BipedalWalker::new()),
    ),
    Registration::rust(
        car_racing::ID_DISCRETE,
        1000,
        Some(900.0),
        Physics::Box2d,
        || car_racing::make(false),
    ),
    Registration::rust(
        car_racing::ID_CONTINUOUS,
        1000,
        Some(900.0),
        Physics::Box2d,
        || car_racing::make(true),
    ),
];

/// Every row, in listing order: classic control, the paper's bridged
/// environments, MuJoCo v5, CarRacing on Box2D, then the substitute-physics
/// tasks.
static REGISTRY: LazyLock<Vec<Registration>> = LazyLock::new(|| {
    let native = RUST_ROWS.iter().filter(|r| r.physics == Physics::Native);
    let bridged = paper_envs().iter().map(|p| Registration {
        id: p.id,
        max_episode_steps: p.max_episode_steps,
        reward_threshold: p.reward_threshold,
        physics: Physics::Gymnasium(p.family),
        make: Maker::Bridge,
    });
    let box2d = RUST_ROWS.iter().filter(|r| r.physics == Physics::Box2d);
    let rapier2d = RUST_ROWS.iter().filter(|r| r.physics == Physics::Rapier2d);
    native
        .copied()
        .chain(bridged)
        .chain(mujoco::REGISTRATIONS)
        .chain(box2d.copied())
        .chain(rapier2d.copied())
        .chain(rapier::REGISTRATIONS)
        .collect()
});

/// A row's constructors, here where the rows meet the Gymnasium bridge
/// (the row type itself, in the env core, names no backend).
impl Registration {
    /// The bridge config of a bridged row (`None` for a Rust row).
    pub fn bridge_config(&self) -> Result<Option<GymConfig>, EnvError> {
        match self.make {
            Maker::Rust(_) => Ok(None),
            Maker::Bridge => paper_config(self.id).map(Some),
        }
    }

    /// The environment without the registry's time limit (a bridged env
    /// has Gymnasium's own, inside the worker).
    pub fn make_unlimited(&self) -> Result<Box<dyn Env>, EnvError> {
        match self.make {
            Maker::Rust(f) => f(),
            Maker::Bridge => Ok(Box::new(paper_config(self.id)?.make()?)),
        }
    }
}

/// How to make an environment beyond its id.
#[derive(Debug, Clone, Default, PartialEq)]
#[must_use]
pub struct EnvOptions {
    /// Keyword arguments for `gym.make` (bridged environments only): a JSON
    /// object, added on top of a paper preset's own.
    pub kwargs: Option<serde_json::Value>,
    /// The evaluation variant (Atari: whole games and raw scores instead of
    /// episodic life and clipped rewards; the same env elsewhere).
    pub evaluation: bool,
}

impl EnvOptions {
    /// The evaluation variant of these options.
    pub fn evaluation(mut self, evaluation: bool) -> Self {
        self.evaluation = evaluation;
        self
    }
}

/// The bridge config of `id` (a bridged row or `gym:<id>`), `None` for a
/// Rust environment (where kwargs are an error).
fn bridge(id: &str, opts: &EnvOptions) -> Result<Option<GymConfig>, EnvError> {
    let bridged =
        id.starts_with("gym:") || registration(id).is_ok_and(|r| matches!(r.make, Maker::Bridge));
    if !bridged {
        if opts.kwargs.is_some() {
            return Err(EnvError::KwargsNotTaken {
                env: id.to_string(),
            });
        }
        return Ok(None);
    }
    let cfg = GymConfig::for_id(id, opts.kwargs.as_ref())?.ok_or_else(|| unknown(id))?;
    Ok(Some(cfg.evaluation(opts.evaluation)))
}

/// What an environment is: its id, spaces, limits and physics.
#[derive(Debug, Clone, PartialEq)]
pub struct EnvSpec {
    /// The id.
    pub id: String,
    /// Observation space.
    pub observation_space: Space,
    /// Gymnasium's shape of one observation (`[dim]` for vectors).
    pub observation_shape: Vec<usize>,
    /// Action space.
    pub action_space: Space,
    /// Time limit.
    pub max_episode_steps: Option<usize>,
    /// Average return at which the task counts as solved.
    pub reward_threshold: Option<f64>,
    /// What simulates it.
    pub physics: Physics,
}

impl std::fmt::Display for EnvSpec {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let image = match self.observation_shape.as_slice() {
            [_] => String::new(),
            shape => format!(" as {shape:?}"),
        };
        write!(
            f,
            "{}  obs {}{image}  action {}  max_episode_steps {}  reward_threshold {}  [{}]",
            self.id,
            self.observation_space,
            self.action_space,
            self.max_episode_steps
                .map_or("none".to_string(), |n| n.to_string()),
            self.reward_threshold
                .map_or("none".to_string(), |r| r.to_string()),
            self.physics.describe(),
        )
    }
}

/// Every registration, in listing order.
#[must_use]
pub fn registrations() -> &'static [Registration] {
    &REGISTRY
}

/// The registered ids, in listing order.
#[must_use]
pub fn ids() -> Vec<&'static str> {
    REGISTRY.iter().map(|r| r.id).collect()
}

fn unknown(id: &str) -> EnvError {
    EnvError::UnknownId {
        id: id.to_string(),
        known: format!("{}, or gym:<any Gymnasium id>", ids().join(", ")),
    }
}

/// The registration of `id`.
pub fn registration(id: &str) -> Result<&'static Registration, EnvError> {
    REGISTRY
        .iter()
        .find(|r| r.id == id)
        .ok_or_else(|| unknown(id))
}

/// `gym.make(id)`: the environment wrapped in its registered [`TimeLimit`].
/// Call `reset` before the first `step`.
pub fn make(id: &str) -> Result<Box<dyn Env>, EnvError> {
    make_with(id, &EnvOptions::default())
}

/// [`make`] with `gym.make` kwargs and the evaluation variant.
pub fn make_with(id: &str, opts: &EnvOptions) -> Result<Box<dyn Env>, EnvError> {
    if let Some(cfg) = bridge(id, opts)? {
        return Ok(Box::new(cfg.make()?));
    }
    let r = registration(id)?;
    let env = r.make_unlimited()?;
    Ok(match r.max_episode_steps {
        Some(max) => Box::new(TimeLimit::new(env, max)?),
        None => env,
    })
}

/// `n` copies of [`make_with`] as one vector env (bridged copies are
/// stepped with one message per step).
pub fn make_vec(id: &str, n: usize, opts: &EnvOptions) -> Result<VecEnv, EnvError> {
    if let Some(cfg) = bridge(id, opts)? {
        return cfg.make_vec(n);
    }
    let envs = (0..n)
        .map(|_| make_with(id, opts))
        .collect::<Result<Vec<_>, _>>()?;
    VecEnv::from_envs(envs)
}

impl VecEnv {
    /// `n` copies of [`make(id)`](make) (each with its time limit); bridged
    /// ids (`gym:<id>`, the paper's Box2D, MetaDrive and Atari ids) run on
    /// the Gymnasium bridge. See [`make_vec`] for kwargs.
    pub fn make(id: &str, n: usize) -> Result<Self, EnvError> {
        make_vec(id, n, &EnvOptions::default())
    }
}

/// The set-up script environment `id` needs on any machine, installed or
/// not (`None`: it is built in, or the id is not registered); `gym:<id>`
/// needs the Python-envs venv.
#[must_use]
pub fn setup_script(id: &str) -> Option<&'static str> {
    if id.starts_with("gym:") {
        return Physics::Gymnasium("gym").setup_script();
    }
    registration(id).ok()?.physics.setup_script()
}

/// The set-up script a registered environment needs and this machine
/// lacks (`None`: it can run here, or the id is not registered).
#[must_use]
pub fn missing_setup(id: &str) -> Option<&'static str> {
    let physics = registration(id).ok()?.physics;
    let installed = match physics {
        Physics::Gymnasium(_) => super::backends::gym::python::python_available(),
        Physics::Mujoco => super::backends::mujoco::available().is_ok(),
        Physics::Box2d => cfg!(feature = "box2d"),
        Physics::Native | Physics::Rapier2d | Physics::Rapier3d => true,
    };
    physics.setup_script().filter(|_| !installed)
}

/// Checks `id` and `opts` without starting a simulator where it can: a
/// bridged env's kwargs are checked by its worker.
pub fn check(id: &str, opts: &EnvOptions) -> Result<(), EnvError> {
    match bridge(id, opts)? {
        Some(cfg) => cfg.check(),
        None => registration(id).map(|_| ()),
    }
}

/// The spec of `id` (a bridged env is started to read its spaces).
pub fn spec(id: &str) -> Result<EnvSpec, EnvError> {
    spec_with(id, &EnvOptions::default())
}

/// [`spec`] with options (kwargs may change a bridged env's spaces).
pub fn spec_with(id: &str, opts: &EnvOptions) -> Result<EnvSpec, EnvError> {
    let env = make_with(id, opts)?;
    let (max_episode_steps, reward_threshold, physics) = match registration(id) {
        Ok(r) => (r.max_episode_steps, r.reward_threshold, r.physics),
        Err(_) => (env.max_episode_steps(), None, Physics::Gymnasium("gym")),
    };
    Ok(EnvSpec {
        id: id.to_string(),
        observation_space: env.observation_space().clone(),
        observation_shape: env.observation_shape(),
        action_space: env.action_space().clone(),
        max_episode_steps,
        reward_threshold,
        physics,
    })
}

/// Specs of the Rust-built environments that can be made here (MuJoCo v5
/// needs `scripts/setup-mujoco.sh`), in the order of [`ids`]. Bridged
/// environments are left out: reading their spaces starts Python.
#[must_use]
pub fn specs() -> Vec<EnvSpec> {
    REGISTRY
        .iter()
        .filter(|r| matches!(r.make, Maker::Rust(_)))
        .filter_map(|r| spec(r.id).ok())
        .collect()
}
