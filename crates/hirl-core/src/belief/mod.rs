//! Per-concept beliefs: the experience prior `b_t(.|k)` of each concept `k`.
//!
//! - [`DiscreteBelief`]: action frequencies per concept (paper eq. 3), used by
//!   HI-DQN and HI-PPO.
//! - [`GaussianBelief`]: a Gaussian per concept and action dimension, updated
//!   by the product of Gaussians of paper eq. 11, used by HI-SAC.
//! - [`DirectionalBelief`]: a unit direction per concept, the normalised EMA of
//!   action-gradients (appendix, HI-TD3), used by HI-TD3.
//!
//! All work on plain slices and know nothing of networks or environments.

mod directional;
mod discrete;
mod gaussian;

pub use directional::DirectionalBelief;
pub use discrete::{DiscreteBelief, DiscreteBeliefParams};
pub use gaussian::{GaussianBelief, VarianceFix};

/// Errors of the belief layer; each names the parameter and its allowed range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BeliefError {
    /// A size parameter (number of concepts, actions or dimensions) of zero.
    #[error("{name} = {value} must be >= 1")]
    ZeroSize { name: &'static str, value: usize },
    /// A concept or action index outside its range.
    #[error("{name} = {value} is out of range 0..{bound}")]
    IndexOutOfRange {
        name: &'static str,
        value: usize,
        bound: usize,
    },
    /// A real parameter outside its allowed range.
    #[error("{name} = {value} is outside the allowed range {range}")]
    OutOfRange {
        name: &'static str,
        value: f64,
        range: &'static str,
    },
    /// A slice of the wrong length.
    #[error("length mismatch: {what} has length {got}, expected {expected}")]
    LengthMismatch {
        what: &'static str,
        got: usize,
        expected: usize,
    },
}

pub(crate) fn check_size(name: &'static str, value: usize) -> Result<(), BeliefError> {
    if value == 0 {
        Err(BeliefError::ZeroSize { name, value })
    } else {
        Ok(())
    }
}

pub(crate) fn check_index(
    name: &'static str,
    value: usize,
    bound: usize,
) -> Result<(), BeliefError> {
    if value < bound {
        Ok(())
    } else {
        Err(BeliefError::IndexOutOfRange { name, value, bound })
    }
}

pub(crate) fn check_len(
    what: &'static str,
    got: usize,
    expected: usize,
) -> Result<(), BeliefError> {
    if got == expected {
        Ok(())
    } else {
        Err(BeliefError::LengthMismatch {
            what,
            got,
            expected,
        })
    }
}

/// Carries per-concept rows to a refitted concept map: new row `j` is old row
/// `new_to_old[j]` (see `concept::ConceptRemap`).
pub(crate) fn remap_rows<T: Clone>(
    rows: &[T],
    width: usize,
    new_to_old: &[usize],
) -> Result<Vec<T>, BeliefError> {
    let k_old = rows.len() / width;
    let mut out = Vec::with_capacity(new_to_old.len() * width);
    for &old in new_to_old {
        check_index("new_to_old entry", old, k_old)?;
        out.extend_from_slice(&rows[old * width..(old + 1) * width]);
    }
    Ok(out)
}
