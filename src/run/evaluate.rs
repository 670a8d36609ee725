//! `hirl eval`: episodes of a saved agent. The agent is rebuilt from what
//! its `.safetensors` metadata records ([`SavedRun`]: algorithm,
//! hyperparameter overrides, budget, env, observation statistics and the
//! evaluation that scored the networks), the networks are loaded (a file
//! for another algorithm or observation/action shape is a configuration
//! error), and the episodes run through the training runs' [`Evaluator`].
//!
//! Without `--seed` the episodes replay the evaluation recorded with the
//! networks (its env stream, episode count and policy mode), so the mean is
//! the CSV row's of that evaluation; `--seed S` starts a fresh stream as a
//! run with seed `S` does (first reset `S + 10000`).

use super::eval::{
    mean_std, Episode, EvalError, EvalOptions, Evaluator, SavedEvaluation, Unwatched, Watch,
    EVAL_SEED_OFFSET,
};
use super::launch::{env_spec, LaunchError};
use super::networks::{is_safetensors, safetensors_path};
use super::setup::RunError;
use super::video::{frame_source, video_path, GifRecorder};
use crate::agent;
use crate::config::{parse_set, ConfigError};
use crate::env::{EnvOptions, NormalizeStats};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// What `hirl eval` is asked to do; `None` fields come from the networks'
/// metadata.
#[derive(Debug, Clone, Default)]
pub struct EvalRequest {
    /// Networks saved by a run (hirl's file or its `.safetensors`).
    pub networks: PathBuf,
    /// Environment id.
    pub env: Option<String>,
    /// `gym.make` kwargs of a bridged env.
    pub env_kwargs: Option<serde_json::Value>,
    /// Algorithm the networks belong to.
    pub algo: Option<String>,
    /// Hyperparameter overrides, applied after the recorded ones.
    pub overrides: Vec<(String, toml::Value)>,
    /// Episodes to play.
    pub episodes: Option<usize>,
    /// `Some(true)`: the exploration policy; `Some(false)`: the deterministic one.
    pub stochastic: Option<bool>,
    /// Cut an episode after this many steps.
    pub max_steps: Option<u64>,
    /// Run seed of a fresh evaluation stream (first reset `seed + 10000`).
    pub seed: Option<u64>,
    /// Write the first episode as a GIF into this folder.
    pub video: Option<PathBuf>,
}

/// What a run recorded with its networks (`.safetensors` metadata; keys
/// that older files lack are `None`).
#[derive(Debug, Clone, Default)]
pub struct SavedRun {
    pub algo: Option<String>,
    pub overrides: Option<Vec<(String, toml::Value)>>,
    pub env: Option<String>,
    pub env_kwargs: Option<serde_json::Value>,
    pub label: Option<String>,
    pub seed: Option<u64>,
    /// Env steps done when the networks were saved.
    pub steps: Option<u64>,
    pub budget: Option<u64>,
    pub obs_normalization: Option<NormalizeStats>,
    pub evaluation: Option<SavedEvaluation>,
}

fn bad_file(path: &Path, message: impl std::fmt::Display) -> ConfigError {
    ConfigError::Networks {
        path: path.display().to_string(),
        message: message.to_string(),
    }
}

impl SavedRun {
    /// Reads the metadata of the `.safetensors` of `networks` (itself, or
    /// the copy beside a hirl file); `None` when there is no such file.
    pub fn read(networks: &Path) -> Result<Option<Self>, ConfigError> {
        let st = if is_safetensors(networks) {
            networks.to_path_buf()
        } else {
            safetensors_path(networks)
        };
        if !st.is_file() {
            return Ok(None);
        }
        let bytes = std::fs::read(&st).map_err(|e| bad_file(&st, e))?;
        let meta = crate::nn::safetensors::metadata(&bytes).map_err(|e| bad_file(&st, e))?;
        Self::from_metadata(&meta)
            .map(Some)
            .map_err(|e| bad_file(&st, e))
    }

    fn from_metadata(meta: &BTreeMap<String, String>) -> Result<Self, String> {
        let json = |k: &str| -> Result<Option<serde_json::Value>, String> {
            meta.get(k)
                .map(|v| serde_json::from_str(v).map_err(|e| format!("metadata `{k}`: {e}")))
                .transpose()
        };
        let num = |k: &str| meta.get(k).and_then(|v| v.parse::<u64>().ok());
        let overrides = match json("overrides")? {
            None => None,
            Some(v) => Some(
                v.as_array()
                    .ok_or("metadata `overrides` is not a list")?
                    .iter()
                    .map(|s| parse_set(s.as_str().unwrap_or_default()).map_err(|e| e.to_string()))
                    .collect::<Result<Vec<_>, _>>()?,
            ),
        };
        let obs_normalization = match meta.get("obs_normalization") {
            Some(s) => Some(
                NormalizeStats::from_json(s)
                    .map_err(|e| format!("metadata `obs_normalization`: {e}"))?,
            ),
            None => None,
        };
        let evaluation = match json("evaluation")? {
            Some(v) => {
                Some(SavedEvaluation::from_json(&v).ok_or("metadata `evaluation` is incomplete")?)
            }
            None => None,
        };
        Ok(Self {
            algo: meta.get("algo").cloned(),
            overrides,
            env: meta.get("env").cloned(),
            env_kwargs: json("env_kwargs")?,
            label: meta.get("run").cloned(),
            seed: num("seed"),
            steps: num("steps"),
            budget: num("budget"),
            obs_normalization,
            evaluation,
        })
    }
}

