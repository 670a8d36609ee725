//! Parameter lists of networks, gradient norms and clipping, and
//! target-network updates (hard copy and Polyak averaging).

use super::{Grads, NnError, Result, T1, T2};
use dfdx::prelude::*;

/// A borrowed parameter tensor (weights are matrices, biases vectors).
#[derive(Debug, Clone, Copy)]
pub enum ParamRef<'a> {
    /// A 2-D parameter.
    Matrix(&'a T2),
    /// A 1-D parameter.
    Vector(&'a T1),
}

/// A mutably borrowed parameter tensor.
#[derive(Debug)]
pub enum ParamMut<'a> {
    /// A 2-D parameter.
    Matrix(&'a mut T2),
    /// A 1-D parameter.
    Vector(&'a mut T1),
}

impl ParamRef<'_> {
    /// Number of scalars.
    pub fn len(&self) -> usize {
        match self {
            ParamRef::Matrix(t) => t.shape().num_elements(),
            ParamRef::Vector(t) => t.shape().num_elements(),
        }
    }

    /// True for an empty tensor (never the case for built layers).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Shape as a list of dimensions.
    pub fn dims(&self) -> Vec<usize> {
        match self {
            ParamRef::Matrix(t) => vec![t.shape().0, t.shape().1],
            ParamRef::Vector(t) => vec![t.shape().0],
        }
    }

    /// Copies the values into `dst` (must have `len()` elements).
    pub fn copy_into(&self, dst: &mut [f32]) {
        match self {
            ParamRef::Matrix(t) => t.copy_into(dst),
            ParamRef::Vector(t) => t.copy_into(dst),
        }
    }

    /// The values as a new vector (one memcpy: dfdx's `as_vec` walks the
    /// strides element by element, and target updates call this for every
    /// parameter at every update).
    pub fn to_vec(&self) -> Vec<f32> {
        let mut v = vec![0.0f32; self.len()];
        self.copy_into(&mut v);
        v
    }

    /// Gradient of this parameter in `grads` (zeros are allocated if the
    /// parameter took no part in the graph).
    pub fn grad<'g>(&self, grads: &'g mut Grads) -> Result<&'g mut [f32]> {
        self.grad_vec(grads).map(|v| v.as_mut_slice())
    }
}

impl ParamRef<'_> {
    /// Takes this parameter's gradient out of `grads` (zeros when it took
    /// no part in the graph), to be put back by [`ParamRef::put_grad`]: a
    /// move, so that several gradients can be worked on at once.
    pub fn take_grad(&self, grads: &mut Grads) -> Result<Vec<f32>> {
        Ok(std::mem::take(self.grad_vec(grads)?))
    }

    /// Puts back a gradient taken by [`ParamRef::take_grad`].
    pub fn put_grad(&self, grads: &mut Grads, g: Vec<f32>) -> Result<()> {
        *self.grad_vec(grads)? = g;
        Ok(())
    }

    fn grad_vec<'g>(&self, grads: &'g mut Grads) -> Result<&'g mut Vec<f32>> {
        let g = match self {
            ParamRef::Matrix(t) => grads.get_or_alloc_mut(*t),
            ParamRef::Vector(t) => grads.get_or_alloc_mut(*t),
        };
        Ok(&mut **g?)
    }
}

impl ParamMut<'_> {
    /// Read-only view.
    pub fn as_ref(&self) -> ParamRef<'_> {
        match self {
            ParamMut::Matrix(t) => ParamRef::Matrix(t),
            ParamMut::Vector(t) => ParamRef::Vector(t),
        }
    }

    /// Replaces the tensor by a fresh copy with a new dfdx tensor id (so that
    /// its gradients are never confused with those of the tensor it was
    /// cloned from).
    pub fn reallocate(&mut self) {
        match self {
            ParamMut::Matrix(t) => {
                let shape = *t.shape();
                let fresh = t.device().tensor_from_vec(t.as_vec(), shape);
                **t = fresh;
            }
            ParamMut::Vector(t) => {
                let shape = *t.shape();
                let fresh = t.device().tensor_from_vec(t.as_vec(), shape);
                **t = fresh;
            }
        }
    }

    /// Overwrites the values from `src` (must have `len()` elements).
    pub fn copy_from(&mut self, src: &[f32]) {
        match self {
            ParamMut::Matrix(t) => t.copy_from(src),
            ParamMut::Vector(t) => t.copy_from(src),
        }
    }
}

/// Anything made of parameter tensors, listed in a fixed order.
pub trait HasParams {
    /// All parameters, in a fixed order.
    fn params(&self) -> Vec<ParamRef<'_>>;
    /// All parameters, mutably, in the same order as [`HasParams::params`].
    fn params_mut(&mut self) -> Vec<ParamMut<'_>>;
}

