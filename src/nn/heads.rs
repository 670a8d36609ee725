//! Network heads built from [`Mlp`]: Q networks (plain and dueling),
//! categorical actor-critic, squashed-Gaussian and deterministic actors,
//! and (twin) Q critics on `concat(obs, action)`.

use super::linear::ParamGrads;
use super::{
    Activation, HasParams, Linear, Mlp, NetSpec, NnError, ParamMut, ParamRef, Result, Tp, Weights,
    T1, T2,
};
use dfdx::prelude::*;
use rand::Rng;

/// Lower clamp of the Gaussian actor's log-std (SB3 / XuanCe value).
pub const LOG_STD_MIN: f32 = -20.0;
/// Upper clamp of the Gaussian actor's log-std (SB3 / XuanCe value).
pub const LOG_STD_MAX: f32 = 2.0;

fn column_to_vec<T: Tp>(x: T2<T>) -> T1<T> {
    let b = x.shape().0;
    x.reshape_like(&(b,))
}

fn last_hidden(spec: &NetSpec, what: &'static str) -> Result<usize> {
    spec.hidden
        .last()
        .copied()
        .ok_or_else(|| NnError::param(what, "[]", "at least one hidden layer"))
}

/// Trunk MLP `in -> ... -> hidden.last()` with the hidden activation applied
/// on its output too.
fn trunk<R: Rng + ?Sized>(dev: &Cpu, in_dim: usize, spec: &NetSpec, rng: &mut R) -> Result<Mlp> {
    let h = last_hidden(spec, "net_arch")?;
    let mut inner = spec.clone();
    inner.hidden.pop();
    inner.output_init = None;
    Mlp::new(dev, in_dim, h, &inner, spec.activation, rng)
}

/// `obs -> Q(obs, .)` for discrete actions.
#[derive(Debug, Clone)]
pub struct QNetwork {
    /// The underlying MLP (`obs_dim -> n_actions`, no output activation).
    pub mlp: Mlp,
}

impl QNetwork {
    /// Builds the network.
    pub fn new<R: Rng + ?Sized>(
        dev: &Cpu,
        obs_dim: usize,
        n_actions: usize,
        spec: &NetSpec,
        rng: &mut R,
    ) -> Result<Self> {
        Ok(Self {
            mlp: Mlp::new(dev, obs_dim, n_actions, spec, Activation::Identity, rng)?,
        })
    }

    /// Q values `(batch, n_actions)`.
    pub fn forward<T: Tp>(&self, obs: T2<T>) -> Result<T2<T>> {
        self.mlp.forward(obs)
    }

    /// Greedy actions for a flat `(batch, obs_dim)` slice of observations.
    pub fn greedy_actions(&self, obs: &[f32], batch: usize) -> Result<Vec<usize>> {
        let q = self.mlp.forward_slice(obs, batch)?;
        super::argmax_rows(&q, self.mlp.out_dim())
    }
}

impl HasParams for QNetwork {
    fn params(&self) -> Vec<ParamRef<'_>> {
        self.mlp.params()
    }
    fn params_mut(&mut self) -> Vec<ParamMut<'_>> {
        self.mlp.params_mut()
    }
}

/// Dueling Q network: shared trunk, `Q = V + A - mean_a A`.
#[derive(Debug, Clone)]
pub struct DuelingQNetwork {
    /// `obs -> last hidden` (activation applied).
    pub trunk: Mlp,
    /// State value `hidden -> 1`.
    pub value: Linear,
    /// Advantages `hidden -> n_actions`.
    pub advantage: Linear,
}

impl DuelingQNetwork {
    /// Builds the network; `spec.hidden` must be non-empty (its last entry is
    /// the trunk's output size).
    pub fn new<R: Rng + ?Sized>(
        dev: &Cpu,
        obs_dim: usize,
        n_actions: usize,
        spec: &NetSpec,
        rng: &mut R,
    ) -> Result<Self> {
        let trunk = trunk(dev, obs_dim, spec, rng)?;
        let h = trunk.out_dim();
        let out_init = spec.output_init.unwrap_or(spec.init);
        Ok(Self {
            value: Linear::new(dev, h, 1, out_init, rng)?,
            advantage: Linear::new(dev, h, n_actions, out_init, rng)?,
            trunk,
        })
    }

