//! The paper's MuJoCo tasks: Gymnasium 1.4.0's MuJoCo v5 tasks on the real
//! MuJoCo library (3.17.0, loaded at run time by
//! [`backends::mujoco`](crate::env::backends::mujoco)), bit for bit: the
//! same model files (`assets/mujoco/`), `MujocoEnv` semantics
//! (`mujoco_env.py`: reset = `mj_resetData` + the task's `reset_model` +
//! `set_state` with `mj_forward`; step = `ctrl` set, `mj_step` `frame_skip`
//! times, `mj_rnePostConstraint`), the v5 default arguments, and reset noise
//! drawn as NumPy draws it ([`Pcg64::uniform`],
//! [`standard_normal`](crate::env::standard_normal)).
//!
//! Registered ids: InvertedPendulum-v5, InvertedDoublePendulum-v5,
//! Reacher-v5, Swimmer-v5, Hopper-v5, HalfCheetah-v5, Walker2d-v5, Ant-v5,
//! Pusher-v5, Humanoid-v5, HumanoidStandup-v5 ([`REGISTRATIONS`]). The
//! health and termination rules ([`rules`]) and Gymnasium's task arguments
//! ([`gymnasium`]) are shared with the rapier3d stand-ins
//! ([`tasks::rapier`](crate::env::tasks::rapier), `<Name>-rapier`).
//!
//! Observations are Gymnasium's float64 values cast to float32; `qpos`,
//! `qvel`, rewards and the info terms ([`V5Env::info`]) are Gymnasium's
//! float64 values exactly. Without the library, construction fails with
//! [`EnvError::MujocoUnavailable`] naming `scripts/setup-mujoco.sh`.

pub mod gymnasium;
pub mod numpy;
pub mod rules;

mod arms;
mod humanoid;
mod locomotion;
mod pendulums;

pub use arms::{Pusher, Reacher};
pub use humanoid::{Humanoid, HumanoidStandup};
pub use locomotion::{Ant, HalfCheetah, Hopper, Swimmer, Walker2d};
pub use pendulums::{InvertedDoublePendulum, InvertedPendulum};

use crate::env::backends::mujoco::{Model, Sim};
use crate::env::{check_buffer, Action, Env, EnvError, Pcg64, Space, StepOutcome};
use crate::env::{Physics, Registration};

/// Gymnasium's `info` dict of the last step: numeric terms by name, in the
/// order Gymnasium builds it (arrays such as `tendon_length` have several
/// values).
#[derive(Debug, Clone, Default)]
pub struct Info {
    names: Vec<&'static str>,
    starts: Vec<usize>,
    values: Vec<f64>,
}

impl Info {
    fn clear(&mut self) {
        self.names.clear();
        self.starts.clear();
        self.values.clear();
    }

    /// Appends a term.
    pub fn push(&mut self, name: &'static str, values: &[f64]) {
        self.names.push(name);
        self.starts.push(self.values.len());
        self.values.extend_from_slice(values);
    }

    /// Appends a scalar term.
    pub fn set(&mut self, name: &'static str, value: f64) {
        self.push(name, &[value]);
    }

    /// The values of term `name`.
    #[must_use]
    pub fn get(&self, name: &str) -> Option<&[f64]> {
        let k = self.names.iter().position(|n| *n == name)?;
        let end = self.starts.get(k + 1).copied().unwrap_or(self.values.len());
        Some(&self.values[self.starts[k]..end])
    }

    /// The term names, in order.
    #[must_use]
    pub fn names(&self) -> &[&'static str] {
        &self.names
    }
}

/// What one v5 task adds to [`V5Env`]: its model, reset distribution,
/// observation, reward and termination (Gymnasium's `*_v5.py`).
pub trait V5Task: Send + Default + 'static {
    /// Gymnasium id.
    const ID: &'static str;
    /// The MJCF model (an `assets/mujoco/` file).
    const XML: &'static str;
    /// `frame_skip`.
    const FRAME_SKIP: usize;
    /// Observation length.
    const OBS_DIM: usize;
    /// `max_episode_steps` of Gymnasium's registration.
    const MAX_EPISODE_STEPS: usize;
    /// `reward_threshold` of Gymnasium's registration.
    const REWARD_THRESHOLD: Option<f64>;

    /// Looks up the body / site ids the task reads.
    fn bind(&mut self, _model: &Model) -> Result<(), EnvError> {
        Ok(())
    }

    /// `reset_model`: writes the start state into `qpos` / `qvel`, which hold
    /// `init_qpos` / `init_qvel` on entry.
    fn reset_model(&mut self, rng: &mut Pcg64, qpos: &mut [f64], qvel: &mut [f64]);

    /// `_get_obs` (float64, as Gymnasium returns it).
    fn write_obs(&self, sim: &Sim, obs: &mut [f64]);

    /// Records what the step needs from the state before the physics.
    fn before_step(&mut self, _sim: &Sim) {}

    /// The rest of `step` after `do_simulation`: reward, `terminated`, info.
    fn after_step(&mut self, ctx: &StepContext<'_>, info: &mut Info) -> (f64, bool);
}

