//! Vectorisable `exp`, `tanh` and sigmoid for the layers' activations.
//!
//! libm's `expf` is a scalar call per element: in a PPO run with 64-wide
//! tanh layers (`perf`, CartPole-v1, rl-zoo config) it was 22% of the
//! samples by itself. These versions are straight-line code that the compiler
//! turns into SIMD loops; the loops are compiled three times (AVX-512, AVX2
//! and the baseline) and chosen at run time. No fused multiply-add is
//! formed (Rust never contracts `a * b + c`), so every version gives the
//! same bits.
//!
//! `exp`: Cody-Waite range reduction `x = n ln 2 + r`, `|r| <= ln 2 / 2`,
//! then the degree-7 Taylor polynomial of `e^r` (truncation error below
//! `r^8 / 8! < 5e-9` relative), scaled by `2^n` through the exponent bits.
//! Accuracy against f64 (the tests below, and `tests/nn_core.rs` through the
//! activations): exp within 4e-7 relative, tanh and the sigmoid within
//! 2.5e-7 absolute.

const LOG2E: f32 = std::f32::consts::LOG2_E;
/// ln 2 split in a part with trailing zero bits (exact products with small
/// integers) and the rest.
const LN2_HI: f32 = 0.693_145_75;
const LN2_LO: f32 = 1.428_606_8e-6;
/// 1.5 * 2^23: adding and subtracting it rounds to the nearest integer.
const ROUND: f32 = 12_582_912.0;

/// `e^x` for `x` in `[-87, 88]` (clamped there: below, results are
/// subnormal or zero; above, they overflow).
#[inline(always)]
pub fn exp(x: f32) -> f32 {
    // Selects, not `clamp` or `max`: NaN passes through, and the loop stays
    // vectorised.
    let x = if x < -87.0 { -87.0 } else { x };
    let x = if x > 88.0 { 88.0 } else { x };
    // t = 1.5 * 2^23 + n: the low bits of t hold n (no float-to-int cast,
    // whose saturation would not vectorise).
    let t = x * LOG2E + ROUND;
    let n = t - ROUND;
    let r = (x - n * LN2_HI) - n * LN2_LO;
    let mut p = 1.0 / 5040.0;
    p = p * r + 1.0 / 720.0;
    p = p * r + 1.0 / 120.0;
    p = p * r + 1.0 / 24.0;
    p = p * r + 1.0 / 6.0;
    p = p * r + 0.5;
    p = p * r + 1.0;
    p = p * r + 1.0;
    let n_bits = t.to_bits().wrapping_sub(ROUND.to_bits());
    let scale = f32::from_bits(n_bits.wrapping_add(127) << 23);
    p * scale
}

/// `tanh(x) = sign(x) (1 - 2 / (e^{2|x|} + 1))` (the form that does not
/// overflow; saturates to +-1 from |x| = 44).
#[inline(always)]
pub fn tanh(x: f32) -> f32 {
    let t = 1.0 - 2.0 / (exp(2.0 * x.abs()) + 1.0);
    t.copysign(x)
}

/// `1 / (1 + e^{-x})`.
#[inline(always)]
pub fn sigmoid(x: f32) -> f32 {
    1.0 / (1.0 + exp(-x))
}

macro_rules! dispatched {
    ($name:ident, $f:ident, $doc:literal) => {
        #[doc = $doc]
        pub fn $name(x: &mut [f32]) {
            #[inline(always)]
            fn body(x: &mut [f32]) {
                x.iter_mut().for_each(|v| *v = $f(*v));
            }
            #[cfg(target_arch = "x86_64")]
            {
                #[target_feature(enable = "avx512f")]
                unsafe fn avx512(x: &mut [f32]) {
                    body(x)
                }
                #[target_feature(enable = "avx2")]
                unsafe fn avx2(x: &mut [f32]) {
                    body(x)
                }
                if is_x86_feature_detected!("avx512f") {
                    // SAFETY: the CPU has the feature the function is compiled for.
                    return unsafe { avx512(x) };
                }
                if is_x86_feature_detected!("avx2") {
                    // SAFETY: as above.
                    return unsafe { avx2(x) };
                }
            }
            body(x)
        }
    };
}

dispatched!(tanh_in_place, tanh, "[`tanh`] of every element, in place.");
dispatched!(
    sigmoid_in_place,
    sigmoid,
    "[`sigmoid`] of every element, in place."
);

#[cfg(test)]
mod tests {
    use super::*;

    fn grid() -> impl Iterator<Item = f32> {
        (-200_000..=200_000).map(|i| i as f32 * 4.4e-4)
    }

    #[test]
    fn exp_is_within_4e7_relative_of_f64() {
        let mut worst = 0.0f64;
        for x in grid()
            .filter(|&x| x >= -87.0)
            .chain([-87.0, 0.0, -0.0, 1e-8, -1e-8])
        {
            let want = f64::from(x).exp();
            let err = ((f64::from(exp(x)) - want) / want).abs();
            worst = worst.max(err);
        }
        assert!(worst < 4e-7, "worst relative error {worst}");
        // Below the range the value is clamped (e^-87 = 1.6e-38).
        assert_eq!(exp(-100.0), exp(-87.0));
    }

    #[test]
    fn tanh_and_sigmoid_are_within_2_5e7_of_f64_and_saturate() {
        let (mut wt, mut ws) = (0.0f64, 0.0f64);
        for x in grid() {
            wt = wt.max((f64::from(tanh(x)) - f64::from(x).tanh()).abs());
            ws = ws.max((f64::from(sigmoid(x)) - 1.0 / (1.0 + (-f64::from(x)).exp())).abs());
        }
        assert!(wt < 2.5e-7 && ws < 2.5e-7, "tanh {wt}, sigmoid {ws}");
        assert_eq!(tanh(1e4), 1.0);
        assert_eq!(tanh(-1e4), -1.0);
        assert_eq!(sigmoid(-1e4), sigmoid(-88.0));
        assert!(tanh(f32::NAN).is_nan() && sigmoid(f32::NAN).is_nan() && exp(f32::NAN).is_nan());
        assert_eq!(tanh(-0.0).to_bits(), (-0.0f32).to_bits());
    }

    #[test]
    fn every_dispatched_loop_gives_the_scalar_bits() {
        let xs: Vec<f32> = grid().step_by(97).collect();
        let mut t = xs.clone();
        tanh_in_place(&mut t);
        let mut s = xs.clone();
        sigmoid_in_place(&mut s);
        for (i, &x) in xs.iter().enumerate() {
            assert_eq!(t[i].to_bits(), tanh(x).to_bits());
            assert_eq!(s[i].to_bits(), sigmoid(x).to_bits());
        }
    }
}
