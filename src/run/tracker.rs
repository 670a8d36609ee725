//! The bookkeeping both training loops share: the evaluation schedule, the
//! CSV log, the TensorBoard log, the progress bar, timing and the recent
//! training returns. It is part of a checkpoint, so a resumed run continues
//! its CSV and schedule (and starts a new TensorBoard session after the
//! checkpoint's last evaluation).

use super::csv_log::{CsvLog, Digest, Row, RunId};
use super::eval::Evaluator;
use super::progress::Progress;
use super::setup::{RunConfig, RunError, Summary};
use super::tensorboard::{run_dir, TensorBoardLog};
use crate::agent::Policy;
use crate::checkpoint::{Archive, CheckpointError, Persist};
use crate::env::{VecNormalize, VecStep};
use std::time::Instant;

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
            eval: Evaluator::new(&cfg.env, &cfg.env_options, cfg.seed)?,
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

    /// Evaluates and logs if `step` has reached the next evaluation point (or `force`).
    pub(super) fn maybe_eval(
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
        let wall_s = self.elapsed();
        if self.log.is_some() || self.tensorboard.is_some() {
            let train_return = if self.recent_returns.is_empty() {
                f64::NAN
            } else {
                self.recent_returns.iter().sum::<f64>() / self.recent_returns.len() as f64
            };
            let mut metrics = policy.metrics().values().to_vec();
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
    /// the checkpoint. Loading reopens the CSV cut to that length.
    fn persist(&mut self, ar: &mut Archive) -> Result<(), CheckpointError> {
        ar.val("next_eval", &mut self.next_eval)?;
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
