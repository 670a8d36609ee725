//! Errors of the environment layer (`EnvError`).
//!
//! Mirrors the failures Gymnasium 1.4.0 raises (`ResetNeeded` from
//! `wrappers/common.py::OrderEnforcing`, the `action_space.contains` asserts of
//! the classic-control envs) plus the ones this crate adds on purpose: stepping
//! after the end of an episode, NaN actions, wrong action lengths.

use thiserror::Error;

/// Everything that can go wrong when building or stepping an environment.
#[derive(Debug, Error)]
pub enum EnvError {
    /// `step` was called before the first `reset` (Gymnasium: `ResetNeeded`).
    #[error("{env}: step() called before reset(); call reset() first")]
    ResetNeeded {
        /// Environment id.
        env: String,
    },
    /// `step` was called after the episode returned `terminated` or `truncated`.
    #[error(
        "{env}: step() called after the episode ended (terminated={terminated}, \
         truncated={truncated}); call reset() first"
    )]
    EpisodeEnded {
        /// Environment id.
        env: String,
        /// Whether the last step terminated.
        terminated: bool,
        /// Whether the last step was truncated.
        truncated: bool,
    },
    /// A discrete action outside `0..n`.
    #[error("{env}: discrete action {action} is out of range; allowed values are 0..{n} (0 to {max})", max = n.saturating_sub(1))]
    ActionOutOfRange {
        /// Environment id.
        env: String,
        /// The action passed.
        action: usize,
        /// Number of actions.
        n: usize,
    },
    /// A continuous action of the wrong length.
    #[error("{env}: continuous action has length {got}, expected {expected}")]
    ActionLength {
        /// Environment id.
        env: String,
        /// Length passed.
        got: usize,
        /// Length of the action space.
        expected: usize,
    },
    /// A continuous action containing NaN.
    #[error("{env}: action[{index}] is NaN; actions must be numbers")]
    NanAction {
        /// Environment id.
        env: String,
        /// Index of the first NaN component.
        index: usize,
    },
    /// A discrete action for a continuous space or the other way round.
    #[error("{env}: expected a {expected} action, got a {got} action")]
    ActionKind {
        /// Environment id.
        env: String,
        /// Kind the action space needs (`"discrete"` or `"continuous"`).
        expected: &'static str,
        /// Kind passed.
        got: &'static str,
    },
    /// `make` with an id that is not registered.
    #[error("unknown environment id {id:?}; known ids: {known}")]
    UnknownId {
        /// The id asked for.
        id: String,
        /// Comma-separated list of the registered ids.
        known: String,
    },
    /// `set_state` with a state of the wrong length or with NaN.
    #[error("{env}: invalid state: {reason}")]
    InvalidState {
        /// Environment id.
        env: String,
        /// What is wrong.
        reason: String,
    },
    /// The environment does not expose its internal state.
    #[error("{env}: {what} is not supported by this environment")]
    Unsupported {
        /// Environment id.
        env: String,
        /// Which operation.
        what: &'static str,
    },
    /// An output buffer of the wrong length was passed to a `*_into` method.
    #[error("{what}: buffer has length {got}, expected {expected}")]
    BufferLength {
        /// Which buffer.
        what: &'static str,
        /// Length passed.
        got: usize,
        /// Length needed.
        expected: usize,
    },
    /// A configuration value outside its allowed range.
    #[error("invalid {field} = {value}: allowed {allowed}")]
    InvalidConfig {
        /// Name of the field.
        field: &'static str,
        /// Value passed.
        value: String,
        /// Allowed range or values.
        allowed: &'static str,
    },
    /// `gym.make` kwargs for an environment hirl builds itself.
    #[error(
        "env kwargs (--env-kwargs) were given for {env}, which hirl builds itself and which \
         takes none: kwargs go to gym.make of a Gymnasium-bridged environment only (gym:<id> \
         and the bridged ids of `hirl list`); drop them, or run a Gymnasium env through the \
         bridge as gym:<id>"
    )]
    KwargsNotTaken {
        /// Environment id.
        env: String,
    },
    /// Reading or writing normalisation statistics failed.
    #[error("normalisation statistics file {path}: {source}")]
    Io {
        /// File path.
        path: String,
        /// Underlying error.
        #[source]
        source: std::io::Error,
    },
    /// Normalisation statistics could not be (de)serialised.
    #[error("normalisation statistics: {0}")]
    Serde(String),
    /// The bridge's Python is missing or cannot start.
    #[error(
        "Python for the Gymnasium bridge not usable ({python}): {reason}; \
         run scripts/setup-python-envs.sh (or set HIRL_PYTHON)"
    )]
    PythonNotFound {
        /// The interpreter path tried.
        python: String,
        /// Why it cannot be used.
        reason: String,
    },
    /// The bridge's Python lacks a package the environment needs.
    #[error(
        "{env}: Python package {package:?} is missing in {python}; \
         run scripts/setup-python-envs.sh"
    )]
    PythonPackageMissing {
        /// Environment id.
        env: String,
        /// The module Python could not import.
        package: String,
        /// The interpreter path.
        python: String,
    },
    /// A Gymnasium id the worker's Gymnasium does not know.
    #[error("gym:{id}: unknown Gymnasium id: {message}")]
    GymUnknownId {
        /// The id asked for.
        id: String,
        /// Gymnasium's message.
        message: String,
    },
    /// `gym.make` rejected the keyword arguments.
    #[error("{env}: invalid environment kwargs {kwargs}: {message}")]
    GymInvalidKwargs {
        /// Environment id.
        env: String,
        /// The kwargs as JSON.
        kwargs: String,
        /// What Python said.
        message: String,
    },
    /// The environment raised a Python exception.
    #[error("{env}: Python raised {exception} during {phase}: {message}")]
    GymPython {
        /// Environment id.
        env: String,
        /// Exception class name.
        exception: String,
        /// `str(exception)`.
        message: String,
        /// `init`, `reset`, `step` or `rng`.
        phase: String,
        /// The Python traceback (last frames).
        traceback: String,
    },
    /// The worker process died or broke the protocol.
    #[error("{env}: Gymnasium worker process failed ({detail}); last stderr lines:\n{stderr}")]
    GymWorkerDied {
        /// Environment id.
        env: String,
        /// Exit status or I/O error.
        detail: String,
        /// The worker's last stderr lines.
        stderr: String,
    },
    /// The MuJoCo library (for the `*-v5` tasks) could not be loaded.
    #[error(
        "MuJoCo 3.17.0 is not available ({reason}); run scripts/setup-mujoco.sh \
         (or point HIRL_MUJOCO_DIR at a folder holding lib/libmujoco.so.3.17.0)"
    )]
    MujocoUnavailable {
        /// What failed (path tried, loader message, version found).
        reason: String,
    },
    /// A Box2D task of this build's missing `box2d` feature.
    #[error(
        "{env} runs on Box2D 2.3.1, which this hirl was built without; run \
         scripts/setup-box2d.sh (it installs cmake), then build with `--features box2d` \
         (e.g. cargo run --release --features box2d -- train --env {env} ...)"
    )]
    Box2dUnavailable {
        /// Environment id.
        env: String,
    },
    /// MuJoCo rejected a model or a model lacks a body/site a task needs.
    #[error("{env}: MuJoCo model: {reason}")]
    MujocoModel {
        /// Environment id.
        env: String,
        /// The compiler's message or the missing name.
        reason: String,
    },
}
