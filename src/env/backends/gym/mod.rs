//! The Gymnasium bridge: environments whose copies live in Python worker
//! processes running Gymnasium 1.4.0 (and MetaDrive, ALE), stepped from Rust
//! over a compact binary pipe protocol.
//!
//! - [`GymConfig`]: what to run (a Gymnasium id plus `gym.make` kwargs, or a
//!   paper preset from [`paper`]), with [`GymConfig::make`] for one
//!   [`GymEnv`] (an [`Env`](crate::env::Env)) and [`GymConfig::make_vec`]
//!   for a [`VecEnv`](crate::env::VecEnv) whose copies are all stepped with
//!   one message per step and autoreset inside the worker (Gymnasium's
//!   same-step autoreset, the true final observation handed back).
//! - Python is `HIRL_PYTHON`, else `<repo>/.venv-envs/bin/python`
//!   ([`python`]); `scripts/setup-python-envs.sh` makes that venv. Errors
//!   name the script when Python or a package is missing.
//! - Spaces are read from the worker: `Discrete` and `Box` (uint8 image
//!   boxes travel as bytes and are widened to f32 here; the shape is
//!   [`GymEnv::observation_shape`]).
//! - Checkpoints: a copy's RNG is its NumPy `PCG64`
//!   (`env.unwrapped.np_random`), carried as the crate's [`Pcg64`]; with the
//!   `VecEnv` tape (reset seed + actions), a restored run continues exactly.
//!   ALE keeps its own RNG inside the emulator, so Atari envs refuse
//!   checkpoints.
//!
//! See docs/bridge.md for the protocol, the paper presets and measured speeds.

mod batch;
mod env;
pub mod paper;
mod pin;
pub mod python;
mod vec;
mod wire;
mod worker;

use serde_json::{Map, Value};

pub use env::GymEnv;
pub use paper::{paper_config, paper_envs, PaperEnv};
pub use pin::Pinning;

pub(crate) use batch::GymBatch;

use crate::env::{EnvError, VecEnv};

/// Pinning used when neither [`GymConfig::pinning`] nor `HIRL_GYM_PIN` says
/// otherwise (chosen from the measurements in docs/bridge.md).
pub const DEFAULT_PINNING: Pinning = Pinning::Auto;

/// Which worker-side environment to build.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WorkerKind {
    /// `gym.make(id, **kwargs)`.
    Gym,
    /// An ALE v5 game with XuanCe's PPO preprocessing (see [`paper`]);
    /// `train` selects episodic life and sign-clipped rewards.
    Atari {
        /// Training variant (`true`) or evaluation variant (`false`).
        train: bool,
    },
    /// `MetaDriveEnv(config)`, one per worker process.
    MetaDrive,
}

/// What a bridged environment runs.
#[derive(Debug, Clone, PartialEq)]
#[must_use]
pub struct GymConfig {
    id: String,
    name: String,
    kind: WorkerKind,
    kwargs: Map<String, Value>,
    options: Map<String, Value>,
    pinning: Option<Pinning>,
    spread: bool,
    python: Option<std::path::PathBuf>,
}

impl GymConfig {
    /// `gym.make(id, **kwargs)`; the env reports the id `gym:<id>`.
    ///
    /// `kwargs` must be a JSON object (or `None`/`null`); anything else is
    /// [`EnvError::GymInvalidKwargs`] at once. Keyword arguments that
    /// `gym.make` rejects are the same error when the env is made.
    pub fn new(id: &str, kwargs: Option<&Value>) -> Result<Self, EnvError> {
        let kwargs = match kwargs {
            None | Some(Value::Null) => Map::new(),
            Some(Value::Object(m)) => m.clone(),
            Some(other) => {
                return Err(EnvError::GymInvalidKwargs {
                    env: format!("gym:{id}"),
                    kwargs: other.to_string(),
                    message: "kwargs must be a JSON object such as {\"continuous\": true}".into(),
                })
            }
        };
        if id.trim().is_empty() {
            return Err(EnvError::GymUnknownId {
                id: id.to_string(),
                message: "empty id".into(),
            });
        }
        Ok(Self {
            id: id.to_string(),
            name: format!("gym:{id}"),
            kind: WorkerKind::Gym,
            kwargs,
            options: Map::new(),
            pinning: None,
            spread: false,
            python: None,
        })
    }

    /// The bridge config of a registry id: a paper id from [`paper_envs`]
    /// (its preset, `kwargs` added on top: `gym.make` keywords, or MetaDrive
    /// config keys) or `gym:<gymnasium id>`; `Ok(None)` for any other id
    /// (a native env). Bad kwargs are [`EnvError::GymInvalidKwargs`].
    pub fn for_id(id: &str, kwargs: Option<&Value>) -> Result<Option<Self>, EnvError> {
        if let Some(gym_id) = id.strip_prefix("gym:") {
            return Self::new(gym_id, kwargs).map(Some);
        }
        if !paper_envs().iter().any(|e| e.id == id) {
            return Ok(None);
        }
        let extra = Self::new(id, kwargs)?.kwargs;
        let mut cfg = paper_config(id)?;
        cfg.kwargs.extend(extra);
        Ok(Some(cfg))
    }

