//! Gaussian concept belief of HI-SAC, paper eq. 11: per concept k and action
//! dimension, `(mu_e, var_e)` is combined with the actor's `(mu_c, var_c)` by
//! the product of Gaussians,
//!
//! `mu <- (var_c mu_e + var_e mu_c) / (var_c + var_e)`,
//! `var <- 1 / (1/var_c + 1/var_e)`.
//!
//! Initial belief: `N(0, 1)` in every dimension (docs/method.md §3.7).
//!
//! Known defect of eq. 11 as written: precision only grows, so `var -> 0` and
//! the belief freezes at a weighted average of early actor means
//! (`proofs-tests/gaussian_belief.rs` proves the collapse). [`VarianceFix`]
//! offers two documented remedies; `VarianceFix::None` is eq. 11 as written
//! and the default.

use super::{check_index, check_len, check_size, remap_rows, BeliefError};
use serde::{Deserialize, Serialize};

/// What to do about the variance collapse of eq. 11.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum VarianceFix {
    /// Eq. 11 as written (variance collapses to 0).
    #[default]
    None,
    /// Before each update the belief's precision is multiplied by `rho` in
    /// (0, 1): the belief forgets, and under a constant actor `(mu_c, var_c)`
    /// its variance settles at `var_c (1 - rho)` instead of 0.
    PrecisionDecay { rho: f64 },
    /// After each update the variance is raised to at least `min_var` > 0.
    Floor { min_var: f64 },
}

impl VarianceFix {
    fn validate(&self) -> Result<(), BeliefError> {
        match *self {
            VarianceFix::None => Ok(()),
            VarianceFix::PrecisionDecay { rho } if rho > 0.0 && rho < 1.0 => Ok(()),
            VarianceFix::PrecisionDecay { rho } => Err(BeliefError::OutOfRange {
                name: "precision_decay",
                value: rho,
                range: "(0, 1)",
            }),
            VarianceFix::Floor { min_var } if min_var > 0.0 && min_var.is_finite() => Ok(()),
            VarianceFix::Floor { min_var } => Err(BeliefError::OutOfRange {
                name: "variance_floor",
                value: min_var,
                range: "(0, inf)",
            }),
        }
    }
}

/// Per-concept, per-dimension Gaussian belief.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GaussianBelief {
    n_concepts: usize,
    dim: usize,
    fix: VarianceFix,
    mean: Vec<f64>,
    var: Vec<f64>,
    /// Scratch for batch averaging: per concept sums of mu, var and a count.
    #[serde(skip)]
    scratch: Vec<f64>,
}

impl GaussianBelief {
    /// A belief of `N(0, 1)` for each of `n_concepts` concepts and `dim` action dimensions.
    pub fn new(n_concepts: usize, dim: usize, fix: VarianceFix) -> Result<Self, BeliefError> {
        check_size("n_concepts", n_concepts)?;
        check_size("action_dim", dim)?;
        fix.validate()?;
        Ok(Self {
            n_concepts,
            dim,
            fix,
            mean: vec![0.0; n_concepts * dim],
            var: vec![1.0; n_concepts * dim],
            scratch: Vec::new(),
        })
    }

    /// Number of concepts.
    pub fn n_concepts(&self) -> usize {
        self.n_concepts
    }

    /// Action dimension.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// Belief mean of concept `k`.
    pub fn mean(&self, k: usize) -> &[f64] {
        &self.mean[k * self.dim..(k + 1) * self.dim]
    }

    /// Belief variance of concept `k`.
    pub fn var(&self, k: usize) -> &[f64] {
        &self.var[k * self.dim..(k + 1) * self.dim]
    }

