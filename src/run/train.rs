//! The two training loops: one for every off-policy agent, one for every
//! on-policy agent (XuanCe's counting, DESIGN 3.10: one loop iteration steps
//! each of the `n_envs` environments once; `steps` count env steps over all
//! environments). Both evaluate every `eval_every` env steps, write one CSV
//! row per evaluation, show a progress bar, and end with a [`Summary`].

use super::eval::EvalError;
use super::progress::ProgressMode;
use super::resume::{CheckpointOptions, Checkpointer, LoopState, Networks, WarmStart};
use super::tracker::Tracker;
use crate::agent::{
    Actions, AgentError, AnyAgent, Learner, Normalization, OffPolicyAgent, OnPolicyAgent,
};
use crate::buffer::{ActionKind, BufferError, ReplayBuffer, RolloutBuffer, StepData};
use crate::checkpoint::{Archive, CheckpointError};
use crate::env::{EnvError, NormalizeConfig, Space, VecActions, VecEnv, VecNormalize};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::path::PathBuf;

/// Seed offset of the replay-sampling stream.
const SAMPLING_STREAM: u64 = 0x2545_F491;

/// What to run.
#[derive(Debug, Clone)]
pub struct RunConfig {
    /// Experiment name written in every CSV row.
    pub experiment: String,
    /// Gymnasium id.
    pub env: String,
    /// Algorithm name (as in `hirl list`).
    pub algo: String,
    /// Env-step budget over all environments.
    pub steps: u64,
    /// The one seed that decides everything.
    pub seed: u64,
    /// Evaluate every this many env steps (and at step 0 and at the end).
    pub eval_every: u64,
    /// Episodes per evaluation.
    pub eval_episodes: usize,
    /// CSV output (None: no file).
    pub out: Option<PathBuf>,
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
            algo: algo.into(),
            steps,
            seed,
            eval_every,
            eval_episodes: 10,
            out: None,
            progress: ProgressMode::Off,
            checkpoint: CheckpointOptions::default(),
            warm_start: WarmStart::default(),
        }
    }

    /// What a checkpoint of this run must match.
    fn header(&self, kind: &str) -> String {
        format!(
            "{kind} env={} algo={} seed={} steps={} eval_every={} eval_episodes={} {}",
            self.env,
            self.algo,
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
            cfg.algo,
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
    #[error("environment: {0}")]
    Env(#[from] EnvError),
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
    /// The run reached `stop_at` and left a checkpoint to resume from.
    #[error("paused at env step {step}; resume from {}", checkpoint.display())]
    Paused { step: u64, checkpoint: PathBuf },
}

/// Keeps glibc's malloc from returning and re-mapping the per-update tensor
/// buffers: with its default dynamic thresholds, buffers above the mmap
/// threshold are mapped and unmapped on every allocation, and a freed heap
/// top is trimmed, so each update pays page faults. Fixed thresholds (mmap
/// above 4 MiB, trim above 64 MiB) measured +11% PPO and +34% DQN env steps/s
/// (CLI, CartPole). Process-wide, set once by the first [`train`] call;
/// other platforms and allocators are left alone.
fn tune_allocator() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        #[cfg(all(target_os = "linux", target_env = "gnu"))]
        // SAFETY: mallopt only sets allocator parameters; it is called once,
        // before this process's training allocates its buffers.
        unsafe {
            libc::mallopt(libc::M_MMAP_THRESHOLD, 4 << 20);
            libc::mallopt(libc::M_TRIM_THRESHOLD, 64 << 20);
        }
    });
}

/// Trains `agent` as `cfg` says.
pub fn train(cfg: &RunConfig, agent: AnyAgent) -> Result<Summary, RunError> {
    tune_allocator();
    match agent {
        AnyAgent::Off(mut a) => train_off_policy(cfg, a.as_mut()),
        AnyAgent::On(mut a) => train_on_policy(cfg, a.as_mut()),
    }
}

fn make_venv(env: &str, n_envs: usize, norm: Normalization) -> Result<VecNormalize, EnvError> {
    let config = NormalizeConfig::default()
        .norm_obs(norm.obs)
        .norm_reward(norm.reward)
        .clip_obs(norm.clip)
        .clip_reward(norm.clip)
        .gamma(norm.gamma);
    VecNormalize::new(VecEnv::make(env, n_envs)?, config)
}