/// The result of `hirl eval`.
#[derive(Debug, Clone)]
pub struct EvalReport {
    /// The env evaluated on, and the algorithm.
    pub env: String,
    pub algo: String,
    /// Each episode.
    pub episodes: Vec<Episode>,
    /// Mean and (population) std of the returns.
    pub return_mean: f64,
    pub return_std: f64,
    /// Whether the exploration policy acted.
    pub stochastic: bool,
    /// The recorded evaluation these episodes replayed, if they did.
    pub replayed: Option<SavedEvaluation>,
    /// The video written, with its frame count.
    pub video: Option<(PathBuf, usize)>,
    /// Things the user should know (where frames came from, a fresh stream).
    pub notes: Vec<String>,
}

impl EvalReport {
    /// The lines `hirl eval` prints: one per episode, the mean, and a last
    /// line of exact values named like the CSV's columns.
    #[must_use]
    pub fn lines(&self) -> Vec<String> {
        let mut out: Vec<String> = self.notes.iter().map(|n| format!("note: {n}")).collect();
        for (i, e) in self.episodes.iter().enumerate() {
            out.push(format!(
                "episode {}: return {:.2}, length {} ({})",
                i + 1,
                e.ret,
                e.len,
                e.end.as_str()
            ));
        }
        out.push(format!(
            "mean return {:.2} +- {:.2} over {} episodes ({} policy)",
            self.return_mean,
            self.return_std,
            self.episodes.len(),
            if self.stochastic {
                "stochastic"
            } else {
                "deterministic"
            }
        ));
        if let Some(r) = &self.replayed {
            out.push(format!(
                "replayed the run's evaluation at env step {}, which recorded {:.2} +- {:.2}",
                r.step, r.return_mean, r.return_std
            ));
        }
        if let Some((path, n)) = &self.video {
            out.push(format!("video: {} ({n} frames)", path.display()));
        }
        out.push(format!(
            "final: env={} algo={} episodes={} eval_return_mean={} eval_return_std={}",
            self.env,
            self.algo,
            self.episodes.len(),
            self.return_mean,
            self.return_std
        ));
        out
    }
}

