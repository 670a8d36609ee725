//! Error type of the network layer.

use thiserror::Error;

/// Everything that can go wrong when building, running, updating or
/// (de)serialising networks.
#[derive(Debug, Error)]
pub enum NnError {
    /// A constructor or function argument is outside its allowed range.
    #[error("invalid parameter `{name}` = {value}: allowed {allowed}")]
    InvalidParam {
        /// Parameter name.
        name: &'static str,
        /// Offending value, formatted.
        value: String,
        /// Human readable allowed range.
        allowed: &'static str,
    },
    /// A tensor or slice does not have the expected shape.
    #[error("shape mismatch for `{what}`: expected {expected}, got {got}")]
    Shape {
        /// What was being checked.
        what: &'static str,
        /// Expected shape or length.
        expected: String,
        /// Actual shape or length.
        got: String,
    },
    /// Two networks (or a network and an optimiser state) have different
    /// parameter layouts.
    #[error("parameter layout mismatch: {0}")]
    Layout(String),
    /// I/O failure while saving or loading.
    #[error("i/o error: {0}")]
    Io(#[from] std::io::Error),
    /// A checkpoint file is malformed.
    #[error("malformed checkpoint: {0}")]
    Format(String),
}

impl NnError {
    pub(crate) fn param(name: &'static str, value: impl ToString, allowed: &'static str) -> Self {
        Self::InvalidParam {
            name,
            value: value.to_string(),
            allowed,
        }
    }

    pub(crate) fn shape(what: &'static str, expected: impl ToString, got: impl ToString) -> Self {
        Self::Shape {
            what,
            expected: expected.to_string(),
            got: got.to_string(),
        }
    }
}

/// dfdx failed to allocate a gradient in its store (out of memory).
impl From<dfdx::tensor::CpuError> for NnError {
    fn from(e: dfdx::tensor::CpuError) -> Self {
        Self::Layout(format!("gradient allocation failed: {e:?}"))
    }
}

/// Result alias of this module.
pub type Result<T> = std::result::Result<T, NnError>;
