//! The `*-rapier` stand-ins, a secondary room: Gymnasium 1.4.0's MuJoCo
//! tasks (`envs/mujoco/*_v5.py` with their `assets/*.xml` models) rebuilt on
//! rapier3d, so that a run needs no set-up. They are not the paper's
//! simulator: the paper's tasks are the `*-v5` ids of
//! [`tasks::mujoco`](crate::env::tasks::mujoco), on the MuJoCo library and
//! bit for bit with Gymnasium.
//!
//! Each task keeps Gymnasium v5's morphology (body sizes, densities, joint
//! axes and ranges, damping, armature, stiffness, actuator gears and control
//! ranges), timestep and frame skip, observation vector, reward terms and
//! weights, termination rule, reset noise and time limit. The physics engine
//! differs (rapier's multibody solver and contact model instead of MuJoCo's
//! soft constraints; see [`world`] for the mapping), so the tasks are
//! registered as `<Name>-rapier` and their returns are comparable only within
//! this suite.
//!
//! Registered ids (obs / action dims): `InvertedPendulum-rapier` (4/1),
//! `InvertedDoublePendulum-rapier` (9/1), `Reacher-rapier` (10/2, 50-step
//! limit as in Gymnasium), `Swimmer-rapier` (8/2), `Hopper-rapier` (11/3),
//! `HalfCheetah-rapier` (17/6), `Walker2d-rapier` (17/6), `Ant-rapier`
//! (105/8: v5's default includes the clipped `cfrc_ext` of bodies 1..14),
//! `Pusher-rapier` (23/7, 100-step limit), `Humanoid-rapier` (348/17, v5's
//! default observation with `cinert`, `cvel`, `qfrc_actuator`, `cfrc_ext`),
//! `HumanoidStandup-rapier` (348/17).
//!
//! What these tasks share with the `*-v5` ones is in
//! [`tasks::mujoco`](crate::env::tasks::mujoco): the rules both physics use
//! (health and termination tests, forward velocity, in [`rules`]) and
//! Gymnasium's task arguments (frame skip, weights, reset noise, in
//! [`gymnasium`](crate::env::tasks::mujoco::gymnasium)); the task files here
//! keep what the rapier models add. [`REGISTRATIONS`] gives each id's time
//! limit, reward threshold and constructor. The rapier model data are in
//! [`model`], their rapier build in [`world`].
//!
//! Common semantics of the rapier tasks (Gymnasium `MujocoEnv`): actions must have the action
//! space's length and no NaN (else [`EnvError`]); the physics uses them clipped
//! to each actuator's `ctrlrange` (MuJoCo's `ctrllimited`), while the control
//! cost uses the action as passed, as Gymnasium does. Reset noise is drawn
//! from [`Pcg64`] (uniform via `uniform`, normal via `rand_distr`), so the
//! draws are deterministic under a seed but not NumPy's. Observations are
//! float32 (Gymnasium's are float64). [`MujocoEnv::reward_terms`] returns the
//! last step's reward components, which add up to the reward.

pub mod model;
pub mod world;

mod ant;
mod half_cheetah;
mod hopper;
mod humanoid;
mod inverted_double_pendulum;
mod inverted_pendulum;
mod pusher;
mod reacher;
mod swimmer;
mod walker2d;

pub use ant::Ant;
pub use half_cheetah::HalfCheetah;
pub use hopper::Hopper;
pub use humanoid::{Humanoid, HumanoidStandup};
pub use inverted_double_pendulum::InvertedDoublePendulum;
pub use inverted_pendulum::InvertedPendulum;
pub use pusher::Pusher;
pub use reacher::Reacher;
pub use swimmer::Swimmer;
pub use walker2d::Walker2d;

use crate::env::tasks::mujoco::rules;
use crate::env::{
    check_buffer, Action, Env, EnvError, Pcg64, Physics, Registration, Space, StepOutcome,
};
use rand_distr::{Distribution, StandardNormal};
use world::{ModelSpec, World};

