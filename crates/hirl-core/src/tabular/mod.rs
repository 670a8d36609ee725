//! Finite MDPs and (smoothed) Bellman operators, used to check the paper's
//! claims about the Smoothed Bellman Operator (appendix "Smoothed Bellman
//! Operator": the Jensen lemma and the convergence lemma).
//!
//! - [`FiniteMdp`]: transition tensor, expected rewards, discount; a seedable
//!   random generator ([`FiniteMdp::random`]) that proptest strategies map
//!   seeds through.
//! - [`operators`]: the Bellman optimality operator `T`, the smoothed operator
//!   `T_q Q(s,a) = r(s,a) + gamma sum_s' P(s'|s,a) sum_a' q(a'|s') Q(s',a')`,
//!   value iteration, policy evaluation, and the fixed point of a smoothed
//!   operator.
//! - [`q_learning`]: tabular Q-learning with a smoothed target, a temperature
//!   schedule and Robbins-Monro step sizes `1/N(s,a)^omega`.
//!
//! Q-functions are row-major `[n_states, n_actions]` `Vec<f64>`.

mod mdp;
pub mod operators;
mod q_learning;

pub use mdp::FiniteMdp;
pub use q_learning::{
    q_learning, q_learning_observed, QLearningConfig, StepSize, TemperatureSchedule,
};

/// Errors of the tabular layer.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TabularError {
    /// A size of zero.
    #[error("{name} must be >= 1")]
    ZeroSize { name: &'static str },
    /// A parameter outside its allowed range.
    #[error("{name} = {value} is outside the allowed range {range}")]
    OutOfRange {
        name: &'static str,
        value: f64,
        range: &'static str,
    },
    /// A slice of the wrong length.
    #[error("length mismatch: {what} has length {got}, expected {expected}")]
    LengthMismatch {
        what: &'static str,
        got: usize,
        expected: usize,
    },
    /// A transition row that is not a probability vector.
    #[error("P(.|s={state}, a={action}) is not a probability vector (sum {sum})")]
    NotStochastic {
        state: usize,
        action: usize,
        sum: f64,
    },
    /// An iteration that did not converge.
    #[error("{what} did not converge within {iterations} iterations (last change {change})")]
    NotConverged {
        what: &'static str,
        iterations: usize,
        change: f64,
    },
}

/// `max |a - b|` over all entries.
pub fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).fold(0.0, |m, (x, y)| m.max((x - y).abs()))
}
