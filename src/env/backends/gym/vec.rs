//! The bridge as a [`VecBackend`]: the copies of a [`VecEnv`] live in the
//! Python workers of a [`GymBatch`], every copy is stepped with one message
//! per worker, and the same-step autoreset is done worker-side, with the
//! semantics of `VecEnv`'s in-process copies (the true final observation and
//! the RNG before the autoreset come back with the step).
//!
//! [`VecEnv`]: crate::env::VecEnv

use super::GymBatch;
use crate::checkpoint::CheckpointError;
use crate::env::{EnvError, Ledger, ReplayTape, Space, VecActions, VecBackend, VecStep};

/// A [`GymBatch`] driven by a `VecEnv`.
pub(crate) struct Bridged(pub(crate) GymBatch);

impl VecBackend for Bridged {
    fn id(&self) -> &str {
        self.0.name()
    }

    fn num_envs(&self) -> usize {
        self.0.num_envs()
    }

    fn observation_space(&self) -> &Space {
        self.0.observation_space()
    }

    fn action_space(&self) -> &Space {
        self.0.action_space()
    }

    fn observation_shape(&self) -> Vec<usize> {
        self.0.obs_shape().to_vec()
    }

    fn observation_is_u8(&self) -> bool {
        self.0.obs_is_u8()
    }

    fn max_episode_steps(&self) -> Option<usize> {
        self.0.max_episode_steps()
    }

    fn is_bridged(&self) -> bool {
        true
    }

    fn worker_pids(&self) -> Vec<u32> {
        self.0.worker_pids()
    }

    /// The RNGs of every copy in one message, then the resets in another.
    fn reset(
        &mut self,
        seeds: &[Option<u64>],
        obs: &mut [f32],
        ledger: &mut Ledger,
    ) -> Result<(), EnvError> {
        let batch = &mut self.0;
        if batch.checkpoints() {
            for (i, (rng, seed)) in batch.rng_states()?.into_iter().zip(seeds).enumerate() {
                ledger.begin(i, rng, *seed);
            }
        } else {
            for (i, seed) in seeds.iter().enumerate() {
                let refused = EnvError::Unsupported {
                    env: batch.name().to_string(),
                    what: "checkpoints",
                };
                ledger.begin(i, Err(refused), *seed);
            }
        }
        batch.reset(seeds, obs)
    }

    /// Checks every action here (the worker trusts them), then one message
    /// per worker.
    fn step(
        &mut self,
        actions: VecActions<'_>,
        out: &mut VecStep,
        ledger: &mut Ledger,
    ) -> Result<(), EnvError> {
        let batch = &mut self.0;
        let (n, ad) = (batch.num_envs(), batch.action_space().dim());
        for i in 0..n {
            let a = actions.for_copy(i, ad);
            batch.action_space().check_action(batch.name(), a)?;
        }
        let step = batch.step(actions, true, &mut out.obs)?;
        for (i, &reward) in step.rewards.iter().enumerate() {
            ledger.step(i, actions.for_copy(i, ad), reward);
        }
        out.rewards = step.rewards;
        out.terminated = step.terminated;
        out.truncated = step.truncated;
        for (i, fin, rng) in step.ended {
            out.final_obs[i] = Some(fin);
            out.episodes.push(ledger.end(i, out.terminated[i], rng));
        }
        Ok(())
    }

    /// Every tape in one message per worker.
    fn replay(&mut self, tapes: &[ReplayTape<'_>]) -> Result<(), CheckpointError> {
        let mut obs = vec![0.0; self.0.num_envs() * self.0.observation_space().dim()];
        self.0
            .replay(tapes, &mut obs)
            .map_err(|e| CheckpointError::invalid("tapes", e))
    }
}