/// Env type of `Hopper-rapier` etc.
pub type InvertedPendulumEnv = MujocoEnv<InvertedPendulum>;
/// `InvertedDoublePendulum-rapier`.
pub type InvertedDoublePendulumEnv = MujocoEnv<InvertedDoublePendulum>;
/// `Reacher-rapier`.
pub type ReacherEnv = MujocoEnv<Reacher>;
/// `Swimmer-rapier`.
pub type SwimmerEnv = MujocoEnv<Swimmer>;
/// `Hopper-rapier`.
pub type HopperEnv = MujocoEnv<Hopper>;
/// `HalfCheetah-rapier`.
pub type HalfCheetahEnv = MujocoEnv<HalfCheetah>;
/// `Walker2d-rapier`.
pub type Walker2dEnv = MujocoEnv<Walker2d>;
/// `Ant-rapier`.
pub type AntEnv = MujocoEnv<Ant>;
/// `Pusher-rapier`.
pub type PusherEnv = MujocoEnv<Pusher>;
/// `Humanoid-rapier`.
pub type HumanoidEnv = MujocoEnv<Humanoid>;
/// `HumanoidStandup-rapier`.
pub type HumanoidStandupEnv = MujocoEnv<HumanoidStandup>;

/// The ids of this module, in registry order.
pub const IDS: [&str; 11] = [
    InvertedPendulum::ID,
    InvertedDoublePendulum::ID,
    Reacher::ID,
    Swimmer::ID,
    Hopper::ID,
    HalfCheetah::ID,
    Walker2d::ID,
    Ant::ID,
    Pusher::ID,
    Humanoid::ID,
    HumanoidStandup::ID,
];

fn unlimited<T: Task>() -> Result<Box<dyn Env>, EnvError> {
    Ok(Box::new(MujocoEnv::<T>::new()))
}

const fn rapier<T: Task>(max_episode_steps: usize, reward_threshold: Option<f64>) -> Registration {
    Registration::rust(
        T::ID,
        max_episode_steps,
        reward_threshold,
        Physics::Rapier3d,
        unlimited::<T>,
    )
}

/// The eleven `-rapier` ids with their time limits and thresholds, in registry order.
pub const REGISTRATIONS: [Registration; 11] = [
    rapier::<InvertedPendulum>(1000, Some(950.0)),
    rapier::<InvertedDoublePendulum>(1000, Some(9100.0)),
    rapier::<Reacher>(50, None),
    rapier::<Swimmer>(1000, None),
    rapier::<Hopper>(1000, None),
    rapier::<HalfCheetah>(1000, None),
    rapier::<Walker2d>(1000, None),
    rapier::<Ant>(1000, None),
    rapier::<Pusher>(100, None),
    rapier::<Humanoid>(1000, None),
    rapier::<HumanoidStandup>(1000, None),
];

/// The reward components of one step (Gymnasium's `info["reward_*"]`, signed
/// as added: costs are negative). Unused terms are 0; they add up to the
/// reward ([`RewardTerms::total`]).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct RewardTerms {
    /// `reward_forward` (x velocity times its weight).
    pub forward: f64,
    /// `reward_ctrl` (minus the control cost).
    pub ctrl: f64,
    /// `reward_contact` (minus the contact cost, Ant).
    pub contact: f64,
    /// `reward_survive` (healthy / alive bonus).
    pub survive: f64,
    /// `reward_dist` (Reacher) or `distance_penalty` (InvertedDoublePendulum).
    pub distance: f64,
    /// `velocity_penalty` (InvertedDoublePendulum).
    pub velocity: f64,
    /// `reward_near` (Pusher: minus the weighted tips-object distance).
    pub near: f64,
}

impl RewardTerms {
    /// Sum of the terms, in a fixed order.
    #[must_use]
    pub fn total(&self) -> f64 {
        self.forward
            + self.survive
            + self.distance
            + self.velocity
            + self.near
            + self.ctrl
            + self.contact
    }
}

