//! Shared helpers of the CarRacing tests (track, renderer, native env
//! against Gymnasium): Python's `float.hex()` text read back exactly, and
//! frame differences with the bounds the renderer is held to.
#![allow(dead_code)]

/// Mean absolute difference per value over all compared frames.
pub const MAX_MEAN: f64 = 0.25;
/// Mean absolute difference in any one frame (zoom frames are the worst,
/// about 0.37).
pub const MAX_FRAME_MEAN: f64 = 0.5;
/// Largest difference of any value.
pub const MAX_DIFF: u8 = 110;
/// Fraction of values differing by more than 8, over all frames and in
/// any one frame.
pub const MAX_FAR: f64 = 0.006;
/// See [`MAX_FAR`].
pub const MAX_FRAME_FAR: f64 = 0.013;

/// Python's `float.hex()` (`[-]0x1.hhhhp+e`, `0x0.0p+0`, `inf`) as the f64
/// it names, exactly.
pub fn float_hex(s: &str) -> f64 {
    let (neg, s) = s.strip_prefix('-').map_or((false, s), |r| (true, r));
    let v = if s == "inf" {
        f64::INFINITY
    } else {
        let s = s.strip_prefix("0x").expect("0x");
        let (mant, exp) = s.split_once('p').expect("p");
        let (int, frac) = mant.split_once('.').unwrap_or((mant, ""));
        let m = frac
            .chars()
            .fold(u64::from_str_radix(int, 16).expect("hex"), |m, c| {
                m * 16 + u64::from(c.to_digit(16).expect("hex digit"))
            });
        let e = exp.parse::<i32>().expect("exponent") - 4 * frac.len() as i32;
        // Exact: at most 53 significant bits, scaled by a power of two.
        m as f64 * 2f64.powi(e)
    };
    if neg {
        -v
    } else {
        v
    }
}

/// [`float_hex`] of a JSON string.
pub fn hex_value(v: &serde_json::Value) -> f64 {
    float_hex(v.as_str().expect("hex float string"))
}

/// Sum and max of the absolute differences of frames, and how many exceed 8.
#[derive(Debug, Default, Clone, Copy)]
pub struct Diff {
    pub sum: u64,
    pub max: u8,
    pub far: u64,
    pub n: u64,
}

impl Diff {
    /// Adds the differences of two frames.
    pub fn add(&mut self, a: &[u8], b: &[u8]) {
        assert_eq!(a.len(), b.len(), "frame sizes");
        for (&x, &y) in a.iter().zip(b) {
            let d = x.abs_diff(y);
            self.sum += u64::from(d);
            self.max = self.max.max(d);
            self.far += u64::from(d > 8);
        }
        self.n += a.len() as u64;
    }
    /// Mean absolute difference per value.
    pub fn mean(&self) -> f64 {
        self.sum as f64 / self.n as f64
    }
    /// Fraction of values off by more than 8.
    pub fn far(&self) -> f64 {
        self.far as f64 / self.n as f64
    }
}