    /// Q values `(batch, n_actions)`.
    pub fn forward<T: Tp>(&self, obs: T2<T>) -> Result<T2<T>> {
        let (q, _, _) = self.forward_parts(obs)?;
        Ok(q)
    }

    /// Greedy actions for a flat `(batch, obs_dim)` slice of observations.
    pub fn greedy_actions(&self, obs: &[f32], batch: usize) -> Result<Vec<usize>> {
        let dev = self.value.weight().device().clone();
        let x = super::tensor2(&dev, obs, batch, self.trunk.in_dim())?;
        let q = self.forward(x)?.as_vec();
        super::argmax_rows(&q, self.advantage.out_dim())
    }

    /// `(Q, V, A)` with shapes `(batch, n)`, `(batch,)`, `(batch, n)`.
    #[allow(clippy::type_complexity)]
    pub fn forward_parts<T: Tp>(&self, obs: T2<T>) -> Result<(T2<T>, T1, T2)> {
        let f = self.trunk.forward(obs)?;
        let v = self.value.forward(f.with_empty_tape())?;
        let a = self.advantage.forward(f)?;
        let shape = *a.shape();
        let v_plain = v.with_empty_tape().retaped::<NoneTape>();
        let a_plain = a.with_empty_tape().retaped::<NoneTape>();
        let mean_a = a
            .with_empty_tape()
            .mean::<(usize,), Axis<1>>()
            .broadcast_like::<_, Axis<1>>(&shape);
        let v_b = column_to_vec(v).broadcast_like::<_, Axis<1>>(&shape);
        let q = a - mean_a + v_b;
        Ok((q, column_to_vec(v_plain), a_plain))
    }
}

impl HasParams for DuelingQNetwork {
    fn params(&self) -> Vec<ParamRef<'_>> {
        let mut p = self.trunk.params();
        p.extend(self.value.params());
        p.extend(self.advantage.params());
        p
    }
    fn params_mut(&mut self) -> Vec<ParamMut<'_>> {
        let mut p = self.trunk.params_mut();
        p.extend(self.value.params_mut());
        p.extend(self.advantage.params_mut());
        p
    }
}

/// Reparameterised tanh-squashed Gaussian sample: `u = mean + exp(log_std) * eps`,
/// `a = tanh(u)`, and
/// `log pi(a) = sum_j [N(u_j; mean_j, std_j)] - sum_j log(1 - a_j^2 + 1e-6)`.
/// `eps` is standard-normal noise of the same shape (drawn by the caller so
/// that one RNG decides everything). Returns `(a, log_pi)`.
pub fn squashed_gaussian<T: Tp>(mean: T2<T>, log_std: T2<T>, eps: &T2) -> Result<(T2<T>, T1<T>)> {
    let shape = *mean.shape();
    if *log_std.shape() != shape || *eps.shape() != shape {
        return Err(NnError::shape(
            "squashed_gaussian inputs",
            format!("{shape:?}"),
            format!("log_std {:?}, eps {:?}", log_std.shape(), eps.shape()),
        ));
    }
    let half_log_2pi = 0.5 * (2.0 * std::f32::consts::PI).ln();
    let std = log_std.with_empty_tape().exp();
    let u = mean + std * eps.clone();
    let a = u.tanh();
    // (u - mean) / std == eps exactly under the reparameterisation.
    let gauss = (log_std.negate() - half_log_2pi) + eps.clone().square() * -0.5;
    let corr = (a.with_empty_tape().square().negate() + (1.0 + 1e-6)).ln();
    let log_pi = (gauss - corr).sum::<(usize,), Axis<1>>();
    Ok((a, log_pi))
}

/// SAC actor: trunk, then linear heads for the mean and the (clamped) log-std.
#[derive(Debug, Clone)]
pub struct SquashedGaussianActor {
    /// `obs -> last hidden` (activation applied).
    pub trunk: Mlp,
    /// Mean head.
    pub mean: Linear,
    /// Log-std head (clamped to `[LOG_STD_MIN, LOG_STD_MAX]`).
    pub log_std: Linear,
}

