//! Discrete concept belief, paper eq. 3:
//! `b_t(a|k) = sum_{s in C_k} N_t(s,a) / sum_a' sum_{s in C_k} N_t(s,a')`.
//!
//! Only the per-concept totals `N(k, a)` matter, so that is what is stored. A
//! concept with no counts has the uniform belief. Two options, both off by
//! default as in the paper:
//!
//! - `pseudo_count` alpha >= 0: a symmetric Dirichlet prior,
//!   `b(a|k) = (N(k,a) + alpha) / (N(k) + A alpha)`.
//! - `forgetting` lambda in (0, 1]: before a count is added to concept k, the
//!   counts of concept k are multiplied by lambda, so a row is an exponential
//!   average of the actions taken in that concept over roughly `1/(1-lambda)`
//!   visits. Other concepts' counts are untouched (forgetting is per visit,
//!   not per wall-clock step). lambda = 1 is no forgetting.

use super::{check_index, check_len, check_size, remap_rows, BeliefError};
use serde::{Deserialize, Serialize};

/// Options of a [`DiscreteBelief`], validated by [`DiscreteBeliefParams::build`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[must_use]
pub struct DiscreteBeliefParams {
    /// Number of concepts K (>= 1).
    pub n_concepts: usize,
    /// Number of actions A (>= 1).
    pub n_actions: usize,
    /// Dirichlet pseudo-count alpha (>= 0; default 0, as eq. 3).
    pub pseudo_count: f64,
    /// Per-visit forgetting factor lambda in (0, 1] (default 1: none).
    pub forgetting: f64,
}

impl DiscreteBeliefParams {
    /// Paper defaults: no pseudo-count, no forgetting.
    pub fn new(n_concepts: usize, n_actions: usize) -> Self {
        Self {
            n_concepts,
            n_actions,
            pseudo_count: 0.0,
            forgetting: 1.0,
        }
    }

    /// Sets the Dirichlet pseudo-count.
    pub fn pseudo_count(mut self, alpha: f64) -> Self {
        self.pseudo_count = alpha;
        self
    }

    /// Sets the forgetting factor.
    pub fn forgetting(mut self, lambda: f64) -> Self {
        self.forgetting = lambda;
        self
    }

    /// Validates every field and builds an empty belief.
    pub fn build(self) -> Result<DiscreteBelief, BeliefError> {
        check_size("n_concepts", self.n_concepts)?;
        check_size("n_actions", self.n_actions)?;
        if !(self.pseudo_count.is_finite() && self.pseudo_count >= 0.0) {
            return Err(BeliefError::OutOfRange {
                name: "pseudo_count",
                value: self.pseudo_count,
                range: "[0, inf)",
            });
        }
        if !(self.forgetting > 0.0 && self.forgetting <= 1.0) {
            return Err(BeliefError::OutOfRange {
                name: "forgetting",
                value: self.forgetting,
                range: "(0, 1]",
            });
        }
        Ok(DiscreteBelief {
            params: self,
            counts: vec![0.0; self.n_concepts * self.n_actions],
            totals: vec![0.0; self.n_concepts],
        })
    }
}

/// Action counts per concept and the belief they define.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DiscreteBelief {
    params: DiscreteBeliefParams,
    /// `N(k, a)`, row-major `[K, A]`.
    counts: Vec<f64>,
    /// `N(k) = sum_a N(k, a)`.
    totals: Vec<f64>,
}

impl DiscreteBelief {
    /// An empty belief with the paper's options (see [`DiscreteBeliefParams`]).
    pub fn new(n_concepts: usize, n_actions: usize) -> Result<Self, BeliefError> {
        DiscreteBeliefParams::new(n_concepts, n_actions).build()
    }

    /// Number of concepts K.
    pub fn n_concepts(&self) -> usize {
        self.params.n_concepts
    }

    /// Number of actions A.
    pub fn n_actions(&self) -> usize {
        self.params.n_actions
    }

    /// The options this belief was built with.
    pub fn params(&self) -> &DiscreteBeliefParams {
        &self.params
    }

    /// Records that `action` was taken in a state of concept `concept`.
    pub fn update(&mut self, concept: usize, action: usize) -> Result<(), BeliefError> {
        check_index("concept", concept, self.n_concepts())?;
        check_index("action", action, self.n_actions())?;
        let a = self.n_actions();
        let row = &mut self.counts[concept * a..(concept + 1) * a];
        let lambda = self.params.forgetting;
        if lambda < 1.0 {
            row.iter_mut().for_each(|c| *c *= lambda);
            self.totals[concept] *= lambda;
        }
        row[action] += 1.0;
        self.totals[concept] += 1.0;
        Ok(())
    }

    /// [`update`](Self::update) for a batch of (concept, action) pairs.
    pub fn update_batch(
        &mut self,
        concepts: &[usize],
        actions: &[usize],
    ) -> Result<(), BeliefError> {
        check_len("actions", actions.len(), concepts.len())?;
        for (&k, &a) in concepts.iter().zip(actions) {
            self.update(k, a)?;
        }
        Ok(())
    }

    /// `N(k, a)` of concept `concept`.
    pub fn counts(&self, concept: usize) -> &[f64] {
        let a = self.n_actions();
        &self.counts[concept * a..(concept + 1) * a]
    }

    /// `b(a | k)`. Panics if an index is out of range (internal use; see
    /// [`belief_into`](Self::belief_into) for the checked form).
    pub fn prob(&self, concept: usize, action: usize) -> f64 {
        let a = self.n_actions() as f64;
        let alpha = self.params.pseudo_count;
        let total = self.totals[concept] + a * alpha;
        if total > 0.0 {
            (self.counts[concept * self.n_actions() + action] + alpha) / total
        } else {
            1.0 / a
        }
    }

