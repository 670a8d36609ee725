//! Smoothing operators: the task-driven action-preference distribution
//! `q_t(.|s)` built from a row of Q-values (paper eq. 6 and the appendix table
//! "Smoothing strategies").
//!
//! | operator | formula |
//! | --- | --- |
//! | [`softmax`] | `q(a) ∝ exp(Q(a) / tau)` |
//! | [`top_k_softmax`] | softmax over the `k` largest Q-values, 0 elsewhere (eq. 6) |
//! | [`clipped_max`] | `1 - tau` on the argmax, `tau / (A - 1)` elsewhere |
//! | [`clipped_softmax`] | softmax over an index set `I`, 0 outside |
//!
//! `tau` is a temperature (the paper's inverse temperature `beta` of the
//! clipped softmax is `1 / tau`). Edge cases are explicit: NaN is an error;
//! `-inf` entries get probability 0; if the maximum is `+inf` the mass is
//! spread uniformly over the `+inf` entries; if every entry is `-inf` the
//! result is uniform over the candidate set. Ties are broken towards the lower
//! index (as `numpy.argmax`).

use super::{check_len, FusionError};
use num_traits::Float;
use serde::{Deserialize, Serialize};

/// Which smoothing operator to apply; the temperature (or, for
/// [`Smoothing::ClippedMax`], the exploration mass) is passed at call time
/// because it is usually scheduled.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Smoothing {
    /// One-hot on the argmax: the greedy Bellman backup of DQN.
    Greedy,
    /// Softmax over all actions.
    Softmax,
    /// Softmax over the `k` largest Q-values (the authors' HI-DQN, `k = 2`).
    TopKSoftmax { k: usize },
    /// `1 - tau` on the argmax, `tau / (A - 1)` on every other action.
    ClippedMax,
}

impl Smoothing {
    /// Checks the operator against the number of actions.
    pub fn validate(&self, n_actions: usize) -> Result<(), FusionError> {
        if n_actions == 0 {
            return Err(FusionError::Empty { what: "q" });
        }
        if let Smoothing::TopKSoftmax { k } = *self {
            check_k(k, n_actions)?;
        }
        Ok(())
    }

    /// Writes the smoothed distribution of `q` into `out`.
    pub fn apply<F: Float>(&self, q: &[F], tau: F, out: &mut [F]) -> Result<(), FusionError> {
        match *self {
            Smoothing::Greedy => greedy(q, out),
            Smoothing::Softmax => softmax(q, tau, out),
            Smoothing::TopKSoftmax { k } => top_k_softmax(q, k, tau, out),
            Smoothing::ClippedMax => clipped_max(q, tau, out),
        }
    }
}

fn check_k(k: usize, n: usize) -> Result<(), FusionError> {
    if (1..=n).contains(&k) {
        Ok(())
    } else {
        Err(FusionError::CountOutOfRange {
            name: "top_k",
            value: k,
            min: 1,
            max: n,
        })
    }
}

fn check_q<F: Float>(q: &[F], out_len: usize) -> Result<(), FusionError> {
    if q.is_empty() {
        return Err(FusionError::Empty { what: "q" });
    }
    check_len("out", out_len, q.len())?;
    if let Some(index) = q.iter().position(|x| x.is_nan()) {
        return Err(FusionError::NaN { what: "q", index });
    }
    Ok(())
}

fn check_tau<F: Float>(tau: F) -> Result<(), FusionError> {
    if tau.is_finite() && tau > F::zero() {
        Ok(())
    } else {
        Err(FusionError::NonPositive {
            name: "tau",
            value: tau.to_f64().unwrap_or(f64::NAN),
        })
    }
}

/// Index of the largest entry, the first one on ties. `q` must be non-empty and NaN-free.
pub fn argmax<F: Float>(q: &[F]) -> usize {
    let mut best = 0;
    for (i, &x) in q.iter().enumerate().skip(1) {
        if x > q[best] {
            best = i;
        }
    }
    best
}

/// Softmax with temperature `tau` over the entries where `out[i] != 0` on
/// entry; the others are set to 0. The shared kernel of every softmax here.
fn masked_softmax<F: Float>(q: &[F], tau: F, out: &mut [F]) {
    let mut m = F::neg_infinity();
    for (&x, &o) in q.iter().zip(out.iter()) {
        if o != F::zero() && x > m {
            m = x;
        }
    }
    if m == F::infinity() || m == F::neg_infinity() {
        // Uniform over the entries equal to the extreme value.
        let mut n = F::zero();
        for (&x, o) in q.iter().zip(out.iter_mut()) {
            *o = if *o != F::zero() && x == m {
                F::one()
            } else {
                F::zero()
            };
            n = n + *o;
        }
        for o in out.iter_mut() {
            *o = *o / n;
        }
        return;
    }
    let mut sum = F::zero();
    for (&x, o) in q.iter().zip(out.iter_mut()) {
        *o = if *o != F::zero() {
            ((x - m) / tau).exp()
        } else {
            F::zero()
        };
        sum = sum + *o;
    }
    for o in out.iter_mut() {
        *o = *o / sum;
    }
}

