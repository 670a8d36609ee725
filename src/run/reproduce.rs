//! `hirl reproduce`: runs every (env, run, seed) of an experiment spec,
//! `jobs` at a time, into `<out>/<experiment>/<env>__<label>__<seed>.csv`.
//!
//! Each CSV is written to `<file>.partial` and renamed when its run
//! completes, so a complete file is never half-written; runs whose CSV
//! exists are skipped, and an interrupted run resumes from its last
//! checkpoint (`<file>.ckpt`, written every `checkpoint_every` env steps and
//! deleted when the run completes) with the CSV it would have written anyway.
//! Runs that other runs start from (`init_from`, `concepts_from`) go first.
//!
//! One invocation can do a [`Selection`] of the runs (one run index, a
//! shard; see [`super::plan`]), so that a cluster's array tasks share an
//! experiment; the results folder's [`Manifest`] keeps builds and specs
//! from mixing ([`claim`]). After a SIGTERM or SIGUSR1 ([`super::signal`])
//! the runs in progress checkpoint and stop, and no further run starts.
//!
//! Each run is done under its lock ([`super::lock`]): a run another process
//! holds (a second `reproduce` on the same folder, or a Slurm task given the
//! same run) is left to it while this one goes on with the others; at the
//! end of each phase it waits for those runs, finds them complete (or
//! resumes one whose process died), so that the runs that start from them
//! find their networks. Two processes on one folder share its work.

use super::experiment::{load_text, plan_envs, PlannedRun, Source, Spec};
use super::launch::{prepare_holding, ConceptsFrom, RunRequest};
use super::lock::RunLock;
use super::manifest::{Manifest, ManifestError};
pub use super::plan::Selection;
use super::setup::{CheckpointOptions, RunError, Summary};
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
    /// Only the runs with these labels (None: all).
    pub runs: Option<Vec<String>>,
    /// Runs at a time.
    pub jobs: usize,
    /// Results root; CSVs go to `<out>/<experiment>/`.
    pub out: PathBuf,
    /// Where the specs are.
    pub experiments_dir: PathBuf,
    /// Progress: bars on a terminal, else a line per run now and then
    /// ([`super::progress`]).
    pub progress: bool,
    /// TensorBoard root: each run's event files go to
    /// `<dir>/<experiment>/<env>__<label>__<seed>/`, the CSVs' layout under
    /// `out` (None: none).
    pub tensorboard: Option<PathBuf>,
    /// Which runs of the plan to do.
    pub selection: Selection,
    /// Write into a results folder whose manifest names another build or
    /// spec (the manifest records the mix).
    pub allow_mixed: bool,
}

/// One finished (or failed, or skipped) run.
#[derive(Debug)]
pub struct Outcome {
    pub run: PlannedRun,
    pub result: Result<Option<Summary>, String>,
    /// The run stopped on a SIGTERM or SIGUSR1 with a checkpoint to resume from.
    pub interrupted: bool,
}

/// A checked experiment: its spec and the runs it expands to.
#[derive(Debug, Clone)]
pub struct Plan {
    /// The parsed spec.
    pub spec: Spec,
    /// The selected runs, in the spec's order (subset by `--envs`).
    pub runs: Vec<PlannedRun>,
    /// The identity the results folder must carry.
    pub manifest: Manifest,
}

