//! `hirl reproduce`: runs every (env, run, seed) of an experiment spec,
//! `jobs` at a time, into `<out>/<experiment>/<env>__<label>__<seed>.csv`.
//!
//! Each CSV is written to `<file>.partial` and renamed when its run
//! completes, so a complete file is never half-written; runs whose CSV
//! exists are skipped, and an interrupted run resumes from its last
//! checkpoint (`<file>.ckpt`, written every `checkpoint_every` env steps and
//! deleted when the run completes) with the CSV it would have written anyway.
//! Runs that other runs start from (`init_from`, `concepts_from`) go first.

use super::experiment::{load, plan, PlannedRun, Source, Spec};
use super::launch::{prepare, ConceptsFrom, RunRequest};
use super::setup::{CheckpointOptions, Summary};
use super::{ConfigError, ProgressMode};
use indicatif::{MultiProgress, ProgressBar, ProgressStyle};
use std::collections::VecDeque;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// What to reproduce.
#[derive(Debug, Clone)]
pub struct Options {
    /// Experiment name (a folder of `experiments_dir` with a `spec.toml`).
    pub experiment: String,
    /// Use the quick budgets.
    pub quick: bool,
    /// Seeds replacing the spec's.
    pub seeds: Option<Vec<u64>>,
    /// Only these environments of the spec (None: all).
    pub envs: Option<Vec<String>>,
    /// Runs at a time.
    pub jobs: usize,
    /// Results root; CSVs go to `<out>/<experiment>/`.
    pub out: PathBuf,
    /// Where the specs are.
    pub experiments_dir: PathBuf,
    /// Progress bars (on a terminal).
    pub progress: bool,
    /// TensorBoard root: each run's event files go to
    /// `<dir>/<experiment>/<env>__<label>__<seed>/`, the CSVs' layout under
    /// `out` (None: none).
    pub tensorboard: Option<PathBuf>,
}

/// One finished (or failed, or skipped) run.
#[derive(Debug)]
pub struct Outcome {
    pub run: PlannedRun,
    pub result: Result<Option<Summary>, String>,
}

/// A checked experiment: its spec and the runs it expands to.
#[derive(Debug, Clone)]
pub struct Plan {
    /// The parsed spec.
    pub spec: Spec,
    /// Every run, in the spec's order (subset by `--envs`).
    pub runs: Vec<PlannedRun>,
}

/// Validates the whole experiment (spec, environments, algorithms,
/// hyperparameters) without running anything.
pub fn check(opts: &Options) -> Result<Plan, ConfigError> {
    let spec = load(&opts.experiments_dir, &opts.experiment)?;
    if opts.jobs == 0 {
        return Err(ConfigError::OutOfRange {
            field: "jobs",
            value: "0".into(),
            allowed: ">= 1".into(),
        });
    }
    let mut spec = spec;
    match &opts.envs {
        // Only the named environments are checked and run (warm starts stay
        // within one env, so a subset is self-contained); a named env whose
        // simulator is not set up is an error naming the script.
        Some(envs) => {
            if let Some(env) = envs.iter().find(|x| !spec.env.iter().any(|e| &e.id == *x)) {
                return Err(ConfigError::Unknown {
                    what: "environment of this experiment",
                    value: env.clone(),
                    known: spec
                        .env
                        .iter()
                        .map(|e| e.id.as_str())
                        .collect::<Vec<_>>()
                        .join(", "),
                });
            }
            spec.env.retain(|e| envs.contains(&e.id));
        }
        // Environments whose simulator is not set up here are left out, and
        // the rest of the table runs.
        None => spec.env.retain(|e| match crate::env::missing_setup(&e.id) {
            Some(script) => {
                eprintln!("{}: skipped (run {script} to include it)", e.id);
                false
            }
            None => true,
        }),
    }
    let runs = plan(&spec, opts.quick, opts.seeds.as_deref())?;
    Ok(Plan { spec, runs })
}

