//! Synchronous vector environment with same-step autoreset, mirroring
//! Gymnasium 1.4.0 `vector/sync_vector_env.py` with
//! `autoreset_mode=AutoresetMode.SAME_STEP` (and SB3's `DummyVecEnv`): when a
//! copy's episode ends, its final observation is handed back in
//! [`VecStep::final_obs`] and the returned observation is already the first
//! observation of the next episode.
//!
//! Seeding follows Gymnasium's vector envs: `reset(Some(seed))` seeds copy
//! `i` with `seed + i`; autoresets call `reset(None)`, which continues each
//! copy's own RNG stream.
//!
//! Two backends share this API: native copies (`Box<dyn Env>`, stepped one
//! by one here) and bridged copies living in Python workers
//! ([`crate::env::gym`]), stepped with one message per step per worker, the
//! autoreset done worker-side with the same semantics.

use super::gym::{GymBatch, ReplayTape};
use super::{Action, Env, EnvError, Pcg64, Space, DEFAULT_SEED};
use crate::checkpoint::{Archive, CheckpointError, Persist};

/// Actions for all copies of a [`VecEnv`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum VecActions<'a> {
    /// One index per copy.
    Discrete(&'a [usize]),
    /// `num_envs * action_dim` values, row-major (copy `i` owns
    /// `[i * dim, (i + 1) * dim)`).
    Continuous(&'a [f32]),
}

/// A finished episode, for logging.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EpisodeRecord {
    /// Index of the copy.
    pub env: usize,
    /// Undiscounted return (raw rewards, before any normalisation).
    pub ret: f64,
    /// Number of steps.
    pub len: usize,
    /// Ended by termination (otherwise by truncation only).
    pub terminated: bool,
}

/// Result of [`VecEnv::step`].
#[derive(Debug, Clone, PartialEq)]
pub struct VecStep {
    /// Observation length per copy.
    pub obs_dim: usize,
    /// `num_envs * obs_dim` observations, row-major: the next observation to
    /// act on (the reset observation for copies whose episode just ended).
    pub obs: Vec<f32>,
    /// Reward per copy.
    pub rewards: Vec<f64>,
    /// Terminated flag per copy.
    pub terminated: Vec<bool>,
    /// Truncated flag per copy.
    pub truncated: Vec<bool>,
    /// For copies whose episode ended on this step, the true last
    /// observation of that episode (bootstrap from it when truncated).
    pub final_obs: Vec<Option<Vec<f32>>>,
    /// Episodes that ended on this step.
    pub episodes: Vec<EpisodeRecord>,
}

impl VecStep {
    /// Number of copies.
    #[must_use]
    pub fn num_envs(&self) -> usize {
        self.rewards.len()
    }

    /// Observation row of copy `i`.
    #[must_use]
    pub fn obs_row(&self, i: usize) -> &[f32] {
        &self.obs[i * self.obs_dim..(i + 1) * self.obs_dim]
    }

    /// `terminated[i] || truncated[i]`.
    #[must_use]
    pub fn done(&self, i: usize) -> bool {
        self.terminated[i] || self.truncated[i]
    }
}

/// Where the copies live.
enum Backend {
    /// In-process copies.
    Native(Vec<Box<dyn Env>>),
    /// Copies in Python workers (the Gymnasium bridge).
    Gym(Box<GymBatch>),
}

/// N copies of one environment, stepped in lockstep.
pub struct VecEnv {
    backend: Backend,
    id: String,
    num_envs: usize,
    observation_space: Space,
    action_space: Space,
    obs_dim: usize,
    act_dim: usize,
    seeded: bool,
    ep_returns: Vec<f64>,
    ep_lengths: Vec<usize>,
    episodes_done: usize,
    tapes: Vec<Tape>,
}