/// Validates the whole experiment (spec, environments, algorithms,
/// hyperparameters) without running anything.
pub fn check(opts: &Options) -> Result<Plan, ConfigError> {
    let (spec, text) = load_text(&opts.experiments_dir, &opts.experiment)?;
    let full = spec.clone();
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
                return Err(ConfigError::unknown(
                    "environment of this experiment",
                    env,
                    spec.env.iter().map(|e| e.id.as_str()),
                ));
            }
            spec.env.retain(|e| envs.contains(&e.id));
        }
        None => spec
            .env
            .retain(|e| match default_env(&full, &e.id, opts.quick) {
                Ok(()) => true,
                Err(why) => {
                    eprintln!("{}: {why}", e.id);
                    false
                }
            }),
    }
    let kept = |e: &super::experiment::EnvEntry| spec.env.iter().any(|k| k.id == e.id);
    let spec_file = opts
        .experiments_dir
        .join(&opts.experiment)
        .join("spec.toml");
    let mut runs = plan_envs(&full, opts.quick, opts.seeds.as_deref(), kept).map_err(|e| {
        ConfigError::File {
            path: spec_file.display().to_string(),
            message: e.to_string(),
        }
    })?;
    if let Some(labels) = &opts.runs {
        keep_labels(&mut runs, labels, &full)?;
    }
    opts.selection.check(&runs)?;
    runs.retain(|r| opts.selection.contains(r.index));
    let manifest = Manifest::ours(&opts.experiment, &text, opts.quick);
    Ok(Plan {
        spec,
        runs,
        manifest,
    })
}

/// Whether an experiment run without `--envs` includes its env `id`
/// (`Err`: why not, and how to include it). A quick run is the same on
/// every machine: it runs the envs that need no optional set-up (native
/// Rust and rapier), and one named with `--envs` runs whatever it needs;
/// an experiment whose every env needs a set-up runs those set up here.
/// Full budgets run every env set up here. Either way an env whose
/// simulator is missing here is left out, naming the script.
fn default_env(spec: &Spec, id: &str, quick: bool) -> Result<(), String> {
    let built_in = |e: &super::experiment::EnvEntry| crate::env::setup_script(&e.id).is_none();
    if quick && spec.env.iter().any(built_in) {
        if let Some(script) = crate::env::setup_script(id) {
            return Err(format!(
                "not in a --quick run without --envs (it needs {script}; --envs {id} runs it)"
            ));
        }
    }
    match crate::env::missing_setup(id) {
        Some(script) => Err(format!("skipped (run {script} to include it)")),
        None => Ok(()),
    }
}

/// Keeps the runs labelled one of `labels` (`--runs`), after checking that
/// each label is one of the spec's. A kept run whose warm-start source is
/// left out needs that source complete (as with `--run-index`).
fn keep_labels(
    runs: &mut Vec<PlannedRun>,
    labels: &[String],
    spec: &Spec,
) -> Result<(), ConfigError> {
    let known: Vec<&str> = spec.run.iter().map(|r| r.label()).collect();
    if let Some(bad) = labels.iter().find(|l| !known.contains(&l.as_str())) {
        return Err(ConfigError::unknown(
            "run label of this experiment",
            bad,
            known.iter().copied(),
        ));
    }
    runs.retain(|r| labels.contains(&r.label));
    Ok(())
}

/// Claims the results folder of a checked experiment for this build and
/// spec (see [`Manifest::claim`]); call before [`reproduce`].
pub fn claim(opts: &Options, plan: &Plan) -> Result<(), ManifestError> {
    plan.manifest
        .claim(&opts.out.join(&opts.experiment), opts.allow_mixed)
}

/// Why a run did not complete.
struct Failure {
    message: String,
    /// Stopped by a signal, with a checkpoint.
    interrupted: bool,
}

impl From<String> for Failure {
    fn from(message: String) -> Self {
        Self {
            message,
            interrupted: false,
        }
    }
}

