//! The bookkeeping both training loops share: the evaluation schedule, the
//! CSV log, the TensorBoard log, the progress bar, timing, the recent
//! training returns and the best evaluation so far (whose networks
//! `save_best` keeps). It is part of a checkpoint, so a resumed run
//! continues its CSV and schedule (and starts a new TensorBoard session
//! after the checkpoint's last evaluation).

use super::csv_log::{CsvLog, Digest, Row, RunId};
use super::eval::{Evaluator, SavedEvaluation, Watch};
use super::networks;
use super::progress::Progress;
use super::setup::{RunConfig, RunError, Summary};
use super::tensorboard::{run_dir, TensorBoardLog};
use crate::agent::{Learner, OffPolicyAgent, OnPolicyAgent, Policy};
use crate::checkpoint::{Archive, CheckpointError, Persist};
use crate::env::{Env, VecNormalize, VecStep};
use std::time::Instant;

/// An agent as evaluation sees it: the policy that acts, the learner whose
/// networks a new best evaluation saves.
pub(super) trait Evaluated {
    fn policy(&mut self) -> &mut dyn Policy;
    fn learner(&mut self) -> &mut dyn Learner;
}

impl Evaluated for dyn OffPolicyAgent + '_ {
    fn policy(&mut self) -> &mut dyn Policy {
        self
    }
    fn learner(&mut self) -> &mut dyn Learner {
        self
    }
}

impl Evaluated for dyn OnPolicyAgent + '_ {
    fn policy(&mut self) -> &mut dyn Policy {
        self
    }
    fn learner(&mut self) -> &mut dyn Learner {
        self
    }
}

/// Evaluation progress on the run's bar: the episode and its step count.
struct ProgressWatch<'p> {
    progress: &'p Progress,
    episodes: usize,
}

impl Watch for ProgressWatch<'_> {
    fn after(
        &mut self,
        episode: usize,
        t: u64,
        _env: &mut dyn Env,
    ) -> Result<(), super::eval::EvalError> {
        // Every 256 steps: a message costs an allocation and a lock.
        if t.is_multiple_of(256) {
            self.progress.evaluating(episode, self.episodes, t);
        }
        Ok(())
    }
}

/// Loop metrics appended after the agent's.
const LOOP_METRICS: [&str; 2] = ["train_return", "sps"];

/// Training returns averaged into the `train_return` column.
const RECENT_EPISODES: usize = 20;

pub(super) struct Tracker<'a> {
    cfg: &'a RunConfig,
    eval: Evaluator,
    log: Option<CsvLog>,
    tensorboard: Option<TensorBoardLog>,
    metric_names: Vec<String>,
    progress: Progress,
    start: Instant,
    /// Seconds of earlier sessions of a resumed run.
    time_offset: f64,
    eval_time: f64,
    next_eval: u64,
    episodes: u64,
    recent_returns: Vec<f64>,
    last: (f64, f64),
    pub(super) last_eval_step: Option<u64>,
    /// The latest evaluation, recorded with the final networks.
    last_evaluation: Option<SavedEvaluation>,
    /// The best evaluation's mean return so far (kept with `save_best`).
    best: Option<f64>,
}

impl<'a> Tracker<'a> {
    /// A tracker with a new CSV, or none yet when `resuming` (loading a
    /// checkpoint reopens the interrupted run's CSV).
    pub(super) fn new(
        cfg: &'a RunConfig,
        metric_names: &[&str],
        resuming: bool,
    ) -> Result<Self, RunError> {
        let metric_names: Vec<String> = metric_names
            .iter()
            .chain(LOOP_METRICS.iter())
            .map(|s| s.to_string())
            .collect();
        let log = match &cfg.out {
            Some(path) if !resuming => {
                Some(CsvLog::create(path, run_id(cfg), metric_names.clone())?)
            }
            _ => None,
        };
        let tensorboard = match resuming {
            false => open_tensorboard(cfg, 0, &metric_names)?,
            true => None,
        };
        Ok(Self {
            eval: Evaluator::new(&cfg.env, &cfg.env_options, cfg.seed)?
                .with_options(&cfg.evaluation),
            log,
            tensorboard,
            metric_names,
            progress: Progress::new(
                cfg.steps,
                &cfg.progress,
                &format!("{} {} seed {}", cfg.env, cfg.label, cfg.seed),
            ),
            start: Instant::now(),
            time_offset: 0.0,
            eval_time: 0.0,
            next_eval: 0,
            episodes: 0,
            recent_returns: Vec::new(),
            last: (f64::NAN, f64::NAN),
            last_eval_step: None,
            last_evaluation: None,
            best: None,
            cfg,
        })
    }

    pub(super) fn record_episodes(&mut self, out: &VecStep) {
        for e in &out.episodes {
            self.episodes += 1;
            self.recent_returns.push(e.ret);
            if self.recent_returns.len() > RECENT_EPISODES {
                self.recent_returns.remove(0);
            }
        }
    }

    fn elapsed(&self) -> f64 {
        self.time_offset + self.start.elapsed().as_secs_f64()
    }

    fn sps(&self, step: u64) -> f64 {
        let train_time = self.elapsed() - self.eval_time;
        step as f64 / train_time.max(1e-9)
    }

