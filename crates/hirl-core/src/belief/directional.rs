//! Directional concept belief of HI-TD3 (appendix, HI-TD3 EMA equation):
//! `b_k <- normalise((1 - eta) b_k + eta g_hat)`, with `g_hat` the normalised
//! action-gradient `grad_a min(Q1, Q2)` (docs/method.md §3.8 normalises `g`; the paper's
//! equation uses the raw gradient, available with `normalise_gradient = false`).
//!
//! `b_k` starts at 0; the first update sets it to `g_hat`. A zero gradient
//! leaves `b_k` unchanged, and so does an update whose sum is exactly zero
//! (a gradient exactly opposite to the belief with `eta = 1/2`), so `b_k` is
//! always either 0 or a unit vector.

use super::{check_index, check_len, check_size, remap_rows, BeliefError};
use crate::fusion::directional::norm;
use serde::{Deserialize, Serialize};

/// Per-concept unit direction.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DirectionalBelief {
    n_concepts: usize,
    dim: usize,
    eta: f32,
    normalise_gradient: bool,
    dirs: Vec<f32>,
}

impl DirectionalBelief {
    /// Zero directions for `n_concepts` concepts of dimension `dim`, EMA rate `eta` in (0, 1].
    pub fn new(n_concepts: usize, dim: usize, eta: f32) -> Result<Self, BeliefError> {
        check_size("n_concepts", n_concepts)?;
        check_size("action_dim", dim)?;
        if !(eta > 0.0 && eta <= 1.0) {
            return Err(BeliefError::OutOfRange {
                name: "eta",
                value: f64::from(eta),
                range: "(0, 1]",
            });
        }
        Ok(Self {
            n_concepts,
            dim,
            eta,
            normalise_gradient: true,
            dirs: vec![0.0; n_concepts * dim],
        })
    }

    /// Use the raw gradient in the EMA (the paper's equation) instead of the normalised one.
    #[must_use]
    pub fn with_raw_gradient(mut self) -> Self {
        self.normalise_gradient = false;
        self
    }

    /// Number of concepts.
    pub fn n_concepts(&self) -> usize {
        self.n_concepts
    }

    /// Action dimension.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// The direction of concept `k` (zero until its first update).
    pub fn direction(&self, k: usize) -> &[f32] {
        &self.dirs[k * self.dim..(k + 1) * self.dim]
    }

    /// One EMA step of concept `k` towards the gradient `g`.
    pub fn update(&mut self, k: usize, g: &[f32]) -> Result<(), BeliefError> {
        check_index("concept", k, self.n_concepts)?;
        check_len("g", g.len(), self.dim)?;
        let gn = norm(g);
        if !(gn > 0.0 && gn.is_finite()) {
            return Ok(());
        }
        let scale = if self.normalise_gradient {
            1.0 / gn
        } else {
            1.0
        };
        let d = self.dim;
        let row = &mut self.dirs[k * d..(k + 1) * d];
        let fresh = row.iter().all(|&x| x == 0.0);
        let mut next = [0.0f32; 32];
        let mut heap;
        let buf: &mut [f32] = if d <= 32 {
            &mut next[..d]
        } else {
            heap = vec![0.0f32; d];
            &mut heap
        };
        for ((o, &b), &gi) in buf.iter_mut().zip(row.iter()).zip(g) {
            *o = if fresh {
                gi * scale
            } else {
                (1.0 - self.eta) * b + self.eta * gi * scale
            };
        }
        let n = norm(buf);
        if n > 0.0 && n.is_finite() {
            for (r, &o) in row.iter_mut().zip(buf.iter()) {
                *r = o / n;
            }
        }
        Ok(())
    }

    /// The belief carried to a refitted concept map (see `concept::ConceptRemap`).
    pub fn remap(&self, new_to_old: &[usize]) -> Result<Self, BeliefError> {
        check_size("new_to_old length", new_to_old.len())?;
        Ok(Self {
            n_concepts: new_to_old.len(),
            dirs: remap_rows(&self.dirs, self.dim, new_to_old)?,
            ..self.clone()
        })
    }
}