#[allow(clippy::too_many_arguments)]
fn run_one(
    run: &PlannedRun,
    lock: RunLock,
    experiment: &str,
    dir: &Path,
    episodes: usize,
    expert: usize,
    mode: ProgressMode,
    tensorboard: Option<&Path>,
) -> Result<Summary, Failure> {
    let source_networks = |src: &Source| {
        let path = run.source_networks(src, dir);
        if path.is_file() {
            Ok(path)
        } else {
            Err(format!(
                "{} has no networks of run `{}` (same env and seed): it must complete first",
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
        evaluation: Default::default(),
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
    let prepared = prepare_holding(request, Some(lock)).map_err(|e| e.to_string())?;
    prepared.train().map_err(|e| Failure {
        interrupted: matches!(e, RunError::Interrupted { .. }),
        message: e.to_string(),
    })
}

/// One phase's runs: those not tried yet, and those another process held
/// when tried (taken up once none is left untried, waiting for their lock).
struct Phase {
    untried: Mutex<VecDeque<PlannedRun>>,
    held: Mutex<Vec<PlannedRun>>,
}

impl Phase {
    fn new(runs: Vec<PlannedRun>) -> Self {
        Self {
            untried: Mutex::new(runs.into()),
            held: Mutex::new(Vec::new()),
        }
    }

    /// The next run for this process, with its lock (or why the lock could
    /// not be taken); `None` when none is left or a signal asked to stop.
    fn next(&self, dir: &Path) -> Option<(PlannedRun, std::io::Result<RunLock>)> {
        loop {
            // No run starts once a signal asked to stop.
            if super::signal::pending().is_some() {
                return None;
            }
            let Some(run) = self.untried.lock().ok().and_then(|mut q| q.pop_front()) else {
                break;
            };
            let csv = run.csv_path(dir);
            match RunLock::try_acquire(&csv) {
                Ok(Some(lock)) => return Some((run, Ok(lock))),
                Ok(None) => {
                    eprintln!(
                        "{}: another hirl process{} is writing it; this one goes on with the \
                         other runs and comes back to it",
                        csv.display(),
                        RunLock::holder(&csv).map_or_else(String::new, |p| format!(" (pid {p})"))
                    );
                    self.held.lock().ok()?.push(run);
                }
                Err(e) => return Some((run, Err(e))),
            }
        }
        let run = self.held.lock().ok().and_then(|mut h| h.pop())?;
        match wait_for_lock(&run.csv_path(dir)) {
            Ok(Some(lock)) => Some((run, Ok(lock))),
            Ok(None) => None,
            Err(e) => Some((run, Err(e))),
        }
    }
}

/// Waits until this process holds the lock of the run writing `csv`
/// (`None`: a signal asked to stop first).
fn wait_for_lock(csv: &Path) -> std::io::Result<Option<RunLock>> {
    loop {
        if super::signal::pending().is_some() {
            return Ok(None);
        }
        if let Some(lock) = RunLock::try_acquire(csv)? {
            return Ok(Some(lock));
        }
        std::thread::sleep(std::time::Duration::from_millis(200));
    }
}

/// Runs a checked experiment ([`check`]); returns one outcome per planned run.
pub fn reproduce(opts: &Options, plan: Plan) -> Vec<Outcome> {
    let Plan { spec, runs, .. } = plan;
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
        let phase = Phase::new(phase);
        std::thread::scope(|scope| {
            for _ in 0..opts.jobs {
                scope.spawn(|| {
                    while let Some((run, lock)) = phase.next(&dir) {
                        let result = match lock {
                            Err(e) => Err(Failure::from(e.to_string())),
                            Ok(_) if run.complete(&dir) => Ok(None),
                            Ok(lock) => {
                                let mode = match (show, opts.progress) {
                                    (true, _) => ProgressMode::Group(multi.clone()),
                                    (false, true) => ProgressMode::Lines,
                                    (false, false) => ProgressMode::Off,
                                };
                                let (episodes, expert) = (run.eval_episodes, spec.expert_states);
                                let tb = opts.tensorboard.as_deref();
                                run_one(
                                    &run,
                                    lock,
                                    &opts.experiment,
                                    &dir,
                                    episodes,
                                    expert,
                                    mode,
                                    tb,
                                )
                                .map(Some)
                            }
                        };
                        overall.inc(1);
                        let interrupted = result.as_ref().is_err_and(|f| f.interrupted);
                        let result = result.map_err(|f| f.message);
                        if let Ok(mut o) = outcomes.lock() {
                            o.push(Outcome {
                                run,
                                result,
                                interrupted,
                            });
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
