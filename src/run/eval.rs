//! Evaluation (docs/evaluation.md): mean undiscounted return of N episodes of
//! the deterministic policy on a separate environment instance, seeded from
//! the run seed, with observations normalised by the training statistics
//! (frozen: evaluation never updates them). [`EvalOptions`] change how it
//! acts (the exploration policy), cut long episodes and keep the best
//! evaluation's networks; a [`Watch`] sees every step (the progress bar, a
//! video).

use crate::agent::{Actions, AgentError, Policy};
use crate::config::ConfigError;
use crate::env::{make_with, Action, Env, EnvError, EnvOptions, Pcg64};
use std::path::PathBuf;

/// Offset of the evaluation env's seed from the run seed.
pub const EVAL_SEED_OFFSET: u64 = 10_000;

/// How evaluation acts and what it keeps; the defaults are the protocol's.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct EvalOptions {
    /// Act with the exploration policy (sampled actions; epsilon-greedy at
    /// the current rate for the DQN family; noisy actions for TD3 and DDPG)
    /// instead of the deterministic one. Its draws come from the agent's
    /// exploration stream, so a run with it trains differently after its
    /// first evaluation (as in SB3 and XuanCe, whose evaluations draw from
    /// the training RNG too).
    pub stochastic: bool,
    /// Cut an evaluation episode after this many env steps (its return so
    /// far counts); `None`: the env's own time limit only.
    pub max_steps: Option<u64>,
    /// Keep the networks of the best evaluation so far in this file
    /// (written when an evaluation beats every earlier one).
    pub save_best: Option<PathBuf>,
}

impl EvalOptions {
    /// Checks the options (a step cap of at least 1).
    pub fn check(&self) -> Result<(), ConfigError> {
        match self.max_steps {
            Some(n) => crate::config::check(n >= 1, "eval_max_steps", n, ">= 1"),
            None => Ok(()),
        }
    }

    /// What these options add to a run's identity: nothing for the
    /// defaults, so checkpoints of runs without them read as before.
    #[must_use]
    pub fn identity(&self) -> String {
        let mut parts = Vec::new();
        if self.stochastic {
            parts.push("eval_stochastic=true".to_string());
        }
        if let Some(n) = self.max_steps {
            parts.push(format!("eval_max_steps={n}"));
        }
        if self.save_best.is_some() {
            parts.push("save_best=true".to_string());
        }
        parts.join(" ")
    }
}

/// How an evaluation episode ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EpisodeEnd {
    /// The MDP terminated (Atari in evaluation: the game is over).
    Terminated,
    /// The env's time limit truncated it.
    Truncated,
    /// [`EvalOptions::max_steps`] cut it.
    Capped,
}

impl EpisodeEnd {
    /// `terminated`, `truncated` or `capped`.
    #[must_use]
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Terminated => "terminated",
            Self::Truncated => "truncated",
            Self::Capped => "capped",
        }
    }
}

/// One evaluation episode.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Episode {
    /// Undiscounted return of the raw rewards.
    pub ret: f64,
    /// Env steps.
    pub len: u64,
    /// How it ended.
    pub end: EpisodeEnd,
}

/// Where an evaluation's episodes come from: the evaluation env's pending
/// first seed, or its RNG before the evaluation's first reset. Saved with
/// networks, it lets `hirl eval` replay the evaluation that scored them.
#[derive(Debug, Clone, PartialEq)]
pub enum EvalStart {
    /// The first evaluation: its first reset takes this seed.
    Seed(u64),
    /// A later one: the first reset continues this RNG.
    Rng(Pcg64),
}

impl EvalStart {
    /// `{"seed": s}` or `{"rng": {"state", "inc", "buffered"}}` (128-bit
    /// numbers as decimal strings).
    #[must_use]
    pub fn to_json(&self) -> serde_json::Value {
        match self {
            Self::Seed(s) => serde_json::json!({ "seed": s }),
            Self::Rng(r) => serde_json::json!({ "rng": {
                "state": r.state().to_string(),
                "inc": r.increment().to_string(),
                "buffered": r.buffered(),
            }}),
        }
    }

