//! Fixed-capacity ring replay buffer with uniform sampling (with
//! replacement, like SB3).
//!
//! Time-limit truncations must be stored with `terminated = false` and
//! `next_obs` = the true final observation (not the reset observation), so
//! that the target bootstraps from it.

use super::error::check_len;
use super::obs_store::{ObsEncoding, ObsStore};
use super::{BufferError, Result};
use rand::Rng;

/// What the buffer stores as actions.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ActionKind {
    /// One index per transition.
    Discrete,
    /// A vector of `dim` floats per transition.
    Continuous {
        /// Action dimension, `>= 1`.
        dim: usize,
    },
}

/// A sampled minibatch, row-major and contiguous. Reuse one across calls to
/// [`ReplayBuffer::sample_into`] to avoid allocation.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Batch {
    /// Number of rows.
    pub len: usize,
    /// `(len, obs_dim)`.
    pub obs: Vec<f32>,
    /// `(len, act_dim)` for continuous buffers (empty for discrete ones).
    pub actions: Vec<f32>,
    /// `(len,)` for discrete buffers (empty for continuous ones).
    pub actions_discrete: Vec<usize>,
    /// `(len,)`.
    pub rewards: Vec<f32>,
    /// `(len, obs_dim)`.
    pub next_obs: Vec<f32>,
    /// `(len,)`, 1.0 where the episode terminated (no bootstrap), else 0.0.
    pub terminated: Vec<f32>,
    /// `(len,)`, the ring slots the rows came from.
    pub indices: Vec<usize>,
    /// `(len,)`, which stored transition each row is: two rows with the same
    /// id are the same transition, for the life of the buffer in memory (a
    /// slot overwritten gets a new id; loading a checkpoint renumbers).
    /// Empty for a batch built by hand: its rows have no identity.
    pub ids: Vec<u64>,
}

/// Ring replay buffer.
#[derive(Debug, Clone)]
pub struct ReplayBuffer {
    capacity: usize,
    obs_dim: usize,
    kind: ActionKind,
    obs: ObsStore,
    next_obs: ObsStore,
    actions: Vec<f32>,
    actions_discrete: Vec<usize>,
    rewards: Vec<f32>,
    terminated: Vec<bool>,
    /// The id of each slot's transition (see [`Batch::ids`]).
    ids: Vec<u64>,
    /// Pushes since the buffer was made or loaded: the next id.
    pushed: u64,
    pos: usize,
    len: usize,
}

impl ReplayBuffer {
    /// Allocates storage for `capacity >= 1` transitions, observations as
    /// `f32`.
    pub fn new(capacity: usize, obs_dim: usize, kind: ActionKind) -> Result<Self> {
        Self::with_obs_encoding(capacity, obs_dim, kind, ObsEncoding::F32)
    }

    /// Allocates storage for `capacity >= 1` transitions with observations
    /// stored as `encoding` ([`ObsEncoding::Bytes`] for raw pixels).
    pub fn with_obs_encoding(
        capacity: usize,
        obs_dim: usize,
        kind: ActionKind,
        encoding: ObsEncoding,
    ) -> Result<Self> {
        if capacity == 0 {
            return Err(BufferError::param("capacity", capacity, ">= 1"));
        }
        if obs_dim == 0 {
            return Err(BufferError::param("obs_dim", obs_dim, ">= 1"));
        }
        let act_dim = match kind {
            ActionKind::Discrete => 0,
            ActionKind::Continuous { dim: 0 } => {
                return Err(BufferError::param("action dim", 0, ">= 1"))
            }
            ActionKind::Continuous { dim } => dim,
        };
        let n_disc = if act_dim == 0 { capacity } else { 0 };
        Ok(Self {
            capacity,
            obs_dim,
            kind,
            obs: ObsStore::new(encoding, capacity, obs_dim),
            next_obs: ObsStore::new(encoding, capacity, obs_dim),
            actions: vec![0.0; capacity * act_dim],
            actions_discrete: vec![0; n_disc],
            rewards: vec![0.0; capacity],
            terminated: vec![false; capacity],
            ids: vec![u64::MAX; capacity],
            pushed: 0,
            pos: 0,
            len: 0,
        })
    }

    /// Capacity.
    pub fn capacity(&self) -> usize {
        self.capacity
    }

    /// Stored transitions (`<= capacity`).
    pub fn len(&self) -> usize {
        self.len
    }

    /// True when nothing is stored.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Observation dimension.
    pub fn obs_dim(&self) -> usize {
        self.obs_dim
    }

    /// Action kind.
    pub fn action_kind(&self) -> ActionKind {
        self.kind
    }