/// What rebuilds one copy's state for a checkpoint: its RNG before the
/// episode's reset, the reset's seed, and the episode's actions so far.
/// Restoring replays them on a fresh copy, which is exact because every
/// registered env is a deterministic function of that history and builds its
/// simulation anew at each reset.
#[derive(Debug, Clone, Default)]
struct Tape {
    rng: Option<Pcg64>,
    /// The env could not report its RNG (see [`Env::rng_state`]).
    unsupported: bool,
    seed: Option<u64>,
    discrete: Vec<usize>,
    continuous: Vec<f32>,
}

impl Tape {
    /// Starts a new episode's tape, just before `env.reset(seed)`, from
    /// the env's `rng_state()`.
    fn begin(&mut self, rng: Result<Option<Pcg64>, EnvError>, seed: Option<u64>) {
        match rng {
            Ok(rng) => {
                self.rng = rng;
                self.unsupported = false;
            }
            Err(_) => {
                self.rng = None;
                self.unsupported = true;
            }
        }
        self.seed = seed;
        self.discrete.clear();
        self.continuous.clear();
    }

    /// Replays the tape on `env` (a fresh copy); `obs` receives the current observation.
    fn replay(&self, env: &mut dyn Env, obs: &mut [f32], act_dim: usize) -> Result<(), EnvError> {
        env.set_rng_state(self.rng.clone())?;
        env.reset_into(self.seed, obs)?;
        let n = if self.discrete.is_empty() {
            self.continuous.len() / act_dim.max(1)
        } else {
            self.discrete.len()
        };
        for t in 0..n {
            let a = if self.discrete.is_empty() {
                Action::Continuous(&self.continuous[t * act_dim..(t + 1) * act_dim])
            } else {
                Action::Discrete(self.discrete[t])
            };
            env.step_into(a, obs)?;
        }
        Ok(())
    }
}

impl Persist for Tape {
    fn persist(&mut self, ar: &mut Archive) -> Result<(), CheckpointError> {
        ar.option("rng", &mut self.rng, || Ok(Pcg64::new(0, 0)))?;
        ar.opt_val("seed", &mut self.seed)?;
        ar.vec("discrete", &mut self.discrete)?;
        ar.vec("continuous", &mut self.continuous)
    }
}

impl Persist for VecEnv {
    /// Saves the episode bookkeeping and each copy's tape; loading replays
    /// the tapes, so the copies are exactly where they were.
    fn persist(&mut self, ar: &mut Archive) -> Result<(), CheckpointError> {
        if self.tapes.iter().any(|t| t.unsupported) {
            return Err(CheckpointError::Unsupported(format!(
                "environment {}",
                self.id()
            )));
        }
        let id = self.id().to_string();
        ar.expect("id", &id)?;
        ar.val("seeded", &mut self.seeded)?;
        ar.slice("ep_returns", &mut self.ep_returns)?;
        ar.slice("ep_lengths", &mut self.ep_lengths)?;
        ar.val("episodes_done", &mut self.episodes_done)?;
        ar.each("tapes", &mut self.tapes)?;
        if ar.is_loading() {
            match &mut self.backend {
                Backend::Native(envs) => {
                    let mut obs = vec![0.0; self.obs_dim];
                    for (i, (env, tape)) in envs.iter_mut().zip(&self.tapes).enumerate() {
                        tape.replay(env.as_mut(), &mut obs, self.act_dim)
                            .map_err(|e| CheckpointError::invalid(&format!("tapes/{i}"), e))?;
                    }
                }
                Backend::Gym(batch) => {
                    let tapes: Vec<ReplayTape<'_>> = self
                        .tapes
                        .iter()
                        .map(|t| ReplayTape {
                            rng: t.rng.as_ref(),
                            seed: t.seed,
                            discrete: &t.discrete,
                            continuous: &t.continuous,
                        })
                        .collect();
                    let mut obs = vec![0.0; self.num_envs * self.obs_dim];
                    batch
                        .replay(&tapes, &mut obs)
                        .map_err(|e| CheckpointError::invalid("tapes", e))?;
                }
            }
        }
        Ok(())
    }
}

