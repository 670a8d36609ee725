//! The two training loops: one for every off-policy agent, one for every
//! on-policy agent (XuanCe's counting, DESIGN 3.10: one loop iteration steps
//! each of the `n_envs` environments once; `steps` count env steps over all
//! environments). Both evaluate every `eval_every` env steps, write one CSV
//! row per evaluation, show a progress bar, and end with a [`Summary`].

use super::csv_log::{CsvLog, Row, RunId};
use super::eval::{EvalError, Evaluator};
use super::progress::{Progress, ProgressMode};
use crate::agent::{
    Actions, AgentError, AnyAgent, Normalization, OffPolicyAgent, OnPolicyAgent, Policy,
};
use crate::buffer::{ActionKind, BufferError, ReplayBuffer, RolloutBuffer, StepData};
use crate::env::{EnvError, NormalizeConfig, Space, VecActions, VecEnv, VecNormalize, VecStep};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::path::PathBuf;
use std::time::Instant;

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
}

/// Trains `agent` as `cfg` says.
pub fn train(cfg: &RunConfig, agent: AnyAgent) -> Result<Summary, RunError> {
    match agent {
        AnyAgent::Off(mut a) => train_off_policy(cfg, a.as_mut()),
        AnyAgent::On(mut a) => train_on_policy(cfg, a.as_mut()),
    }
}

/// Shared bookkeeping of both loops: evaluation schedule, CSV, progress, timing.
struct Tracker<'a> {
    cfg: &'a RunConfig,
    eval: Evaluator,
    log: Option<CsvLog>,
    progress: Progress,
    start: Instant,
    eval_time: f64,
    next_eval: u64,
    episodes: u64,
    recent_returns: Vec<f64>,
    last: (f64, f64),
    last_eval_step: Option<u64>,
}

/// Loop metrics appended after the agent's.
const LOOP_METRICS: [&str; 2] = ["train_return", "sps"];

impl<'a> Tracker<'a> {
    fn new(cfg: &'a RunConfig, metric_names: &[&str]) -> Result<Self, RunError> {
        let log = match &cfg.out {
            Some(path) => {
                let id = RunId {
                    experiment: cfg.experiment.clone(),
                    env: cfg.env.clone(),
                    algo: cfg.algo.clone(),
                    seed: cfg.seed,
                };
                let names = metric_names
                    .iter()
                    .chain(LOOP_METRICS.iter())
                    .map(|s| s.to_string())
                    .collect();
                Some(CsvLog::create(path, id, names)?)
            }
            None => None,
        };
        Ok(Self {
            eval: Evaluator::new(&cfg.env, cfg.seed)?,
            log,
            progress: Progress::new(
                cfg.steps,
                &cfg.progress,
                &format!("{} {} seed {}", cfg.env, cfg.algo, cfg.seed),
            ),
            start: Instant::now(),
            eval_time: 0.0,
            next_eval: 0,
            episodes: 0,
            recent_returns: Vec::new(),
            last: (f64::NAN, f64::NAN),
            last_eval_step: None,
            cfg,
        })
    }

    fn record_episodes(&mut self, out: &VecStep) {
        for e in &out.episodes {
            self.episodes += 1;
            self.recent_returns.push(e.ret);
            if self.recent_returns.len() > 20 {
                self.recent_returns.remove(0);
            }
        }
    }

    fn sps(&self, step: u64) -> f64 {
        let train_time = self.start.elapsed().as_secs_f64() - self.eval_time;
        step as f64 / train_time.max(1e-9)
    }

    /// Evaluates and logs if `step` has reached the next evaluation point (or `force`).
    fn maybe_eval(
        &mut self,
        step: u64,
        policy: &mut dyn Policy,
        norm: &VecNormalize,
        force: bool,
    ) -> Result<(), RunError> {
        self.progress
            .set(step.min(self.cfg.steps), self.episodes, self.last.0);
        if step < self.next_eval && !force {
            return Ok(());
        }
        while self.next_eval <= step {
            self.next_eval += self.cfg.eval_every;
        }
        let t0 = Instant::now();
        self.last = self
            .eval
            .evaluate(policy, norm, self.cfg.eval_episodes, step)?;
        self.last_eval_step = Some(step);
        self.eval_time += t0.elapsed().as_secs_f64();
        let sps = self.sps(step);
        if let Some(log) = self.log.as_mut() {
            let train_return = if self.recent_returns.is_empty() {
                f64::NAN
            } else {
                self.recent_returns.iter().sum::<f64>() / self.recent_returns.len() as f64
            };
            let mut metrics = policy.metrics().values().to_vec();
            metrics.push(train_return);
            metrics.push(sps);
            log.write(&Row {
                step,
                wall_s: self.start.elapsed().as_secs_f64(),
                eval_return_mean: self.last.0,
                eval_return_std: self.last.1,
                episodes: self.episodes,
                metrics,
            })?;
        }
        Ok(())
    }

    fn finish(self, step: u64) -> Result<Summary, RunError> {
        let sps = self.sps(step);
        let wall_s = self.start.elapsed().as_secs_f64();
        self.progress.finish();
        let csv = match self.log {
            Some(log) => Some(log.finish()?),
            None => None,
        };
        Ok(Summary {
            steps: step,
            eval_return_mean: self.last.0,
            eval_return_std: self.last.1,
            episodes: self.episodes,
            sps,
            wall_s,
            csv,
        })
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
    let mut tracker = Tracker::new(cfg, agent.metrics().names())?;
    let mut obs = venv.reset(Some(cfg.seed))?;
    let (mut step, mut iteration) = (0u64, 0u64);
    tracker.maybe_eval(step, agent, &venv, true)?;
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
    }
    if tracker.last_eval_step != Some(step) {
        tracker.maybe_eval(step, agent, &venv, true)?;
    }
    tracker.finish(step)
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
    let mut tracker = Tracker::new(cfg, agent.metrics().names())?;
    let mut obs = venv.reset(Some(cfg.seed))?;
    let mut step = 0u64;
    tracker.maybe_eval(step, agent, &venv, true)?;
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
        // Evaluations fall on rollout boundaries, after the update.
        tracker.maybe_eval(step, agent, &venv, false)?;
    }
    if tracker.last_eval_step != Some(step) {
        tracker.maybe_eval(step, agent, &venv, true)?;
    }
    tracker.finish(step)
}