    /// How observations are stored.
    pub fn obs_encoding(&self) -> ObsEncoding {
        self.obs.encoding()
    }

    /// Slot the next push writes to.
    pub fn position(&self) -> usize {
        self.pos
    }

    fn push_common(
        &mut self,
        obs: &[f32],
        reward: f32,
        next_obs: &[f32],
        terminated: bool,
    ) -> Result<usize> {
        check_len("obs", self.obs_dim, obs.len())?;
        check_len("next_obs", self.obs_dim, next_obs.len())?;
        let i = self.pos;
        // Both checked before either is written: a rejected pixel value
        // leaves the slot (possibly the oldest transition) as it was.
        self.obs.check(obs)?;
        self.next_obs.check(next_obs)?;
        self.obs.write(i, obs);
        self.next_obs.write(i, next_obs);
        self.rewards[i] = reward;
        self.terminated[i] = terminated;
        self.ids[i] = self.pushed;
        self.pushed += 1;
        Ok(i)
    }

    fn advance(&mut self) {
        self.pos = (self.pos + 1) % self.capacity;
        self.len = (self.len + 1).min(self.capacity);
    }

    /// Stores a transition with a continuous action, overwriting the oldest
    /// one when full.
    pub fn push(
        &mut self,
        obs: &[f32],
        action: &[f32],
        reward: f32,
        next_obs: &[f32],
        terminated: bool,
    ) -> Result<()> {
        let ActionKind::Continuous { dim } = self.kind else {
            return Err(BufferError::ActionKind {
                expected: "discrete",
            });
        };
        check_len("action", dim, action.len())?;
        let i = self.push_common(obs, reward, next_obs, terminated)?;
        self.actions[i * dim..(i + 1) * dim].copy_from_slice(action);
        self.advance();
        Ok(())
    }

    /// Stores a transition with a discrete action.
    pub fn push_discrete(
        &mut self,
        obs: &[f32],
        action: usize,
        reward: f32,
        next_obs: &[f32],
        terminated: bool,
    ) -> Result<()> {
        if self.kind != ActionKind::Discrete {
            return Err(BufferError::ActionKind {
                expected: "continuous",
            });
        }
        let i = self.push_common(obs, reward, next_obs, terminated)?;
        self.actions_discrete[i] = action;
        self.advance();
        Ok(())
    }

    /// Stores `n` transitions with continuous actions given as flat
    /// row-major arrays (one row per parallel environment).
    pub fn push_many(
        &mut self,
        obs: &[f32],
        actions: &[f32],
        rewards: &[f32],
        next_obs: &[f32],
        terminated: &[bool],
    ) -> Result<()> {
        let ActionKind::Continuous { dim } = self.kind else {
            return Err(BufferError::ActionKind {
                expected: "discrete",
            });
        };
        let n = rewards.len();
        let d = self.obs_dim;
        check_len("obs", n * d, obs.len())?;
        check_len("next_obs", n * d, next_obs.len())?;
        check_len("actions", n * dim, actions.len())?;
        check_len("terminated", n, terminated.len())?;
        for i in 0..n {
            self.push(
                &obs[i * d..(i + 1) * d],
                &actions[i * dim..(i + 1) * dim],
                rewards[i],
                &next_obs[i * d..(i + 1) * d],
                terminated[i],
            )?;
        }
        Ok(())
    }

    /// Stores `n` transitions with discrete actions (flat row-major arrays,
    /// one row per parallel environment).
    pub fn push_discrete_many(
        &mut self,
        obs: &[f32],
        actions: &[usize],
        rewards: &[f32],
        next_obs: &[f32],
        terminated: &[bool],
    ) -> Result<()> {
        if self.kind != ActionKind::Discrete {
            return Err(BufferError::ActionKind {
                expected: "continuous",
            });
        }
        let n = rewards.len();
        let d = self.obs_dim;
        check_len("obs", n * d, obs.len())?;
        check_len("next_obs", n * d, next_obs.len())?;
        check_len("actions", n, actions.len())?;
        check_len("terminated", n, terminated.len())?;
        for i in 0..n {
            self.push_discrete(
                &obs[i * d..(i + 1) * d],
                actions[i],
                rewards[i],
                &next_obs[i * d..(i + 1) * d],
                terminated[i],
            )?;
        }
        Ok(())
    }