fn run_one(
    run: &PlannedRun,
    experiment: &str,
    dir: &Path,
    episodes: usize,
    expert: usize,
    mode: ProgressMode,
    tensorboard: Option<&Path>,
) -> Result<Summary, String> {
    let source_networks = |src: &Source| {
        let path = run.source_networks(src, dir);
        if path.is_file() {
            Ok(path)
        } else {
            Err(format!(
                "{} has no networks of run `{}` (did it fail?)",
                path.display(),
                src.label
            ))
        }
    };
    let concepts_from = match &run.concepts_from {
        Some(src) => Some(ConceptsFrom {
            networks: source_networks(src)?,
            algo: src.algo.clone(),
            overrides: src.overrides.clone(),
            states: expert,
        }),
        None => None,
    };
    let request = RunRequest {
        experiment: experiment.to_string(),
        env: run.env.clone(),
        algo: run.algo.clone(),
        label: Some(run.label.clone()),
        overrides: run.overrides.clone(),
        env_kwargs: None,
        steps: run.steps,
        seed: run.seed,
        eval_every: run.eval_every,
        eval_episodes: episodes,
        out: Some(run.csv_path(dir)),
        tensorboard: tensorboard.map(|d| d.join(experiment)),
        progress: mode,
        checkpoint: CheckpointOptions {
            every: run.checkpoint_every,
            resume: true,
            ..CheckpointOptions::default()
        },
        init_from: run.init_from.as_ref().map(source_networks).transpose()?,
        save_networks: run.save_networks.then(|| run.networks_path(dir)),
        concepts_from,
    };
    let prepared = prepare(request).map_err(|e| e.to_string())?;
    prepared.train().map_err(|e| e.to_string())
}

/// Runs a checked experiment ([`check`]); returns one outcome per planned run.
pub fn reproduce(opts: &Options, plan: Plan) -> Vec<Outcome> {
    let Plan { spec, runs } = plan;
    let dir = opts.out.join(&opts.experiment);
    let show = opts.progress && std::io::stderr().is_terminal();
    let multi = MultiProgress::new();
    let overall = if show {
        multi.add(ProgressBar::new(runs.len() as u64))
    } else {
        ProgressBar::hidden()
    };
    overall.set_style(
        ProgressStyle::with_template(
            "{prefix:32} [{elapsed_precise}] {bar:30} {pos}/{len} runs {msg}",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    overall.set_prefix(opts.experiment.clone());
    let outcomes: Mutex<Vec<Outcome>> = Mutex::new(Vec::new());
    // Phase 1: runs from scratch; phase 2: runs that start from them.
    let (first, second): (Vec<PlannedRun>, Vec<PlannedRun>) =
        runs.into_iter().partition(|r| !r.depends());
    for phase in [first, second] {
        let queue: Mutex<VecDeque<PlannedRun>> = Mutex::new(phase.into_iter().collect());
        std::thread::scope(|scope| {
            for _ in 0..opts.jobs {
                scope.spawn(|| {
                    while let Some(run) = queue.lock().map(|mut q| q.pop_front()).unwrap_or(None) {
                        let result = if run.complete(&dir) {
                            Ok(None)
                        } else {
                            let mode = if show {
                                ProgressMode::Group(multi.clone())
                            } else {
                                ProgressMode::Off
                            };
                            let (episodes, expert) = (run.eval_episodes, spec.expert_states);
                            let tb = opts.tensorboard.as_deref();
                            run_one(&run, &opts.experiment, &dir, episodes, expert, mode, tb)
                                .map(Some)
                        };
                        overall.inc(1);
                        if let Ok(mut o) = outcomes.lock() {
                            o.push(Outcome { run, result });
                        }
                    }
                });
            }
        });
    }
    overall.finish_and_clear();
    let mut outcomes = outcomes.into_inner().unwrap_or_default();
    outcomes.sort_by(|a, b| {
        (&a.run.env, &a.run.label, a.run.seed).cmp(&(&b.run.env, &b.run.label, b.run.seed))
    });
    outcomes
}
