//! Error type of the buffer layer.

use thiserror::Error;

/// Everything that can go wrong when filling or sampling buffers.
#[derive(Debug, Error, PartialEq)]
pub enum BufferError {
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
    /// An input slice has the wrong length.
    #[error("wrong length for `{what}`: expected {expected}, got {got}")]
    Length {
        /// Which input.
        what: &'static str,
        /// Expected length.
        expected: usize,
        /// Actual length.
        got: usize,
    },
    /// The buffer holds too few transitions.
    #[error("buffer holds {len} transitions, {needed} needed")]
    NotEnoughData {
        /// Transitions stored.
        len: usize,
        /// Transitions needed.
        needed: usize,
    },
    /// The rollout buffer is full; call `reset` after the update.
    #[error("rollout buffer is full ({0} steps); call reset()")]
    Full(usize),
    /// Advantages were requested before `compute_gae`.
    #[error("advantages not computed: call compute_gae() first")]
    NotComputed,
    /// The wrong action kind was used (discrete vs continuous).
    #[error("action kind mismatch: buffer stores {expected} actions")]
    ActionKind {
        /// The kind this buffer was built for.
        expected: &'static str,
    },
}

impl BufferError {
    pub(crate) fn param(name: &'static str, value: impl ToString, allowed: &'static str) -> Self {
        Self::InvalidParam {
            name,
            value: value.to_string(),
            allowed,
        }
    }
}

pub(crate) fn check_len(what: &'static str, expected: usize, got: usize) -> Result<()> {
    if expected == got {
        Ok(())
    } else {
        Err(BufferError::Length {
            what,
            expected,
            got,
        })
    }
}

/// Result alias of this module.
pub type Result<T> = std::result::Result<T, BufferError>;