    /// Samples `batch_size >= 1` transitions uniformly with replacement from
    /// the filled slots into `out` (its vectors are resized, not reallocated
    /// once large enough).
    pub fn sample_into<R: Rng + ?Sized>(
        &self,
        batch_size: usize,
        rng: &mut R,
        out: &mut Batch,
    ) -> Result<()> {
        if batch_size == 0 {
            return Err(BufferError::param("batch_size", batch_size, ">= 1"));
        }
        if self.len == 0 {
            return Err(BufferError::NotEnoughData { len: 0, needed: 1 });
        }
        out.indices.clear();
        out.indices
            .extend((0..batch_size).map(|_| rng.gen_range(0..self.len)));
        self.gather_into(out);
        Ok(())
    }

    /// Allocating convenience wrapper of [`ReplayBuffer::sample_into`].
    pub fn sample<R: Rng + ?Sized>(&self, batch_size: usize, rng: &mut R) -> Result<Batch> {
        let mut b = Batch::default();
        self.sample_into(batch_size, rng, &mut b)?;
        Ok(b)
    }

    /// Fills `out` from the slots in `out.indices` (each `< len()`).
    fn gather_into(&self, out: &mut Batch) {
        let d = self.obs_dim;
        let n = out.indices.len();
        out.len = n;
        out.obs.clear();
        out.next_obs.clear();
        out.actions.clear();
        out.actions_discrete.clear();
        out.rewards.clear();
        out.terminated.clear();
        out.ids.clear();
        for &i in &out.indices {
            out.ids.push(self.ids[i]);
            self.obs.extend_row(i, d, &mut out.obs);
            self.next_obs.extend_row(i, d, &mut out.next_obs);
            out.rewards.push(self.rewards[i]);
            out.terminated
                .push(if self.terminated[i] { 1.0 } else { 0.0 });
            match self.kind {
                ActionKind::Discrete => out.actions_discrete.push(self.actions_discrete[i]),
                ActionKind::Continuous { dim } => out
                    .actions
                    .extend_from_slice(&self.actions[i * dim..(i + 1) * dim]),
            }
        }
    }

    /// Observation stored in slot `i` (`i < len()`), for inspection.
    pub fn obs_at(&self, i: usize) -> Result<Vec<f32>> {
        if i >= self.len {
            return Err(BufferError::param("slot", i, "< len()"));
        }
        let mut out = Vec::with_capacity(self.obs_dim);
        self.obs.extend_row(i, self.obs_dim, &mut out);
        Ok(out)
    }

    /// Reward stored in slot `i` (`i < len()`).
    pub fn reward_at(&self, i: usize) -> Result<f32> {
        if i >= self.len {
            return Err(BufferError::param("slot", i, "< len()"));
        }
        Ok(self.rewards[i])
    }
}

impl crate::checkpoint::Persist for ReplayBuffer {
    /// The filled part of the storage plus the write position; capacity,
    /// dimensions and action kind come from the configuration and are checked.
    fn persist(
        &mut self,
        ar: &mut crate::checkpoint::Archive,
    ) -> std::result::Result<(), crate::checkpoint::CheckpointError> {
        // Byte storage is named in the layout (f32 buffers keep the layout
        // string of earlier checkpoints).
        let bytes = match self.obs.encoding() {
            ObsEncoding::F32 => "",
            ObsEncoding::Bytes => " bytes",
        };
        ar.expect(
            "layout",
            &format!(
                "{} x {} {:?}{bytes}",
                self.capacity, self.obs_dim, self.kind
            ),
        )?;
        ar.val("pos", &mut self.pos)?;
        ar.val("len", &mut self.len)?;
        if self.len > self.capacity || self.pos >= self.capacity {
            return Err(crate::checkpoint::CheckpointError::invalid(
                "replay",
                format!(
                    "pos {} / len {} beyond capacity {}",
                    self.pos, self.len, self.capacity
                ),
            ));
        }
        let (n, d) = (self.len, self.obs_dim);
        let a = self.actions.len() / self.capacity;
        self.obs.persist(ar, "obs", n * d)?;
        self.next_obs.persist(ar, "next_obs", n * d)?;
        ar.prefix("actions", &mut self.actions, n * a)?;
        let nd = if self.actions_discrete.is_empty() {
            0
        } else {
            n
        };
        ar.prefix("actions_discrete", &mut self.actions_discrete, nd)?;
        ar.prefix("rewards", &mut self.rewards, n)?;
        ar.prefix("terminated", &mut self.terminated, n)?;
        if ar.is_loading() {
            // Ids from the top down, never one a later push gives.
            for (s, id) in self.ids.iter_mut().enumerate() {
                *id = u64::MAX - 1 - s as u64;
            }
            self.pushed = 0;
        }
        Ok(())
    }
}