/// What [`V5Task::after_step`] reads.
#[derive(Debug)]
pub struct StepContext<'a> {
    /// The simulation after the step.
    pub sim: &'a Sim,
    /// The action as passed (float32).
    pub action: &'a [f32],
    /// `dt = timestep * frame_skip`.
    pub dt: f64,
    /// `init_qpos` (the model's `qpos0`).
    pub init_qpos: &'a [f64],
}

/// A v5 task on MuJoCo with Gymnasium `MujocoEnv` semantics.
#[derive(Debug)]
pub struct V5Env<T: V5Task> {
    task: T,
    sim: Sim,
    init_qpos: Vec<f64>,
    init_qvel: Vec<f64>,
    dt: f64,
    rng: Option<Pcg64>,
    observation_space: Space,
    action_space: Space,
    started: bool,
    ended: Option<bool>,
    info: Info,
    obs64: Vec<f64>,
    scratch_q: Vec<f64>,
    scratch_v: Vec<f64>,
}

/// A v5 env seen through its MuJoCo state and info (what the golden test
/// compares beyond [`Env`]).
pub trait MujocoState: Env {
    /// `data.qpos`.
    fn qpos(&self) -> &[f64];
    /// `data.qvel`.
    fn qvel(&self) -> &[f64];
    /// The info of the last step.
    fn info(&self) -> &Info;
    /// The last observation in float64 ([`V5Env::obs_f64`]).
    fn obs_f64(&self) -> &[f64];
}

impl<T: V5Task> V5Env<T> {
    /// Loads the model (fails without the MuJoCo library). Call `reset`
    /// before `step`.
    pub fn new() -> Result<Self, EnvError> {
        let model = Model::from_xml(T::ID, T::XML)?;
        let mut task = T::default();
        task.bind(&model)?;
        let sim = Sim::new(model)?;
        let m = sim.model();
        let range = m.actuator_ctrlrange();
        let action_space = Space::Box {
            low: range.chunks_exact(2).map(|r| r[0] as f32).collect(),
            high: range.chunks_exact(2).map(|r| r[1] as f32).collect(),
        };
        let dt = m.timestep() * T::FRAME_SKIP as f64;
        let init_qpos = sim.qpos().to_vec();
        let init_qvel = sim.qvel().to_vec();
        Ok(Self {
            task,
            dt,
            rng: None,
            observation_space: Space::Box {
                low: vec![f32::NEG_INFINITY; T::OBS_DIM],
                high: vec![f32::INFINITY; T::OBS_DIM],
            },
            action_space,
            started: false,
            ended: None,
            info: Info::default(),
            obs64: vec![0.0; T::OBS_DIM],
            scratch_q: init_qpos.clone(),
            scratch_v: init_qvel.clone(),
            init_qpos,
            init_qvel,
            sim,
        })
    }

    /// `data.qpos`.
    #[must_use]
    pub fn qpos(&self) -> &[f64] {
        self.sim.qpos()
    }

    /// `data.qvel`.
    #[must_use]
    pub fn qvel(&self) -> &[f64] {
        self.sim.qvel()
    }

    /// Gymnasium's `dt`.
    #[must_use]
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// The info of the last step.
    #[must_use]
    pub fn info(&self) -> &Info {
        &self.info
    }

    /// The last observation as Gymnasium's float64 values (the float32
    /// observation is their cast).
    #[must_use]
    pub fn obs_f64(&self) -> &[f64] {
        &self.obs64
    }

    fn observe(&mut self, obs: &mut [f32]) {
        self.task.write_obs(&self.sim, &mut self.obs64);
        for (o, x) in obs.iter_mut().zip(&self.obs64) {
            *o = *x as f32;
        }
    }

    /// The simulation (read-only).
    #[must_use]
    pub fn sim(&self) -> &Sim {
        &self.sim
    }

    /// The task state (e.g. the Reacher goal).
    #[must_use]
    pub fn task(&self) -> &T {
        &self.task
    }

    /// `set_state(qpos, qvel)`: writes the state and runs `mj_forward`.
    fn write_state(&mut self) {
        self.sim.qpos_mut().copy_from_slice(&self.scratch_q);
        self.sim.qvel_mut().copy_from_slice(&self.scratch_v);
        self.sim.forward();
        self.started = true;
        self.ended = None;
        self.info.clear();
    }

    fn validate<'a>(&self, action: Action<'a>) -> Result<&'a [f32], EnvError> {
        // The space is a Box: a discrete action is refused here as the wrong kind.
        self.action_space.check_action(T::ID, action)?;
        Ok(match action {
            Action::Continuous(a) => a,
            Action::Discrete(_) => &[],
        })
    }
}