/// One-hot on the argmax (the greedy limit of every operator here).
pub fn greedy<F: Float>(q: &[F], out: &mut [F]) -> Result<(), FusionError> {
    check_q(q, out.len())?;
    out.iter_mut().for_each(|o| *o = F::zero());
    out[argmax(q)] = F::one();
    Ok(())
}

/// `q(a) = exp(Q(a)/tau) / sum_b exp(Q(b)/tau)`, computed stably.
pub fn softmax<F: Float>(q: &[F], tau: F, out: &mut [F]) -> Result<(), FusionError> {
    check_q(q, out.len())?;
    check_tau(tau)?;
    out.iter_mut().for_each(|o| *o = F::one());
    masked_softmax(q, tau, out);
    Ok(())
}

/// Softmax over the `k` largest Q-values, 0 elsewhere (paper eq. 6). Ties at
/// the k-th place go to the lower index.
pub fn top_k_softmax<F: Float>(
    q: &[F],
    k: usize,
    tau: F,
    out: &mut [F],
) -> Result<(), FusionError> {
    check_q(q, out.len())?;
    check_k(k, q.len())?;
    check_tau(tau)?;
    out.iter_mut().for_each(|o| *o = F::zero());
    for _ in 0..k {
        // The largest not yet selected entry; `out[i] != 0` marks selection.
        let mut best: Option<usize> = None;
        for (i, &x) in q.iter().enumerate() {
            if out[i] == F::zero() && best.is_none_or(|b| x > q[b]) {
                best = Some(i);
            }
        }
        if let Some(b) = best {
            out[b] = F::one();
        }
    }
    masked_softmax(q, tau, out);
    Ok(())
}

/// `1 - tau` on the argmax, `tau / (A - 1)` elsewhere; `tau` in `[0, 1]`.
/// With a single action the distribution is `[1]`.
pub fn clipped_max<F: Float>(q: &[F], tau: F, out: &mut [F]) -> Result<(), FusionError> {
    check_q(q, out.len())?;
    let t = tau.to_f64().unwrap_or(f64::NAN);
    if !(t.is_finite() && (0.0..=1.0).contains(&t)) {
        return Err(FusionError::BetaOutOfRange {
            name: "tau",
            value: t,
        });
    }
    let n = q.len();
    if n == 1 {
        out[0] = F::one();
        return Ok(());
    }
    let rest = tau / F::from(n - 1).unwrap_or_else(F::one);
    out.iter_mut().for_each(|o| *o = rest);
    out[argmax(q)] = F::one() - tau;
    Ok(())
}

