//! Concept formation inside an agent (docs/method.md §3.1): collect the states of the
//! agent's own first `warmup` env steps, fit K-means on them once, then
//! assign. Shared by every HI agent; the beliefs live beside it.
//!
//! K-means is seeded from its own stream, so an HI agent draws exactly the
//! random numbers of its baseline.

use super::AgentError;
use crate::concept::{ConceptMap, FitPrecision, KMeansConceptParams, KMeansConcepts};
use crate::config::{check, check_count, ConfigError};

/// Checks the concept keys every HI agent has: `n_concepts >= 1` and a
/// `concept_warmup` of at least `n_concepts` states.
pub fn validate_concept_keys(n_concepts: usize, concept_warmup: u64) -> Result<(), ConfigError> {
    check_count("n_concepts", n_concepts)?;
    check(
        concept_warmup >= n_concepts as u64,
        "concept_warmup",
        concept_warmup,
        ">= n_concepts",
    )
}

/// K-means concepts fitted after a warm-up.
#[derive(Debug, Clone)]
pub struct WarmupConcepts {
    n_concepts: usize,
    warmup: u64,
    obs_dim: usize,
    seed: u64,
    standardise: bool,
    precision: FitPrecision,
    sample: Vec<f32>,
    map: Option<KMeansConcepts>,
}

impl WarmupConcepts {
    /// K concepts over `obs_dim`-dimensional states, fitted after `warmup` states.
    pub fn new(n_concepts: usize, warmup: u64, obs_dim: usize, seed: u64) -> Self {
        Self {
            n_concepts,
            warmup,
            obs_dim,
            seed,
            standardise: true,
            precision: FitPrecision::F64,
            sample: Vec::new(),
            map: None,
        }
    }

    /// K-means on standardised features (the default) or on the raw states.
    #[must_use]
    pub fn standardise(mut self, on: bool) -> Self {
        self.standardise = on;
        self
    }

    /// The arithmetic of the K-means fit (f64 by default).
    #[must_use]
    pub fn precision(mut self, precision: FitPrecision) -> Self {
        self.precision = precision;
        self
    }

    fn params(&self) -> KMeansConceptParams {
        KMeansConceptParams::new(self.n_concepts)
            .seed(self.seed)
            .standardise(self.standardise)
            .precision(self.precision)
    }

    /// Number of concepts K.
    pub fn n_concepts(&self) -> usize {
        self.n_concepts
    }

    /// True once K-means has been fitted.
    pub fn fitted(&self) -> bool {
        self.map.is_some()
    }

    /// The fitted map, if any.
    pub fn map(&self) -> Option<&KMeansConcepts> {
        self.map.as_ref()
    }

    /// Adds states to the warm-up sample and fits when it is complete.
    /// Returns the fitting sample on the call that fitted (so a belief can
    /// count the warm-up steps), `None` otherwise.
    pub fn observe(&mut self, obs: &[f32]) -> Result<Option<Vec<f32>>, AgentError> {
        if self.map.is_some() {
            return Ok(None);
        }
        if self.sample.capacity() == 0 && !obs.is_empty() {
            // The whole warm-up at once (calls of `obs.len()` each): no
            // doubling, which would hold up to twice the sample's memory.
            let calls = (self.warmup as usize)
                .div_ceil(obs.len() / self.obs_dim)
                .max(1);
            self.sample.reserve_exact(calls * obs.len());
        }
        self.sample.extend_from_slice(obs);
        if (self.sample.len() / self.obs_dim) as u64 >= self.warmup {
            let map = self.params().fit(&self.sample, self.obs_dim)?;
            self.map = Some(map);
            return Ok(Some(std::mem::take(&mut self.sample)));
        }
        Ok(None)
    }

    /// Fits K-means on `states` now (concepts from another source, e.g.
    /// expert rollouts); the warm-up sample is dropped.
    pub fn fit_now(&mut self, states: &[f32]) -> Result<(), AgentError> {
        let map = self.params().fit(states, self.obs_dim)?;
        self.map = Some(map);
        self.sample = Vec::new();
        Ok(())
    }

    /// Concepts of a batch of states into `out`; false (and `out` untouched) before the fit.
    pub fn assign(&self, obs: &[f32], out: &mut Vec<usize>) -> Result<bool, AgentError> {
        match &self.map {
            None => Ok(false),
            Some(map) => {
                out.resize(obs.len() / self.obs_dim, 0);
                map.assign_batch(obs, out)?;
                Ok(true)
            }
        }
    }
}

impl crate::checkpoint::Persist for WarmupConcepts {
    fn persist(
        &mut self,
        ar: &mut crate::checkpoint::Archive,
    ) -> Result<(), crate::checkpoint::CheckpointError> {
        let (k, dim) = (self.n_concepts, self.obs_dim);
        ar.vec("sample", &mut self.sample)?;
        ar.option("map", &mut self.map, || {
            Ok(KMeansConcepts::placeholder(k, dim))
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// 40 four-pixel "frames" around two patterns, in [0, 255].
    fn frames() -> Vec<f32> {
        (0..160)
            .map(|e| {
                let (i, j) = (e / 4, e % 4);
                let base = if i % 2 == 0 { 30.0 } else { 200.0 };
                base + ((i * 7 + j * 13) % 17) as f32
            })
            .collect()
    }

    #[test]
    fn the_warm_up_fits_in_the_precision_it_is_given() {
        let x = frames();
        for precision in [FitPrecision::F64, FitPrecision::F32] {
            let mut c = WarmupConcepts::new(2, 40, 4, 9)
                .standardise(false)
                .precision(precision);
            // Ten calls of four states; the fit comes on the tenth.
            for (call, obs) in x.chunks(16).enumerate() {
                let fitted = c.observe(obs).unwrap();
                assert_eq!(fitted.is_some(), call == 9, "call {call}");
            }
            let direct = KMeansConceptParams::new(2)
                .seed(9)
                .standardise(false)
                .precision(precision)
                .fit(&x, 4)
                .unwrap();
            assert_eq!(c.map(), Some(&direct), "{precision:?}");
        }
        let fit = |p| {
            KMeansConceptParams::new(2)
                .seed(9)
                .standardise(false)
                .precision(p)
                .fit(&x, 4)
                .unwrap()
        };
        assert_ne!(fit(FitPrecision::F32), fit(FitPrecision::F64));
    }
}