impl<T: V5Task> Env for V5Env<T> {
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
        self.sim.reset_data();
        self.scratch_q.copy_from_slice(&self.init_qpos);
        self.scratch_v.copy_from_slice(&self.init_qvel);
        self.task
            .reset_model(rng, &mut self.scratch_q, &mut self.scratch_v);
        self.write_state();
        self.observe(obs);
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
        self.task.before_step(&self.sim);
        for (c, x) in self.sim.ctrl_mut().iter_mut().zip(a) {
            *c = f64::from(*x);
        }
        for _ in 0..T::FRAME_SKIP {
            self.sim.step();
        }
        self.sim.rne_post_constraint();
        self.observe(obs);
        self.info.clear();
        let ctx = StepContext {
            sim: &self.sim,
            action: a,
            dt: self.dt,
            init_qpos: &self.init_qpos,
        };
        let (reward, terminated) = self.task.after_step(&ctx, &mut self.info);
        if terminated {
            self.ended = Some(true);
        }
        Ok(StepOutcome {
            reward,
            terminated,
            truncated: false,
        })
    }

    /// `[qpos..., qvel...]` (`state_vector()`).
    fn state(&self) -> Option<Vec<f64>> {
        let mut s = self.sim.qpos().to_vec();
        s.extend_from_slice(self.sim.qvel());
        Some(s)
    }

    /// Gymnasium's `set_state(qpos, qvel)` from a `[qpos, qvel]` vector (after
    /// `mj_resetData`, as a reset would do).
    fn set_state(&mut self, state: &[f64]) -> Result<Vec<f32>, EnvError> {
        let (nq, nv) = (self.init_qpos.len(), self.init_qvel.len());
        let (qpos, qvel) = rules::split_state(T::ID, state, nq, nv)?;
        self.sim.reset_data();
        self.scratch_q.copy_from_slice(qpos);
        self.scratch_v.copy_from_slice(qvel);
        self.write_state();
        let mut obs = vec![0.0; T::OBS_DIM];
        self.observe(&mut obs);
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

impl<T: V5Task> MujocoState for V5Env<T> {
    fn qpos(&self) -> &[f64] {
        self.sim.qpos()
    }
    fn qvel(&self) -> &[f64] {
        self.sim.qvel()
    }
    fn info(&self) -> &Info {
        &self.info
    }
    fn obs_f64(&self) -> &[f64] {
        &self.obs64
    }
}

fn boxed<T: V5Task>() -> Result<Box<dyn Env>, EnvError> {
    Ok(Box::new(V5Env::<T>::new()?))
}

fn boxed_state<T: V5Task>() -> Result<Box<dyn MujocoState>, EnvError> {
    Ok(Box::new(V5Env::<T>::new()?))
}

const fn registration<T: V5Task>() -> Registration {
    Registration::rust(
        T::ID,
        T::MAX_EPISODE_STEPS,
        T::REWARD_THRESHOLD,
        Physics::Mujoco,
        boxed::<T>,
    )
}

/// The eleven v5 ids with Gymnasium's `max_episode_steps` and
/// `reward_threshold` and a constructor of the unwrapped env, in
/// Gymnasium's registration order of this suite.
pub const REGISTRATIONS: [Registration; 11] = [
    registration::<InvertedPendulum>(),
    registration::<InvertedDoublePendulum>(),
    registration::<Reacher>(),
    registration::<Swimmer>(),
    registration::<Hopper>(),
    registration::<HalfCheetah>(),
    registration::<Walker2d>(),
    registration::<Ant>(),
    registration::<Pusher>(),
    registration::<Humanoid>(),
    registration::<HumanoidStandup>(),
];

/// The unwrapped v5 env of `id` as a [`MujocoState`] (`None` for another id).
pub fn make_with_state(id: &str) -> Option<Result<Box<dyn MujocoState>, EnvError>> {
    Some(match id {
        InvertedPendulum::ID => boxed_state::<InvertedPendulum>(),
        InvertedDoublePendulum::ID => boxed_state::<InvertedDoublePendulum>(),
        Reacher::ID => boxed_state::<Reacher>(),
        Swimmer::ID => boxed_state::<Swimmer>(),
        Hopper::ID => boxed_state::<Hopper>(),
        HalfCheetah::ID => boxed_state::<HalfCheetah>(),
        Walker2d::ID => boxed_state::<Walker2d>(),
        Ant::ID => boxed_state::<Ant>(),
        Pusher::ID => boxed_state::<Pusher>(),
        Humanoid::ID => boxed_state::<Humanoid>(),
        HumanoidStandup::ID => boxed_state::<HumanoidStandup>(),
        _ => return None,
    })
}

/// Looks up a body id, failing with the task's id.
pub(crate) fn body(model: &Model, env: &str, name: &str) -> Result<usize, EnvError> {
    model
        .name2id(crate::env::backends::mujoco::OBJ_BODY, name)
        .ok_or_else(|| EnvError::MujocoModel {
            env: env.to_string(),
            reason: format!("no body named {name:?}"),
        })
}

/// Writes the values into `obs` from `at`, returning the next index.
pub(crate) fn put(obs: &mut [f64], at: usize, xs: impl IntoIterator<Item = f64>) -> usize {
    let mut k = at;
    for x in xs {
        obs[k] = x;
        k += 1;
    }
    k
}
