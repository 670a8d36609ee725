//! `beta_t`, the weight of the concept belief in the fusion of paper eq. 2.
//!
//! The paper asks for `beta_t in [0, 1]`, monotone in `t`, with a limit
//! `beta_star`. It says beta "increases gradually" (HI-PPO) but also that
//! HI-PPO "exploits priors early", which needs a decreasing beta; both
//! directions are supported (docs/method.md §3.3). The authors' code uses linear ramps,
//! e.g. HI-DQN `min(t / 199000, 0.25)`, which is
//! `BetaSchedule::Linear { start: 0.0, end: 0.25, steps: 49_750 }`.

use super::{check_beta, FusionError};
use serde::{Deserialize, Serialize};

/// A monotone schedule for `beta_t` with limit `beta_star` (= `end`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum BetaSchedule {
    /// `beta_t = beta` for all `t`.
    Constant { beta: f64 },
    /// `beta_t = start + (end - start) * min(t / steps, 1)`: a ramp up
    /// (`end > start`) or down (`end < start`), then constant at `end`.
    Linear { start: f64, end: f64, steps: u64 },
    /// `beta_t = end + (start - end) * exp(-t / timescale)`: an exponential
    /// approach to `end` from either side.
    Exponential {
        start: f64,
        end: f64,
        timescale: f64,
    },
}

impl BetaSchedule {
    /// A constant schedule, validated.
    pub fn constant(beta: f64) -> Result<Self, FusionError> {
        let s = Self::Constant { beta };
        s.validate()?;
        Ok(s)
    }

    /// A linear ramp from `start` to `end` over `steps` steps, validated.
    pub fn linear(start: f64, end: f64, steps: u64) -> Result<Self, FusionError> {
        let s = Self::Linear { start, end, steps };
        s.validate()?;
        Ok(s)
    }

    /// An exponential approach from `start` to `end` with time constant `timescale`, validated.
    pub fn exponential(start: f64, end: f64, timescale: f64) -> Result<Self, FusionError> {
        let s = Self::Exponential {
            start,
            end,
            timescale,
        };
        s.validate()?;
        Ok(s)
    }

    /// Checks every field: weights in `[0, 1]`, `steps >= 1`, `timescale > 0`.
    pub fn validate(&self) -> Result<(), FusionError> {
        match *self {
            Self::Constant { beta } => check_beta("beta", beta),
            Self::Linear { start, end, steps } => {
                check_beta("beta_start", start)?;
                check_beta("beta_end", end)?;
                if steps == 0 {
                    return Err(FusionError::CountOutOfRange {
                        name: "beta_steps",
                        value: 0,
                        min: 1,
                        max: usize::MAX,
                    });
                }
                Ok(())
            }
            Self::Exponential {
                start,
                end,
                timescale,
            } => {
                check_beta("beta_start", start)?;
                check_beta("beta_end", end)?;
                if !(timescale.is_finite() && timescale > 0.0) {
                    return Err(FusionError::NonPositive {
                        name: "beta_timescale",
                        value: timescale,
                    });
                }
                Ok(())
            }
        }
    }

    /// `beta_t` at step `t` (the unit of `t` is the caller's: learner updates for
    /// HI-DQN, minibatch updates for HI-PPO, as in the authors' code).
    #[must_use]
    pub fn value(&self, t: u64) -> f64 {
        match *self {
            Self::Constant { beta } => beta,
            Self::Linear { start, end, steps } => {
                let frac = (t as f64 / steps as f64).min(1.0);
                start + (end - start) * frac
            }
            Self::Exponential {
                start,
                end,
                timescale,
            } => end + (start - end) * (-(t as f64) / timescale).exp(),
        }
    }

    /// The limit `beta_star = lim_{t -> inf} beta_t`.
    #[must_use]
    pub fn limit(&self) -> f64 {
        match *self {
            Self::Constant { beta } => beta,
            Self::Linear { end, .. } | Self::Exponential { end, .. } => end,
        }
    }

    /// True when this schedule is identically zero (HI reduces to its baseline).
    #[must_use]
    pub fn is_zero(&self) -> bool {
        match *self {
            Self::Constant { beta } => beta == 0.0,
            Self::Linear { start, end, .. } | Self::Exponential { start, end, .. } => {
                start == 0.0 && end == 0.0
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn authors_hi_dqn_ramp() {
        let s = BetaSchedule::linear(0.0, 0.25, 49_750).unwrap();
        for t in [0u64, 1000, 20_000, 49_750, 100_000] {
            let authors = (t as f64 / 199_000.0).min(0.25);
            assert!((s.value(t) - authors).abs() < 1e-12, "t = {t}");
        }
    }

    #[test]
    fn is_zero_only_for_schedules_that_are_zero_throughout() {
        let lin = |a, b| BetaSchedule::linear(a, b, 100).unwrap();
        let exp = |a, b| BetaSchedule::exponential(a, b, 10.0).unwrap();
        assert!(lin(0.0, 0.0).is_zero() && exp(0.0, 0.0).is_zero());
        for (a, b) in [(0.0, 0.25), (0.25, 0.0), (0.1, 0.3)] {
            assert!(!lin(a, b).is_zero(), "linear {a} -> {b}");
            assert!(!exp(a, b).is_zero(), "exponential {a} -> {b}");
        }
        assert!(BetaSchedule::Constant { beta: 0.0 }.is_zero());
        assert!(!BetaSchedule::Constant { beta: 0.05 }.is_zero());
    }

    #[test]
    fn decreasing_ramp_and_exponential_reach_their_limit() {
        let down = BetaSchedule::linear(0.5, 0.1, 100).unwrap();
        assert_eq!(down.value(0), 0.5);
        assert!((down.value(1_000) - 0.1).abs() < 1e-12);
        let exp = BetaSchedule::exponential(0.0, 0.3, 10.0).unwrap();
        assert!((exp.value(10_000) - 0.3).abs() < 1e-9);
        assert_eq!(exp.limit(), 0.3);
    }

    #[test]
    fn invalid_schedules_name_their_field() {
        let e = BetaSchedule::linear(0.0, 1.5, 10).unwrap_err();
        assert!(e.to_string().contains("beta_end"), "{e}");
        let e = BetaSchedule::linear(0.0, 0.5, 0).unwrap_err();
        assert!(e.to_string().contains("beta_steps"), "{e}");
        let e = BetaSchedule::exponential(0.0, 0.5, -1.0).unwrap_err();
        assert!(e.to_string().contains("beta_timescale"), "{e}");
        let e = BetaSchedule::constant(-0.1).unwrap_err();
        assert!(e.to_string().contains("beta"), "{e}");
    }
}