impl std::fmt::Debug for VecEnv {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("VecEnv")
            .field("id", &self.id())
            .field("num_envs", &self.num_envs)
            .field("episodes_done", &self.episodes_done)
            .finish()
    }
}

impl VecEnv {
    /// Builds from given copies; they must be at least one and share id and
    /// spaces.
    pub fn from_envs(envs: Vec<Box<dyn Env>>) -> Result<Self, EnvError> {
        let first = envs.first().ok_or(EnvError::InvalidConfig {
            field: "num_envs",
            value: "0".into(),
            allowed: ">= 1",
        })?;
        let observation_space = first.observation_space().clone();
        let action_space = first.action_space().clone();
        let id = first.id().to_string();
        if let Some(other) = envs.iter().find(|e| {
            e.id() != id
                || *e.observation_space() != observation_space
                || *e.action_space() != action_space
        }) {
            return Err(EnvError::InvalidConfig {
                field: "envs",
                value: format!("{} mixed with {}", id, other.id()),
                allowed: "copies of one environment with identical spaces",
            });
        }
        let n = envs.len();
        Ok(Self {
            obs_dim: observation_space.dim(),
            act_dim: action_space.dim(),
            observation_space,
            action_space,
            backend: Backend::Native(envs),
            id,
            num_envs: n,
            seeded: false,
            ep_returns: vec![0.0; n],
            ep_lengths: vec![0; n],
            episodes_done: 0,
            tapes: vec![Tape::default(); n],
        })
    }

    /// Builds on bridged copies (see [`crate::env::gym::GymConfig::make_vec`]).
    pub(crate) fn from_gym(batch: GymBatch) -> Result<Self, EnvError> {
        let n = batch.num_envs();
        let observation_space = batch.observation_space().clone();
        let action_space = batch.action_space().clone();
        Ok(Self {
            obs_dim: observation_space.dim(),
            act_dim: action_space.dim(),
            observation_space,
            action_space,
            id: batch.name().to_string(),
            num_envs: n,
            backend: Backend::Gym(Box::new(batch)),
            seeded: false,
            ep_returns: vec![0.0; n],
            ep_lengths: vec![0; n],
            episodes_done: 0,
            tapes: vec![Tape::default(); n],
        })
    }

    /// Number of copies.
    #[must_use]
    pub fn num_envs(&self) -> usize {
        self.num_envs
    }

    /// Gymnasium id of the copies.
    #[must_use]
    pub fn id(&self) -> &str {
        &self.id
    }

    /// Shape of one observation as the environment defines it (`[obs_dim]`
    /// for vectors; e.g. `[4, 84, 84]` for a bridged Atari game, `[96, 96,
    /// 3]` for CarRacing).
    /// Observations are that array flattened in C order.
    #[must_use]
    pub fn observation_shape(&self) -> Vec<usize> {
        match &self.backend {
            Backend::Native(envs) => envs[0].observation_shape(),
            Backend::Gym(b) => b.obs_shape().to_vec(),
        }
    }

    /// Whether observations are uint8 images (values 0..=255 as f32).
    #[must_use]
    pub fn observation_is_u8(&self) -> bool {
        match &self.backend {
            Backend::Native(envs) => envs[0].observation_is_u8(),
            Backend::Gym(b) => b.obs_is_u8(),
        }
    }

    /// Whether the copies run in Python workers (the Gymnasium bridge).
    #[must_use]
    pub fn is_bridged(&self) -> bool {
        matches!(self.backend, Backend::Gym(_))
    }

    /// Time limit of the copies, if any.
    #[must_use]
    pub fn max_episode_steps(&self) -> Option<usize> {
        match &self.backend {
            Backend::Native(envs) => envs[0].max_episode_steps(),
            Backend::Gym(b) => b.max_episode_steps(),
        }
    }