/// Total number of scalars in `net`.
pub fn num_params<N: HasParams + ?Sized>(net: &N) -> usize {
    net.params().iter().map(|p| p.len()).sum()
}

/// Global L2 norm of the gradients of all of `net`'s parameters.
pub fn grad_norm<N: HasParams + ?Sized>(net: &N, grads: &mut Grads) -> Result<f32> {
    let mut sq = 0.0f64;
    for p in net.params() {
        sq += p
            .grad(grads)?
            .iter()
            .map(|&g| f64::from(g) * f64::from(g))
            .sum::<f64>();
    }
    Ok(sq.sqrt() as f32)
}

/// Scales all of `net`'s gradients so that their global L2 norm is at most
/// `max_norm` (PyTorch's `clip_grad_norm_`, coefficient
/// `max_norm / (norm + 1e-6)`); returns the norm before clipping.
pub fn clip_grad_norm<N: HasParams + ?Sized>(
    net: &N,
    grads: &mut Grads,
    max_norm: f32,
) -> Result<f32> {
    if !(max_norm.is_finite() && max_norm > 0.0) {
        return Err(NnError::param("max_norm", max_norm, "finite and > 0"));
    }
    let norm = grad_norm(net, grads)?;
    let coef = max_norm / (norm + 1e-6);
    if coef < 1.0 {
        for p in net.params() {
            for g in p.grad(grads)?.iter_mut() {
                *g *= coef;
            }
        }
    }
    Ok(norm)
}

fn check_layout(target: &[ParamRef<'_>], source: &[ParamRef<'_>]) -> Result<()> {
    if target.len() != source.len() {
        return Err(NnError::Layout(format!(
            "target has {} parameter tensors, source {}",
            target.len(),
            source.len()
        )));
    }
    for (i, (t, s)) in target.iter().zip(source).enumerate() {
        if t.dims() != s.dims() {
            return Err(NnError::Layout(format!(
                "parameter {i}: target shape {:?}, source shape {:?}",
                t.dims(),
                s.dims()
            )));
        }
    }
    Ok(())
}

/// A copy of `net` for use as a target network. Unlike `net.clone()` (which
/// shares dfdx tensor ids with the original), every parameter gets a new id,
/// so online and target networks can appear in the same taped graph.
#[must_use]
pub fn target_copy<N: HasParams + Clone>(net: &N) -> N {
    let mut t = net.clone();
    for mut p in t.params_mut() {
        p.reallocate();
    }
    t
}

/// `target <- source` (values only; the target keeps its own tensor ids).
pub fn hard_update<N: HasParams + ?Sized>(target: &mut N, source: &N) -> Result<()> {
    let src = source.params();
    check_layout(&target.params(), &src)?;
    for (mut t, s) in target.params_mut().into_iter().zip(src) {
        t.copy_from(&s.to_vec());
    }
    Ok(())
}

/// Parameters per update from which [`polyak_update`] blends its tensors on
/// rayon's threads (the twin critics of SAC and TD3: 2.4e5; not DQN's or
/// PPO's 64-wide networks).
const PAR_PARAMS: usize = 1 << 16;

/// Polyak averaging `target <- tau * source + (1 - tau) * target`, with
/// `tau` in `(0, 1]` (`tau = 1` is a hard copy). Element-wise: the same
/// values whichever thread blends a tensor.
pub fn polyak_update<N: HasParams + ?Sized>(target: &mut N, source: &N, tau: f32) -> Result<()> {
    if !(tau > 0.0 && tau <= 1.0) {
        return Err(NnError::param("tau", tau, "(0, 1]"));
    }
    let src = source.params();
    check_layout(&target.params(), &src)?;
    let total: usize = src.iter().map(|p| p.len()).sum();
    let blend = |(mut t, s): (ParamMut<'_>, ParamRef<'_>)| {
        let sv = s.to_vec();
        let mut b = t.as_ref().to_vec();
        for (b, &x) in b.iter_mut().zip(&sv) {
            *b = tau * x + (1.0 - tau) * *b;
        }
        t.copy_from(&b);
    };
    let pairs: Vec<_> = target.params_mut().into_iter().zip(src).collect();
    if total >= PAR_PARAMS && rayon::current_num_threads() > 1 {
        use rayon::prelude::*;
        pairs.into_par_iter().for_each(blend);
    } else {
        pairs.into_iter().for_each(blend);
    }
    Ok(())
}

/// A bare vector is a parameter list of one tensor (for example a
/// state-independent log-std).
impl HasParams for T1 {
    fn params(&self) -> Vec<ParamRef<'_>> {
        vec![ParamRef::Vector(self)]
    }
    fn params_mut(&mut self) -> Vec<ParamMut<'_>> {
        vec![ParamMut::Vector(self)]
    }
}
