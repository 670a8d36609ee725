//! Weight initialisation schemes: orthogonal (XuanCe's default) and
//! PyTorch's default uniform `±1/sqrt(fan_in)`.
//!
//! All schemes draw from a caller-supplied RNG, so one seed decides every
//! weight. Weights are produced in this crate's storage layout
//! `(in, out)` row-major (the transpose of PyTorch's `(out, in)`).

use super::{NnError, Result};
use rand::Rng;
use rand_distr::{Distribution, StandardNormal, Uniform};

/// How a linear layer's weight and bias are initialised.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Init {
    /// Orthogonal weights scaled by `gain`, zero bias (XuanCe: gain 1).
    ///
    /// In PyTorch's `(out, in)` layout the rows are orthonormal when
    /// `out <= in`, otherwise the columns are.
    Orthogonal {
        /// Scale applied to the orthogonal matrix.
        gain: f32,
    },
    /// PyTorch / dfdx default: weight and bias uniform in
    /// `[-1/sqrt(in), 1/sqrt(in)]`.
    TorchDefault,
}

impl Default for Init {
    /// XuanCe's default: orthogonal with gain 1.
    fn default() -> Self {
        Init::Orthogonal { gain: 1.0 }
    }
}

impl Init {
    /// Checks parameters (gain finite and `>= 0`).
    pub fn validate(&self) -> Result<()> {
        if let Init::Orthogonal { gain } = *self {
            if !(gain.is_finite() && gain >= 0.0) {
                return Err(NnError::param("orthogonal gain", gain, "finite and >= 0"));
            }
        }
        Ok(())
    }

    /// Returns `(weight, bias)` for a layer with `in_dim` inputs and
    /// `out_dim` outputs; the weight is `(in_dim, out_dim)` row-major.
    pub fn sample<R: Rng + ?Sized>(
        &self,
        in_dim: usize,
        out_dim: usize,
        rng: &mut R,
    ) -> (Vec<f32>, Vec<f32>) {
        match *self {
            Init::Orthogonal { gain } => {
                let w_pt = orthogonal(out_dim, in_dim, rng);
                let mut w = vec![0.0f32; in_dim * out_dim];
                for o in 0..out_dim {
                    for i in 0..in_dim {
                        w[i * out_dim + o] = gain * w_pt[o * in_dim + i] as f32;
                    }
                }
                (w, vec![0.0; out_dim])
            }
            Init::TorchDefault => {
                let bound = 1.0 / (in_dim.max(1) as f32).sqrt();
                let u = Uniform::new_inclusive(-bound, bound);
                let w = (0..in_dim * out_dim).map(|_| u.sample(rng)).collect();
                let b = (0..out_dim).map(|_| u.sample(rng)).collect();
                (w, b)
            }
        }
    }
}

/// A `rows x cols` (row-major) matrix whose rows are orthonormal if
/// `rows <= cols`, otherwise whose columns are orthonormal; drawn as the Q
/// factor of a Gaussian matrix with the sign convention `diag(R) > 0`
/// (which makes it Haar-distributed, like `torch.nn.init.orthogonal_`).
pub fn orthogonal<R: Rng + ?Sized>(rows: usize, cols: usize, rng: &mut R) -> Vec<f64> {
    // Work on a tall n x k matrix (n >= k) stored column by column.
    let (n, k) = if rows >= cols {
        (rows, cols)
    } else {
        (cols, rows)
    };
    let mut q: Vec<Vec<f64>> = (0..k)
        .map(|_| (0..n).map(|_| StandardNormal.sample(rng)).collect())
        .collect();
    // Modified Gram-Schmidt, run twice for accuracy. Each column norm is a
    // positive diagonal entry of R, so no sign correction is needed.
    for _pass in 0..2 {
        for j in 0..k {
            let (done, rest) = q.split_at_mut(j);
            let col = &mut rest[0];
            for prev in done.iter() {
                let dot: f64 = prev.iter().zip(col.iter()).map(|(a, b)| a * b).sum();
                for (c, p) in col.iter_mut().zip(prev.iter()) {
                    *c -= dot * p;
                }
            }
            let norm = col.iter().map(|c| c * c).sum::<f64>().sqrt();
            if norm > 1e-12 {
                for c in col.iter_mut() {
                    *c /= norm;
                }
            }
        }
    }
    let mut out = vec![0.0f64; rows * cols];
    for (j, col) in q.iter().enumerate() {
        for (i, &v) in col.iter().enumerate() {
            if rows >= cols {
                // columns of the output are the q columns
                out[i * cols + j] = v;
            } else {
                // rows of the output are the q columns
                out[j * cols + i] = v;
            }
        }
    }
    out
}
