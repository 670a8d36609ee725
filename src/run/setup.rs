//! What a run is: its configuration ([`RunConfig`] with [`CheckpointOptions`]
//! and [`WarmStart`]), its result ([`Summary`]) and what stops it
//! ([`RunError`]). The training loops, the tracker, checkpoints and
//! `reproduce` all import these from here.

use super::eval::{EvalError, EvalOptions};
use super::progress::ProgressMode;
use crate::agent::AgentError;
use crate::buffer::BufferError;
use crate::checkpoint::CheckpointError;
use crate::env::{EnvError, EnvOptions};
use std::path::{Path, PathBuf};

/// What to run.
#[derive(Debug, Clone)]
pub struct RunConfig {
    /// Experiment name written in every CSV row.
    pub experiment: String,
    /// Gymnasium id.
    pub env: String,
    /// The run's label: the algorithm name (as in `hirl list`) for `hirl
    /// train`, a spec's run label for `reproduce`. Written as the CSV's
    /// `algo` column.
    pub label: String,
    /// The algorithm (as in `hirl list`) the agent was built with, recorded
    /// with saved networks so that `hirl eval` can rebuild the agent
    /// ([`RunConfig::new`]: the label).
    pub algo: String,
    /// The hyperparameter overrides the agent was built with, recorded
    /// likewise ([`RunConfig::new`]: none).
    pub overrides: Vec<(String, toml::Value)>,
    /// How the environments are made (`gym.make` kwargs of a bridged env).
    pub env_options: EnvOptions,
    /// Env-step budget over all environments.
    pub steps: u64,
    /// The one seed that decides everything.
    pub seed: u64,
    /// Evaluate every this many env steps (and at step 0 and at the end).
    pub eval_every: u64,
    /// Episodes per evaluation.
    pub eval_episodes: usize,
    /// How evaluation acts, its step cap, and the best networks' file.
    pub evaluation: EvalOptions,
    /// CSV output (None: no file).
    pub out: Option<PathBuf>,
    /// TensorBoard root: event files go to `<dir>/<env>__<label>__<seed>/`
    /// (None: no event files).
    pub tensorboard: Option<PathBuf>,
    /// Where progress goes.
    pub progress: ProgressMode,
    /// Checkpoints and resume (default: none).
    pub checkpoint: CheckpointOptions,
    /// Warm start from another run (default: from scratch).
    pub warm_start: WarmStart,
}

impl RunConfig {
    /// A run of `algo` on `env` for `steps` env steps with `seed`, evaluated
    /// every `eval_every` steps over 10 episodes, no CSV, no progress bar,
    /// no checkpoints.
    #[must_use]
    pub fn new(env: &str, algo: &str, steps: u64, seed: u64, eval_every: u64) -> Self {
        Self {
            experiment: "train".into(),
            env: env.into(),
            label: algo.into(),
            algo: algo.into(),
            overrides: Vec::new(),
            env_options: EnvOptions::default(),
            steps,
            seed,
            eval_every,
            eval_episodes: 10,
            evaluation: EvalOptions::default(),
            out: None,
            tensorboard: None,
            progress: ProgressMode::Off,
            checkpoint: CheckpointOptions::default(),
            warm_start: WarmStart::default(),
        }
    }

    /// What a checkpoint of this run must match.
    pub(super) fn header(&self, kind: &str) -> String {
        let kwargs = self
            .env_options
            .kwargs
            .as_ref()
            .map_or_else(|| "none".to_string(), |k| k.to_string());
        // Non-default evaluation options extend the identity; the defaults
        // add nothing, so earlier checkpoints still match.
        let eval = match self.evaluation.identity() {
            e if e.is_empty() => e,
            e => format!(" {e}"),
        };
        format!(
            "{kind} experiment={} env={} env_kwargs={kwargs} algo={} seed={} steps={} \
             eval_every={} eval_episodes={}{eval} {}",
            self.experiment,
            self.env,
            self.label,
            self.seed,
            self.steps,
            self.eval_every,
            self.eval_episodes,
            self.checkpoint.fingerprint
        )
    }
}

/// The result of a run.
#[derive(Debug, Clone, PartialEq)]
pub struct Summary {
    /// Env steps done.
    pub steps: u64,
    /// Final evaluation.
    pub eval_return_mean: f64,
    pub eval_return_std: f64,
    /// Training episodes finished.
    pub episodes: u64,
    /// Env steps per second of training (evaluation time excluded).
    pub sps: f64,
    /// Wall-clock seconds, evaluation included.
    pub wall_s: f64,
    /// Where the CSV went.
    pub csv: Option<PathBuf>,
}

impl Summary {
    /// The CLI's last line.
    pub fn final_line(&self, cfg: &RunConfig) -> String {
        format!(
            "final: env={} algo={} seed={} steps={} eval_return={:.2} +- {:.2} sps={:.0}",
            cfg.env,
            cfg.label,
            cfg.seed,
            self.steps,
            self.eval_return_mean,
            self.eval_return_std,
            self.sps
        )
    }
}