/// Runs `req` (see the module doc). Bad input (a file that does not fit,
/// an unknown env or algorithm, a missing record) is
/// [`LaunchError::Config`], a failure while playing [`LaunchError::Run`].
pub fn evaluate(req: &EvalRequest) -> Result<EvalReport, LaunchError> {
    if !req.networks.is_file() {
        return Err(bad_file(&req.networks, "no such file").into());
    }
    let saved = SavedRun::read(&req.networks)?.unwrap_or_default();
    let missing = |what: &str, flag: &str| {
        bad_file(
            &req.networks,
            format!(
                "records no {what} (no .safetensors beside it, or one saved by an older \
                 hirl): pass {flag}"
            ),
        )
    };
    let algo = match (&req.algo, &saved.algo) {
        (Some(a), _) => a.clone(),
        (None, Some(a)) => a.clone(),
        (None, None) => return Err(missing("algorithm", "--algo NAME").into()),
    };
    let env_id = req
        .env
        .clone()
        .or_else(|| saved.env.clone())
        .ok_or_else(|| missing("environment", "--env ID"))?;
    let env_kwargs = req.env_kwargs.clone().or_else(|| saved.env_kwargs.clone());
    // The recorded overrides belong to the recorded algorithm.
    let mut overrides = match &saved.algo {
        Some(a) if *a == algo => saved.overrides.clone().unwrap_or_default(),
        _ => Vec::new(),
    };
    overrides.extend(req.overrides.iter().cloned());
    let options = EnvOptions {
        kwargs: env_kwargs.clone(),
        evaluation: false,
    };
    let spec = env_spec(&env_id, &options)?;
    let algorithm = agent::algorithm(&algo)?;
    algorithm.check(&spec, &overrides)?;
    let seed = req.seed.or(saved.seed).unwrap_or(0);
    let budget = saved.budget.or(saved.steps).unwrap_or(1).max(1);
    let mut agent = algorithm.build(&spec, &overrides, budget, seed)?;
    super::networks::load(agent.learner_mut(), &req.networks).map_err(|e| {
        let saved_by = match (&saved.algo, &saved.env) {
            (Some(a), Some(env)) => format!("; it was saved by `{a}` on {env}"),
            _ => String::new(),
        };
        bad_file(
            &req.networks,
            format!(
                "does not fit `{algo}` on {env_id} (observation shape {:?}, actions {}){saved_by}: {e}",
                spec.observation_shape, spec.action_space
            ),
        )
    })?;
    let stats = saved.obs_normalization.clone();
    if agent.policy_mut().normalization().obs && stats.is_none() {
        return Err(missing(
            "observation statistics (the agent normalises its inputs)",
            "the .safetensors saved with it",
        )
        .into());
    }
    if let Some(s) = stats.as_ref().filter(|s| s.config.norm_obs) {
        if s.obs_rms.dim() != spec.observation_space.dim() {
            return Err(bad_file(
                &req.networks,
                format!(
                    "its observation statistics have {} components, {env_id} observes {}",
                    s.obs_rms.dim(),
                    spec.observation_space.dim()
                ),
            )
            .into());
        }
    }
    // The evaluation to replay, unless a seed asks for a fresh stream.
    let recorded = saved.evaluation.clone().filter(|_| req.seed.is_none());
    let stochastic = req
        .stochastic
        .or(recorded.as_ref().map(|r| r.stochastic))
        .unwrap_or(false);
    let max_steps = req
        .max_steps
        .or(recorded.as_ref().and_then(|r| r.max_steps));
    let episodes = req
        .episodes
        .or(recorded.as_ref().map(|r| r.episodes))
        .unwrap_or(10);
    crate::config::check_count("episodes", episodes)?;
    let eval_opts = EvalOptions {
        stochastic,
        max_steps,
        save_best: None,
    };
    eval_opts.check()?;
    let mut notes = Vec::new();
    let (run_env, run_options) = match &req.video {
        Some(_) => {
            let src = frame_source(&env_id, env_kwargs.as_ref())?;
            notes.extend(src.note.clone());
            (src.env, src.options)
        }
        None => (env_id.clone(), options),
    };
    let mut evaluator = Evaluator::new(&run_env, &run_options, seed)
        .map_err(RunError::from)?
        .with_options(&eval_opts);
    let start = recorded.as_ref().and_then(|r| r.start.clone());
    let replayed = match (start, &recorded) {
        (Some(start), Some(r)) => {
            evaluator.restore(&start).map_err(RunError::from)?;
            if stochastic {
                notes.push(
                    "stochastic actions draw from this agent's own stream: the episodes start \
                     as the recorded evaluation's did, their actions differ"
                        .into(),
                );
            }
            Some(r.clone())
        }
        (None, Some(_)) => {
            notes.push(format!(
                "the run's evaluation stream could not be recorded ({env_id} keeps its RNG \
                 to itself): fresh episodes from seed {}",
                seed + EVAL_SEED_OFFSET
            ));
            None
        }
        (None, None) | (Some(_), None) => {
            if req.seed.is_none() {
                notes.push(format!(
                    "no evaluation recorded with the networks: fresh episodes from seed {}",
                    seed + EVAL_SEED_OFFSET
                ));
            }
            None
        }
    };
    let step = recorded
        .as_ref()
        .map(|r| r.step)
        .or(saved.steps)
        .unwrap_or(0);
    let normalize = |obs: &mut [f32]| {
        if let Some(s) = &stats {
            s.normalize_obs(obs);
        }
    };
    let label = saved.label.clone().unwrap_or_else(|| algo.clone());
    let mut recorder = req
        .video
        .as_ref()
        .map(|dir| GifRecorder::new(&video_path(dir, &env_id, &label, seed), 0));
    let watch: &mut dyn Watch = match recorder.as_mut() {
        Some(r) => r,
        None => &mut Unwatched,
    };
    let played = evaluator
        .run_episodes(agent.policy_mut(), &normalize, episodes, step, watch)
        .map_err(|e| match e {
            EvalError::Env(e) => RunError::from(e),
            other => RunError::Eval(other),
        })?;
    let video = match recorder {
        Some(r) => {
            let n = r.frames();
            r.finish().map_err(RunError::Eval)?.map(|p| (p, n))
        }
        None => None,
    };
    let (return_mean, return_std) = mean_std(&played.iter().map(|e| e.ret).collect::<Vec<_>>());
    Ok(EvalReport {
        env: env_id,
        algo,
        episodes: played,
        return_mean,
        return_std,
        stochastic,
        replayed,
        video,
        notes,
    })
}
