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
//! Where the copies live is a [`VecBackend`]: in-process copies
//! (`Box<dyn Env>`, stepped one by one by [`VecEnv::from_envs`]'s backend
//! below) or any other implementation, such as the Gymnasium bridge's
//! Python workers (`env/backends/gym/vec.rs`), stepped with one message per
//! step per worker and autoreset worker-side with the same semantics. The vector env
//! keeps the episode bookkeeping and the checkpoint tapes in a [`Ledger`]
//! that the backend reports each step and each episode's end to.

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

impl<'a> VecActions<'a> {
    /// Copy `i`'s action (`act_dim` values per copy if continuous).
    #[inline]
    #[must_use]
    pub fn for_copy(self, i: usize, act_dim: usize) -> Action<'a> {
        match self {
            VecActions::Discrete(a) => Action::Discrete(a[i]),
            VecActions::Continuous(a) => Action::Continuous(&a[i * act_dim..(i + 1) * act_dim]),
        }
    }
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

/// Where the copies of a [`VecEnv`] live and how they are stepped; a new
/// kind of copies is a new implementation, the vector env is unchanged.
///
/// The backend writes observations and flags into the buffers it is given
/// and reports to the [`Ledger`], as they happen, each copy's RNG before a
/// reset ([`Ledger::begin`]), each step ([`Ledger::step`]) and each
/// episode's end ([`Ledger::end`]).
pub trait VecBackend: Send {
    /// Gymnasium id of the copies.
    fn id(&self) -> &str;

    /// Number of copies (at least one).
    fn num_envs(&self) -> usize;

    /// Observation space of one copy.
    fn observation_space(&self) -> &Space;

    /// Action space of one copy.
    fn action_space(&self) -> &Space;

    /// See [`VecEnv::observation_shape`].
    fn observation_shape(&self) -> Vec<usize>;

    /// See [`VecEnv::observation_is_u8`].
    fn observation_is_u8(&self) -> bool;

    /// Time limit of the copies, if any.
    fn max_episode_steps(&self) -> Option<usize>;

    /// Whether the copies run in Python workers (the Gymnasium bridge).
    fn is_bridged(&self) -> bool {
        false
    }

    /// OS process ids of the workers holding the copies (none in-process).
    fn worker_pids(&self) -> Vec<u32> {
        Vec::new()
    }

    /// The in-process copies (none for copies held elsewhere).
    fn envs(&self) -> &[Box<dyn Env>] {
        &[]
    }

    /// Resets copy `i` with `seeds[i]`, its observation into row `i` of
    /// `obs`, after `ledger.begin(i, rng, seeds[i])` with its RNG as it was
    /// before the reset.
    fn reset(
        &mut self,
        seeds: &[Option<u64>],
        obs: &mut [f32],
        ledger: &mut Ledger,
    ) -> Result<(), EnvError>;

    /// Steps every copy (`actions` of the right length) and fills `out`:
    /// `ledger.step` for each copy; for each copy whose episode ends, its
    /// final observation into `out.final_obs` and the record of
    /// `ledger.end` (given the RNG before the autoreset) into
    /// `out.episodes`, then the reset, its observation into `out.obs`.
    fn step(
        &mut self,
        actions: VecActions<'_>,
        out: &mut VecStep,
        ledger: &mut Ledger,
    ) -> Result<(), EnvError>;

    /// Puts every copy where its tape says (a checkpoint being loaded).
    fn replay(&mut self, tapes: &[ReplayTape<'_>]) -> Result<(), CheckpointError>;
}

/// One copy's checkpoint tape, for [`VecBackend::replay`]: its RNG before
/// the episode's reset, the reset's seed, and the episode's actions so far
/// (`action_dim` values per step for continuous actions).
#[derive(Debug, Clone, Copy)]
pub struct ReplayTape<'a> {
    pub rng: Option<&'a Pcg64>,
    pub seed: Option<u64>,
    pub discrete: &'a [usize],
    pub continuous: &'a [f32],
}

/// A [`VecEnv`]'s bookkeeping per copy: the running episode's return and
/// length, and the tape that rebuilds it for a checkpoint.
#[derive(Debug, Clone)]
pub struct Ledger {
    ep_returns: Vec<f64>,
    ep_lengths: Vec<usize>,
    episodes_done: usize,
    tapes: Vec<Tape>,
}

impl Ledger {
    fn new(n: usize) -> Self {
        Self {
            ep_returns: vec![0.0; n],
            ep_lengths: vec![0; n],
            episodes_done: 0,
            tapes: vec![Tape::default(); n],
        }
    }

