//! Checkpoints of a training run (save every N env steps, resume after an
//! interruption with the same CSV as an uninterrupted run) and warm starts
//! (networks copied from another run, concepts fitted on expert states).
//!
//! A checkpoint holds everything the loop and the agent change: the agent's
//! networks, optimiser states, RNG streams and HI layer; the replay buffer
//! (off-policy) or nothing of the rollout (on-policy checkpoints fall on
//! rollout boundaries, where the rollout buffer is empty); the environments
//! (each copy's RNG at its episode's reset plus the episode's actions, replayed
//! on load), the normalisation statistics, the replay-sampling RNG, the step
//! counters, the evaluator's RNG, the evaluation schedule and the CSV's length.

use super::setup::CheckpointOptions;
use super::tracker::Tracker;
use crate::agent::Learner;
use crate::buffer::ReplayBuffer;
use crate::checkpoint::{Archive, CheckpointError, Persist};
use crate::env::VecNormalize;
use rand_chacha::ChaCha8Rng;
use std::path::{Path, PathBuf};

pub use super::networks::Networks;

/// An agent's whole training state as a [`Persist`] value.
struct AgentState<'a>(&'a mut dyn Learner);

impl Persist for AgentState<'_> {
    fn persist(&mut self, ar: &mut Archive) -> Result<(), CheckpointError> {
        self.0.persist_state(ar)
    }
}

/// Everything a loop owns, borrowed for one save or load.
pub(super) struct LoopState<'s, 't> {
    /// Identifies the run: a checkpoint of another run is refused.
    pub header: &'s str,
    pub agent: &'s mut dyn Learner,
    pub venv: &'s mut VecNormalize,
    /// The replay buffer and its sampling RNG (off-policy loops).
    pub replay: Option<(&'s mut ReplayBuffer, &'s mut ChaCha8Rng)>,
    pub tracker: &'s mut Tracker<'t>,
    pub obs: &'s mut Vec<f32>,
    pub step: &'s mut u64,
    pub iteration: &'s mut u64,
}

impl Persist for LoopState<'_, '_> {
    fn persist(&mut self, ar: &mut Archive) -> Result<(), CheckpointError> {
        ar.expect("run", self.header)?;
        ar.val("step", self.step)?;
        ar.val("iteration", self.iteration)?;
        ar.vec("obs", self.obs)?;
        ar.section("agent", &mut AgentState(&mut *self.agent))?;
        ar.section("env", self.venv)?;
        if let Some((buffer, rng)) = self.replay.as_mut() {
            ar.section("replay", *buffer)?;
            ar.section("sampling_rng", *rng)?;
        }
        ar.section("tracker", self.tracker)
    }
}

/// A loop's checkpoint schedule.
pub(super) struct Checkpointer {
    file: Option<PathBuf>,
    every: u64,
    next: u64,
    resume: bool,
    keep: bool,
    stop_at: Option<u64>,
}

impl Checkpointer {
    pub(super) fn new(opts: &CheckpointOptions, out: Option<&Path>) -> Self {
        Self {
            file: opts.file(out),
            every: opts.every,
            next: opts.every,
            resume: opts.resume,
            keep: opts.keep,
            stop_at: opts.stop_at,
        }
    }

    /// The checkpoint to resume from, if resuming and one exists.
    pub(super) fn resume_file(&self) -> Option<&Path> {
        self.file.as_deref().filter(|f| self.resume && f.is_file())
    }

    /// Restores `state` from the checkpoint and schedules the next save.
    pub(super) fn load(&mut self, state: &mut LoopState) -> Result<(), super::RunError> {
        let file = self
            .resume_file()
            .ok_or_else(|| CheckpointError::invalid("resume", "no checkpoint file"))?
            .to_path_buf();
        Archive::load_file(state, &file)
            .map_err(|source| super::RunError::Resume { file, source })?;
        self.schedule_after(*state.step);
        Ok(())
    }

    fn schedule_after(&mut self, step: u64) {
        if self.every > 0 {
            while self.next <= step {
                self.next += self.every;
            }
        }
    }

    /// Saves `state` if its step has reached the next checkpoint; at
    /// `stop_at`, saves and returns `Paused`; after a SIGTERM or SIGUSR1
    /// ([`super::signal`]), saves and returns `Interrupted`.
    pub(super) fn maybe_save(&mut self, state: &mut LoopState) -> Result<(), super::RunError> {
        let step = *state.step;
        if let Some(signal) = super::signal::pending() {
            if let Some(file) = &self.file {
                Archive::save_file(state, file)?;
            }
            return Err(super::RunError::Interrupted {
                signal,
                step,
                checkpoint: self.file.clone(),
            });
        }
        let Some(file) = self.file.clone() else {
            return Ok(());
        };
        let stop = self.stop_at.is_some_and(|s| step >= s);
        if stop || (self.every > 0 && step >= self.next) {
            self.schedule_after(step);
            match Archive::save_file(state, &file) {
                // A periodic checkpoint of an env that has none (ALE keeps
                // its RNG inside the emulator): the run goes on without
                // checkpoints, and an interrupted run starts again.
                Err(CheckpointError::Unsupported(what)) if !stop => {
                    eprintln!(
                        "note: {what} cannot be checkpointed: this run writes no checkpoints \
                         (interrupted, it starts again from step 0)"
                    );
                    self.every = 0;
                    self.file = None;
                    return Ok(());
                }
                r => r?,
            }
        }
        if stop {
            return Err(super::RunError::Paused {
                step,
                checkpoint: file,
            });
        }
        Ok(())
    }

    /// After a complete run: deletes the checkpoint unless it is kept.
    pub(super) fn finish(&self) -> std::io::Result<()> {
        match &self.file {
            Some(f)
                if !self.keep
                    && (self.every > 0 || self.resume || self.stop_at.is_some())
                    && f.is_file() =>
            {
                std::fs::remove_file(f)
            }
            _ => Ok(()),
        }
    }
}

/// Offset of the expert-rollout env's seed from the run seed.
pub const EXPERT_SEED_OFFSET: u64 = 20_000;

/// States visited by the deterministic policy of `agent` after loading the
/// networks in `networks` (the authors fitted their concepts on 10,000
/// states of a pretrained policy): `n` states of `env`, whose first episode
/// is seeded with `seed + EXPERT_SEED_OFFSET`.
///
/// Errors if the agent normalises observations (the saved networks do not
/// carry the statistics their inputs were normalised with).
pub fn expert_states(
    mut agent: crate::agent::AnyAgent,
    env: &str,
    networks: &Path,
    n: usize,
    seed: u64,
) -> Result<Vec<f32>, super::RunError> {
    use crate::agent::Actions;
    use crate::env::Action;
    if agent.policy_mut().normalization().obs {
        return Err(CheckpointError::Unsupported(
            "expert concepts for an agent that normalises observations".into(),
        )
        .into());
    }
    super::networks::load(agent.learner_mut(), networks)?;
    let mut env = crate::env::make(env)?;
    let dim = env.observation_space().dim();
    let mut obs = env.reset(Some(seed + EXPERT_SEED_OFFSET))?;
    let mut states = Vec::with_capacity(n * dim);
    while states.len() < n * dim {
        states.extend_from_slice(&obs);
        let out = match agent.policy_mut().act(&obs, 1, false, 0)? {
            Actions::Discrete(a) => env.step_into(Action::Discrete(a[0]), &mut obs)?,
            Actions::Continuous(a) => env.step_into(Action::Continuous(&a), &mut obs)?,
        };
        if out.done() {
            env.reset_into(None, &mut obs)?;
        }
    }
    Ok(states)
}