impl SquashedGaussianActor {
    /// Builds the actor; `spec.hidden` must be non-empty.
    pub fn new<R: Rng + ?Sized>(
        dev: &Cpu,
        obs_dim: usize,
        act_dim: usize,
        spec: &NetSpec,
        rng: &mut R,
    ) -> Result<Self> {
        let trunk = trunk(dev, obs_dim, spec, rng)?;
        let h = trunk.out_dim();
        let out_init = spec.output_init.unwrap_or(spec.init);
        Ok(Self {
            mean: Linear::new(dev, h, act_dim, out_init, rng)?,
            log_std: Linear::new(dev, h, act_dim, out_init, rng)?,
            trunk,
        })
    }

    /// `(mean, log_std)` of the pre-tanh Gaussian, each `(batch, act_dim)`.
    pub fn mean_log_std<T: Tp>(&self, obs: T2<T>) -> Result<(T2<T>, T2<T>)> {
        let f = self.trunk.forward(obs)?;
        let mean = self.mean.forward(f.with_empty_tape())?;
        let log_std = self.log_std.forward(f)?.clamp(LOG_STD_MIN, LOG_STD_MAX);
        Ok((mean, log_std))
    }

    /// Sampled action in `[-1, 1]` and its log-probability, given noise `eps`.
    pub fn sample<T: Tp>(&self, obs: T2<T>, eps: &T2) -> Result<(T2<T>, T1<T>)> {
        let (mean, log_std) = self.mean_log_std(obs)?;
        squashed_gaussian(mean, log_std, eps)
    }

    /// Deterministic action `tanh(mean)`.
    pub fn deterministic<T: Tp>(&self, obs: T2<T>) -> Result<T2<T>> {
        let f = self.trunk.forward(obs)?;
        Ok(self.mean.forward(f)?.tanh())
    }
}

impl HasParams for SquashedGaussianActor {
    fn params(&self) -> Vec<ParamRef<'_>> {
        let mut p = self.trunk.params();
        p.extend(self.mean.params());
        p.extend(self.log_std.params());
        p
    }
    fn params_mut(&mut self) -> Vec<ParamMut<'_>> {
        let mut p = self.trunk.params_mut();
        p.extend(self.mean.params_mut());
        p.extend(self.log_std.params_mut());
        p
    }
}

/// TD3 / DDPG actor: `obs -> tanh(...)` in `[-1, 1]^act_dim`.
#[derive(Debug, Clone)]
pub struct DeterministicActor {
    /// The MLP, with tanh output activation.
    pub mlp: Mlp,
}

impl DeterministicActor {
    /// Builds the actor.
    pub fn new<R: Rng + ?Sized>(
        dev: &Cpu,
        obs_dim: usize,
        act_dim: usize,
        spec: &NetSpec,
        rng: &mut R,
    ) -> Result<Self> {
        Ok(Self {
            mlp: Mlp::new(dev, obs_dim, act_dim, spec, Activation::Tanh, rng)?,
        })
    }

    /// Actions `(batch, act_dim)`.
    pub fn forward<T: Tp>(&self, obs: T2<T>) -> Result<T2<T>> {
        self.mlp.forward(obs)
    }
}

impl HasParams for DeterministicActor {
    fn params(&self) -> Vec<ParamRef<'_>> {
        self.mlp.params()
    }
    fn params_mut(&mut self) -> Vec<ParamMut<'_>> {
        self.mlp.params_mut()
    }
}

/// Two independent critics `Q_i(concat(obs, action)) -> (batch,)`
/// (use `q1` alone for DDPG).
#[derive(Debug, Clone)]
pub struct TwinQ {
    /// First critic, `obs_dim + act_dim -> 1`.
    pub q1: Mlp,
    /// Second critic, `obs_dim + act_dim -> 1`.
    pub q2: Mlp,
}

impl TwinQ {
    /// Builds both critics (q1 first, then q2).
    pub fn new<R: Rng + ?Sized>(
        dev: &Cpu,
        obs_dim: usize,
        act_dim: usize,
        spec: &NetSpec,
        rng: &mut R,
    ) -> Result<Self> {
        let d = obs_dim + act_dim;
        Ok(Self {
            q1: Mlp::new(dev, d, 1, spec, Activation::Identity, rng)?,
            q2: Mlp::new(dev, d, 1, spec, Activation::Identity, rng)?,
        })
    }