    /// Copy `i` is about to be reset with `seed`; `rng` is its RNG now (an
    /// error: it cannot report one, and the env refuses checkpoints).
    #[inline]
    pub fn begin(&mut self, i: usize, rng: Result<Option<Pcg64>, EnvError>, seed: Option<u64>) {
        self.tapes[i].begin(rng, seed);
    }

    /// Copy `i` took `action` and got `reward` (raw).
    #[inline]
    pub fn step(&mut self, i: usize, action: Action<'_>, reward: f64) {
        let tape = &mut self.tapes[i];
        match action {
            Action::Discrete(a) => tape.discrete.push(a),
            Action::Continuous(a) => tape.continuous.extend_from_slice(a),
        }
        self.ep_returns[i] += reward;
        self.ep_lengths[i] += 1;
    }

    /// Copy `i`'s episode ended on the step just reported (`terminated`, or
    /// else truncated); `rng` is its RNG before the autoreset. Returns the
    /// episode's record and starts the next episode's tape.
    #[inline]
    pub fn end(
        &mut self,
        i: usize,
        terminated: bool,
        rng: Result<Option<Pcg64>, EnvError>,
    ) -> EpisodeRecord {
        let record = EpisodeRecord {
            env: i,
            ret: self.ep_returns[i],
            len: self.ep_lengths[i],
            terminated,
        };
        self.episodes_done += 1;
        self.ep_returns[i] = 0.0;
        self.ep_lengths[i] = 0;
        self.tapes[i].begin(rng, None);
        record
    }
}

/// N copies of one environment, stepped in lockstep.
pub struct VecEnv {
    backend: Box<dyn VecBackend>,
    id: String,
    num_envs: usize,
    observation_space: Space,
    action_space: Space,
    obs_dim: usize,
    act_dim: usize,
    seeded: bool,
    ledger: Ledger,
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

    fn replay_tape(&self) -> ReplayTape<'_> {
        ReplayTape {
            rng: self.rng.as_ref(),
            seed: self.seed,
            discrete: &self.discrete,
            continuous: &self.continuous,
        }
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
        let l = &mut self.ledger;
        if l.tapes.iter().any(|t| t.unsupported) {
            return Err(CheckpointError::Unsupported(format!(
                "environment {}",
                self.id
            )));
        }
        ar.expect("id", &self.id)?;
        ar.val("seeded", &mut self.seeded)?;
        ar.slice("ep_returns", &mut l.ep_returns)?;
        ar.slice("ep_lengths", &mut l.ep_lengths)?;
        ar.val("episodes_done", &mut l.episodes_done)?;
        ar.each("tapes", &mut l.tapes)?;
        if ar.is_loading() {
            let tapes: Vec<ReplayTape<'_>> = l.tapes.iter().map(Tape::replay_tape).collect();
            self.backend.replay(&tapes)?;
        }
        Ok(())
    }
}