fn action_kind(space: &Space) -> ActionKind {
    match space {
        Space::Discrete { .. } => ActionKind::Discrete,
        Space::Box { low, .. } => ActionKind::Continuous { dim: low.len() },
    }
}

fn vec_actions(a: &Actions) -> VecActions<'_> {
    match a {
        Actions::Discrete(v) => VecActions::Discrete(v),
        Actions::Continuous(v) => VecActions::Continuous(v),
    }
}

/// The off-policy loop (DQN family; SAC, TD3, DDPG).
pub fn train_off_policy(
    cfg: &RunConfig,
    agent: &mut dyn OffPolicyAgent,
) -> Result<Summary, RunError> {
    let s = agent.schedule();
    let mut venv = make_venv(&cfg.env, s.n_envs, agent.normalization())?;
    let obs_dim = venv.observation_space().dim();
    let mut buffer = ReplayBuffer::new(s.buffer_size, obs_dim, action_kind(venv.action_space()))?;
    let mut rng = ChaCha8Rng::seed_from_u64(cfg.seed.wrapping_add(SAMPLING_STREAM));
    let mut ckpt = Checkpointer::new(&cfg.checkpoint, cfg.out.as_deref());
    let header = cfg.header("off-policy");
    let resuming = ckpt.resume_file().is_some();
    let mut tracker = Tracker::new(cfg, agent.metrics().names(), resuming)?;
    let (mut obs, mut step, mut iteration) = (Vec::new(), 0u64, 0u64);
    // Everything the loop owns, borrowed for one checkpoint save or load.
    macro_rules! state {
        () => {
            LoopState {
                header: &header,
                agent: &mut *agent,
                venv: &mut venv,
                replay: Some((&mut buffer, &mut rng)),
                tracker: &mut tracker,
                obs: &mut obs,
                step: &mut step,
                iteration: &mut iteration,
            }
        };
    }
    if resuming {
        ckpt.load(&mut state!())?;
    } else {
        warm_start(cfg, &mut *agent)?;
        obs = venv.reset(Some(cfg.seed))?;
        tracker.maybe_eval(step, agent, &venv, true)?;
    }
    while step < cfg.steps {
        let actions = agent.act(&obs, s.n_envs, true, step)?;
        let out = venv.step(vec_actions(&actions))?;
        for i in 0..s.n_envs {
            // CRUCIAL: an ended episode's next state is its true final
            // observation; only termination stops the bootstrap.
            let next = out.final_obs[i]
                .as_deref()
                .unwrap_or_else(|| out.obs_row(i));
            let o = &obs[i * obs_dim..(i + 1) * obs_dim];
            let r = out.rewards[i] as f32;
            match &actions {
                Actions::Discrete(a) => {
                    buffer.push_discrete(o, a[i], r, next, out.terminated[i])?
                }
                Actions::Continuous(a) => {
                    let d = a.len() / s.n_envs;
                    buffer.push(o, &a[i * d..(i + 1) * d], r, next, out.terminated[i])?
                }
            }
        }
        agent.observe(&obs, &actions, step)?;
        step += s.n_envs as u64;
        iteration += 1;
        tracker.record_episodes(&out);
        obs = out.obs;
        if step >= s.learning_starts
            && iteration % s.train_freq == 0
            && buffer.len() >= s.batch_size.min(buffer.capacity())
        {
            for _ in 0..s.gradient_steps {
                let batch = buffer.sample(s.batch_size, &mut rng)?;
                agent.update(&batch, step)?;
            }
        }
        tracker.maybe_eval(step, agent, &venv, false)?;
        ckpt.maybe_save(&mut state!())?;
    }
    if tracker.last_eval_step != Some(step) {
        tracker.maybe_eval(step, agent, &venv, true)?;
    }
    finish(cfg, agent, tracker, &ckpt, step)
}

