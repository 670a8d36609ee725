//! Fusion of the agent's own action distribution with the concept belief
//! (paper eq. 2): `B(.|s) = (1 - beta_t) Z(.|s) + beta_t b(.|c(s))`.
//!
//! Everything here works on plain slices, so the HI-RL layer can be used with
//! an agent written elsewhere:
//!
//! - [`fuse`] / [`fuse_into`]: the convex mixture of eq. 2 for discrete actions.
//! - [`BetaSchedule`]: how `beta_t` moves with `t` (monotone, limit `beta_star`).
//! - [`smoothing`]: the task-driven distributions `q_t(.|s)` built from Q-values
//!   (softmax, top-k softmax, clipped max, clipped softmax; paper eq. 6 and the
//!   appendix table of smoothing strategies).
//! - [`gaussian`]: the fused Gaussian of HI-SAC (paper eq. 12-13).
//! - [`directional`]: the directional fusion and blended action of HI-TD3
//!   (appendix eqs. for HI-TD3).

mod beta;
pub mod directional;
pub mod gaussian;
pub mod smoothing;

pub use beta::BetaSchedule;
pub use smoothing::Smoothing;

use num_traits::Float;

/// Errors of the fusion layer. Each names the parameter and its allowed range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FusionError {
    /// A mixing weight outside `[0, 1]` (or not finite).
    #[error("{name} = {value} is outside the allowed range [0, 1]")]
    BetaOutOfRange { name: &'static str, value: f64 },
    /// Two slices that must have the same length do not.
    #[error("length mismatch: {what} has length {got}, expected {expected}")]
    LengthMismatch {
        what: &'static str,
        got: usize,
        expected: usize,
    },
    /// A temperature that is not strictly positive and finite.
    #[error("{name} = {value} must be finite and > 0")]
    NonPositive { name: &'static str, value: f64 },
    /// A count parameter outside its range, e.g. top-k with k = 0 or k > A.
    #[error("{name} = {value} is outside the allowed range {min}..={max}")]
    CountOutOfRange {
        name: &'static str,
        value: usize,
        min: usize,
        max: usize,
    },
    /// An input value that is NaN.
    #[error("{what} contains NaN at index {index}")]
    NaN { what: &'static str, index: usize },
    /// An empty action set.
    #[error("{what} is empty; at least one action is required")]
    Empty { what: &'static str },
}

/// Checks that `beta` is a finite number in `[0, 1]`.
pub fn check_beta(name: &'static str, beta: f64) -> Result<(), FusionError> {
    if beta.is_finite() && (0.0..=1.0).contains(&beta) {
        Ok(())
    } else {
        Err(FusionError::BetaOutOfRange { name, value: beta })
    }
}

pub(crate) fn check_len(
    what: &'static str,
    got: usize,
    expected: usize,
) -> Result<(), FusionError> {
    if got == expected {
        Ok(())
    } else {
        Err(FusionError::LengthMismatch {
            what,
            got,
            expected,
        })
    }
}

/// Writes `out[a] = (1 - beta) z[a] + beta b[a]` (paper eq. 2).
///
/// If `z` and `b` are probability vectors and `beta` is in `[0, 1]`, `out` is a
/// probability vector (checked by `proofs-tests/fusion_probability.rs`).
pub fn fuse_into<F: Float>(z: &[F], b: &[F], beta: F, out: &mut [F]) -> Result<(), FusionError> {
    check_beta("beta", beta.to_f64().unwrap_or(f64::NAN))?;
    check_len("b", b.len(), z.len())?;
    check_len("out", out.len(), z.len())?;
    let keep = F::one() - beta;
    for ((o, &zi), &bi) in out.iter_mut().zip(z).zip(b) {
        *o = keep * zi + beta * bi;
    }
    Ok(())
}

/// Allocating form of [`fuse_into`].
pub fn fuse<F: Float>(z: &[F], b: &[F], beta: F) -> Result<Vec<F>, FusionError> {
    let mut out = vec![F::zero(); z.len()];
    fuse_into(z, b, beta, &mut out)?;
    Ok(out)
}

/// Expectation `sum_a p[a] q[a]`, the smoothed backup of a row of Q-values.
pub fn expectation<F: Float>(p: &[F], q: &[F]) -> F {
    p.iter().zip(q).fold(F::zero(), |acc, (&pi, &qi)| {
        // 0 * (-inf) must not poison the sum: an action with zero mass contributes nothing.
        if pi == F::zero() {
            acc
        } else {
            acc + pi * qi
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fuse_is_the_convex_mixture() {
        let out = fuse(&[1.0f64, 0.0], &[0.0, 1.0], 0.25).unwrap();
        assert_eq!(out, vec![0.75, 0.25]);
    }

    #[test]
    fn fuse_rejects_bad_beta_and_lengths() {
        assert!(matches!(
            fuse(&[1.0f32], &[1.0], 1.5),
            Err(FusionError::BetaOutOfRange { name: "beta", .. })
        ));
        assert!(matches!(
            fuse(&[1.0f32], &[1.0], f32::NAN),
            Err(FusionError::BetaOutOfRange { .. })
        ));
        assert!(matches!(
            fuse(&[1.0f32, 0.0], &[1.0], 0.5),
            Err(FusionError::LengthMismatch { what: "b", .. })
        ));
    }

    #[test]
    fn expectation_ignores_zero_mass_on_minus_infinity() {
        assert_eq!(expectation(&[1.0f64, 0.0], &[2.0, f64::NEG_INFINITY]), 2.0);
    }
}
