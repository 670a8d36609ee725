//! Adam optimiser over a network's parameter list (PyTorch's formulation,
//! bias-corrected), with readable/writable state for checkpoints.

use super::{Grads, HasParams, NnError, ParamMut, Result};
use serde::{Deserialize, Serialize};

/// Adam hyperparameters.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct AdamConfig {
    /// Learning rate, `> 0`.
    pub lr: f32,
    /// First-moment decay, in `[0, 1)`.
    pub beta1: f32,
    /// Second-moment decay, in `[0, 1)`.
    pub beta2: f32,
    /// Denominator epsilon, `> 0` (XuanCe uses 1e-5, PyTorch 1e-8).
    pub eps: f32,
}

impl AdamConfig {
    /// `lr` with betas (0.9, 0.999) and XuanCe's eps 1e-5.
    pub fn new(lr: f32) -> Result<Self> {
        let c = Self {
            lr,
            beta1: 0.9,
            beta2: 0.999,
            eps: 1e-5,
        };
        c.validate()?;
        Ok(c)
    }

    /// Sets the betas.
    #[must_use]
    pub fn betas(mut self, beta1: f32, beta2: f32) -> Self {
        self.beta1 = beta1;
        self.beta2 = beta2;
        self
    }

    /// Sets eps.
    #[must_use]
    pub fn eps(mut self, eps: f32) -> Self {
        self.eps = eps;
        self
    }

    /// Checks every field.
    pub fn validate(&self) -> Result<()> {
        if !(self.lr.is_finite() && self.lr > 0.0) {
            return Err(NnError::param("lr", self.lr, "finite and > 0"));
        }
        if !(0.0..1.0).contains(&self.beta1) {
            return Err(NnError::param("beta1", self.beta1, "[0, 1)"));
        }
        if !(0.0..1.0).contains(&self.beta2) {
            return Err(NnError::param("beta2", self.beta2, "[0, 1)"));
        }
        if !(self.eps.is_finite() && self.eps > 0.0) {
            return Err(NnError::param("eps", self.eps, "finite and > 0"));
        }
        Ok(())
    }
}

/// Values per thread's share of a large tensor's update (tensors of at
/// least twice this many values, a CNN's weights, update on rayon's
/// threads; smaller ones on the caller's).
const PAR_CHUNK: usize = 1 << 16;

/// Values of a network from which its tensors update on rayon's threads
/// (the twin critics and actors of SAC and TD3: 1.2e5 to 2.4e5 values; not
/// the 64-wide networks of DQN and PPO).
const PAR_PARAMS: usize = 1 << 16;

/// Subnormal moments (left behind by parameters whose gradient stays exactly
/// zero, e.g. dead ReLU units) make `sqrt`/`div` an order of magnitude
/// slower on x86; flushing them to zero changes the update by less than
/// `1e-38` relative.
#[inline(always)]
fn flush_subnormal(x: f32) -> f32 {
    if x.abs() < f32::MIN_POSITIVE {
        0.0
    } else {
        x
    }
}

/// Optimiser state: step count and moment estimates, one vector per
/// parameter tensor in [`HasParams::params`] order.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AdamState {
    /// Number of steps taken.
    pub step: u64,
    /// First moments.
    pub m: Vec<Vec<f32>>,
    /// Second moments.
    pub v: Vec<Vec<f32>>,
}

/// Adam optimiser bound to one network's parameter layout.
#[derive(Debug, Clone)]
pub struct Adam {
    cfg: AdamConfig,
    state: AdamState,
    /// One buffer per tensor for its new values.
    scratch: Vec<Vec<f32>>,
}

impl Adam {
    /// Creates an optimiser for `net` with zeroed moments.
    pub fn new<N: HasParams + ?Sized>(cfg: AdamConfig, net: &N) -> Self {
        let sizes: Vec<usize> = net.params().iter().map(|p| p.len()).collect();
        Self {
            cfg,
            state: AdamState {
                step: 0,
                m: sizes.iter().map(|&n| vec![0.0; n]).collect(),
                v: sizes.iter().map(|&n| vec![0.0; n]).collect(),
            },
            scratch: Vec::new(),
        }
    }

    /// Hyperparameters.
    pub fn config(&self) -> &AdamConfig {
        &self.cfg
    }

    /// Changes the learning rate (for schedules).
    pub fn set_lr(&mut self, lr: f32) -> Result<()> {
        if !(lr.is_finite() && lr > 0.0) {
            return Err(NnError::param("lr", lr, "finite and > 0"));
        }
        self.cfg.lr = lr;
        Ok(())
    }

    /// Current state (for checkpoints).
    pub fn state(&self) -> &AdamState {
        &self.state
    }