/// What a task adds to the shared MuJoCo env: model, reset noise, observation,
/// reward and termination.
pub trait Task: Send + Clone + Default + 'static {
    /// Registry id (`<Name>-rapier`).
    const ID: &'static str;
    /// Observation length.
    const OBS_DIM: usize;

    /// The model (built once per env).
    #[doc(hidden)]
    fn model() -> ModelSpec;

    /// Adds the reset noise to `qpos` / `qvel` (which hold `qpos0` and zeros).
    #[doc(hidden)]
    fn reset_noise(&mut self, rng: &mut Pcg64, qpos: &mut [f64], qvel: &mut [f64]);

    /// Writes the observation of the current state.
    #[doc(hidden)]
    fn write_obs(&self, world: &World, obs: &mut [f32]);

    /// Reward terms and `terminated` after a step; `qpos_before` is the state
    /// before it, `action` the action as passed.
    #[doc(hidden)]
    fn evaluate(
        &mut self,
        world: &World,
        qpos_before: &[f64],
        action: &[f32],
    ) -> (RewardTerms, bool);

    /// Extra per-step bookkeeping before the physics (e.g. a body position).
    #[doc(hidden)]
    fn before_step(&mut self, _world: &World) {}
}

/// A MuJoCo-style task on rapier3d with Gymnasium `MujocoEnv` semantics.
#[derive(Debug, Clone)]
pub struct MujocoEnv<T: Task> {
    task: T,
    spec: ModelSpec,
    world: World,
    rng: Option<Pcg64>,
    observation_space: Space,
    action_space: Space,
    started: bool,
    ended: Option<bool>,
    terms: RewardTerms,
    qpos_before: Vec<f64>,
}

impl<T: Task> Default for MujocoEnv<T> {
    fn default() -> Self {
        Self::new()
    }
}

fn unbounded_box(n: usize) -> Space {
    Space::Box {
        low: vec![f32::NEG_INFINITY; n],
        high: vec![f32::INFINITY; n],
    }
}

/// Gymnasium `np_random.uniform(low, high, size=n)` added to `x`.
pub(crate) fn add_uniform(rng: &mut Pcg64, x: &mut [f64], scale: f64) {
    for v in x {
        *v += rng.uniform(-scale, scale);
    }
}

/// `scale * np_random.standard_normal(n)` added to `x` (not NumPy's draws).
pub(crate) fn add_normal(rng: &mut Pcg64, x: &mut [f64], scale: f64) {
    for v in x {
        let z: f64 = StandardNormal.sample(rng);
        *v += scale * z;
    }
}

/// Sum of squares of an action, Gymnasium's `np.sum(np.square(action))`.
pub(crate) fn sum_sq(action: &[f32]) -> f64 {
    action.iter().map(|a| f64::from(*a) * f64::from(*a)).sum()
}

impl<T: Task> MujocoEnv<T> {
    /// A new env (call `reset` before `step`).
    #[must_use]
    pub fn new() -> Self {
        let spec = T::model();
        let world = World::new(spec.clone());
        let action_space = Space::Box {
            low: spec.motors.iter().map(|m| m.ctrlrange.0 as f32).collect(),
            high: spec.motors.iter().map(|m| m.ctrlrange.1 as f32).collect(),
        };
        let nq = spec.nq();
        Self {
            task: T::default(),
            world,
            rng: None,
            observation_space: unbounded_box(T::OBS_DIM),
            action_space,
            started: false,
            ended: None,
            terms: RewardTerms::default(),
            qpos_before: vec![0.0; nq],
            spec,
        }
    }

    /// The reward components of the last step.
    #[must_use]
    pub fn reward_terms(&self) -> RewardTerms {
        self.terms
    }

    /// MuJoCo `data.qpos` of the current state.
    #[must_use]
    pub fn qpos(&self) -> &[f64] {
        self.world.qpos()
    }

    /// MuJoCo `data.qvel` of the current state.
    #[must_use]
    pub fn qvel(&self) -> &[f64] {
        self.world.qvel()
    }

    /// Gymnasium's `dt` (`timestep * frame_skip`).
    #[must_use]
    pub fn dt(&self) -> f64 {
        self.world.dt()
    }

    /// Total robot mass (kg) as built in rapier.
    #[must_use]
    pub fn total_mass(&self) -> f64 {
        self.world.total_mass()
    }