    /// Reads [`EvalStart::to_json`]'s form.
    pub fn from_json(v: &serde_json::Value) -> Option<Self> {
        if let Some(s) = v.get("seed").and_then(serde_json::Value::as_u64) {
            return Some(Self::Seed(s));
        }
        let r = v.get("rng")?;
        let big = |k: &str| r.get(k)?.as_str()?.parse::<u128>().ok();
        let buffered = match r.get("buffered") {
            Some(serde_json::Value::Null) | None => None,
            Some(b) => Some(u32::try_from(b.as_u64()?).ok()?),
        };
        Some(Self::Rng(Pcg64::from_parts(
            big("state")?,
            big("inc")?,
            buffered,
        )))
    }
}

/// One evaluation of a run, recorded with the networks it scored: the env
/// step, the episodes, the result and where its episodes came from.
#[derive(Debug, Clone, PartialEq)]
pub struct SavedEvaluation {
    /// Env step of the evaluation.
    pub step: u64,
    /// Episodes played.
    pub episodes: usize,
    /// Mean and (population) std of their returns.
    pub return_mean: f64,
    pub return_std: f64,
    /// Whether it acted with the exploration policy.
    pub stochastic: bool,
    /// Its step cap.
    pub max_steps: Option<u64>,
    /// Where its episodes started (`None`: the env's RNG cannot be read).
    pub start: Option<EvalStart>,
}

impl SavedEvaluation {
    /// JSON (a NaN return as `null`).
    #[must_use]
    pub fn to_json(&self) -> serde_json::Value {
        serde_json::json!({
            "step": self.step,
            "episodes": self.episodes,
            "return_mean": self.return_mean,
            "return_std": self.return_std,
            "stochastic": self.stochastic,
            "max_steps": self.max_steps,
            "start": self.start.as_ref().map(EvalStart::to_json),
        })
    }

    /// Reads [`SavedEvaluation::to_json`]'s form.
    pub fn from_json(v: &serde_json::Value) -> Option<Self> {
        let f = |k: &str| {
            v.get(k)
                .and_then(serde_json::Value::as_f64)
                .unwrap_or(f64::NAN)
        };
        Some(Self {
            step: v.get("step")?.as_u64()?,
            episodes: usize::try_from(v.get("episodes")?.as_u64()?).ok()?,
            return_mean: f("return_mean"),
            return_std: f("return_std"),
            stochastic: v.get("stochastic")?.as_bool()?,
            max_steps: v.get("max_steps").and_then(serde_json::Value::as_u64),
            start: v.get("start").and_then(EvalStart::from_json),
        })
    }
}

/// What watches an evaluation as it runs.
pub trait Watch {
    /// After each episode's reset (`t = 0`) and after each of its steps
    /// (`t` steps done); `env` is the evaluation env (to draw a frame).
    fn after(&mut self, episode: usize, t: u64, env: &mut dyn Env) -> Result<(), EvalError> {
        let _ = (episode, t, env);
        Ok(())
    }
}

/// A watch that sees nothing.
pub struct Unwatched;

impl Watch for Unwatched {}

/// A separate environment for evaluation.
pub struct Evaluator {
    env: Box<dyn Env>,
    seed: Option<u64>,
    obs: Vec<f32>,
    stochastic: bool,
    max_steps: Option<u64>,
}

