//! Rollout buffer for PPO / A2C with `n_steps x n_envs` layout (row
//! `t * n_envs + e`) and GAE(lambda).
//!
//! Episode ends: a step flagged `terminated` does not bootstrap; a step
//! flagged `truncated` (time limit) bootstraps from `V(final_obs)`, the value
//! of the true final observation, which the caller passes to
//! [`RolloutBuffer::add`]. Both stop the GAE recursion at that step:
//!
//! ```text
//! terminated: delta_t = r_t - V_t,                      A_t = delta_t
//! truncated:  delta_t = r_t + gamma V(final_obs) - V_t, A_t = delta_t
//! otherwise:  delta_t = r_t + gamma V_{t+1} - V_t,      A_t = delta_t + gamma lambda A_{t+1}
//! ```
//!
//! with `V_{t+1}` the next stored value, or `last_values` after the final
//! step. This is exactly SB3's treatment (it adds `gamma V(final_obs)` to the
//! reward and then treats the step as done), without modifying the stored
//! rewards. Returns are `A_t + V_t`.

use super::error::check_len;
use super::{ActionKind, BufferError, Result};
use rand::seq::SliceRandom;
use rand::Rng;

/// Advantage normalisation `(A - mean) / (std + 1e-8)`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AdvNorm {
    /// Leave advantages as computed.
    None,
    /// Over the whole buffer with the population std.
    Buffer,
    /// Over each minibatch with the population std (XuanCe 1.4.4's
    /// `DummyOnPolicyBuffer.sample`, numpy's `np.std`), summed in f64.
    Minibatch,
}

/// Mean and population std of `xs` (non-empty), summed in f64.
fn mean_std(xs: &[f32]) -> (f32, f32) {
    let n = xs.len() as f64;
    let mean = xs.iter().map(|&a| f64::from(a)).sum::<f64>() / n;
    let var = xs
        .iter()
        .map(|&a| (f64::from(a) - mean).powi(2))
        .sum::<f64>()
        / n;
    (mean as f32, var.sqrt() as f32)
}

/// A minibatch of rollout data, row-major and contiguous.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RolloutBatch {
    /// Rows.
    pub len: usize,
    /// `(len, obs_dim)`.
    pub obs: Vec<f32>,
    /// `(len, act_dim)` for continuous buffers.
    pub actions: Vec<f32>,
    /// `(len,)` for discrete buffers.
    pub actions_discrete: Vec<usize>,
    /// Behaviour-policy log-probabilities `(len,)`.
    pub log_probs: Vec<f32>,
    /// Value estimates at collection time `(len,)`.
    pub values: Vec<f32>,
    /// Advantages `(len,)` (normalised if requested).
    pub advantages: Vec<f32>,
    /// Returns `A + V` `(len,)` (from unnormalised advantages).
    pub returns: Vec<f32>,
}

/// On-policy rollout storage.
#[derive(Debug, Clone)]
pub struct RolloutBuffer {
    n_steps: usize,
    n_envs: usize,
    obs_dim: usize,
    kind: ActionKind,
    obs: Vec<f32>,
    actions: Vec<f32>,
    actions_discrete: Vec<usize>,
    log_probs: Vec<f32>,
    values: Vec<f32>,
    rewards: Vec<f32>,
    terminated: Vec<bool>,
    truncated: Vec<bool>,
    final_values: Vec<f32>,
    advantages: Vec<f32>,
    returns: Vec<f32>,
    step: usize,
    computed: bool,
    norm: AdvNorm,
    adv_mean: f32,
    adv_std: f32,
}

/// One vectorised environment step, every slice with one entry (or
/// `obs_dim` / `act_dim` entries) per environment.
#[derive(Debug, Clone, Copy)]
pub struct StepData<'a> {
    /// Observations the actions were taken in, `(n_envs, obs_dim)`.
    pub obs: &'a [f32],
    /// Rewards received.
    pub rewards: &'a [f32],
    /// Episode terminated (no bootstrap).
    pub terminated: &'a [bool],
    /// Episode truncated by a time limit (bootstrap from `final_values`).
    pub truncated: &'a [bool],
    /// `V(obs)` at collection time.
    pub values: &'a [f32],
    /// `log pi(a | obs)` of the taken actions.
    pub log_probs: &'a [f32],
    /// `V(true final obs)` where truncated (read only there; pass zeros or
    /// anything elsewhere).
    pub final_values: &'a [f32],
}