    /// Writes `b(.|k)` into `out` (length A).
    pub fn belief_into<F: num_traits::Float>(
        &self,
        concept: usize,
        out: &mut [F],
    ) -> Result<(), BeliefError> {
        check_index("concept", concept, self.n_concepts())?;
        check_len("out", out.len(), self.n_actions())?;
        for (a, o) in out.iter_mut().enumerate() {
            *o = F::from(self.prob(concept, a)).unwrap_or_else(F::zero);
        }
        Ok(())
    }

    /// `b(.|k)` as a new vector.
    pub fn belief(&self, concept: usize) -> Result<Vec<f64>, BeliefError> {
        let mut out = vec![0.0; self.n_actions()];
        self.belief_into(concept, &mut out)?;
        Ok(out)
    }

    /// The belief carried to a refitted concept map: new concept `j` takes the
    /// counts of old concept `new_to_old[j]`.
    pub fn remap(&self, new_to_old: &[usize]) -> Result<Self, BeliefError> {
        check_size("new_to_old length", new_to_old.len())?;
        let counts = remap_rows(&self.counts, self.n_actions(), new_to_old)?;
        let totals = remap_rows(&self.totals, 1, new_to_old)?;
        Ok(Self {
            params: DiscreteBeliefParams {
                n_concepts: new_to_old.len(),
                ..self.params
            },
            counts,
            totals,
        })
    }
}

impl crate::checkpoint::Persist for DiscreteBelief {
    fn persist(
        &mut self,
        ar: &mut crate::checkpoint::Archive,
    ) -> Result<(), crate::checkpoint::CheckpointError> {
        ar.slice("counts", &mut self.counts)?;
        ar.slice("totals", &mut self.totals)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_define_frequencies_and_empty_is_uniform() {
        let mut b = DiscreteBelief::new(2, 3).unwrap();
        assert_eq!(b.belief(1).unwrap(), vec![1.0 / 3.0; 3]);
        b.update(0, 2).unwrap();
        b.update(0, 2).unwrap();
        b.update(0, 0).unwrap();
        let p = b.belief(0).unwrap();
        assert!(
            (p[0] - 1.0 / 3.0).abs() < 1e-12 && p[1] == 0.0 && (p[2] - 2.0 / 3.0).abs() < 1e-12
        );
    }

    #[test]
    fn pseudo_count_and_forgetting() {
        let mut b = DiscreteBeliefParams::new(1, 2)
            .pseudo_count(1.0)
            .build()
            .unwrap();
        b.update(0, 0).unwrap();
        assert_eq!(b.belief(0).unwrap(), vec![2.0 / 3.0, 1.0 / 3.0]);
        let mut f = DiscreteBeliefParams::new(1, 2)
            .forgetting(0.5)
            .build()
            .unwrap();
        for _ in 0..50 {
            f.update(0, 0).unwrap();
        }
        f.update(0, 1).unwrap();
        // After a long run of action 0, one action 1 weighs 1 / (1 + 0.5 + 0.25 + ...) ~ 1/2.
        assert!((f.prob(0, 1) - 0.5).abs() < 1e-6);
    }

    #[test]
    fn bad_inputs_name_the_field() {
        assert!(DiscreteBelief::new(0, 2)
            .unwrap_err()
            .to_string()
            .contains("n_concepts"));
        assert!(DiscreteBelief::new(2, 0)
            .unwrap_err()
            .to_string()
            .contains("n_actions"));
        let e = DiscreteBeliefParams::new(2, 2)
            .pseudo_count(-1.0)
            .build()
            .unwrap_err();
        assert!(e.to_string().contains("pseudo_count"));
        let e = DiscreteBeliefParams::new(2, 2)
            .forgetting(0.0)
            .build()
            .unwrap_err();
        assert!(e.to_string().contains("forgetting"));
        let mut b = DiscreteBelief::new(2, 2).unwrap();
        assert!(b.update(2, 0).unwrap_err().to_string().contains("concept"));
        assert!(b.update(0, 5).unwrap_err().to_string().contains("action"));
    }

    #[test]
    fn remap_carries_rows() {
        let mut b = DiscreteBelief::new(2, 2).unwrap();
        b.update(1, 1).unwrap();
        let r = b.remap(&[1, 1, 0]).unwrap();
        assert_eq!(r.n_concepts(), 3);
        assert_eq!(r.belief(0).unwrap(), vec![0.0, 1.0]);
        assert_eq!(r.belief(2).unwrap(), vec![0.5, 0.5]);
        assert!(b.remap(&[3]).is_err());
    }

    #[test]
    fn counts_and_params_are_what_was_recorded() {
        let p = DiscreteBeliefParams::new(2, 3)
            .pseudo_count(0.5)
            .forgetting(0.9);
        let mut b = p.build().unwrap();
        assert_eq!(*b.params(), p);
        assert_eq!((b.n_concepts(), b.n_actions()), (2, 3));
        b.update(1, 2).unwrap();
        b.update(1, 0).unwrap();
        assert_eq!(b.counts(0), &[0.0, 0.0, 0.0]);
        assert_eq!(b.counts(1), &[1.0, 0.0, 0.9]);
        // (N + alpha) / (N_total + A alpha) with N_total = 1.9.
        assert!((b.prob(1, 2) - 1.4 / 3.4).abs() < 1e-12);
        assert!((b.prob(0, 1) - 1.0 / 3.0).abs() < 1e-12);
    }
}
