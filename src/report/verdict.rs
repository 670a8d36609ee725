//! The HI-vs-baseline decision rule.
//!
//! With `m_hi ± s_hi` and `m_base ± s_base` the mean ± std over seeds of the
//! final returns, and `margin = max(s_hi, s_base)`:
//!
//! - "HI better" when `m_hi - m_base > margin`,
//! - "HI worse" when `m_base - m_hi > margin`,
//! - "no clear difference" otherwise (including when a number is missing).
//!
//! This is a coarse rule of thumb for three seeds, not a significance test.

use super::aggregate::MeanStd;
use std::fmt;

/// The rule as one sentence, for RESULTS.md.
pub const RULE: &str = "\"HI better\" when the HI agent's mean final return exceeds the \
baseline's by more than the larger of the two stds over seeds, \"HI worse\" when it is lower \
by more than that, otherwise \"no clear difference\" (also when either side has no finite \
number). A rule of thumb for a few seeds, not a significance test.";

/// Outcome of the rule.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    HiBetter,
    HiWorse,
    NoClearDifference,
}

impl fmt::Display for Verdict {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Verdict::HiBetter => "HI better",
            Verdict::HiWorse => "HI worse",
            Verdict::NoClearDifference => "no clear difference",
        })
    }
}

/// Applies the rule to raw numbers.
pub fn verdict(hi_mean: f64, hi_std: f64, base_mean: f64, base_std: f64) -> Verdict {
    let margin = hi_std.max(base_std);
    if !(hi_mean.is_finite() && base_mean.is_finite() && margin.is_finite()) {
        return Verdict::NoClearDifference;
    }
    let diff = hi_mean - base_mean;
    if diff > margin {
        Verdict::HiBetter
    } else if -diff > margin {
        Verdict::HiWorse
    } else {
        Verdict::NoClearDifference
    }
}

/// Applies the rule to two aggregated samples.
pub fn verdict_of(hi: &MeanStd, base: &MeanStd) -> Verdict {
    verdict(hi.mean, hi.std, base.mean, base.std)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn margin_is_the_larger_std() {
        assert_eq!(verdict(10.0, 1.0, 5.0, 4.0), Verdict::HiBetter);
        assert_eq!(verdict(10.0, 1.0, 5.0, 5.0), Verdict::NoClearDifference);
        assert_eq!(verdict(5.0, 6.0, 10.0, 1.0), Verdict::NoClearDifference);
        assert_eq!(verdict(5.0, 1.0, 10.0, 2.0), Verdict::HiWorse);
        assert_eq!(verdict(f64::NAN, 0.0, 1.0, 0.0), Verdict::NoClearDifference);
    }
}