    /// OS process ids of the bridge's workers (empty for native copies).
    #[must_use]
    pub fn worker_pids(&self) -> Vec<u32> {
        match &self.backend {
            Backend::Native(_) => Vec::new(),
            Backend::Gym(b) => b.worker_pids(),
        }
    }

    /// Observation space of one copy.
    #[must_use]
    pub fn observation_space(&self) -> &Space {
        &self.observation_space
    }

    /// Action space of one copy.
    #[must_use]
    pub fn action_space(&self) -> &Space {
        &self.action_space
    }

    /// Observation length of one copy.
    #[must_use]
    pub fn obs_dim(&self) -> usize {
        self.obs_dim
    }

    /// Episodes finished since construction.
    #[must_use]
    pub fn episodes_done(&self) -> usize {
        self.episodes_done
    }

    /// The copies (empty for bridged copies, which live in Python workers).
    #[must_use]
    pub fn envs(&self) -> &[Box<dyn Env>] {
        match &self.backend {
            Backend::Native(envs) => envs,
            Backend::Gym(_) => &[],
        }
    }

    /// Resets every copy; returns `num_envs * obs_dim` observations.
    ///
    /// `Some(seed)` seeds copy `i` with `seed + i` (error if that overflows
    /// u64). `None` continues each copy's RNG; on a never-seeded `VecEnv` it
    /// seeds copy `i` with [`DEFAULT_SEED`]` + i` so the copies differ.
    /// Running episode returns are discarded.
    pub fn reset(&mut self, seed: Option<u64>) -> Result<Vec<f32>, EnvError> {
        let base = match (seed, self.seeded) {
            (Some(s), _) => Some(s),
            (None, false) => Some(DEFAULT_SEED),
            (None, true) => None,
        };
        let n = self.num_envs;
        if let Some(b) = base {
            if b.checked_add(n as u64 - 1).is_none() {
                return Err(EnvError::InvalidConfig {
                    field: "seed",
                    value: b.to_string(),
                    allowed: "seed + num_envs - 1 <= u64::MAX",
                });
            }
        }
        let mut obs = vec![0.0; n * self.obs_dim];
        match &mut self.backend {
            Backend::Native(envs) => {
                for (i, (env, row)) in envs
                    .iter_mut()
                    .zip(obs.chunks_exact_mut(self.obs_dim))
                    .enumerate()
                {
                    let seed = base.map(|b| b + i as u64);
                    self.tapes[i].begin(env.rng_state(), seed);
                    env.reset_into(seed, row)?;
                }
            }
            Backend::Gym(batch) => {
                let seeds: Vec<Option<u64>> = (0..n).map(|i| base.map(|b| b + i as u64)).collect();
                if batch.checkpoints() {
                    for ((tape, rng), seed) in
                        self.tapes.iter_mut().zip(batch.rng_states()?).zip(&seeds)
                    {
                        tape.begin(rng, *seed);
                    }
                } else {
                    for (tape, seed) in self.tapes.iter_mut().zip(&seeds) {
                        tape.begin(
                            Err(EnvError::Unsupported {
                                env: self.id.clone(),
                                what: "checkpoints",
                            }),
                            *seed,
                        );
                    }
                }
                batch.reset(&seeds, &mut obs)?;
            }
        }
        self.seeded = true;
        self.ep_returns.iter_mut().for_each(|r| *r = 0.0);
        self.ep_lengths.iter_mut().for_each(|l| *l = 0);
        Ok(obs)
    }