impl RolloutBuffer {
    /// Buffer for `n_steps >= 1` steps of `n_envs >= 1` environments.
    pub fn new(n_steps: usize, n_envs: usize, obs_dim: usize, kind: ActionKind) -> Result<Self> {
        if n_steps == 0 {
            return Err(BufferError::param("n_steps", n_steps, ">= 1"));
        }
        if n_envs == 0 {
            return Err(BufferError::param("n_envs", n_envs, ">= 1"));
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
        let n = n_steps * n_envs;
        Ok(Self {
            n_steps,
            n_envs,
            obs_dim,
            kind,
            obs: vec![0.0; n * obs_dim],
            actions: vec![0.0; n * act_dim],
            actions_discrete: vec![0; if act_dim == 0 { n } else { 0 }],
            log_probs: vec![0.0; n],
            values: vec![0.0; n],
            rewards: vec![0.0; n],
            terminated: vec![false; n],
            truncated: vec![false; n],
            final_values: vec![0.0; n],
            advantages: vec![0.0; n],
            returns: vec![0.0; n],
            step: 0,
            computed: false,
            norm: AdvNorm::None,
            adv_mean: 0.0,
            adv_std: 1.0,
        })
    }

    /// Total rows `n_steps * n_envs`.
    pub fn capacity(&self) -> usize {
        self.n_steps * self.n_envs
    }

    /// Steps stored so far (`<= n_steps`).
    pub fn steps(&self) -> usize {
        self.step
    }

    /// True once `n_steps` steps are stored.
    pub fn is_full(&self) -> bool {
        self.step == self.n_steps
    }

    /// Empties the buffer for the next rollout.
    pub fn reset(&mut self) {
        self.step = 0;
        self.computed = false;
    }

    fn check_step(&self, s: &StepData<'_>) -> Result<()> {
        if self.is_full() {
            return Err(BufferError::Full(self.n_steps));
        }
        let e = self.n_envs;
        check_len("obs", e * self.obs_dim, s.obs.len())?;
        check_len("rewards", e, s.rewards.len())?;
        check_len("terminated", e, s.terminated.len())?;
        check_len("truncated", e, s.truncated.len())?;
        check_len("values", e, s.values.len())?;
        check_len("log_probs", e, s.log_probs.len())?;
        check_len("final_values", e, s.final_values.len())
    }

    fn store(&mut self, s: &StepData<'_>) {
        let e = self.n_envs;
        let r0 = self.step * e;
        let d = self.obs_dim;
        self.obs[r0 * d..(r0 + e) * d].copy_from_slice(s.obs);
        self.rewards[r0..r0 + e].copy_from_slice(s.rewards);
        self.terminated[r0..r0 + e].copy_from_slice(s.terminated);
        self.truncated[r0..r0 + e].copy_from_slice(s.truncated);
        self.values[r0..r0 + e].copy_from_slice(s.values);
        self.log_probs[r0..r0 + e].copy_from_slice(s.log_probs);
        self.final_values[r0..r0 + e].copy_from_slice(s.final_values);
        self.step += 1;
        self.computed = false;
    }

    /// Adds one step with continuous actions `(n_envs, act_dim)`.
    pub fn add(&mut self, step: &StepData<'_>, actions: &[f32]) -> Result<()> {
        let ActionKind::Continuous { dim } = self.kind else {
            return Err(BufferError::ActionKind {
                expected: "discrete",
            });
        };
        self.check_step(step)?;
        check_len("actions", self.n_envs * dim, actions.len())?;
        let r0 = self.step * self.n_envs;
        self.actions[r0 * dim..(r0 + self.n_envs) * dim].copy_from_slice(actions);
        self.store(step);
        Ok(())
    }

    /// Adds one step with discrete actions `(n_envs,)`.
    pub fn add_discrete(&mut self, step: &StepData<'_>, actions: &[usize]) -> Result<()> {
        if self.kind != ActionKind::Discrete {
            return Err(BufferError::ActionKind {
                expected: "continuous",
            });
        }
        self.check_step(step)?;
        check_len("actions", self.n_envs, actions.len())?;
        let r0 = self.step * self.n_envs;
        self.actions_discrete[r0..r0 + self.n_envs].copy_from_slice(actions);
        self.store(step);
        Ok(())
    }

    /// Computes advantages and returns over the stored steps (see the module
    /// docs); `last_values[e]` is `V` of each env's observation after the
    /// last stored step. `gamma` and `lambda` must be in `[0, 1]`.
    pub fn compute_gae(
        &mut self,
        last_values: &[f32],
        gamma: f32,
        lambda: f32,
        norm: AdvNorm,
    ) -> Result<()> {
        if !(0.0..=1.0).contains(&gamma) {
            return Err(BufferError::param("gamma", gamma, "[0, 1]"));
        }
        if !(0.0..=1.0).contains(&lambda) {
            return Err(BufferError::param("gae_lambda", lambda, "[0, 1]"));
        }
        check_len("last_values", self.n_envs, last_values.len())?;
        if self.step == 0 {
            return Err(BufferError::NotEnoughData { len: 0, needed: 1 });
        }
        let e = self.n_envs;
        for (env, &last) in last_values.iter().enumerate() {
            let mut gae = 0.0f32;
            let mut next_value = last;
            for t in (0..self.step).rev() {
                let i = t * e + env;
                let (delta, cont) = if self.terminated[i] {
                    (self.rewards[i] - self.values[i], 0.0)
                } else if self.truncated[i] {
                    (
                        self.rewards[i] + gamma * self.final_values[i] - self.values[i],
                        0.0,
                    )
                } else {
                    (self.rewards[i] + gamma * next_value - self.values[i], 1.0)
                };
                gae = delta + cont * gamma * lambda * gae;
                self.advantages[i] = gae;
                self.returns[i] = gae + self.values[i];
                next_value = self.values[i];
            }
        }
        (self.adv_mean, self.adv_std) = mean_std(&self.advantages[..self.step * e]);
        self.norm = norm;
        self.computed = true;
        Ok(())
    }

    /// Advantages of all stored rows (unnormalised), row `t * n_envs + e`.
    pub fn advantages(&self) -> Result<&[f32]> {
        if !self.computed {
            return Err(BufferError::NotComputed);
        }
        Ok(&self.advantages[..self.step * self.n_envs])
    }

    /// Returns of all stored rows, row `t * n_envs + e`.
    pub fn returns(&self) -> Result<&[f32]> {
        if !self.computed {
            return Err(BufferError::NotComputed);
        }
        Ok(&self.returns[..self.step * self.n_envs])
    }

    /// Seeded shuffle of all stored rows, chunked into minibatches of
    /// `minibatch_size >= 1` rows (the last one may be smaller).
    pub fn minibatch_indices<R: Rng + ?Sized>(
        &self,
        minibatch_size: usize,
        rng: &mut R,
    ) -> Result<Vec<Vec<usize>>> {
        if minibatch_size == 0 {
            return Err(BufferError::param("minibatch_size", minibatch_size, ">= 1"));
        }
        let mut idx: Vec<usize> = (0..self.step * self.n_envs).collect();
        idx.shuffle(rng);
        Ok(idx.chunks(minibatch_size).map(<[usize]>::to_vec).collect())
    }

    /// Copies the rows `idx` into `out`, normalising advantages as chosen in
    /// `compute_gae`.
    pub fn fill_batch(&self, idx: &[usize], out: &mut RolloutBatch) -> Result<()> {
        if !self.computed {
            return Err(BufferError::NotComputed);
        }
        let n = self.step * self.n_envs;
        if let Some(&bad) = idx.iter().find(|&&i| i >= n) {
            return Err(BufferError::param("row index", bad, "< stored rows"));
        }
        let d = self.obs_dim;
        out.len = idx.len();
        out.obs.clear();
        out.actions.clear();
        out.actions_discrete.clear();
        out.log_probs.clear();
        out.values.clear();
        out.advantages.clear();
        out.returns.clear();
        for &i in idx {
            out.obs.extend_from_slice(&self.obs[i * d..(i + 1) * d]);
            match self.kind {
                ActionKind::Discrete => out.actions_discrete.push(self.actions_discrete[i]),
                ActionKind::Continuous { dim } => out
                    .actions
                    .extend_from_slice(&self.actions[i * dim..(i + 1) * dim]),
            }
            out.log_probs.push(self.log_probs[i]);
            out.values.push(self.values[i]);
            out.advantages.push(self.advantages[i]);
            out.returns.push(self.returns[i]);
        }
        match self.norm {
            AdvNorm::None => {}
            AdvNorm::Buffer => {
                for a in &mut out.advantages {
                    *a = (*a - self.adv_mean) / (self.adv_std + 1e-8);
                }
            }
            AdvNorm::Minibatch => {
                let (mean, std) = mean_std(&out.advantages);
                for a in &mut out.advantages {
                    *a = (*a - mean) / (std + 1e-8);
                }
            }
        }
        Ok(())
    }
}