/// Softmax with temperature `tau` over the index set `index_set`, 0 outside
/// (the appendix table's "clipped softmax" with inverse temperature `1/tau`).
pub fn clipped_softmax<F: Float>(
    q: &[F],
    tau: F,
    index_set: &[usize],
    out: &mut [F],
) -> Result<(), FusionError> {
    check_q(q, out.len())?;
    check_tau(tau)?;
    if index_set.is_empty() {
        return Err(FusionError::Empty { what: "index_set" });
    }
    out.iter_mut().for_each(|o| *o = F::zero());
    for &i in index_set {
        if i >= q.len() {
            return Err(FusionError::CountOutOfRange {
                name: "index_set",
                value: i,
                min: 0,
                max: q.len() - 1,
            });
        }
        out[i] = F::one();
    }
    masked_softmax(q, tau, out);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: &[f64], b: &[f64]) -> bool {
        a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-12)
    }

    #[test]
    fn softmax_matches_direct_formula() {
        let q = [1.0f64, 2.0, 3.0];
        let mut out = [0.0; 3];
        softmax(&q, 0.5, &mut out).unwrap();
        let e: Vec<f64> = q.iter().map(|x| (x / 0.5f64).exp()).collect();
        let s: f64 = e.iter().sum();
        let want: Vec<f64> = e.iter().map(|x| x / s).collect();
        assert!(close(&out, &want), "{out:?} vs {want:?}");
    }

    #[test]
    fn top_k_puts_mass_only_on_the_k_largest_with_low_index_ties() {
        let q = [5.0f64, 1.0, 5.0, 5.0];
        let mut out = [0.0; 4];
        top_k_softmax(&q, 2, 1.0, &mut out).unwrap();
        assert_eq!(out, [0.5, 0.0, 0.5, 0.0]);
        top_k_softmax(&[0.0f64, 3.0, 1.0], 1, 1.0, &mut out[..3]).unwrap();
        assert_eq!(&out[..3], &[0.0, 1.0, 0.0]);
    }

    #[test]
    fn infinities_are_handled() {
        let mut out = [0.0f64; 3];
        softmax(&[f64::NEG_INFINITY, 0.0, f64::NEG_INFINITY], 1.0, &mut out).unwrap();
        assert_eq!(out, [0.0, 1.0, 0.0]);
        softmax(&[f64::INFINITY, 0.0, f64::INFINITY], 1.0, &mut out).unwrap();
        assert_eq!(out, [0.5, 0.0, 0.5]);
        softmax(&[f64::NEG_INFINITY; 3], 1.0, &mut out).unwrap();
        assert!(close(&out, &[1.0 / 3.0; 3]));
        assert!(matches!(
            softmax(&[0.0, f64::NAN, 1.0], 1.0, &mut out),
            Err(FusionError::NaN { index: 1, .. })
        ));
    }

    #[test]
    fn clipped_max_and_clipped_softmax() {
        let mut out = [0.0f64; 3];
        clipped_max(&[0.0, 2.0, 1.0], 0.2, &mut out).unwrap();
        assert!(close(&out, &[0.1, 0.8, 0.1]));
        let mut one = [0.0f64; 1];
        clipped_max(&[3.0], 0.5, &mut one).unwrap();
        assert_eq!(one, [1.0]);
        clipped_softmax(&[0.0, 2.0, 0.0], 1.0, &[0, 2], &mut out).unwrap();
        assert_eq!(out, [0.5, 0.0, 0.5]);
    }

    #[test]
    fn bad_parameters_are_named_errors() {
        let mut out = [0.0f64; 2];
        let e = top_k_softmax(&[0.0, 1.0], 3, 1.0, &mut out).unwrap_err();
        assert!(e.to_string().contains("top_k"), "{e}");
        let e = top_k_softmax(&[0.0, 1.0], 0, 1.0, &mut out).unwrap_err();
        assert!(e.to_string().contains("top_k"), "{e}");
        let e = softmax(&[0.0, 1.0], 0.0, &mut out).unwrap_err();
        assert!(e.to_string().contains("tau"), "{e}");
        let e = clipped_max(&[0.0, 1.0], 1.5, &mut out).unwrap_err();
        assert!(e.to_string().contains("tau"), "{e}");
        let e = clipped_softmax(&[0.0, 1.0], 1.0, &[5], &mut out).unwrap_err();
        assert!(e.to_string().contains("index_set"), "{e}");
        let e = softmax::<f64>(&[], 1.0, &mut []).unwrap_err();
        assert!(matches!(e, FusionError::Empty { .. }));
        assert!(Smoothing::TopKSoftmax { k: 5 }.validate(4).is_err());
    }

    #[test]
    fn operator_checks_are_exact() {
        assert!(Smoothing::Softmax.validate(3).is_ok());
        assert!(Smoothing::TopKSoftmax { k: 3 }.validate(3).is_ok());
        assert!(matches!(
            Smoothing::Greedy.validate(0),
            Err(FusionError::Empty { .. })
        ));
        let mut out = [0.0f64; 2];
        for tau in [f64::INFINITY, -1.0, f64::NAN] {
            assert!(softmax(&[0.0, 1.0], tau, &mut out).is_err(), "tau = {tau}");
        }
        let e = clipped_softmax(&[0.0, 1.0], 1.0, &[2], &mut out).unwrap_err();
        assert_eq!(
            e,
            FusionError::CountOutOfRange {
                name: "index_set",
                value: 2,
                min: 0,
                max: 1
            }
        );
        assert!(clipped_softmax(&[0.0, 1.0], 1.0, &[], &mut out).is_err());
        assert!(clipped_max(&[0.0, 1.0], f64::NAN, &mut out).is_err());
        assert!(clipped_max(&[0.0, 1.0], -0.1, &mut out).is_err());
        assert_eq!(argmax(&[1.0, 3.0, 3.0, 2.0]), 1);
        // The shift is the maximum over the index set, not over all of q: a
        // huge value outside the set must not underflow the set's weights.
        let mut out3 = [0.0f64; 3];
        clipped_softmax(&[0.0, 1000.0, 1.0], 1.0, &[0, 2], &mut out3).unwrap();
        let e = (-1.0f64).exp();
        assert!(
            (out3[0] - e / (1.0 + e)).abs() < 1e-12 && out3[1] == 0.0,
            "{out3:?}"
        );
    }
}