    /// Eq. 11 for one concept with the actor's mean `mu_c` and variance `var_c`.
    pub fn update(&mut self, k: usize, mu_c: &[f64], var_c: &[f64]) -> Result<(), BeliefError> {
        check_index("concept", k, self.n_concepts)?;
        check_len("mu_c", mu_c.len(), self.dim)?;
        check_len("var_c", var_c.len(), self.dim)?;
        // Every dimension is checked before any changes: an error leaves the
        // belief as it was.
        for (&m, &v) in mu_c.iter().zip(var_c) {
            if !(v > 0.0 && v.is_finite() && m.is_finite()) {
                return Err(BeliefError::OutOfRange {
                    name: if m.is_finite() { "var_c" } else { "mu_c" },
                    value: if m.is_finite() { v } else { m },
                    range: "finite, and var_c > 0",
                });
            }
        }
        for (i, (&m, &v)) in mu_c.iter().zip(var_c).enumerate() {
            let j = k * self.dim + i;
            let mut var_e = self.var[j];
            if let VarianceFix::PrecisionDecay { rho } = self.fix {
                var_e /= rho;
            }
            let mu_e = self.mean[j];
            self.mean[j] = (v * mu_e + var_e * m) / (v + var_e);
            let mut var = 1.0 / (1.0 / v + 1.0 / var_e);
            if let VarianceFix::Floor { min_var } = self.fix {
                var = var.max(min_var);
            }
            self.var[j] = var;
        }
        Ok(())
    }

    /// For each concept present in the batch, averages the actor's mean and
    /// variance over the batch states of that concept and applies eq. 11 once
    /// (docs/method.md §3.7). `mu` and `var` are row-major `[batch, dim]`.
    pub fn update_from_batch(
        &mut self,
        concepts: &[usize],
        mu: &[f32],
        var: &[f32],
    ) -> Result<(), BeliefError> {
        let (n, d) = (concepts.len(), self.dim);
        check_len("mu", mu.len(), n * d)?;
        check_len("var", var.len(), n * d)?;
        let width = 2 * d + 1;
        let mut acc = std::mem::take(&mut self.scratch);
        acc.clear();
        acc.resize(self.n_concepts * width, 0.0);
        for (i, &k) in concepts.iter().enumerate() {
            check_index("concept", k, self.n_concepts)?;
            let row = &mut acc[k * width..(k + 1) * width];
            for j in 0..d {
                row[j] += f64::from(mu[i * d + j]);
                row[d + j] += f64::from(var[i * d + j]);
            }
            row[2 * d] += 1.0;
        }
        let mut result = Ok(());
        let (mut m, mut v) = (vec![0.0; d], vec![0.0; d]);
        for k in 0..self.n_concepts {
            let row = &acc[k * width..(k + 1) * width];
            let count = row[2 * d];
            if count == 0.0 {
                continue;
            }
            for j in 0..d {
                m[j] = row[j] / count;
                v[j] = row[d + j] / count;
            }
            result = self.update(k, &m, &v);
            if result.is_err() {
                break;
            }
        }
        self.scratch = acc;
        result
    }

    /// Copies the belief of concept `k` into f32 slices (for agents).
    pub fn write_f32(&self, k: usize, mu_out: &mut [f32], var_out: &mut [f32]) {
        for (o, &x) in mu_out.iter_mut().zip(self.mean(k)) {
            *o = x as f32;
        }
        for (o, &x) in var_out.iter_mut().zip(self.var(k)) {
            *o = x as f32;
        }
    }

    /// The belief carried to a refitted concept map (see `concept::ConceptRemap`).
    pub fn remap(&self, new_to_old: &[usize]) -> Result<Self, BeliefError> {
        check_size("new_to_old length", new_to_old.len())?;
        Ok(Self {
            n_concepts: new_to_old.len(),
            dim: self.dim,
            fix: self.fix,
            mean: remap_rows(&self.mean, self.dim, new_to_old)?,
            var: remap_rows(&self.var, self.dim, new_to_old)?,
            scratch: Vec::new(),
        })
    }
}