    /// The task state (e.g. the Reacher goal).
    #[must_use]
    pub fn task(&self) -> &T {
        &self.task
    }

    fn validate<'a>(&self, action: Action<'a>) -> Result<&'a [f32], EnvError> {
        // The space is a Box: a discrete action is refused here as the wrong kind.
        self.action_space.check_action(T::ID, action)?;
        Ok(match action {
            Action::Continuous(a) => a,
            Action::Discrete(_) => &[],
        })
    }

    fn start_from(&mut self, qpos: &[f64], qvel: &[f64]) {
        // a fresh rapier world per episode: no contact or solver history
        // carries over, so an episode depends only on its initial state
        self.world = World::new(self.spec.clone());
        self.world.set_state(qpos, qvel);
        self.started = true;
        self.ended = None;
        self.terms = RewardTerms::default();
    }
}

impl<T: Task> Env for MujocoEnv<T> {
    fn id(&self) -> &str {
        T::ID
    }

    fn observation_space(&self) -> &Space {
        &self.observation_space
    }

    fn action_space(&self) -> &Space {
        &self.action_space
    }

    fn reset_into(&mut self, seed: Option<u64>, obs: &mut [f32]) -> Result<(), EnvError> {
        check_buffer(obs, T::OBS_DIM)?;
        let rng = Pcg64::for_reset(self.rng.take(), seed);
        let rng = self.rng.insert(rng);
        let mut qpos = self.spec.qpos0();
        let mut qvel = vec![0.0; self.spec.nv()];
        self.task.reset_noise(rng, &mut qpos, &mut qvel);
        self.start_from(&qpos, &qvel);
        self.task.write_obs(&self.world, obs);
        Ok(())
    }

    fn step_into(&mut self, action: Action<'_>, obs: &mut [f32]) -> Result<StepOutcome, EnvError> {
        if !self.started {
            return Err(EnvError::ResetNeeded {
                env: T::ID.to_string(),
            });
        }
        if let Some(terminated) = self.ended {
            return Err(EnvError::EpisodeEnded {
                env: T::ID.to_string(),
                terminated,
                truncated: false,
            });
        }
        let a = self.validate(action)?;
        check_buffer(obs, T::OBS_DIM)?;
        self.qpos_before.copy_from_slice(self.world.qpos());
        self.task.before_step(&self.world);
        self.world.set_ctrl(a);
        self.world.do_simulation();
        let (terms, mut terminated) = self.task.evaluate(&self.world, &self.qpos_before, a);
        self.task.write_obs(&self.world, obs);
        if obs.iter().any(|x| !x.is_finite()) {
            // a diverged simulation ends the episode rather than emitting NaN
            terminated = true;
            for x in obs.iter_mut() {
                if !x.is_finite() {
                    *x = 0.0;
                }
            }
        }
        self.terms = terms;
        if terminated {
            self.ended = Some(true);
        }
        let reward = terms.total();
        Ok(StepOutcome {
            reward: if reward.is_finite() { reward } else { 0.0 },
            terminated,
            truncated: false,
        })
    }

    /// `[qpos..., qvel...]` (MuJoCo's `state_vector()`).
    fn state(&self) -> Option<Vec<f64>> {
        let mut s = self.world.qpos().to_vec();
        s.extend_from_slice(self.world.qvel());
        Some(s)
    }

    fn set_state(&mut self, state: &[f64]) -> Result<Vec<f32>, EnvError> {
        let (nq, nv) = (self.spec.nq(), self.spec.nv());
        let (qpos, qvel) = rules::split_state(T::ID, state, nq, nv)?;
        self.start_from(qpos, qvel);
        let mut obs = vec![0.0; T::OBS_DIM];
        self.task.write_obs(&self.world, &mut obs);
        Ok(obs)
    }

    fn rng_state(&self) -> Result<Option<Pcg64>, EnvError> {
        Ok(self.rng.clone())
    }

    fn set_rng_state(&mut self, rng: Option<Pcg64>) -> Result<(), EnvError> {
        self.rng = rng;
        Ok(())
    }
}