    /// `concat(obs, act)` along columns. Both inputs carry the same tape
    /// type; lift a plain tensor with `.retaped::<OwnedTape<f32, Cpu>>()`.
    pub fn concat<T: Tp>(obs: T2<T>, act: T2<T>) -> Result<T2<T>> {
        if obs.shape().0 != act.shape().0 {
            return Err(NnError::shape(
                "TwinQ action rows",
                obs.shape().0,
                act.shape().0,
            ));
        }
        Ok((obs, act).concat_along(Axis::<1>))
    }

    /// `(Q1, Q2)`, each `(batch,)`.
    pub fn forward<T: Tp>(&self, obs: T2<T>, act: T2<T>) -> Result<(T1<T>, T1<T>)> {
        self.forward_with(obs, act, Weights::Train)
    }

    /// `(Q1, Q2)` with the critics held fixed: the backward pass gives the
    /// gradients of the inputs (the actor's action) and none of the critics'
    /// parameters (the actor steps of SAC and TD3).
    pub fn forward_frozen<T: Tp>(&self, obs: T2<T>, act: T2<T>) -> Result<(T1<T>, T1<T>)> {
        self.forward_with(obs, act, Weights::Frozen)
    }

    fn forward_with<T: Tp>(
        &self,
        obs: T2<T>,
        act: T2<T>,
        weights: Weights,
    ) -> Result<(T1<T>, T1<T>)> {
        let x = Self::concat(obs, act)?;
        let (q1, q2) = match weights {
            Weights::Train => (self.q1.forward(x.with_empty_tape())?, self.q2.forward(x)?),
            Weights::Frozen => (
                self.q1.forward_frozen(x.with_empty_tape())?,
                self.q2.forward_frozen(x)?,
            ),
        };
        Ok((column_to_vec(q1), column_to_vec(q2)))
    }

    /// `Q1` only, `(batch,)` (DDPG's critic loss).
    pub fn forward_q1<T: Tp>(&self, obs: T2<T>, act: T2<T>) -> Result<T1<T>> {
        let x = Self::concat(obs, act)?;
        Ok(column_to_vec(self.q1.forward(x)?))
    }

    /// `Q1` only with the critic held fixed (the DDPG and TD3 actor losses).
    pub fn forward_q1_frozen<T: Tp>(&self, obs: T2<T>, act: T2<T>) -> Result<T1<T>> {
        let x = Self::concat(obs, act)?;
        Ok(column_to_vec(self.q1.forward_frozen(x)?))
    }
}

/// One critic regression step of [`TwinQ::regression`].
pub struct CriticStep {
    /// `mean((Q1 - y)^2) + mean((Q2 - y)^2)` (Q1's term alone for one critic).
    pub loss: f32,
    /// Q1's values on the batch.
    pub q1: Vec<f32>,
    /// The gradients of the critics' parameters.
    pub grads: super::Grads,
}