/// Errors that stop a run.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The environment failed (boxed: its Python-side variants are large).
    #[error("environment: {0}")]
    Env(Box<EnvError>),
    #[error("agent: {0}")]
    Agent(#[from] AgentError),
    #[error("buffer: {0}")]
    Buffer(#[from] BufferError),
    #[error("{0}")]
    Eval(#[from] EvalError),
    #[error("writing results: {0}")]
    Io(#[from] std::io::Error),
    #[error("{0}")]
    Checkpoint(#[from] CheckpointError),
    /// The checkpoint a run was to resume from was refused (damaged, of
    /// another run or version, or its CSV does not match it).
    #[error("cannot resume: {source}\n  {}", resume_way_on(source, file))]
    Resume {
        file: PathBuf,
        source: CheckpointError,
    },
    /// Another process holds the run's lock ([`super::lock`]): it is
    /// writing the same output.
    #[error(
        "another hirl process{} is writing {}: it holds {}; wait for it to end, \
         or write this run to another --out",
        pid.map_or_else(String::new, |p| format!(" (pid {p})")),
        output.display(),
        super::lock::lock_path(output).display()
    )]
    Busy { output: PathBuf, pid: Option<u32> },
    /// The run reached `stop_at` and left a checkpoint to resume from.
    #[error("paused at env step {step}; resume from {}", checkpoint.display())]
    Paused { step: u64, checkpoint: PathBuf },
    /// A SIGTERM or SIGUSR1 stopped the run at a safe point, after saving
    /// a checkpoint there (none when the run has no checkpoint file).
    #[error("stopped by {signal} at env step {step}; {}", match checkpoint {
        Some(c) => format!("checkpoint {}", c.display()),
        None => "no checkpoint (the run has no --out or --checkpoint file)".into(),
    })]
    Interrupted {
        signal: super::signal::Signal,
        step: u64,
        checkpoint: Option<PathBuf>,
    },
}

/// What to do about a refused resume: a checkpoint of other settings
/// resumes with those; anything else (damage, another format) only starts
/// again.
fn resume_way_on(source: &CheckpointError, file: &Path) -> String {
    let cause = match source {
        CheckpointError::InFile { error, .. } => error.as_ref(),
        other => other,
    };
    let again = format!(
        "delete {} (and the CSV's .partial beside it) to start the run again from step 0",
        file.display()
    );
    match cause {
        CheckpointError::Mismatch { .. } => {
            format!("resume it with the settings that wrote it, or {again}")
        }
        _ => again,
    }
}

impl From<EnvError> for RunError {
    fn from(e: EnvError) -> Self {
        RunError::Env(Box::new(e))
    }
}

/// When and where a run checkpoints.
#[derive(Debug, Clone, Default)]
pub struct CheckpointOptions {
    /// Save every this many env steps (0: never).
    pub every: u64,
    /// The checkpoint file; `None`: `<csv>.ckpt` next to the CSV.
    pub path: Option<PathBuf>,
    /// Resume from the checkpoint file if it exists (otherwise start afresh).
    pub resume: bool,
    /// Keep the checkpoint once the run is complete (default: delete it).
    pub keep: bool,
    /// Stop once this many env steps are done, leaving a checkpoint to
    /// resume from (a budget in pieces, e.g. under a cluster's time limit);
    /// the run returns [`RunError::Paused`](super::RunError::Paused).
    pub stop_at: Option<u64>,
    /// Anything else that must match for a resume ([`launch::prepare`]
    /// sets every resolved hyperparameter and the warm-start inputs);
    /// checked with the experiment, env, env kwargs, algorithm, seed and
    /// budget.
    ///
    /// [`launch::prepare`]: super::launch::prepare
    pub fingerprint: String,
}

impl CheckpointOptions {
    /// The checkpoint file for a run whose CSV goes to `out`.
    pub fn file(&self, out: Option<&Path>) -> Option<PathBuf> {
        self.path.clone().or_else(|| out.map(checkpoint_path))
    }
}

/// The numerics of this build, a declared compatibility for resumes: a
/// checkpoint resumes only in a build with the same value (it is part of
/// every run's checkpoint identity). Change it with any change that moves a
/// run's numbers (a matrix kernel, a layer op, an environment's dynamics,
/// an agent's update); a change shown to keep every CSV bit for bit (a run
/// recomputed by both builds) leaves it, so that rebuilding to fix a typo
/// does not strand a checkpoint. `hirl reproduce` also checks the build
/// itself through the results folder's manifest.
pub const NUMERICS: &str = "2026-12-24";

/// Key-value pairs as one `key=value` string (in order), for
/// [`CheckpointOptions::fingerprint`].
pub fn fingerprint<'a>(pairs: impl IntoIterator<Item = (&'a String, &'a toml::Value)>) -> String {
    let kv: Vec<String> = pairs.into_iter().map(|(k, v)| format!("{k}={v}")).collect();
    kv.join(" ")
}

/// `<csv>.ckpt`.
pub fn checkpoint_path(csv: &Path) -> PathBuf {
    let mut s = csv.as_os_str().to_owned();
    s.push(".ckpt");
    PathBuf::from(s)
}

/// How a run starts when it does not start from scratch.
#[derive(Debug, Clone, Default)]
pub struct WarmStart {
    /// Load the networks (online and target) saved by another run's
    /// `save_networks` before training; the optimiser, buffers, schedules and
    /// HI layer start fresh, as in the authors' `load_model`.
    pub init_from: Option<PathBuf>,
    /// Fit the HI concepts on these states (`n * obs_dim`) before the first
    /// step instead of on the agent's own warm-up (`concept_source = "expert"`).
    pub concept_states: Option<Vec<f32>>,
    /// Save the final networks here (for other runs' `init_from`).
    pub save_networks: Option<PathBuf>,
}
