//! The categorical actor-critic that PPO, HI-PPO and A2C share: acting,
//! rollout sampling with log-probabilities and values, and value estimates.
//! The losses live in `ppo.rs` and `a2c.rs`.
//!
//! The network is XuanCe's `Categorical_AC`: a representation MLP shared by
//! actor and critic (`representation_hidden_size`, activation on its
//! output), then an actor head (`actor_hidden_size` -> logits) and a critic
//! head (`critic_hidden_size` -> V).

use super::{Actions, AgentError, RolloutStep};
use crate::nn::{self, Activation, HasParams, Mlp, NetSpec, ParamMut, ParamRef, Tp, T1, T2};
use dfdx::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Shared representation, actor head and critic head.
#[derive(Debug, Clone)]
pub struct SharedActorCritic {
    /// `obs -> representation` (None: the heads read the observation).
    pub trunk: Option<Mlp>,
    /// `representation -> logits`.
    pub actor: Mlp,
    /// `representation -> V`.
    pub critic: Mlp,
}

impl SharedActorCritic {
    fn features<T: Tp>(&self, obs: T2<T>) -> nn::Result<T2<T>> {
        match &self.trunk {
            Some(t) => t.forward(obs),
            None => Ok(obs),
        }
    }

    /// Logits `(n, n_actions)`.
    pub fn logits<T: Tp>(&self, obs: T2<T>) -> nn::Result<T2<T>> {
        self.actor.forward(self.features(obs)?)
    }

    /// Values `(n,)`.
    pub fn value<T: Tp>(&self, obs: T2<T>) -> nn::Result<T1<T>> {
        let v = self.critic.forward(self.features(obs)?)?;
        let n = v.shape().0;
        Ok(v.reshape_like(&(n,)))
    }

    /// Logits and values from one pass through the shared representation.
    pub fn logits_and_value<T: Tp>(&self, obs: T2<T>) -> nn::Result<(T2<T>, T1<T>)> {
        let f = self.features(obs)?;
        let logits = self.actor.forward(f.with_empty_tape())?;
        let v = self.critic.forward(f)?;
        let n = v.shape().0;
        Ok((logits, v.reshape_like(&(n,))))
    }
}

impl HasParams for SharedActorCritic {
    fn params(&self) -> Vec<ParamRef<'_>> {
        let mut p = self.trunk.as_ref().map(|t| t.params()).unwrap_or_default();
        p.extend(self.actor.params());
        p.extend(self.critic.params());
        p
    }
    fn params_mut(&mut self) -> Vec<ParamMut<'_>> {
        let mut p = self
            .trunk
            .as_mut()
            .map(|t| t.params_mut())
            .unwrap_or_default();
        p.extend(self.actor.params_mut());
        p.extend(self.critic.params_mut());
        p
    }
}

/// Actor and critic networks plus the sampling RNG.
pub struct CategoricalPolicy {
    pub dev: Cpu,
    pub net: SharedActorCritic,
    pub obs_dim: usize,
    pub n_actions: usize,
    rng: ChaCha8Rng,
}

impl CategoricalPolicy {
    /// Builds representation `[obs -> rep_arch]`, actor `[-> actor_arch -> n_actions]`
    /// and critic `[-> critic_arch -> 1]`.
    pub fn new(
        obs_dim: usize,
        n_actions: usize,
        arch: [&[usize]; 3],
        activation: Activation,
        seed: u64,
    ) -> Result<Self, AgentError> {
        let [rep_arch, actor_arch, critic_arch] = arch;
        let dev = Cpu::seed_from_u64(seed);
        let mut init_rng = ChaCha8Rng::seed_from_u64(seed);
        let (trunk, feat) = match rep_arch.split_last() {
            None => (None, obs_dim),
            Some((&out, hidden)) => {
                let spec = NetSpec::new(hidden.to_vec()).activation(activation);
                (
                    Some(Mlp::new(
                        &dev,
                        obs_dim,
                        out,
                        &spec,
                        activation,
                        &mut init_rng,
                    )?),
                    out,
                )
            }
        };
        let actor = NetSpec::new(actor_arch.to_vec()).activation(activation);
        let critic = NetSpec::new(critic_arch.to_vec()).activation(activation);
        let net = SharedActorCritic {
            trunk,
            actor: Mlp::new(
                &dev,
                feat,
                n_actions,
                &actor,
                Activation::Identity,
                &mut init_rng,
            )?,
            critic: Mlp::new(&dev, feat, 1, &critic, Activation::Identity, &mut init_rng)?,
        };
        Ok(Self {
            dev,
            net,
            obs_dim,
            n_actions,
            rng: ChaCha8Rng::seed_from_u64(seed.wrapping_add(super::EXPLORATION_STREAM)),
        })
    }

    /// Observations as a `(n, obs_dim)` tensor.
    pub fn obs_tensor(&self, obs: &[f32], n: usize) -> Result<nn::T2, AgentError> {
        Ok(nn::tensor2(&self.dev, obs, n, self.obs_dim)?)
    }

    /// Action probabilities, row-major `(n, n_actions)`.
    pub fn probs(&self, obs: &[f32], n: usize) -> Result<Vec<f32>, AgentError> {
        let logits = self.net.logits(self.obs_tensor(obs, n)?)?;
        Ok(nn::softmax(logits).as_vec())
    }

    /// Greedy (explore = false) or sampled actions.
    pub fn act(&mut self, obs: &[f32], n: usize, explore: bool) -> Result<Actions, AgentError> {
        let probs = self.probs(obs, n)?;
        if !explore {
            return Ok(Actions::Discrete(nn::argmax_rows(&probs, self.n_actions)?));
        }
        let actions = probs
            .chunks_exact(self.n_actions)
            .map(|p| sample(p, &mut self.rng))
            .collect();
        Ok(Actions::Discrete(actions))
    }

    /// Sampled actions with `log pi(a|s)` and `V(s)`.
    pub fn act_rollout(&mut self, obs: &[f32], n: usize) -> Result<RolloutStep, AgentError> {
        let (logits, values) = self.net.logits_and_value(self.obs_tensor(obs, n)?)?;
        let log_probs_all = nn::log_softmax(logits).as_vec();
        let values = values.as_vec();
        let mut actions = Vec::with_capacity(n);
        let mut log_probs = Vec::with_capacity(n);
        let mut p = vec![0.0f32; self.n_actions];
        for row in log_probs_all.chunks_exact(self.n_actions) {
            p.iter_mut().zip(row).for_each(|(pi, &lp)| *pi = lp.exp());
            let a = sample(&p, &mut self.rng);
            actions.push(a);
            log_probs.push(row[a]);
        }
        Ok(RolloutStep {
            actions: Actions::Discrete(actions),
            log_probs,
            values,
        })
    }

    /// `V(s)` for each row of `obs`.
    pub fn values(&self, obs: &[f32], n: usize) -> Result<Vec<f32>, AgentError> {
        Ok(self.net.value(self.obs_tensor(obs, n)?)?.as_vec())
    }
}

/// Samples an index from the probability vector `p` (inverse CDF).
fn sample<R: Rng>(p: &[f32], rng: &mut R) -> usize {
    let u: f32 = rng.gen();
    let mut acc = 0.0;
    for (i, &pi) in p.iter().enumerate() {
        acc += pi;
        if u < acc {
            return i;
        }
    }
    p.iter().rposition(|&x| x > 0.0).unwrap_or(0)
}