    /// Evaluates and logs if `step` has reached the next evaluation point
    /// (or `force`); with `save_best`, saves the networks of an evaluation
    /// that beats every earlier one.
    pub(super) fn maybe_eval<A: Evaluated + ?Sized>(
        &mut self,
        step: u64,
        agent: &mut A,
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
        let start = self.eval.start();
        let mut watch = ProgressWatch {
            progress: &self.progress,
            episodes: self.cfg.eval_episodes,
        };
        self.last = self.eval.evaluate(
            agent.policy(),
            &|obs: &mut [f32]| norm.normalize_obs(obs),
            self.cfg.eval_episodes,
            step,
            &mut watch,
        )?;
        self.last_eval_step = Some(step);
        let evaluation = SavedEvaluation {
            step,
            episodes: self.cfg.eval_episodes,
            return_mean: self.last.0,
            return_std: self.last.1,
            stochastic: self.cfg.evaluation.stochastic,
            max_steps: self.cfg.evaluation.max_steps,
            start,
        };
        if let Some(path) = &self.cfg.evaluation.save_best {
            // The first evaluation reaching the best mean keeps its networks.
            let mean = self.last.0;
            if !mean.is_nan() && self.best.is_none_or(|b| mean > b) {
                let meta = networks::metadata(self.cfg, norm, step, Some(&evaluation));
                networks::save(agent.learner(), path, &meta)?;
                self.best = Some(mean);
            }
        }
        self.last_evaluation = Some(evaluation);
        self.progress
            .evaluated(step.min(self.cfg.steps), self.episodes, self.last.0);
        self.eval_time += t0.elapsed().as_secs_f64();
        let sps = self.sps(step);
        let wall_s = self.elapsed();
        if self.log.is_some() || self.tensorboard.is_some() {
            let train_return = if self.recent_returns.is_empty() {
                f64::NAN
            } else {
                self.recent_returns.iter().sum::<f64>() / self.recent_returns.len() as f64
            };
            let mut metrics = agent.policy().metrics().values().to_vec();
            metrics.push(train_return);
            metrics.push(sps);
            let row = Row {
                step,
                wall_s,
                eval_return_mean: self.last.0,
                eval_return_std: self.last.1,
                episodes: self.episodes,
                metrics,
            };
            if let Some(log) = self.log.as_mut() {
                log.write(&row)?;
            }
            if let Some(tb) = self.tensorboard.as_mut() {
                tb.write(&row)?;
            }
        }
        Ok(())
    }

    /// The latest evaluation of this session (recorded with the final networks).
    pub(super) fn last_evaluation(&self) -> Option<&SavedEvaluation> {
        self.last_evaluation.as_ref()
    }

    pub(super) fn finish(self, step: u64) -> Result<Summary, RunError> {
        let sps = self.sps(step);
        let wall_s = self.elapsed();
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

/// The run's TensorBoard session starting at `first_step`, if asked for.
fn open_tensorboard(
    cfg: &RunConfig,
    first_step: u64,
    metric_names: &[String],
) -> std::io::Result<Option<TensorBoardLog>> {
    cfg.tensorboard
        .as_ref()
        .map(|dir| {
            let dir = run_dir(dir, &cfg.env, &cfg.label, cfg.seed);
            TensorBoardLog::create(&dir, first_step, metric_names)
        })
        .transpose()
}

fn run_id(cfg: &RunConfig) -> RunId {
    RunId {
        experiment: cfg.experiment.clone(),
        env: cfg.env.clone(),
        algo: cfg.label.clone(),
        seed: cfg.seed,
    }
}

impl Persist for Tracker<'_> {
    /// The schedule, counters, timing, evaluator RNG and the CSV's length at
    /// the checkpoint, and with `save_best` the best evaluation's mean so
    /// far (only then: checkpoints of runs without it keep their layout).
    /// Loading reopens the CSV cut to that length.
    fn persist(&mut self, ar: &mut Archive) -> Result<(), CheckpointError> {
        ar.val("next_eval", &mut self.next_eval)?;
        if self.cfg.evaluation.save_best.is_some() {
            ar.opt_val("best_mean", &mut self.best)?;
        }
        ar.val("episodes", &mut self.episodes)?;
        ar.vec("recent_returns", &mut self.recent_returns)?;
        ar.val("last_mean", &mut self.last.0)?;
        ar.val("last_std", &mut self.last.1)?;
        ar.opt_val("last_eval_step", &mut self.last_eval_step)?;
        ar.val("eval_time", &mut self.eval_time)?;
        let mut elapsed = self.elapsed();
        ar.val("elapsed", &mut elapsed)?;
        ar.section("evaluator", &mut self.eval)?;
        let mut csv = match self.log.as_mut() {
            Some(log) => log
                .digest()
                .map_err(|e| CheckpointError::invalid("csv", e))?,
            None => Digest::default(),
        };
        ar.val("csv_len", &mut csv.len)?;
        ar.val("csv_crc32c", &mut csv.crc32c)?;
        if ar.is_loading() {
            self.time_offset = elapsed;
            self.start = Instant::now();
            if let Some(path) = &self.cfg.out {
                self.log = Some(
                    CsvLog::resume(path, run_id(self.cfg), self.metric_names.clone(), csv)
                        .map_err(|e| CheckpointError::invalid("csv", e))?,
                );
            }
            // The CSV keeps rows up to the checkpoint's last evaluation.
            let first = self.last_eval_step.map_or(0, |s| s + 1);
            self.tensorboard = open_tensorboard(self.cfg, first, &self.metric_names)
                .map_err(|e| CheckpointError::invalid("tensorboard", e))?;
        }
        Ok(())
    }
}