impl TwinQ {
    /// The critics' regression step on the batch `concat(obs, act)`: the
    /// loss `mean((Q1 - y)^2) + mean((Q2 - y)^2)` (Q1's term alone when
    /// `!twin`), Q1's values and the gradients of both critics' parameters.
    ///
    /// The two critics run on two of rayon's threads, each its forward and
    /// backward pass on plain values (`Mlp::forward_kept`,
    /// `Mlp::backward_kept`); the loss's gradient comes from dfdx's own
    /// `mse_to_target`. The values and gradients are the bits of the one
    /// taped graph `Q1(x) -> mse + Q2(x) -> mse` (`tests/nn_mlp.rs`); the
    /// inputs get no gradient (a batch from the buffer).
    pub fn regression(&self, obs: &T2, act: &T2, y: &[f32], twin: bool) -> Result<CriticStep> {
        let n = obs.shape().0;
        if act.shape().0 != n || y.len() != n {
            return Err(NnError::shape(
                "TwinQ::regression action rows and targets",
                n,
                format!("{} and {}", act.shape().0, y.len()),
            ));
        }
        let plain = |t: &T2| {
            let mut v = vec![0.0f32; t.shape().0 * t.shape().1];
            t.copy_into(&mut v);
            v
        };
        let x = self.rows(&plain(obs), &plain(act), n)?;
        let dev = obs.device();
        let mut grads = super::Grads::leaky();
        let taken = |q: &Mlp, grads: &mut super::Grads| -> Result<Vec<ParamGrads>> {
            q.layers
                .iter()
                .map(|l| Ok(l.take_grads(grads, Weights::Train)?))
                .collect()
        };
        let mut p1 = taken(&self.q1, &mut grads)?;
        let mut p2 = if twin {
            taken(&self.q2, &mut grads)?
        } else {
            Vec::new()
        };
        let (first, second) = rayon::join(
            || critic_regression(dev, &self.q1, &x, n, y, &mut p1),
            || twin.then(|| critic_regression(dev, &self.q2, &x, n, y, &mut p2)),
        );
        let (mut loss, q1) = first?;
        if let Some(second) = second {
            // As dfdx's `l1 + l2`.
            loss += second?.0;
        }
        let layers = self.q1.layers.iter().zip(p1);
        for (layer, p) in layers.chain(self.q2.layers.iter().zip(p2)) {
            layer.put_grads(&mut grads, p)?;
        }
        Ok(CriticStep { loss, q1, grads })
    }

    /// `(Q1, Q2)` on plain rows, no tape (the target critics), each
    /// `(batch,)`.
    pub fn values(&self, obs: &[f32], act: &[f32], batch: usize) -> Result<(Vec<f32>, Vec<f32>)> {
        let x = self.rows(obs, act, batch)?;
        // The two critics on two of rayon's threads (plain values: no tape
        // to share), each the same products as alone.
        let (q1, q2) = rayon::join(
            || self.q1.forward_slice(&x, batch),
            || self.q2.forward_slice(&x, batch),
        );
        Ok((q1?, q2?))
    }

    /// The critics' input rows `concat(obs, act)` from plain row-major
    /// values, `batch` rows of each.
    fn rows(&self, obs: &[f32], act: &[f32], batch: usize) -> Result<Vec<f32>> {
        let d = self.q1.in_dim();
        if batch == 0 || obs.len() + act.len() != batch * d || !obs.len().is_multiple_of(batch) {
            return Err(NnError::shape(
                "TwinQ obs + act lengths",
                format!("{batch} rows of {d} values, split evenly"),
                format!("{} + {}", obs.len(), act.len()),
            ));
        }
        let (od, ad) = (obs.len() / batch, act.len() / batch);
        let mut x = Vec::with_capacity(batch * d);
        for i in 0..batch {
            x.extend_from_slice(&obs[i * od..(i + 1) * od]);
            x.extend_from_slice(&act[i * ad..(i + 1) * ad]);
        }
        Ok(x)
    }
}

/// One critic's `mean((Q(x) - y)^2)` and `Q(x)` on plain rows `x` `(n, d)`,
/// its parameter gradients summed into `params` (one entry per layer).
fn critic_regression(
    dev: &Cpu,
    q: &Mlp,
    x: &[f32],
    n: usize,
    y: &[f32],
    params: &mut [ParamGrads],
) -> Result<(f32, Vec<f32>)> {
    let acts = q.forward_kept(x.to_vec(), n)?;
    let values = acts[acts.len() - 1].clone();
    // dL/dQ from dfdx's own loss and its backward pass (n values).
    let leaf: T1 = dev.tensor_from_vec(values.clone(), (n,));
    let loss = super::mse_to_target(leaf.leaky_trace(), y)?;
    let value = loss.array();
    let g = loss.backward().get(&leaf).as_vec();
    q.backward_kept(&acts, g, params, None);
    Ok((value, values))
}

impl HasParams for TwinQ {
    fn params(&self) -> Vec<ParamRef<'_>> {
        let mut p = self.q1.params();
        p.extend(self.q2.params());
        p
    }
    fn params_mut(&mut self) -> Vec<ParamMut<'_>> {
        let mut p = self.q1.params_mut();
        p.extend(self.q2.params_mut());
        p
    }
}