/// Errors while evaluating.
#[derive(Debug, thiserror::Error)]
pub enum EvalError {
    #[error("evaluation env: {0}")]
    Env(#[from] EnvError),
    #[error("evaluation policy: {0}")]
    Agent(#[from] AgentError),
    /// What a watch could not do (e.g. write a video).
    #[error("{0}")]
    Watch(String),
}

impl Evaluator {
    /// An evaluation instance of `env_id` (its evaluation variant: Atari
    /// plays whole games with raw scores); its first reset uses
    /// `run_seed + EVAL_SEED_OFFSET`. It acts deterministically, with no
    /// step cap, until [`Evaluator::with_options`] says otherwise.
    pub fn new(env_id: &str, opts: &EnvOptions, run_seed: u64) -> Result<Self, EnvError> {
        let env = make_with(env_id, &opts.clone().evaluation(true))?;
        let dim = env.observation_space().dim();
        Ok(Self {
            env,
            seed: Some(run_seed + EVAL_SEED_OFFSET),
            obs: vec![0.0; dim],
            stochastic: false,
            max_steps: None,
        })
    }

    /// Acts and cuts episodes as `opts` says.
    #[must_use]
    pub fn with_options(mut self, opts: &EvalOptions) -> Self {
        self.stochastic = opts.stochastic;
        self.max_steps = opts.max_steps;
        self
    }

    /// The evaluation env.
    pub fn env(&self) -> &dyn Env {
        self.env.as_ref()
    }

    /// Where the next evaluation's episodes start (`None`: the env's RNG
    /// cannot be read, as ALE's).
    #[must_use]
    pub fn start(&self) -> Option<EvalStart> {
        match self.seed {
            Some(s) => Some(EvalStart::Seed(s)),
            None => self.env.rng_state().ok().flatten().map(EvalStart::Rng),
        }
    }

    /// Makes the next evaluation start where `start` says.
    pub fn restore(&mut self, start: &EvalStart) -> Result<(), EnvError> {
        match start {
            EvalStart::Seed(s) => self.seed = Some(*s),
            EvalStart::Rng(r) => {
                self.env.set_rng_state(Some(r.clone()))?;
                self.seed = None;
            }
        }
        Ok(())
    }

    /// Plays `episodes` episodes; `normalize` maps raw observations to the
    /// policy's inputs (the training statistics, frozen).
    pub fn run_episodes(
        &mut self,
        policy: &mut dyn Policy,
        normalize: &dyn Fn(&mut [f32]),
        episodes: usize,
        step: u64,
        watch: &mut dyn Watch,
    ) -> Result<Vec<Episode>, EvalError> {
        let mut out = Vec::with_capacity(episodes);
        let mut input = self.obs.clone();
        for episode in 0..episodes {
            self.env.reset_into(self.seed.take(), &mut self.obs)?;
            watch.after(episode, 0, self.env.as_mut())?;
            let (mut ret, mut len) = (0.0, 0u64);
            let end = loop {
                input.copy_from_slice(&self.obs);
                normalize(&mut input);
                let out = match policy.act(&input, 1, self.stochastic, step)? {
                    Actions::Discrete(a) => {
                        self.env.step_into(Action::Discrete(a[0]), &mut self.obs)?
                    }
                    Actions::Continuous(a) => {
                        self.env.step_into(Action::Continuous(&a), &mut self.obs)?
                    }
                };
                ret += out.reward;
                len += 1;
                watch.after(episode, len, self.env.as_mut())?;
                if out.terminated {
                    break EpisodeEnd::Terminated;
                }
                if out.truncated {
                    break EpisodeEnd::Truncated;
                }
                if self.max_steps.is_some_and(|m| len >= m) {
                    break EpisodeEnd::Capped;
                }
            };
            out.push(Episode { ret, len, end });
        }
        Ok(out)
    }

    /// Mean and (population) std of the return over `episodes` episodes.
    pub fn evaluate(
        &mut self,
        policy: &mut dyn Policy,
        normalize: &dyn Fn(&mut [f32]),
        episodes: usize,
        step: u64,
        watch: &mut dyn Watch,
    ) -> Result<(f64, f64), EvalError> {
        let eps = self.run_episodes(policy, normalize, episodes, step, watch)?;
        Ok(mean_std(&eps.iter().map(|e| e.ret).collect::<Vec<_>>()))
    }
}

/// Mean and population std.
pub fn mean_std(x: &[f64]) -> (f64, f64) {
    if x.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    let n = x.len() as f64;
    let mean = x.iter().sum::<f64>() / n;
    let var = x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n;
    (mean, var.sqrt())
}

impl crate::checkpoint::Persist for Evaluator {
    /// The pending first seed and the env's RNG (evaluations end between
    /// episodes, so nothing else carries over).
    fn persist(
        &mut self,
        ar: &mut crate::checkpoint::Archive,
    ) -> Result<(), crate::checkpoint::CheckpointError> {
        use crate::checkpoint::CheckpointError;
        ar.opt_val("seed", &mut self.seed)?;
        let mut rng = self
            .env
            .rng_state()
            .map_err(|e| CheckpointError::Unsupported(e.to_string()))?;
        ar.option("rng", &mut rng, || Ok(crate::env::Pcg64::new(0, 0)))?;
        if ar.is_loading() {
            self.env
                .set_rng_state(rng)
                .map_err(|e| CheckpointError::invalid("rng", e))?;
        }
        Ok(())
    }
}
