//! The numeric building blocks that bit-exactness depends on (docs/environments.md §3.3):
//! `pow2`/`powf2` must call libm `pow`/`powf` (which differ from `x*x` for a
//! small fraction of inputs on glibc) instead of being rewritten to `x*x`.

use hirl::env::classic::{pow2, powf2};

#[test]
fn pow2_calls_libm_pow_not_a_multiplication() {
    // pow(x, 2) is within 1 ulp of x*x everywhere ...
    let mut differ = 0;
    let n = 200_000;
    for i in 0..n {
        let x = -10.0 + 20.0 * (i as f64 + 0.5) / n as f64 + 1e-7 * (i % 7) as f64;
        let p = pow2(x);
        let m = x * x;
        assert!((p - m).abs() <= m * 2.3e-16, "{x}: {p} vs {m}");
        if p != m {
            differ += 1;
        }
    }
    // ... and glibc 2.36's pow differs from x*x for ~0.09% of inputs, so a
    // pow2 compiled to x*x would give no difference at all.
    assert!(
        differ > 0,
        "pow2 looks like x*x: no difference in {n} inputs"
    );
}

#[test]
fn powf2_is_within_one_ulp_of_the_square() {
    let mut differ = 0;
    for i in 0..200_000u32 {
        let x = -10.0f32 + 20.0 * (i as f32) / 200_000.0;
        let p = powf2(x);
        let m = x * x;
        assert!((p - m).abs() <= m * 1.2e-7, "{x}");
        if p != m {
            differ += 1;
        }
    }
    // glibc's powf also differs from the float32 square for ~0.08% of inputs
    assert!(differ > 0, "powf2 looks like x*x");
}
