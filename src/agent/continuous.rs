//! Pieces the continuous-action agents share: mapping between the networks'
//! `[-1, 1]` actions and the environment's bounds (XuanCe does not rescale;
//! we do, see docs/method.md §3.10), Gaussian noise from the agent's RNG, and the
//! uniform warm-up actions before `learning_starts`.

use super::AgentError;
use crate::env::Space;
use rand::Rng;
use rand_distr::StandardNormal;

/// Affine map between `[-1, 1]^d` and the env's box `[low, high]`.
#[derive(Debug, Clone, PartialEq)]
pub struct ActionScale {
    low: Vec<f32>,
    high: Vec<f32>,
}

impl ActionScale {
    /// From a `Box` action space with finite bounds.
    pub fn from_space(space: &Space) -> Result<Self, AgentError> {
        match space {
            Space::Box { low, high } if low.iter().chain(high).all(|x| x.is_finite()) => Ok(Self {
                low: low.clone(),
                high: high.clone(),
            }),
            other => Err(AgentError::UnsupportedActionSpace {
                agent: "a continuous agent",
                needed: "a bounded Box",
                got: other.to_string(),
            }),
        }
    }

    /// Action dimension.
    pub fn dim(&self) -> usize {
        self.low.len()
    }

    /// `[-1, 1]` to env units, in place (rows of `dim`), values outside
    /// `[-1, 1]` clipped first.
    pub fn to_env(&self, a: &mut [f32]) {
        self.to_env_with(a, true);
    }

    /// [`ActionScale::to_env`], or with `clip = false` the same affine map
    /// on values as they are (an unclipped Gaussian sample lands outside
    /// the bounds).
    pub fn to_env_with(&self, a: &mut [f32], clip: bool) {
        let d = self.dim();
        for (j, x) in a.iter_mut().enumerate() {
            let (lo, hi) = (self.low[j % d], self.high[j % d]);
            let v = if clip { x.clamp(-1.0, 1.0) } else { *x };
            *x = lo + (v + 1.0) * 0.5 * (hi - lo);
        }
    }

    /// Env units to `[-1, 1]`, in place.
    pub fn from_env(&self, a: &mut [f32]) {
        let d = self.dim();
        for (j, x) in a.iter_mut().enumerate() {
            let (lo, hi) = (self.low[j % d], self.high[j % d]);
            *x = (2.0 * (*x - lo) / (hi - lo) - 1.0).clamp(-1.0, 1.0);
        }
    }
}

/// `n` standard-normal draws.
pub fn normal<R: Rng>(rng: &mut R, n: usize) -> Vec<f32> {
    (0..n)
        .map(|_| rng.sample::<f32, _>(StandardNormal))
        .collect()
}

/// `n` uniform draws in `[-1, 1]`.
pub fn uniform<R: Rng>(rng: &mut R, n: usize) -> Vec<f32> {
    (0..n).map(|_| rng.gen_range(-1.0f32..=1.0)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scaling_round_trips() {
        let s = ActionScale::from_space(&Space::Box {
            low: vec![-2.0, 0.0],
            high: vec![2.0, 1.0],
        })
        .unwrap();
        let mut a = vec![-1.0, 1.0, 0.0, 0.0];
        s.to_env(&mut a);
        assert_eq!(a, vec![-2.0, 1.0, 0.0, 0.5]);
        s.from_env(&mut a);
        assert_eq!(a, vec![-1.0, 1.0, 0.0, 0.0]);
        // Unclipped, the same map carries values past the bounds; clipped,
        // they stop at them.
        let mut b = vec![2.0, -3.0];
        s.to_env_with(&mut b, false);
        assert_eq!(b, vec![4.0, -1.0]);
        let mut c = vec![2.0, -3.0];
        s.to_env_with(&mut c, true);
        assert_eq!(c, vec![2.0, 0.0]);
        assert!(ActionScale::from_space(&Space::Discrete { n: 2 }).is_err());
    }
}
