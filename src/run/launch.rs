//! One library path from a run request to a checked run, used by `hirl
//! train` and by every run of `hirl reproduce`: the environment, algorithm,
//! overrides, budget, evaluation and checkpoint settings are checked, warm
//! starts are loaded (a network of another shape is a configuration error)
//! and expert states collected, all before the first training step.
//!
//! ```no_run
//! use hirl::run::launch::{prepare, RunRequest};
//! let run = prepare(RunRequest::new("CartPole-v1", "hi-dqn", 50_000, 123)).unwrap();
//! let summary = run.train().unwrap();
//! println!("{}", summary.eval_return_mean);
//! ```

use super::eval::EvalOptions;
use super::lock::RunLock;
use super::progress::ProgressMode;
use super::resume::expert_states;
use super::setup::{fingerprint, CheckpointOptions, RunConfig, RunError, Summary, WarmStart};
use super::train::train;
use crate::agent::{self, AgentError, AnyAgent, BuildError};
use crate::config::ConfigError;
use crate::env::{self, EnvError, EnvOptions};
use std::path::{Path, PathBuf};

/// HI concepts fitted on another policy's states (`concept_source = "expert"`).
#[derive(Debug, Clone)]
pub struct ConceptsFrom {
    /// Networks saved by the source run (`save_networks`).
    pub networks: PathBuf,
    /// The source run's algorithm (builds the policy the networks load into).
    pub algo: String,
    /// The source run's overrides (its network shapes).
    pub overrides: Vec<(String, toml::Value)>,
    /// States to collect (the authors used 10,000).
    pub states: usize,
}

/// Everything a single run is asked to do.
#[derive(Debug, Clone)]
pub struct RunRequest {
    /// Experiment name written in every CSV row.
    pub experiment: String,
    /// Environment id.
    pub env: String,
    /// Algorithm name (`hirl list`).
    pub algo: String,
    /// The run's label in results (default: the algorithm name).
    pub label: Option<String>,
    /// Hyperparameter overrides, applied in order.
    pub overrides: Vec<(String, toml::Value)>,
    /// `gym.make` kwargs of a bridged environment (a JSON object).
    pub env_kwargs: Option<serde_json::Value>,
    /// Env-step budget over all environments.
    pub steps: u64,
    /// The one seed.
    pub seed: u64,
    /// Evaluate every this many env steps.
    pub eval_every: u64,
    /// Episodes per evaluation.
    pub eval_episodes: usize,
    /// How evaluation acts, its step cap, and the best networks' file.
    pub evaluation: EvalOptions,
    /// CSV output.
    pub out: Option<PathBuf>,
    /// TensorBoard root (event files in `<dir>/<env>__<label>__<seed>/`).
    pub tensorboard: Option<PathBuf>,
    /// Where progress goes.
    pub progress: ProgressMode,
    /// Checkpoints (the fingerprint is set from the resolved
    /// hyperparameters and the warm-start inputs).
    pub checkpoint: CheckpointOptions,
    /// Start from these networks (another run's `save_networks`).
    pub init_from: Option<PathBuf>,
    /// Save the final networks here.
    pub save_networks: Option<PathBuf>,
    /// Fit HI concepts on another policy's states.
    pub concepts_from: Option<ConceptsFrom>,
}

impl RunRequest {
    /// `algo` on `env` for `steps` env steps with `seed`: evaluation every
    /// 5,000 steps over 10 episodes, no CSV, no progress bar, no
    /// checkpoints, from scratch (the CLI's defaults).
    #[must_use]
    pub fn new(env: &str, algo: &str, steps: u64, seed: u64) -> Self {
        Self {
            experiment: "train".into(),
            env: env.into(),
            algo: algo.into(),
            label: None,
            overrides: Vec::new(),
            env_kwargs: None,
            steps,
            seed,
            eval_every: 5_000,
            eval_episodes: 10,
            evaluation: EvalOptions::default(),
            out: None,
            tensorboard: None,
            progress: ProgressMode::Off,
            checkpoint: CheckpointOptions::default(),
            init_from: None,
            save_networks: None,
            concepts_from: None,
        }
    }
}

/// Why a request did not become a run.
#[derive(Debug, thiserror::Error)]
pub enum LaunchError {
    /// A bad request (the CLI exits with status 2): nothing ran.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// A failure while preparing (e.g. collecting expert states; status 1).
    #[error(transparent)]
    Run(#[from] RunError),
}

impl From<BuildError> for LaunchError {
    fn from(e: BuildError) -> Self {
        match e {
            BuildError::Config(e) | BuildError::Agent(AgentError::Config(e)) => Self::Config(e),
            BuildError::Agent(e) => Self::Run(RunError::Agent(e)),
        }
    }
}

/// A checked run, ready to train.
pub struct PreparedRun {
    /// What the loop runs.
    pub config: RunConfig,
    /// The agent, warm-started if the request said so.
    pub agent: AnyAgent,
    /// The run's lock (a run with an output file), held until training ends.
    lock: Option<RunLock>,
    /// What the settings make of the run that the user may not mean.
    warnings: Vec<String>,
}

impl PreparedRun {
    /// Settings that are valid but leave part of the run idle: a budget
    /// that ends before `learning_starts` (no gradient step) or before the
    /// HI concept warm-up (concepts never fitted, so never used).
    #[must_use]
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }

