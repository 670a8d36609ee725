//! Directional fusion of HI-TD3 (appendix, HI-TD3 equations; docs/method.md §3.8).
//!
//! With `g_hat` the normalised action-gradient `grad_a min(Q1, Q2)` at
//! `(s, pi(s))` and `b` the unit belief direction of the concept of `s`:
//!
//! - `beta = clamp(b . g_hat, 0, 1)` ([`fusion_coefficient`]);
//! - `B = c * normalise((1 - beta) g_hat + beta b)` ([`directional_step`]);
//! - `a_blend = clamp(pi(s) + B, -1, 1)` ([`blend_action`]), with `B` held
//!   constant in the actor loss `-Q_min(s, a_blend)`.
//!
//! The paper's eq. for beta sums `b_t(k) . grad` over k; we read it (docs/method.md §5.18)
//! as the belief of the state's own concept. A zero vector normalises to
//! zero, so a zero gradient with a zero belief gives a zero step.

/// Euclidean norm.
pub fn norm(x: &[f32]) -> f32 {
    x.iter().map(|v| v * v).sum::<f32>().sqrt()
}

/// Scales `x` to unit norm in place; a zero (or non-finite-norm) vector is set to zero.
pub fn normalise_in_place(x: &mut [f32]) {
    let n = norm(x);
    if n > 0.0 && n.is_finite() {
        x.iter_mut().for_each(|v| *v /= n);
    } else {
        x.iter_mut().for_each(|v| *v = 0.0);
    }
}

/// `beta = clamp(b . g_hat, 0, 1)`, where `g_hat = g / |g|`.
pub fn fusion_coefficient(b: &[f32], g: &[f32]) -> f32 {
    let n = norm(g);
    if !(n > 0.0 && n.is_finite()) {
        return 0.0;
    }
    let dot: f32 = b.iter().zip(g).map(|(x, y)| x * y).sum::<f32>() / n;
    dot.clamp(0.0, 1.0)
}

/// Writes `B = c * normalise((1 - beta) g_hat + beta b)` into `out` and returns `beta`.
pub fn directional_step(g: &[f32], b: &[f32], c: f32, out: &mut [f32]) -> f32 {
    let beta = fusion_coefficient(b, g);
    let n = norm(g);
    let inv = if n > 0.0 && n.is_finite() {
        1.0 / n
    } else {
        0.0
    };
    for ((o, &gi), &bi) in out.iter_mut().zip(g).zip(b) {
        *o = (1.0 - beta) * gi * inv + beta * bi;
    }
    normalise_in_place(out);
    out.iter_mut().for_each(|o| *o *= c);
    beta
}

/// `a_blend = clamp(a + step, -1, 1)`, elementwise.
pub fn blend_action(a: &[f32], step: &[f32], out: &mut [f32]) {
    for ((o, &ai), &si) in out.iter_mut().zip(a).zip(step) {
        *o = (ai + si).clamp(-1.0, 1.0);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn aligned_belief_gives_beta_one_and_a_step_of_length_c() {
        let mut out = [0.0f32; 2];
        let beta = directional_step(&[3.0, 4.0], &[0.6, 0.8], 0.05, &mut out);
        assert!((beta - 1.0).abs() < 1e-6);
        assert!((norm(&out) - 0.05).abs() < 1e-6);
    }

    #[test]
    fn opposite_belief_is_ignored() {
        let mut out = [0.0f32; 2];
        let beta = directional_step(&[1.0, 0.0], &[-1.0, 0.0], 1.0, &mut out);
        assert_eq!(beta, 0.0);
        assert_eq!(out, [1.0, 0.0]);
    }

    #[test]
    fn zero_gradient_and_zero_belief_give_zero_step() {
        let mut out = [1.0f32; 3];
        directional_step(&[0.0; 3], &[0.0; 3], 0.05, &mut out);
        assert_eq!(out, [0.0; 3]);
    }

    #[test]
    fn degenerate_gradients_give_beta_zero_and_a_zero_normalisation() {
        assert_eq!(fusion_coefficient(&[1.0, 0.0], &[0.0, 0.0]), 0.0);
        assert_eq!(fusion_coefficient(&[1.0, 0.0], &[f32::INFINITY, 0.0]), 0.0);
        assert!((fusion_coefficient(&[0.6, 0.8], &[3.0, 4.0]) - 1.0).abs() < 1e-6);
        assert!(
            (fusion_coefficient(&[1.0, 0.0], &[1.0, 1.0]) - std::f32::consts::FRAC_1_SQRT_2).abs()
                < 1e-6
        );
        let mut x = [f32::INFINITY, 1.0];
        normalise_in_place(&mut x);
        assert_eq!(x, [0.0, 0.0]);
        let mut y = [3.0f32, -4.0];
        normalise_in_place(&mut y);
        assert_eq!(y, [0.6, -0.8]);
        assert_eq!(norm(&[3.0, -4.0]), 5.0);
        let mut out = [0.0f32; 2];
        blend_action(&[0.5, -0.5], &[0.7, -0.2], &mut out);
        assert_eq!(out, [1.0, -0.7]);
    }
}
