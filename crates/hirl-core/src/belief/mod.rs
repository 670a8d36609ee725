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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::checkpoint::Archive;

    #[test]
    fn beliefs_round_trip_through_a_checkpoint() {
        let mut d = DiscreteBelief::new(3, 2).unwrap();
        d.update_batch(&[0, 2, 2], &[1, 0, 1]).unwrap();
        let mut g = GaussianBelief::new(2, 2, VarianceFix::None).unwrap();
        g.update(1, &[0.5, -1.0], &[0.3, 2.0]).unwrap();
        let mut r = DirectionalBelief::new(2, 3, 0.1).unwrap();
        r.update(1, &[1.0, 2.0, -2.0]).unwrap();

        let mut d2 = DiscreteBelief::new(3, 2).unwrap();
        Archive::load(&mut d2, &Archive::save(&mut d.clone()).unwrap()).unwrap();
        assert_eq!(d2, d);
        let mut g2 = GaussianBelief::new(2, 2, VarianceFix::None).unwrap();
        Archive::load(&mut g2, &Archive::save(&mut g.clone()).unwrap()).unwrap();
        assert_eq!((g2.mean(1), g2.var(1)), (g.mean(1), g.var(1)));
        let mut r2 = DirectionalBelief::new(2, 3, 0.1).unwrap();
        Archive::load(&mut r2, &Archive::save(&mut r.clone()).unwrap()).unwrap();
        assert_eq!(r2, r);
    }

    #[test]
    fn wrong_lengths_and_indices_are_named_errors() {
        let mut g = GaussianBelief::new(2, 2, VarianceFix::None).unwrap();
        let e = g.update(0, &[0.0], &[1.0, 1.0]).unwrap_err();
        assert!(matches!(
            e,
            BeliefError::LengthMismatch {
                what: "mu_c",
                got: 1,
                expected: 2
            }
        ));
        let e = g.update(0, &[0.0, 0.0], &[1.0]).unwrap_err();
        assert!(matches!(
            e,
            BeliefError::LengthMismatch { what: "var_c", .. }
        ));
        let e = g.update(2, &[0.0, 0.0], &[1.0, 1.0]).unwrap_err();
        assert!(matches!(
            e,
            BeliefError::IndexOutOfRange {
                name: "concept",
                value: 2,
                bound: 2
            }
        ));
        let e = g.update_from_batch(&[0], &[0.0], &[1.0, 1.0]).unwrap_err();
        assert!(matches!(e, BeliefError::LengthMismatch { what: "mu", .. }));
        let e = g.update_from_batch(&[0], &[0.0, 0.0], &[1.0]).unwrap_err();
        assert!(matches!(e, BeliefError::LengthMismatch { what: "var", .. }));
        let e = g
            .update_from_batch(&[2], &[0.0, 0.0], &[1.0, 1.0])
            .unwrap_err();
        assert!(matches!(e, BeliefError::IndexOutOfRange { value: 2, .. }));
        // A bad actor variance in the batch is an error, not a silent update.
        assert!(g.update_from_batch(&[1], &[0.0, 0.0], &[1.0, 0.0]).is_err());

        let mut r = DirectionalBelief::new(2, 2, 0.5).unwrap();
        let e = r.update(0, &[1.0]).unwrap_err();
        assert!(matches!(
            e,
            BeliefError::LengthMismatch {
                what: "g",
                got: 1,
                expected: 2
            }
        ));
        let e = r.update(2, &[1.0, 0.0]).unwrap_err();
        assert!(matches!(
            e,
            BeliefError::IndexOutOfRange {
                value: 2,
                bound: 2,
                ..
            }
        ));

        let mut d = DiscreteBelief::new(2, 3).unwrap();
        let e = d.update_batch(&[0, 1], &[0]).unwrap_err();
        assert!(matches!(
            e,
            BeliefError::LengthMismatch {
                what: "actions",
                ..
            }
        ));
        assert!(d.update_batch(&[0], &[3]).is_err());
        let mut out = [0.0f32; 2];
        let e = d.belief_into(0, &mut out).unwrap_err();
        assert!(matches!(
            e,
            BeliefError::LengthMismatch {
                what: "out",
                got: 2,
                expected: 3
            }
        ));
        let e = d.belief_into(2, &mut [0.0f32; 3]).unwrap_err();
        assert!(matches!(e, BeliefError::IndexOutOfRange { value: 2, .. }));
        let e = remap_rows(&[1.0, 2.0, 3.0, 4.0], 2, &[0, 2]).unwrap_err();
        assert!(matches!(
            e,
            BeliefError::IndexOutOfRange {
                value: 2,
                bound: 2,
                ..
            }
        ));
        assert_eq!(
            remap_rows(&[1.0, 2.0, 3.0, 4.0, 5.0, 6.0], 2, &[2, 0]).unwrap(),
            vec![5.0, 6.0, 1.0, 2.0]
        );
    }
}