    /// Parses `kwargs` from a JSON string (the CLI's `--env-kwargs`).
    pub fn with_kwargs_str(id: &str, kwargs: &str) -> Result<Self, EnvError> {
        let v: Value = serde_json::from_str(kwargs).map_err(|e| EnvError::GymInvalidKwargs {
            env: format!("gym:{id}"),
            kwargs: kwargs.to_string(),
            message: format!("not JSON: {e}"),
        })?;
        Self::new(id, Some(&v))
    }

    /// The id the env reports (`Env::id`).
    pub fn name_as(mut self, name: &str) -> Self {
        self.name = name.to_string();
        self
    }

    /// Where the worker processes run (default [`DEFAULT_PINNING`], or `HIRL_GYM_PIN`).
    pub fn pinning(mut self, p: Pinning) -> Self {
        self.pinning = Some(p);
        self
    }

    /// Spreads the copies over one worker per core, to step in parallel
    /// (for envs whose step costs far more than a pipe round trip: Atari's
    /// emulator and frame processing, CarRacing's rendering). The copies
    /// then span several workers, and [`Pinning::Auto`] pins nothing (not
    /// even one copy's worker), so the agent's threads get every core too.
    /// Results do not change: each copy keeps its own seed and RNG.
    pub fn spread_over_cores(mut self) -> Self {
        self.spread = true;
        self
    }

    /// The Python interpreter to run (default: [`python::python_path`]).
    pub fn python(mut self, path: impl Into<std::path::PathBuf>) -> Self {
        self.python = Some(path.into());
        self
    }

    /// Selects the worker-side environment.
    pub fn kind(mut self, kind: WorkerKind) -> Self {
        self.kind = kind;
        self
    }

    /// Sets a worker option (presets use these; e.g. Atari `noop_max`, `fire`).
    pub fn option(mut self, key: &str, value: Value) -> Self {
        self.options.insert(key.to_string(), value);
        self
    }

    /// Adds or replaces one `gym.make` / MetaDrive config keyword.
    pub fn kwarg(mut self, key: &str, value: Value) -> Self {
        self.kwargs.insert(key.to_string(), value);
        self
    }

    /// For Atari presets, the evaluation variant (`true`: whole games, raw
    /// rewards) or the training one (`false`, the default). Other kinds are
    /// unchanged: they have no training-only modification.
    pub fn evaluation(mut self, eval: bool) -> Self {
        if let WorkerKind::Atari { .. } = self.kind {
            self.kind = WorkerKind::Atari { train: !eval };
        }
        self
    }

    /// The Gymnasium id (or MetaDrive map id) run by the worker.
    #[must_use]
    pub fn gym_id(&self) -> &str {
        &self.id
    }

    /// The id the env reports.
    #[must_use]
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The kwargs.
    #[must_use]
    pub fn kwargs(&self) -> &Map<String, Value> {
        &self.kwargs
    }

    /// The worker kind.
    #[must_use]
    pub fn worker_kind(&self) -> WorkerKind {
        self.kind
    }

    /// The pinning in force; [`Pinning::Auto`] pins nothing for spread
    /// envs, even with one copy (an evaluation env), since pinning the
    /// calling thread would also confine the agent's threads to one core.
    pub(crate) fn pinning_value(&self) -> Pinning {
        match self
            .pinning
            .unwrap_or_else(|| Pinning::from_env(DEFAULT_PINNING))
        {
            Pinning::Auto if self.spread => Pinning::Off,
            p => p,
        }
    }

    pub(crate) fn python_value(&self) -> Result<std::path::PathBuf, EnvError> {
        match &self.python {
            Some(p) if p.exists() => Ok(p.clone()),
            Some(p) => Err(EnvError::PythonNotFound {
                python: p.display().to_string(),
                reason: "no such file".into(),
            }),
            None => python::find_python(),
        }
    }

    /// Copies each worker holds, of `n`.
    pub(crate) fn copies_per_worker(&self, n: usize) -> usize {
        match self.kind {
            WorkerKind::MetaDrive => 1,
            _ if self.spread => {
                let cores = std::thread::available_parallelism().map_or(1, |c| c.get());
                n.div_ceil(cores)
            }
            _ => usize::MAX,
        }
    }

    pub(crate) fn init_json(&self, copies: usize) -> String {
        let mut options = self.options.clone();
        let kind = match self.kind {
            WorkerKind::Gym => "gym",
            WorkerKind::Atari { train } => {
                options.insert("train".into(), Value::Bool(train));
                "atari"
            }
            WorkerKind::MetaDrive => "metadrive",
        };
        serde_json::json!({
            "kind": kind,
            "id": self.id,
            "kwargs": self.kwargs,
            "options": options,
            "copies": copies,
        })
        .to_string()
    }

    /// One copy as an [`Env`](crate::env::Env) (starts a worker).
    pub fn make(&self) -> Result<GymEnv, EnvError> {
        GymEnv::start(self)
    }

    /// `n` copies as a [`VecEnv`] (one worker for all, or one per copy for MetaDrive).
    pub fn make_vec(&self, n: usize) -> Result<VecEnv, EnvError> {
        VecEnv::from_backend(Box::new(vec::Bridged(GymBatch::start(self, n)?)))
    }

    /// Starts the env once and closes it: the up-front check for bad ids
    /// and kwargs ([`EnvError::GymInvalidKwargs`], [`EnvError::GymUnknownId`]).
    pub fn check(&self) -> Result<(), EnvError> {
        GymBatch::start(self, 1).map(drop)
    }
}