    /// Replaces the state; its layout must match the current one.
    pub fn set_state(&mut self, state: AdamState) -> Result<()> {
        let same = state.m.len() == self.state.m.len()
            && state.v.len() == self.state.v.len()
            && state
                .m
                .iter()
                .zip(&self.state.m)
                .all(|(a, b)| a.len() == b.len())
            && state
                .v
                .iter()
                .zip(&self.state.v)
                .all(|(a, b)| a.len() == b.len());
        if !same {
            return Err(NnError::Layout(
                "Adam state does not match the network's parameter sizes".into(),
            ));
        }
        self.state = state;
        Ok(())
    }

    /// One Adam step on `net` using the gradients in `grads`.
    ///
    /// Element-wise, so the values do not depend on the threads: networks of
    /// at least `PAR_PARAMS` values update their tensors on rayon's threads
    /// (each tensor on one), and tensors of at least `2 * PAR_CHUNK` values
    /// in chunks on them.
    pub fn step<N: HasParams + ?Sized>(&mut self, net: &mut N, grads: &mut Grads) -> Result<()> {
        let mut params = net.params_mut();
        if params.len() != self.state.m.len() {
            return Err(NnError::Layout(format!(
                "optimiser built for {} tensors, network has {}",
                self.state.m.len(),
                params.len()
            )));
        }
        for (i, p) in params.iter().enumerate() {
            let (n, m) = (p.as_ref().len(), self.state.m[i].len());
            if m != n {
                return Err(NnError::Layout(format!(
                    "tensor {i}: optimiser size {m}, parameter size {n}"
                )));
            }
        }
        self.state.step += 1;
        let AdamConfig {
            lr,
            beta1,
            beta2,
            eps,
        } = self.cfg;
        let t = self.state.step as i32;
        let bc1 = 1.0 - beta1.powi(t);
        let bc2_sqrt = (1.0 - beta2.powi(t)).sqrt();
        let step_size = lr / bc1;
        let inv_bc2_sqrt = 1.0 / bc2_sqrt;
        let update = |x: &mut [f32], g: &[f32], m: &mut [f32], v: &mut [f32]| {
            let n = x.len();
            let (g, m, v) = (&g[..n], &mut m[..n], &mut v[..n]);
            // Index loop over equal-length slices so that LLVM vectorises it.
            for j in 0..n {
                let gj = g[j];
                let mj = flush_subnormal(beta1 * m[j] + (1.0 - beta1) * gj);
                let vj = flush_subnormal(beta2 * v[j] + (1.0 - beta2) * gj * gj);
                m[j] = mj;
                v[j] = vj;
                x[j] -= step_size * mj / (vj.sqrt() * inv_bc2_sqrt + eps);
            }
        };
        let parallel = rayon::current_num_threads() > 1;
        let tensor = |(p, g, m, v, x): (
            &mut ParamMut<'_>,
            &[f32],
            &mut Vec<f32>,
            &mut Vec<f32>,
            &mut Vec<f32>,
        )| {
            let n = m.len();
            x.resize(n, 0.0);
            p.as_ref().copy_into(x);
            if n >= 2 * PAR_CHUNK && parallel {
                use rayon::prelude::*;
                x.par_chunks_mut(PAR_CHUNK)
                    .zip(g[..n].par_chunks(PAR_CHUNK))
                    .zip(m.par_chunks_mut(PAR_CHUNK))
                    .zip(v.par_chunks_mut(PAR_CHUNK))
                    .for_each(|(((x, g), m), v)| update(x, g, m, v));
            } else {
                update(x, &g[..n], m, v);
            }
            p.copy_from(x);
        };
        let total: usize = self.state.m.iter().map(Vec::len).sum();
        let mut gs = Vec::with_capacity(params.len());
        for p in &params {
            gs.push(p.as_ref().take_grad(grads)?);
        }
        self.scratch.resize_with(params.len(), Vec::new);
        let jobs = params
            .iter_mut()
            .zip(&gs)
            .zip(self.state.m.iter_mut().zip(self.state.v.iter_mut()))
            .zip(self.scratch.iter_mut())
            .map(|(((p, g), (m, v)), x)| (p, g.as_slice(), m, v, x));
        if total >= PAR_PARAMS && parallel {
            use rayon::prelude::*;
            jobs.collect::<Vec<_>>().into_par_iter().for_each(tensor);
        } else {
            jobs.for_each(tensor);
        }
        for (p, g) in params.iter().zip(gs) {
            p.as_ref().put_grad(grads, g)?;
        }
        Ok(())
    }
}

impl crate::checkpoint::Persist for Adam {
    fn persist(&mut self, ar: &mut crate::checkpoint::Archive) -> crate::checkpoint::Result<()> {
        use crate::checkpoint::CheckpointError;
        let mut b = Vec::new();
        if !ar.is_loading() {
            self.write_state(&mut b)
                .map_err(|e| CheckpointError::invalid("adam", e))?;
        }
        ar.bytes("adam", &mut b)?;
        if ar.is_loading() {
            self.read_state(&mut b.as_slice())
                .map_err(|e| CheckpointError::invalid("adam", e))?;
        }
        Ok(())
    }
}