impl std::fmt::Debug for VecEnv {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("VecEnv")
            .field("id", &self.id())
            .field("num_envs", &self.num_envs)
            .field("episodes_done", &self.ledger.episodes_done)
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
        Self::from_backend(Box::new(InProcess {
            obs_dim: observation_space.dim(),
            act_dim: action_space.dim(),
            envs,
        }))
    }

    /// Builds on copies that live in `backend` (e.g. the Gymnasium bridge's
    /// workers, see [`crate::env::gym::GymConfig::make_vec`]).
    pub fn from_backend(backend: Box<dyn VecBackend>) -> Result<Self, EnvError> {
        let n = backend.num_envs();
        if n == 0 {
            return Err(EnvError::InvalidConfig {
                field: "num_envs",
                value: "0".into(),
                allowed: ">= 1",
            });
        }
        let observation_space = backend.observation_space().clone();
        let action_space = backend.action_space().clone();
        Ok(Self {
            obs_dim: observation_space.dim(),
            act_dim: action_space.dim(),
            observation_space,
            action_space,
            id: backend.id().to_string(),
            num_envs: n,
            backend,
            seeded: false,
            ledger: Ledger::new(n),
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
        self.backend.observation_shape()
    }

    /// Whether observations are uint8 images (values 0..=255 as f32).
    #[must_use]
    pub fn observation_is_u8(&self) -> bool {
        self.backend.observation_is_u8()
    }

    /// Whether the copies run in Python workers (the Gymnasium bridge).
    #[must_use]
    pub fn is_bridged(&self) -> bool {
        self.backend.is_bridged()
    }

    /// Time limit of the copies, if any.
    #[must_use]
    pub fn max_episode_steps(&self) -> Option<usize> {
        self.backend.max_episode_steps()
    }

    /// OS process ids of the bridge's workers (empty for native copies).
    #[must_use]
    pub fn worker_pids(&self) -> Vec<u32> {
        self.backend.worker_pids()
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
        self.ledger.episodes_done
    }

    /// The copies (empty for bridged copies, which live in Python workers).
    #[must_use]
    pub fn envs(&self) -> &[Box<dyn Env>] {
        self.backend.envs()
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
        let seeds: Vec<Option<u64>> = (0..n).map(|i| base.map(|b| b + i as u64)).collect();
        self.backend.reset(&seeds, &mut obs, &mut self.ledger)?;
        self.seeded = true;
        self.ledger.ep_returns.iter_mut().for_each(|r| *r = 0.0);
        self.ledger.ep_lengths.iter_mut().for_each(|l| *l = 0);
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
        self.backend.step(actions, &mut out, &mut self.ledger)?;
        Ok(out)
    }
}

/// The copies of [`VecEnv::from_envs`], in this process, stepped one after
/// the other.
struct InProcess {
    envs: Vec<Box<dyn Env>>,
    obs_dim: usize,
    act_dim: usize,
}

impl VecBackend for InProcess {
    fn id(&self) -> &str {
        self.envs[0].id()
    }

    fn num_envs(&self) -> usize {
        self.envs.len()
    }

    fn observation_space(&self) -> &Space {
        self.envs[0].observation_space()
    }

    fn action_space(&self) -> &Space {
        self.envs[0].action_space()
    }

    fn observation_shape(&self) -> Vec<usize> {
        self.envs[0].observation_shape()
    }

    fn observation_is_u8(&self) -> bool {
        self.envs[0].observation_is_u8()
    }

    fn max_episode_steps(&self) -> Option<usize> {
        self.envs[0].max_episode_steps()
    }

    fn envs(&self) -> &[Box<dyn Env>] {
        &self.envs
    }

    fn reset(
        &mut self,
        seeds: &[Option<u64>],
        obs: &mut [f32],
        ledger: &mut Ledger,
    ) -> Result<(), EnvError> {
        for (i, (env, row)) in self
            .envs
            .iter_mut()
            .zip(obs.chunks_exact_mut(self.obs_dim))
            .enumerate()
        {
            ledger.begin(i, env.rng_state(), seeds[i]);
            env.reset_into(seeds[i], row)?;
        }
        Ok(())
    }

    fn step(
        &mut self,
        actions: VecActions<'_>,
        out: &mut VecStep,
        ledger: &mut Ledger,
    ) -> Result<(), EnvError> {
        for (i, (env, row)) in self
            .envs
            .iter_mut()
            .zip(out.obs.chunks_exact_mut(self.obs_dim))
            .enumerate()
        {
            let action = actions.for_copy(i, self.act_dim);
            let o = env.step_into(action, row)?;
            ledger.step(i, action, o.reward);
            out.rewards[i] = o.reward;
            out.terminated[i] = o.terminated;
            out.truncated[i] = o.truncated;
            if o.done() {
                out.final_obs[i] = Some(row.to_vec());
                out.episodes
                    .push(ledger.end(i, o.terminated, env.rng_state()));
                env.reset_into(None, row)?;
            }
        }
        Ok(())
    }

    /// Replays each tape on its copy (a fresh one: every registered env is
    /// a deterministic function of its RNG, the reset's seed and the
    /// actions, and builds its simulation anew at each reset).
    fn replay(&mut self, tapes: &[ReplayTape<'_>]) -> Result<(), CheckpointError> {
        let mut obs = vec![0.0; self.obs_dim];
        for (i, (env, tape)) in self.envs.iter_mut().zip(tapes).enumerate() {
            replay_on(env.as_mut(), tape, &mut obs, self.act_dim)
                .map_err(|e| CheckpointError::invalid(&format!("tapes/{i}"), e))?;
        }
        Ok(())
    }
}

/// Replays `tape` on `env`; `obs` receives the current observation.
fn replay_on(
    env: &mut dyn Env,
    tape: &ReplayTape<'_>,
    obs: &mut [f32],
    act_dim: usize,
) -> Result<(), EnvError> {
    env.set_rng_state(tape.rng.cloned())?;
    env.reset_into(tape.seed, obs)?;
    let n = if tape.discrete.is_empty() {
        tape.continuous.len() / act_dim.max(1)
    } else {
        tape.discrete.len()
    };
    for t in 0..n {
        let a = if tape.discrete.is_empty() {
            Action::Continuous(&tape.continuous[t * act_dim..(t + 1) * act_dim])
        } else {
            Action::Discrete(tape.discrete[t])
        };
        env.step_into(a, obs)?;
    }
    Ok(())
}
