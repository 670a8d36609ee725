//! Registry of environments by Gymnasium id, mirroring Gymnasium 1.4.0
//! `envs/__init__.py` (the `register(...)` calls: entry point,
//! `max_episode_steps`, `reward_threshold`) and `gym.make`, which wraps each
//! env in its `TimeLimit`.

use super::box2d::{BipedalWalker, LunarLander};
use super::classic::{
    AcrobotEnv, CartPoleEnv, MountainCarContinuousEnv, MountainCarEnv, PendulumEnv,
};
use super::{Env, EnvError, Space, TimeLimit};
// MuJoCo-style tasks on rapier3d (src/env/mujoco)
use super::mujoco;

const IDS: [&str; 19] = [
    "CartPole-v1",
    "Acrobot-v1",
    "MountainCar-v0",
    "MountainCarContinuous-v0",
    "Pendulum-v1",
    // rapier2d versions of the Box2D tasks: Gymnasium's task definition,
    // different physics engine (see `env::box2d`).
    "LunarLander-v3",
    "LunarLanderContinuous-v3",
    "BipedalWalker-v3",
    // MuJoCo-style tasks on rapier3d (src/env/mujoco)
    mujoco::IDS[0],
    mujoco::IDS[1],
    mujoco::IDS[2],
    mujoco::IDS[3],
    mujoco::IDS[4],
    mujoco::IDS[5],
    mujoco::IDS[6],
    mujoco::IDS[7],
    mujoco::IDS[8],
    mujoco::IDS[9],
    mujoco::IDS[10],
];

/// What `hirl list` shows about a registered environment.
#[derive(Debug, Clone, PartialEq)]
pub struct EnvSpec {
    /// Gymnasium id.
    pub id: &'static str,
    /// Observation space.
    pub observation_space: Space,
    /// Action space.
    pub action_space: Space,
    /// Time limit applied by [`make`].
    pub max_episode_steps: Option<usize>,
    /// Average return at which the task counts as solved.
    pub reward_threshold: Option<f64>,
}

impl std::fmt::Display for EnvSpec {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{}  obs {}  action {}  max_episode_steps {}  reward_threshold {}",
            self.id,
            self.observation_space,
            self.action_space,
            self.max_episode_steps
                .map_or("none".to_string(), |n| n.to_string()),
            self.reward_threshold
                .map_or("none".to_string(), |r| r.to_string()),
        )
    }
}

/// The registered ids, in a fixed order.
#[must_use]
pub fn ids() -> &'static [&'static str] {
    &IDS
}

fn unknown(id: &str) -> EnvError {
    EnvError::UnknownId {
        id: id.to_string(),
        known: IDS.join(", "),
    }
}

fn limits(id: &str) -> Option<(usize, Option<f64>)> {
    Some(match id {
        "CartPole-v1" => (500, Some(475.0)),
        "Acrobot-v1" => (500, Some(-100.0)),
        "MountainCar-v0" => (200, Some(-110.0)),
        "MountainCarContinuous-v0" => (999, Some(90.0)),
        "Pendulum-v1" => (200, None),
        "LunarLander-v3" | "LunarLanderContinuous-v3" => (1000, Some(200.0)),
        "BipedalWalker-v3" => (1600, Some(300.0)),
        // MuJoCo-style tasks on rapier3d (src/env/mujoco)
        _ if mujoco::limits(id).is_some() => return mujoco::limits(id),
        _ => return None,
    })
}

fn make_unlimited(id: &str) -> Result<Box<dyn Env>, EnvError> {
    Ok(match id {
        "CartPole-v1" => Box::new(CartPoleEnv::new()),
        "Acrobot-v1" => Box::new(AcrobotEnv::new()),
        "MountainCar-v0" => Box::new(MountainCarEnv::new()),
        "MountainCarContinuous-v0" => Box::new(MountainCarContinuousEnv::new()),
        "Pendulum-v1" => Box::new(PendulumEnv::new()),
        "LunarLander-v3" => Box::new(LunarLander::new(false)),
        "LunarLanderContinuous-v3" => Box::new(LunarLander::new(true)),
        "BipedalWalker-v3" => Box::new(BipedalWalker::new()),
        // MuJoCo-style tasks on rapier3d (src/env/mujoco)
        _ => return mujoco::make_unlimited(id).ok_or_else(|| unknown(id)),
    })
}

/// `gym.make(id)`: the environment wrapped in its registered [`TimeLimit`].
/// Call `reset` before the first `step`.
pub fn make(id: &str) -> Result<Box<dyn Env>, EnvError> {
    let (max_steps, _) = limits(id).ok_or_else(|| unknown(id))?;
    Ok(match id {
        "CartPole-v1" => Box::new(TimeLimit::new(CartPoleEnv::new(), max_steps)?),
        "Acrobot-v1" => Box::new(TimeLimit::new(AcrobotEnv::new(), max_steps)?),
        "MountainCar-v0" => Box::new(TimeLimit::new(MountainCarEnv::new(), max_steps)?),
        "MountainCarContinuous-v0" => {
            Box::new(TimeLimit::new(MountainCarContinuousEnv::new(), max_steps)?)
        }
        "Pendulum-v1" => Box::new(TimeLimit::new(PendulumEnv::new(), max_steps)?),
        "LunarLander-v3" => Box::new(TimeLimit::new(LunarLander::new(false), max_steps)?),
        "LunarLanderContinuous-v3" => Box::new(TimeLimit::new(LunarLander::new(true), max_steps)?),
        "BipedalWalker-v3" => Box::new(TimeLimit::new(BipedalWalker::new(), max_steps)?),
        // MuJoCo-style tasks on rapier3d (src/env/mujoco)
        _ => return mujoco::make(id).unwrap_or_else(|| Err(unknown(id))),
    })
}

/// The registered spec of `id`.
pub fn spec(id: &str) -> Result<EnvSpec, EnvError> {
    let (max_steps, reward_threshold) = limits(id).ok_or_else(|| unknown(id))?;
    let env = make_unlimited(id)?;
    let canonical = IDS
        .iter()
        .copied()
        .find(|k| *k == id)
        .ok_or_else(|| unknown(id))?;
    Ok(EnvSpec {
        id: canonical,
        observation_space: env.observation_space().clone(),
        action_space: env.action_space().clone(),
        max_episode_steps: Some(max_steps),
        reward_threshold,
    })
}

/// Specs of every registered environment, in the order of [`ids`].
#[must_use]
pub fn specs() -> Vec<EnvSpec> {
    IDS.iter().filter_map(|id| spec(id).ok()).collect()
}