impl crate::checkpoint::Persist for DirectionalBelief {
    fn persist(
        &mut self,
        ar: &mut crate::checkpoint::Archive,
    ) -> Result<(), crate::checkpoint::CheckpointError> {
        ar.slice("dirs", &mut self.dirs)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn first_update_sets_the_normalised_gradient_then_ema() {
        let mut b = DirectionalBelief::new(1, 2, 0.5).unwrap();
        b.update(0, &[0.0, 0.0]).unwrap();
        assert_eq!(b.direction(0), &[0.0, 0.0]);
        b.update(0, &[3.0, 0.0]).unwrap();
        assert_eq!(b.direction(0), &[1.0, 0.0]);
        b.update(0, &[0.0, 5.0]).unwrap();
        let s = std::f32::consts::FRAC_1_SQRT_2;
        assert!((b.direction(0)[0] - s).abs() < 1e-6 && (b.direction(0)[1] - s).abs() < 1e-6);
    }

    #[test]
    fn bad_eta_is_named() {
        assert!(DirectionalBelief::new(1, 1, 0.0)
            .unwrap_err()
            .to_string()
            .contains("eta"));
        assert!(DirectionalBelief::new(1, 1, 1.5)
            .unwrap_err()
            .to_string()
            .contains("eta"));
    }

    #[test]
    fn accessors_remap_and_long_directions() {
        let mut b = DirectionalBelief::new(3, 40, 0.5).unwrap();
        assert_eq!((b.n_concepts(), b.dim()), (3, 40));
        // d > 32 takes the heap buffer: same EMA as the stack one.
        let g: Vec<f32> = (0..40).map(|i| i as f32 - 20.0).collect();
        b.update(2, &g).unwrap();
        let n = crate::fusion::directional::norm(&g);
        for (x, gi) in b.direction(2).iter().zip(&g) {
            assert!((x - gi / n).abs() < 1e-6);
        }
        let h: Vec<f32> = (0..40).map(|i| if i == 0 { 1.0 } else { 0.0 }).collect();
        b.update(2, &h).unwrap();
        let mix: Vec<f32> = g
            .iter()
            .zip(&h)
            .map(|(gi, hi)| 0.5 * gi / n + 0.5 * hi)
            .collect();
        let m = crate::fusion::directional::norm(&mix);
        for (x, w) in b.direction(2).iter().zip(&mix) {
            assert!((x - w / m).abs() < 1e-6);
        }
        assert_eq!(b.direction(0), &[0.0; 40][..]);
        let r = b.remap(&[2, 2, 0, 1]).unwrap();
        assert_eq!(r.n_concepts(), 4);
        assert_eq!(r.direction(0), b.direction(2));
        assert_eq!(r.direction(1), b.direction(2));
        assert_eq!(r.direction(3), b.direction(1));
        assert!(b.remap(&[3]).is_err());
    }

    #[test]
    fn a_first_update_with_a_large_gradient_is_its_unit_direction() {
        // |g| = 5e18 is finite, and g / |g| = (0.6, 0.8); g * |g| would
        // overflow the norm of the next step (cargo-mutants: `* with /`
        // in the first update).
        let mut b = DirectionalBelief::new(2, 2, 0.1).unwrap();
        b.update(1, &[3e18, 4e18]).unwrap();
        assert!(
            (b.direction(1)[0] - 0.6).abs() < 1e-6,
            "{:?}",
            b.direction(1)
        );
        assert!(
            (b.direction(1)[1] - 0.8).abs() < 1e-6,
            "{:?}",
            b.direction(1)
        );
        assert_eq!(b.direction(0), &[0.0, 0.0]);
    }

    #[test]
    fn an_update_summing_to_zero_or_overflowing_leaves_the_belief() {
        let mut b = DirectionalBelief::new(1, 2, 0.5).unwrap();
        b.update(0, &[1.0, 0.0]).unwrap();
        b.update(0, &[-2.0, 0.0]).unwrap();
        assert_eq!(b.direction(0), &[1.0, 0.0]);
        b.update(0, &[f32::INFINITY, 0.0]).unwrap();
        b.update(0, &[f32::NAN, 1.0]).unwrap();
        assert_eq!(b.direction(0), &[1.0, 0.0]);
        // A gradient whose norm overflows (or underflows, raw) is skipped, bit
        // for bit: re-normalising (1 - eta) b would move b by an ulp.
        let mut b = DirectionalBelief::new(1, 2, 0.05).unwrap();
        b.update(0, &[1.0, 2.0]).unwrap();
        let before = b.direction(0).to_vec();
        b.update(0, &[1e20, 1e20]).unwrap();
        assert_eq!(b.direction(0), &before[..]);
        let mut raw = DirectionalBelief::new(1, 2, 0.05)
            .unwrap()
            .with_raw_gradient();
        raw.update(0, &[1.0, 2.0]).unwrap();
        let before = raw.direction(0).to_vec();
        raw.update(0, &[1e-30, 1e-30]).unwrap();
        assert_eq!(raw.direction(0), &before[..]);
        let mut raw = DirectionalBelief::new(1, 2, 0.5)
            .unwrap()
            .with_raw_gradient();
        raw.update(0, &[3.0, 4.0]).unwrap();
        raw.update(0, &[0.0, 10.0]).unwrap();
        // Raw EMA: 0.5 (0.6, 0.8) + 0.5 (0, 10) = (0.3, 5.4), normalised.
        let n = (0.3f32 * 0.3 + 5.4 * 5.4).sqrt();
        assert!((raw.direction(0)[0] - 0.3 / n).abs() < 1e-6);
        assert!((raw.direction(0)[1] - 5.4 / n).abs() < 1e-6);
    }
}