impl crate::checkpoint::Persist for GaussianBelief {
    fn persist(
        &mut self,
        ar: &mut crate::checkpoint::Archive,
    ) -> Result<(), crate::checkpoint::CheckpointError> {
        ar.slice("mean", &mut self.mean)?;
        ar.slice("var", &mut self.var)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_update_is_the_product_of_gaussians() {
        let mut b = GaussianBelief::new(1, 1, VarianceFix::None).unwrap();
        b.update(0, &[2.0], &[1.0]).unwrap();
        assert_eq!(b.mean(0), &[1.0]);
        assert_eq!(b.var(0), &[0.5]);
    }

    #[test]
    fn fixes_keep_the_variance_away_from_zero() {
        let mut decay =
            GaussianBelief::new(1, 1, VarianceFix::PrecisionDecay { rho: 0.9 }).unwrap();
        let mut floor = GaussianBelief::new(1, 1, VarianceFix::Floor { min_var: 0.05 }).unwrap();
        for _ in 0..10_000 {
            decay.update(0, &[0.3], &[0.2]).unwrap();
            floor.update(0, &[0.3], &[0.2]).unwrap();
        }
        assert!(
            (decay.var(0)[0] - 0.2 * 0.1).abs() < 1e-9,
            "{:?}",
            decay.var(0)
        );
        assert_eq!(floor.var(0), &[0.05]);
    }

    #[test]
    fn batch_update_averages_per_concept() {
        let mut b = GaussianBelief::new(2, 1, VarianceFix::None).unwrap();
        b.update_from_batch(&[1, 1], &[1.0, 3.0], &[1.0, 1.0])
            .unwrap();
        assert_eq!(b.mean(0), &[0.0]);
        assert_eq!(b.mean(1), &[1.0]);
    }

    #[test]
    fn a_rejected_update_changes_nothing() {
        let mut b = GaussianBelief::new(1, 2, VarianceFix::None).unwrap();
        b.update(0, &[1.0, 1.0], &[1.0, 1.0]).unwrap();
        let (mean, var) = (b.mean(0).to_vec(), b.var(0).to_vec());
        // The second dimension is bad: the first must not move either.
        assert!(b.update(0, &[5.0, 5.0], &[2.0, -1.0]).is_err());
        assert_eq!(b.mean(0), mean.as_slice());
        assert_eq!(b.var(0), var.as_slice());
    }

    #[test]
    fn bad_inputs_name_the_field() {
        assert!(GaussianBelief::new(0, 1, VarianceFix::None)
            .unwrap_err()
            .to_string()
            .contains("n_concepts"));
        let e = GaussianBelief::new(1, 1, VarianceFix::PrecisionDecay { rho: 1.0 }).unwrap_err();
        assert!(e.to_string().contains("precision_decay"));
        let e = GaussianBelief::new(1, 1, VarianceFix::Floor { min_var: 0.0 }).unwrap_err();
        assert!(e.to_string().contains("variance_floor"));
        let mut b = GaussianBelief::new(1, 1, VarianceFix::None).unwrap();
        assert!(b
            .update(0, &[0.0], &[0.0])
            .unwrap_err()
            .to_string()
            .contains("var_c"));
        assert!(b
            .update(0, &[f64::NAN], &[1.0])
            .unwrap_err()
            .to_string()
            .contains("mu_c"));
    }

    #[test]
    fn accessors_write_f32_remap_and_fix_ranges() {
        let mut b = GaussianBelief::new(3, 2, VarianceFix::None).unwrap();
        assert_eq!((b.n_concepts(), b.dim()), (3, 2));
        b.update(2, &[1.0, -1.0], &[1.0, 3.0]).unwrap();
        let (mut m, mut v) = ([9.0f32; 2], [9.0f32; 2]);
        b.write_f32(2, &mut m, &mut v);
        assert_eq!(m, [0.5, -0.25]);
        assert_eq!(v, [0.5, 0.75]);
        b.write_f32(0, &mut m, &mut v);
        assert_eq!((m, v), ([0.0; 2], [1.0; 2]));
        let r = b.remap(&[2, 0]).unwrap();
        assert_eq!((r.n_concepts(), r.dim()), (2, 2));
        assert_eq!((r.mean(0), r.var(0)), (b.mean(2), b.var(2)));
        assert_eq!((r.mean(1), r.var(1)), (b.mean(0), b.var(0)));
        assert!(b.remap(&[3]).is_err());
        for fix in [
            VarianceFix::PrecisionDecay { rho: 0.0 },
            VarianceFix::PrecisionDecay { rho: 1.5 },
            VarianceFix::Floor {
                min_var: f64::INFINITY,
            },
            VarianceFix::Floor { min_var: -1.0 },
        ] {
            assert!(GaussianBelief::new(1, 1, fix).is_err(), "{fix:?}");
        }
        assert!(GaussianBelief::new(1, 1, VarianceFix::PrecisionDecay { rho: 0.5 }).is_ok());
        assert!(GaussianBelief::new(1, 1, VarianceFix::Floor { min_var: 0.5 }).is_ok());
    }
}
