//! The registry of environments by id: one table row per environment (id,
//! time limit, reward threshold, the physics behind it, constructor),
//! mirroring Gymnasium 1.4.0's `register(...)` calls; [`make`] is
//! `gym.make`: the unwrapped env in its registered [`TimeLimit`].
//!
//! Adding an environment: its file, and one row in [`REGISTRY`].

use super::box2d::{BipedalWalker, LunarLander};
use super::classic::{
    Acrobot, AcrobotEnv, CartPole, CartPoleEnv, Dynamics, MountainCar, MountainCarContinuous,
    MountainCarContinuousEnv, MountainCarEnv, Pendulum, PendulumEnv,
};
use super::mujoco::{self as rapier3d, Task};
use super::{Env, EnvError, Space, TimeLimit};

/// What simulates a registered environment, and so what its returns can be
/// compared with.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Physics {
    /// Gymnasium's own equations in Rust, bit for bit (classic control).
    Native,
    /// Gymnasium's task on rapier2d instead of Box2D: comparable only within
    /// this suite.
    Rapier2d,
    /// Gymnasium's MuJoCo task on rapier3d instead of MuJoCo: comparable
    /// only within this suite.
    Rapier3d,
}

impl Physics {
    /// A short name for listings.
    #[must_use]
    pub fn as_str(self) -> &'static str {
        match self {
            Physics::Native => "native (bit-exact with Gymnasium)",
            Physics::Rapier2d => "rapier2d (not Box2D: suite-internal)",
            Physics::Rapier3d => "rapier3d (not MuJoCo: suite-internal)",
        }
    }
}

/// One registered environment.
pub struct Registration {
    /// The id (`--env`).
    pub id: &'static str,
    /// The [`TimeLimit`] [`make`] applies.
    pub max_episode_steps: usize,
    /// Average return at which the task counts as solved (Gymnasium's).
    pub reward_threshold: Option<f64>,
    /// What simulates it.
    pub physics: Physics,
    /// The unwrapped environment.
    pub make: fn() -> Result<Box<dyn Env>, EnvError>,
}

fn boxed<E: Env + 'static>(env: E) -> Result<Box<dyn Env>, EnvError> {
    Ok(Box::new(env))
}

/// Every environment, in listing order.
static REGISTRY: &[Registration] = &[
    Registration {
        id: CartPole::ID,
        max_episode_steps: 500,
        reward_threshold: Some(475.0),
        physics: Physics::Native,
        make: || boxed(CartPoleEnv::new()),
    },
    Registration {
        id: Acrobot::ID,
        max_episode_steps: 500,
        reward_threshold: Some(-100.0),
        physics: Physics::Native,
        make: || boxed(AcrobotEnv::new()),
    },
    Registration {
        id: MountainCar::ID,
        max_episode_steps: 200,
        reward_threshold: Some(-110.0),
        physics: Physics::Native,
        make: || boxed(MountainCarEnv::new()),
    },
    Registration {
        id: MountainCarContinuous::ID,
        max_episode_steps: 999,
        reward_threshold: Some(90.0),
        physics: Physics::Native,
        make: || boxed(MountainCarContinuousEnv::new()),
    },
    Registration {
        id: Pendulum::ID,
        max_episode_steps: 200,
        reward_threshold: None,
        physics: Physics::Native,
        make: || boxed(PendulumEnv::new()),
    },
    Registration {
        id: LunarLander::ID_DISCRETE,
        max_episode_steps: 1000,
        reward_threshold: Some(200.0),
        physics: Physics::Rapier2d,
        make: || boxed(LunarLander::new(false)),
    },
    Registration {
        id: LunarLander::ID_CONTINUOUS,
        max_episode_steps: 1000,
        reward_threshold: Some(200.0),
        physics: Physics::Rapier2d,
        make: || boxed(LunarLander::new(true)),
    },
    Registration {
        id: BipedalWalker::ID,
        max_episode_steps: 1600,
        reward_threshold: Some(300.0),
        physics: Physics::Rapier2d,
        make: || boxed(BipedalWalker::new()),
    },
    // Gymnasium keeps reward thresholds for the MuJoCo tasks only where they
    // measure survival; the others depend on MuJoCo's physics.
    Registration {
        id: rapier3d::InvertedPendulum::ID,
        max_episode_steps: 1000,
        reward_threshold: Some(950.0),
        physics: Physics::Rapier3d,
        make: || boxed(rapier3d::InvertedPendulumEnv::new()),
    },
    Registration {
        id: rapier3d::InvertedDoublePendulum::ID,
        max_episode_steps: 1000,
        reward_threshold: Some(9100.0),
        physics: Physics::Rapier3d,
        make: || boxed(rapier3d::InvertedDoublePendulumEnv::new()),
    },
    Registration {
        id: rapier3d::Reacher::ID,
        max_episode_steps: 50,
        reward_threshold: None,
        physics: Physics::Rapier3d,
        make: || boxed(rapier3d::ReacherEnv::new()),
    },
    Registration {
        id: rapier3d::Swimmer::ID,
        max_episode_steps: 1000,
        reward_threshold: None,
        physics: Physics::Rapier3d,
        make: || boxed(rapier3d::SwimmerEnv::new()),
    },
    Registration {
        id: rapier3d::Hopper::ID,
        max_episode_steps: 1000,
        reward_threshold: None,
        physics: Physics::Rapier3d,
        make: || boxed(rapier3d::HopperEnv::new()),
    },
    Registration {
        id: rapier3d::HalfCheetah::ID,
        max_episode_steps: 1000,
        reward_threshold: None,
        physics: Physics::Rapier3d,
        make: || boxed(rapier3d::HalfCheetahEnv::new()),
    },
    Registration {
        id: rapier3d::Walker2d::ID,
        max_episode_steps: 1000,
        reward_threshold: None,
        physics: Physics::Rapier3d,
        make: || boxed(rapier3d::Walker2dEnv::new()),
    },
    Registration {
        id: rapier3d::Ant::ID,
        max_episode_steps: 1000,
        reward_threshold: None,
        physics: Physics::Rapier3d,
        make: || boxed(rapier3d::AntEnv::new()),
    },
    Registration {
        id: rapier3d::Pusher::ID,
        max_episode_steps: 100,
        reward_threshold: None,
        physics: Physics::Rapier3d,
        make: || boxed(rapier3d::PusherEnv::new()),
    },
    Registration {
        id: rapier3d::Humanoid::ID,
        max_episode_steps: 1000,
        reward_threshold: None,
        physics: Physics::Rapier3d,
        make: || boxed(rapier3d::HumanoidEnv::new()),
    },
    Registration {
        id: rapier3d::HumanoidStandup::ID,
        max_episode_steps: 1000,
        reward_threshold: None,
        physics: Physics::Rapier3d,
        make: || boxed(rapier3d::HumanoidStandupEnv::new()),
    },
];

