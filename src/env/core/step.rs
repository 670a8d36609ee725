//! The values that cross the [`Env`](super::Env) interface: the [`Action`]
//! passed to a step and what the step returns ([`Step`], and
//! [`StepOutcome`], its allocation-free part).

/// An action passed to [`Env::step`](super::Env::step).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Action<'a> {
    /// An index into a `Discrete` space.
    Discrete(usize),
    /// A vector for a `Box` space (float32 like Gymnasium's action dtype).
    Continuous(&'a [f32]),
}

impl Action<'_> {
    /// `"discrete"` or `"continuous"`.
    #[must_use]
    pub fn kind(&self) -> &'static str {
        match self {
            Action::Discrete(_) => "discrete",
            Action::Continuous(_) => "continuous",
        }
    }
}

/// Reward and end flags of one step (the allocation-free part of [`Step`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepOutcome {
    /// Reward of the step.
    pub reward: f64,
    /// The MDP reached a terminal state (do not bootstrap).
    pub terminated: bool,
    /// The episode was cut by a time limit (bootstrap from the final obs).
    pub truncated: bool,
}

impl StepOutcome {
    /// `terminated || truncated`.
    #[must_use]
    pub fn done(&self) -> bool {
        self.terminated || self.truncated
    }
}

/// Result of [`Env::step`](super::Env::step): Gymnasium's `(obs, reward, terminated, truncated)`.
#[derive(Debug, Clone, PartialEq)]
pub struct Step {
    /// Observation after the step.
    pub obs: Vec<f32>,
    /// Reward of the step.
    pub reward: f64,
    /// The MDP reached a terminal state.
    pub terminated: bool,
    /// The episode was cut by a time limit.
    pub truncated: bool,
}

impl Step {
    /// `terminated || truncated`.
    #[must_use]
    pub fn done(&self) -> bool {
        self.terminated || self.truncated
    }
}
