//! The linear beta ramp of the HI agents (paper eq. 5: `beta_t` rises to
//! its limit `beta_star`), as the three keys `beta_start`, `beta_end` and
//! `beta_steps`, and its range checks as configuration errors.

use crate::config::ConfigError;
use crate::fusion::{BetaSchedule, FusionError};
use serde::{Deserialize, Serialize};

/// `beta_t = beta_start + (beta_end - beta_start) min(t / beta_steps, 1)`,
/// `t` counted in the agent's own unit (updates or minibatch updates).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BetaRamp {
    /// HI: beta at update 0.
    pub beta_start: f64,
    /// HI: beta after `beta_steps` updates (the limit beta_star).
    pub beta_end: f64,
    /// HI: updates of the linear ramp.
    pub beta_steps: u64,
}

impl BetaRamp {
    /// The ramp as a [`BetaSchedule::Linear`].
    #[must_use]
    pub fn schedule(&self) -> BetaSchedule {
        BetaSchedule::Linear {
            start: self.beta_start,
            end: self.beta_end,
            steps: self.beta_steps,
        }
    }

    /// `beta_t` at `t`.
    #[must_use]
    pub fn value(&self, t: u64) -> f64 {
        self.schedule().value(t)
    }

    /// The schedule's range checks ([`BetaSchedule::validate`]) as the
    /// configuration error of the key at fault (`beta_end`, ...).
    pub fn check_ref(&self) -> Result<(), ConfigError> {
        self.schedule().validate().map_err(|e| match e {
            FusionError::BetaOutOfRange { name, value } => ConfigError::OutOfRange {
                field: name,
                value: value.to_string(),
                allowed: "[0, 1]".into(),
            },
            FusionError::CountOutOfRange {
                name, value, min, ..
            } => ConfigError::OutOfRange {
                field: name,
                value: value.to_string(),
                allowed: format!(">= {min}"),
            },
            FusionError::NonPositive { name, value } => ConfigError::OutOfRange {
                field: name,
                value: value.to_string(),
                allowed: "> 0 and finite".into(),
            },
            other => ConfigError::OutOfRange {
                field: "beta schedule",
                value: other.to_string(),
                allowed: "beta_start and beta_end in [0, 1], beta_steps >= 1".into(),
            },
        })
    }
}