    /// Steps every copy; copies whose episode ends are reset at once (see
    /// the module doc).
    pub fn step(&mut self, actions: VecActions<'_>) -> Result<VecStep, EnvError> {
        let n = self.num_envs;
        let (got, expected) = match actions {
            VecActions::Discrete(a) => (a.len(), n),
            VecActions::Continuous(a) => (a.len(), n * self.act_dim),
        };
        if got != expected {
            return Err(EnvError::ActionLength {
                env: format!("VecEnv({})", self.id()),
                got,
                expected,
            });
        }
        let mut out = VecStep {
            obs_dim: self.obs_dim,
            obs: vec![0.0; n * self.obs_dim],
            rewards: vec![0.0; n],
            terminated: vec![false; n],
            truncated: vec![false; n],
            final_obs: vec![None; n],
            episodes: Vec::new(),
        };
        let envs = match &mut self.backend {
            Backend::Native(envs) => envs,
            Backend::Gym(_) => {
                self.step_gym(actions, &mut out)?;
                return Ok(out);
            }
        };
        for (i, (env, row)) in envs
            .iter_mut()
            .zip(out.obs.chunks_exact_mut(self.obs_dim))
            .enumerate()
        {
            let action = match actions {
                VecActions::Discrete(a) => Action::Discrete(a[i]),
                VecActions::Continuous(a) => {
                    Action::Continuous(&a[i * self.act_dim..(i + 1) * self.act_dim])
                }
            };
            let o = env.step_into(action, row)?;
            let tape = &mut self.tapes[i];
            match action {
                Action::Discrete(a) => tape.discrete.push(a),
                Action::Continuous(a) => tape.continuous.extend_from_slice(a),
            }
            out.rewards[i] = o.reward;
            out.terminated[i] = o.terminated;
            out.truncated[i] = o.truncated;
            self.ep_returns[i] += o.reward;
            self.ep_lengths[i] += 1;
            if o.done() {
                out.final_obs[i] = Some(row.to_vec());
                out.episodes.push(EpisodeRecord {
                    env: i,
                    ret: self.ep_returns[i],
                    len: self.ep_lengths[i],
                    terminated: o.terminated,
                });
                self.episodes_done += 1;
                self.ep_returns[i] = 0.0;
                self.ep_lengths[i] = 0;
                self.tapes[i].begin(env.rng_state(), None);
                env.reset_into(None, row)?;
            }
        }
        Ok(out)
    }

    /// [`VecEnv::step`] on bridged copies: one message per worker, the
    /// autoreset done worker-side (same semantics as the native loop above).
    fn step_gym(&mut self, actions: VecActions<'_>, out: &mut VecStep) -> Result<(), EnvError> {
        let Backend::Gym(batch) = &mut self.backend else {
            unreachable!("step_gym on a native VecEnv")
        };
        let ad = self.act_dim;
        for i in 0..self.num_envs {
            let a = match actions {
                VecActions::Discrete(a) => Action::Discrete(a[i]),
                VecActions::Continuous(a) => Action::Continuous(&a[i * ad..(i + 1) * ad]),
            };
            self.action_space.check_action(&self.id, a)?;
        }
        let step = batch.step(actions, true, &mut out.obs)?;
        for i in 0..self.num_envs {
            let tape = &mut self.tapes[i];
            match actions {
                VecActions::Discrete(a) => tape.discrete.push(a[i]),
                VecActions::Continuous(a) => {
                    tape.continuous.extend_from_slice(&a[i * ad..(i + 1) * ad])
                }
            }
            self.ep_returns[i] += step.rewards[i];
            self.ep_lengths[i] += 1;
        }
        out.rewards = step.rewards;
        out.terminated = step.terminated;
        out.truncated = step.truncated;
        for (i, fin, rng) in step.ended {
            out.final_obs[i] = Some(fin);
            out.episodes.push(EpisodeRecord {
                env: i,
                ret: self.ep_returns[i],
                len: self.ep_lengths[i],
                terminated: out.terminated[i],
            });
            self.episodes_done += 1;
            self.ep_returns[i] = 0.0;
            self.ep_lengths[i] = 0;
            self.tapes[i].begin(rng, None);
        }
        Ok(())
    }
}
