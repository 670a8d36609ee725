//! Concept formation: a map from states to one of K concepts (paper
//! Definition "Concept Formation in State Space", section 4.1).
//!
//! [`ConceptMap`] is the interface agents use; [`KMeansConcepts`] is the
//! paper's choice, K-means (linfa-clustering) on standardised features
//! (docs/method.md §3.1), assigning each state to its nearest centroid in L2.

mod distances;
mod kmeans;
mod lane_l2;

pub use kmeans::{FitPrecision, KMeansConceptParams, KMeansConcepts};
pub use lane_l2::LaneL2;

/// Errors of concept formation; each names the parameter or input at fault.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ConceptError {
    /// K = 0.
    #[error("n_concepts = 0: at least one concept is required")]
    ZeroConcepts,
    /// A zero state dimension.
    #[error("dim = 0: states must have at least one feature")]
    ZeroDim,
    /// More concepts than fitting samples (or than distinct samples).
    #[error("n_concepts = {k} exceeds the {n} {what} states in the fitting sample")]
    TooFewSamples {
        k: usize,
        n: usize,
        what: &'static str,
    },
    /// A flat state buffer whose length is not a multiple of the state dimension,
    /// or a state of the wrong length.
    #[error("dimension mismatch: {what} has length {got}, expected {expected}")]
    DimMismatch {
        what: &'static str,
        got: usize,
        expected: usize,
    },
    /// A state with NaN or infinite entries.
    #[error("state {index} contains a non-finite value")]
    NonFinite { index: usize },
    /// A parameter outside its range.
    #[error("{name} = {value} is outside the allowed range {range}")]
    OutOfRange {
        name: &'static str,
        value: f64,
        range: &'static str,
    },
    /// The clustering backend failed.
    #[error("k-means failed: {0}")]
    Fit(String),
}

/// How concepts of a refitted map relate to the old ones, by nearest centroid.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ConceptRemap {
    /// For each new concept, the old concept whose centroid is nearest: beliefs
    /// are carried by `new_belief[j] = old_belief[new_to_old[j]]`.
    pub new_to_old: Vec<usize>,
    /// For each old concept, the new concept whose centroid is nearest.
    pub old_to_new: Vec<usize>,
}

/// A partition of the state space into `n_concepts()` concepts.
pub trait ConceptMap: Send + Sync {
    /// Number of concepts K.
    fn n_concepts(&self) -> usize;

    /// State dimension.
    fn dim(&self) -> usize;

    /// The concept of one state.
    fn assign(&self, state: &[f32]) -> Result<usize, ConceptError>;

    /// The concepts of a row-major batch `[n, dim]` of states, written to `out` (length n).
    fn assign_batch(&self, states: &[f32], out: &mut [usize]) -> Result<(), ConceptError> {
        let d = self.dim();
        if states.len() != out.len() * d {
            return Err(ConceptError::DimMismatch {
                what: "states",
                got: states.len(),
                expected: out.len() * d,
            });
        }
        for (o, s) in out.iter_mut().zip(states.chunks_exact(d)) {
            *o = self.assign(s)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A map without its own `assign_batch`: concept = sign of the first feature.
    struct Sign;
    impl ConceptMap for Sign {
        fn n_concepts(&self) -> usize {
            2
        }
        fn dim(&self) -> usize {
            2
        }
        fn assign(&self, state: &[f32]) -> Result<usize, ConceptError> {
            Ok(usize::from(state[0] >= 0.0))
        }
    }

    #[test]
    fn default_assign_batch_assigns_each_row_and_checks_the_length() {
        let mut out = [9; 3];
        Sign.assign_batch(&[-1.0, 5.0, 2.0, -3.0, 0.0, 0.0], &mut out)
            .unwrap();
        assert_eq!(out, [0, 1, 1]);
        let e = Sign.assign_batch(&[1.0; 5], &mut out).unwrap_err();
        assert_eq!(
            e,
            ConceptError::DimMismatch {
                what: "states",
                got: 5,
                expected: 6
            }
        );
    }
}