    /// Trains to the end (or to `stop_at`), then releases the run's lock.
    pub fn train(self) -> Result<Summary, RunError> {
        let summary = train(&self.config, self.agent);
        drop(self.lock);
        summary
    }
}

/// Takes the lock of the run writing `output`, or says who holds it.
pub fn lock_run(output: &Path) -> Result<RunLock, RunError> {
    RunLock::try_acquire(output)?.ok_or_else(|| RunError::Busy {
        output: output.to_path_buf(),
        pid: RunLock::holder(output),
    })
}

/// The environment's spec; an unknown id, bad kwargs or a simulator whose
/// set-up is missing is a configuration error, a simulator that fails to
/// start (worker crash, model error) a run error.
pub(super) fn env_spec(id: &str, opts: &EnvOptions) -> Result<env::EnvSpec, LaunchError> {
    match env::spec_with(id, opts) {
        Ok(spec) => Ok(spec),
        Err(EnvError::UnknownId { .. }) => Err(ConfigError::UnknownEnv { id: id.into() }.into()),
        Err(EnvError::GymUnknownId {
            id: gym_id,
            message,
        }) => {
            let python = env::gym::python::python_path();
            let gym_id = gym_id.strip_prefix("gym:").unwrap_or(&gym_id);
            Err(ConfigError::Env(format!(
                "the Gymnasium id `{gym_id}` of `{id}` is not registered in the bridge's \
                 Python {} ({}); list the ids it has with `{} -c \"import gymnasium; \
                 print(*gymnasium.registry)\"`, or set HIRL_PYTHON to a Python whose \
                 Gymnasium registers it",
                python.display(),
                message.trim_end_matches('.'),
                python.display()
            ))
            .into())
        }
        Err(
            e @ (EnvError::GymInvalidKwargs { .. }
            | EnvError::InvalidConfig { .. }
            | EnvError::KwargsNotTaken { .. }
            | EnvError::PythonNotFound { .. }
            | EnvError::PythonPackageMissing { .. }
            | EnvError::MujocoUnavailable { .. }
            | EnvError::Box2dUnavailable { .. }),
        ) => Err(ConfigError::Env(e.to_string()).into()),
        Err(e) => Err(RunError::from(e).into()),
    }
}

/// [`PreparedRun::warnings`] of a budget of `steps` with the resolved
/// hyperparameters `params`; `warm_up`: the run fits its concepts on its
/// own first `concept_warmup` steps (an HI agent without an expert).
fn budget_warnings(steps: u64, params: &toml::Table, warm_up: bool) -> Vec<String> {
    let count = |key: &str| params.get(key).and_then(toml::Value::as_integer);
    let mut out = Vec::new();
    if let Some(starts) = count("learning_starts").filter(|&n| steps as i128 <= n as i128) {
        out.push(format!(
            "the budget of {steps} env steps does not go past learning_starts = {starts}: the agent \
             acts without learning and takes no gradient step (raise --steps, or lower it with \
             --set learning_starts=N)"
        ));
    }
    let warmup = count("concept_warmup").filter(|_| warm_up);
    if let Some(warmup) = warmup.filter(|&n| steps as i128 <= n as i128) {
        out.push(format!(
            "the budget of {steps} env steps does not go past the HI concept warm-up, \
             concept_warmup = {warmup}: the concepts are never fitted and the HI target is never \
             used (raise --steps, or lower it with --set concept_warmup=N)"
        ));
    }
    out
}

fn at_least_one(field: &'static str, value: u64) -> Result<(), ConfigError> {
    crate::config::check(value >= 1, field, value, ">= 1")
}

/// What, beyond the [`RunConfig`], decides a run's result: the build's
/// declared numerics ([`super::setup::NUMERICS`]), every resolved
/// hyperparameter, and the warm-start inputs (the CRC-32C of each networks
/// file, the expert's algorithm, overrides and state count).
fn identity(
    algo: &agent::Algorithm,
    spec: &env::EnvSpec,
    req: &RunRequest,
) -> Result<String, ConfigError> {
    let digest = |what: &str, path: &std::path::Path| {
        std::fs::read(path)
            .map(|b| format!("{what}=crc32c:{:08x}", crc32c::crc32c(&b)))
            .map_err(|e| ConfigError::File {
                path: path.display().to_string(),
                message: format!("{what}: {e}"),
            })
    };
    let mut parts = vec![
        format!("numerics={}", super::setup::NUMERICS),
        fingerprint(&algo.resolved(spec, &req.overrides)?),
    ];
    if let Some(f) = &req.init_from {
        parts.push(digest("init_from", f)?);
    }
    if let Some(c) = &req.concepts_from {
        parts.push(digest("concepts_from", &c.networks)?);
        parts.push(format!(
            "concepts_algo={} concepts_set=[{}] concepts_states={}",
            c.algo,
            fingerprint(c.overrides.iter().map(|(k, v)| (k, v))),
            c.states
        ));
    }
    Ok(parts.join(" "))
}

