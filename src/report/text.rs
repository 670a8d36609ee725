//! Numbers as every report (RESULTS.md, the `hirl reproduce` summary)
//! prints them.

use super::stats::Interval;

/// A number with two decimals, or `n/a` when not finite.
pub fn num(x: f64) -> String {
    if x.is_finite() {
        format!("{x:.2}")
    } else {
        "n/a".to_string()
    }
}

/// `[lo, hi]` with two decimals (`[n/a]` when not finite).
pub fn interval(i: Interval) -> String {
    if i.is_finite() {
        format!("[{}, {}]", num(i.lo), num(i.hi))
    } else {
        "[n/a]".to_string()
    }
}