/// What `hirl list` shows about a registered environment.
#[derive(Debug, Clone, PartialEq)]
pub struct EnvSpec {
    /// The id.
    pub id: &'static str,
    /// Observation space.
    pub observation_space: Space,
    /// Action space.
    pub action_space: Space,
    /// Time limit applied by [`make`].
    pub max_episode_steps: Option<usize>,
    /// Average return at which the task counts as solved.
    pub reward_threshold: Option<f64>,
    /// What simulates it.
    pub physics: Physics,
}

impl std::fmt::Display for EnvSpec {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{}  obs {}  action {}  max_episode_steps {}  reward_threshold {}  physics {}",
            self.id,
            self.observation_space,
            self.action_space,
            self.max_episode_steps
                .map_or("none".to_string(), |n| n.to_string()),
            self.reward_threshold
                .map_or("none".to_string(), |r| r.to_string()),
            self.physics.as_str(),
        )
    }
}

/// Every registration, in listing order.
#[must_use]
pub fn registrations() -> &'static [Registration] {
    REGISTRY
}

/// The registered ids, in listing order.
#[must_use]
pub fn ids() -> Vec<&'static str> {
    REGISTRY.iter().map(|r| r.id).collect()
}

/// The registration of `id`.
pub fn registration(id: &str) -> Result<&'static Registration, EnvError> {
    REGISTRY
        .iter()
        .find(|r| r.id == id)
        .ok_or_else(|| EnvError::UnknownId {
            id: id.to_string(),
            known: ids().join(", "),
        })
}

/// `gym.make(id)`: the environment wrapped in its registered [`TimeLimit`].
/// Call `reset` before the first `step`.
pub fn make(id: &str) -> Result<Box<dyn Env>, EnvError> {
    let r = registration(id)?;
    Ok(Box::new(TimeLimit::new((r.make)()?, r.max_episode_steps)?))
}

/// The registered spec of `id`.
pub fn spec(id: &str) -> Result<EnvSpec, EnvError> {
    let r = registration(id)?;
    let env = (r.make)()?;
    Ok(EnvSpec {
        id: r.id,
        observation_space: env.observation_space().clone(),
        action_space: env.action_space().clone(),
        max_episode_steps: Some(r.max_episode_steps),
        reward_threshold: r.reward_threshold,
        physics: r.physics,
    })
}

/// Specs of every registered environment, in the order of [`ids`].
#[must_use]
pub fn specs() -> Vec<EnvSpec> {
    REGISTRY.iter().filter_map(|r| spec(r.id).ok()).collect()
}