/// Checks `req`, takes its run's lock ([`lock_run`]; an output file only)
/// and builds its agent; nothing trains yet.
pub fn prepare(req: RunRequest) -> Result<PreparedRun, LaunchError> {
    prepare_holding(req, None)
}

/// [`prepare`] of a run whose lock the caller holds already (`lock`;
/// `None`: take it here).
pub fn prepare_holding(req: RunRequest, lock: Option<RunLock>) -> Result<PreparedRun, LaunchError> {
    let env_options = EnvOptions {
        kwargs: req.env_kwargs.clone(),
        evaluation: false,
    };
    let spec = env_spec(&req.env, &env_options)?;
    at_least_one("steps", req.steps)?;
    at_least_one("eval_every", req.eval_every)?;
    at_least_one("eval_episodes", req.eval_episodes as u64)?;
    req.evaluation.check()?;
    let algo = agent::algorithm(&req.algo)?;
    algo.check(&spec, &req.overrides)?;
    if spec.observation_shape.len() > 1 && !algo.images {
        return Err(ConfigError::ImageObservations {
            algo: algo.name.into(),
            env: spec.id.clone(),
            shape: spec.observation_shape.clone(),
        }
        .into());
    }
    let concept_file = req.concepts_from.as_ref().map(|c| &c.networks);
    for (what, file) in [
        ("init_from", &req.init_from),
        ("concepts_from", &concept_file.cloned()),
    ] {
        if let Some(f) = file.as_ref().filter(|f| !f.is_file()) {
            return Err(ConfigError::File {
                path: f.display().to_string(),
                message: format!("{what}: no such file"),
            }
            .into());
        }
    }
    let checkpoint = CheckpointOptions {
        fingerprint: identity(algo, &spec, &req)?,
        ..req.checkpoint.clone()
    };
    let ckpt_file = checkpoint.file(req.out.as_deref());
    if (checkpoint.every > 0 || checkpoint.resume || checkpoint.stop_at.is_some())
        && ckpt_file.is_none()
    {
        return Err(ConfigError::OutOfRange {
            field: "checkpoint",
            value: "no file".into(),
            allowed: "--checkpoint FILE or --out FILE (the checkpoint goes to FILE.ckpt)".into(),
        }
        .into());
    }
    if let Some(c) = &req.concepts_from {
        if !algo.is_hi() {
            return Err(ConfigError::OutOfRange {
                field: "concepts_from",
                value: format!("with algorithm {}", algo.name),
                allowed: "an HI algorithm (it fits the concepts)".into(),
            }
            .into());
        }
        agent::check(&c.algo, &spec, &c.overrides)?;
    }
    let warnings = budget_warnings(
        req.steps,
        &algo.resolved(&spec, &req.overrides)?,
        algo.is_hi() && req.concepts_from.is_none(),
    );
    let mut agent = algo.build(&spec, &req.overrides, req.steps, req.seed)?;
    if let Some(file) = &req.init_from {
        // Networks of another shape are a configuration error: check now.
        super::networks::load(agent.learner_mut(), file).map_err(|e| ConfigError::File {
            path: file.display().to_string(),
            message: format!("init_from into `{}`: {e}", algo.name),
        })?;
    }
    let mut warm_start = WarmStart {
        init_from: req.init_from.clone(),
        concept_states: None,
        save_networks: req.save_networks.clone(),
    };
    // From here on the run's files are read: one process at a time.
    let output = req.out.clone().or_else(|| ckpt_file.clone());
    let lock = match (lock, output) {
        (Some(l), _) => Some(l),
        (None, Some(out)) => Some(lock_run(&out)?),
        (None, None) => None,
    };
    // A resumed run has its concepts in the checkpoint already.
    let resuming = checkpoint.resume && ckpt_file.is_some_and(|f| f.is_file());
    if let (Some(c), false) = (&req.concepts_from, resuming) {
        let teacher = agent::build(&c.algo, &spec, &c.overrides, req.steps, req.seed)?;
        let states = expert_states(teacher, &req.env, &c.networks, c.states, req.seed)?;
        warm_start.concept_states = Some(states);
    }
    let config = RunConfig {
        experiment: req.experiment,
        env: req.env,
        env_options,
        label: req.label.unwrap_or_else(|| algo.name.to_string()),
        algo: algo.name.to_string(),
        overrides: req.overrides,
        steps: req.steps,
        seed: req.seed,
        eval_every: req.eval_every,
        eval_episodes: req.eval_episodes,
        evaluation: req.evaluation,
        out: req.out,
        tensorboard: req.tensorboard,
        progress: req.progress,
        checkpoint,
        warm_start,
    };
    Ok(PreparedRun {
        config,
        agent,
        lock,
        warnings,
    })
}
