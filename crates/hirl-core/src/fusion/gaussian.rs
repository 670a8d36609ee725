//! The fused Gaussian of HI-SAC (paper eq. 12-13): mean and variance of the
//! actor's Gaussian mixed, per action dimension, with the concept belief's:
//!
//! `mu_B = (1 - beta) mu_pi + beta mu_b`, `var_B = (1 - beta) var_pi + beta var_b`.
//!
//! Note this is a moment interpolation, not the mixture `(1-beta) N_pi + beta N_b`:
//! the paper samples from `N(mu_B, var_B)` (eq. 13). Variances are variances;
//! the authors' code passes the standard deviation where eq. 12 has `sigma^2`.

use super::{check_beta, check_len, FusionError};

/// Writes the fused mean and variance of eq. 12 into `mu_out`, `var_out`.
pub fn fuse_gaussian_into(
    mu_pi: &[f32],
    var_pi: &[f32],
    mu_b: &[f32],
    var_b: &[f32],
    beta: f32,
    mu_out: &mut [f32],
    var_out: &mut [f32],
) -> Result<(), FusionError> {
    check_beta("beta", f64::from(beta))?;
    let d = mu_pi.len();
    check_len("var_pi", var_pi.len(), d)?;
    check_len("mu_b", mu_b.len(), d)?;
    check_len("var_b", var_b.len(), d)?;
    check_len("mu_out", mu_out.len(), d)?;
    check_len("var_out", var_out.len(), d)?;
    for i in 0..d {
        mu_out[i] = (1.0 - beta) * mu_pi[i] + beta * mu_b[i];
        var_out[i] = (1.0 - beta) * var_pi[i] + beta * var_b[i];
    }
    Ok(())
}

/// `log N(u; mu, var)` summed over dimensions, in f64.
pub fn gaussian_log_prob(u: &[f64], mu: &[f64], var: &[f64]) -> f64 {
    let ln_2pi = (2.0 * std::f64::consts::PI).ln();
    u.iter()
        .zip(mu)
        .zip(var)
        .map(|((&u, &m), &v)| -0.5 * ((u - m) * (u - m) / v + v.ln() + ln_2pi))
        .sum()
}

/// Log-density of `a = tanh(u)` when `u ~ N(mu, var)`: the Gaussian log-density
/// of `u` minus `sum log(1 - tanh(u)^2)`, written in the overflow-free form
/// `2 (ln 2 - u - softplus(-2u))` used by SAC implementations.
pub fn squashed_gaussian_log_prob(u: &[f64], mu: &[f64], var: &[f64]) -> f64 {
    let correction: f64 = u
        .iter()
        .map(|&x| {
            let softplus = (-2.0 * x).max(0.0) + (1.0 + (-(2.0 * x).abs()).exp()).ln();
            2.0 * (std::f64::consts::LN_2 - x - softplus)
        })
        .sum();
    gaussian_log_prob(u, mu, var) - correction
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fused_moments_interpolate() {
        let (mut m, mut v) = ([0.0f32; 2], [0.0f32; 2]);
        fuse_gaussian_into(
            &[0.0, 1.0],
            &[1.0, 1.0],
            &[2.0, 1.0],
            &[3.0, 0.5],
            0.5,
            &mut m,
            &mut v,
        )
        .unwrap();
        assert_eq!(m, [1.0, 1.0]);
        assert_eq!(v, [2.0, 0.75]);
    }

    #[test]
    fn squash_correction_matches_the_naive_formula() {
        let u = [0.3, -1.2];
        let (mu, var) = ([0.1, -0.5], [0.4, 2.0]);
        let naive = gaussian_log_prob(&u, &mu, &var)
            - u.iter()
                .map(|x: &f64| (1.0 - x.tanh().powi(2)).ln())
                .sum::<f64>();
        assert!((squashed_gaussian_log_prob(&u, &mu, &var) - naive).abs() < 1e-10);
    }

    #[test]
    fn gaussian_log_prob_is_the_normal_density() {
        // log N(u; m, v) = -((u - m)^2 / v + ln v + ln 2 pi) / 2, summed.
        let (u, mu, var) = ([0.3f64, -1.2], [0.1, -0.5], [0.4, 2.0]);
        let want: f64 = (0..2)
            .map(|i| {
                let d: f64 = u[i] - mu[i];
                -0.5 * (d * d / var[i] + var[i].ln() + (2.0 * std::f64::consts::PI).ln())
            })
            .sum();
        assert!((gaussian_log_prob(&u, &mu, &var) - want).abs() < 1e-12);
        // N(0; 0, 1) = 1 / sqrt(2 pi).
        let at_zero = gaussian_log_prob(&[0.0], &[0.0], &[1.0]);
        assert!((at_zero + 0.5 * (2.0 * std::f64::consts::PI).ln()).abs() < 1e-12);
    }

    #[test]
    fn fused_moments_at_an_asymmetric_beta() {
        let (mut m, mut v) = ([0.0f32; 1], [0.0f32; 1]);
        fuse_gaussian_into(&[1.0], &[2.0], &[5.0], &[10.0], 0.25, &mut m, &mut v).unwrap();
        assert_eq!((m, v), ([2.0], [4.0]));
        assert!(fuse_gaussian_into(&[1.0], &[2.0], &[5.0], &[10.0], 1.5, &mut m, &mut v).is_err());
        let mut short = [0.0f32; 0];
        assert!(
            fuse_gaussian_into(&[1.0], &[2.0], &[5.0], &[10.0], 0.5, &mut short, &mut v).is_err()
        );
    }
}