/// The on-policy loop (PPO, HI-PPO, A2C).
pub fn train_on_policy(
    cfg: &RunConfig,
    agent: &mut dyn OnPolicyAgent,
) -> Result<Summary, RunError> {
    let s = agent.schedule();
    let mut venv = make_venv(&cfg.env, s.n_envs, agent.normalization())?;
    let obs_dim = venv.observation_space().dim();
    let mut rollout = RolloutBuffer::new(
        s.n_steps,
        s.n_envs,
        obs_dim,
        action_kind(venv.action_space()),
    )?;
    let mut ckpt = Checkpointer::new(&cfg.checkpoint, cfg.out.as_deref());
    let header = cfg.header("on-policy");
    let resuming = ckpt.resume_file().is_some();
    let mut tracker = Tracker::new(cfg, agent.metrics().names(), resuming)?;
    let (mut obs, mut step, mut rollouts) = (Vec::new(), 0u64, 0u64);
    // Everything the loop owns, borrowed for one checkpoint save or load.
    macro_rules! state {
        () => {
            LoopState {
                header: &header,
                agent: &mut *agent,
                venv: &mut venv,
                replay: None,
                tracker: &mut tracker,
                obs: &mut obs,
                step: &mut step,
                iteration: &mut rollouts,
            }
        };
    }
    if resuming {
        ckpt.load(&mut state!())?;
    } else {
        warm_start(cfg, &mut *agent)?;
        obs = venv.reset(Some(cfg.seed))?;
        tracker.maybe_eval(step, agent, &venv, true)?;
    }
    while step < cfg.steps {
        rollout.reset();
        for _ in 0..s.n_steps {
            let rs = agent.act_rollout(&obs, s.n_envs, step)?;
            let out = venv.step(vec_actions(rs.env_actions.as_ref().unwrap_or(&rs.actions)))?;
            // V(true final obs) of truncated episodes, for their bootstrap.
            let mut final_values = vec![0.0f32; s.n_envs];
            for (i, v) in final_values.iter_mut().enumerate() {
                if out.truncated[i] && !out.terminated[i] {
                    if let Some(f) = &out.final_obs[i] {
                        *v = agent.values(f, 1)?[0];
                    }
                }
            }
            let rewards: Vec<f32> = out.rewards.iter().map(|&r| r as f32).collect();
            let data = StepData {
                obs: &obs,
                rewards: &rewards,
                terminated: &out.terminated,
                truncated: &out.truncated,
                values: &rs.values,
                log_probs: &rs.log_probs,
                final_values: &final_values,
            };
            match &rs.actions {
                Actions::Discrete(a) => rollout.add_discrete(&data, a)?,
                Actions::Continuous(a) => rollout.add(&data, a)?,
            }
            agent.observe(&obs, &rs.actions, step)?;
            step += s.n_envs as u64;
            tracker.record_episodes(&out);
            obs = out.obs;
        }
        let last_values = agent.values(&obs, s.n_envs)?;
        rollout.compute_gae(&last_values, s.gamma, s.gae_lambda, s.adv_norm)?;
        agent.update(&rollout, step)?;
        rollouts += 1;
        // Evaluations and checkpoints fall on rollout boundaries, after the update.
        tracker.maybe_eval(step, agent, &venv, false)?;
        ckpt.maybe_save(&mut state!())?;
    }
    if tracker.last_eval_step != Some(step) {
        tracker.maybe_eval(step, agent, &venv, true)?;
    }
    finish(cfg, agent, tracker, &ckpt, step)
}

/// Applies the warm start of a fresh (not resumed) run.
fn warm_start(cfg: &RunConfig, agent: &mut dyn Learner) -> Result<(), RunError> {
    if let Some(path) = &cfg.warm_start.init_from {
        Archive::load_file(&mut Networks(agent), path)?;
    }
    if let Some(states) = &cfg.warm_start.concept_states {
        agent.fit_concepts(states)?;
    }
    Ok(())
}

/// Saves the final networks if asked, completes the CSV and drops the checkpoint.
fn finish(
    cfg: &RunConfig,
    agent: &mut dyn Learner,
    tracker: Tracker,
    ckpt: &Checkpointer,
    step: u64,
) -> Result<Summary, RunError> {
    if let Some(path) = &cfg.warm_start.save_networks {
        Archive::save_file(&mut Networks(agent), path)?;
    }
    let summary = tracker.finish(step)?;
    ckpt.finish()?;
    Ok(summary)
}
