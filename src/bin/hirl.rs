//! `hirl`: train any agent on any environment, list what exists.
//!
//! Exit status: 0 on success, 2 for a bad command line or configuration
//! (reported before any training starts), 1 for a failure during a run, 75
//! when SIGTERM or SIGUSR1 stopped `train` or `reproduce` after a checkpoint.

#[path = "hirl/finish.rs"]
mod finish;
#[path = "hirl/list.rs"]
mod list;
#[path = "hirl/select.rs"]
mod select;
#[path = "hirl/spec_arg.rs"]
mod spec_arg;
#[path = "hirl/steps.rs"]
mod steps;
#[path = "hirl/train.rs"]
mod train;

use clap::{Parser, Subcommand};
use hirl::config::{parse_set, ConfigError};
use hirl::run::experiment;
use hirl::run::launch::LaunchError;
use hirl::run::signal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// `--help`'s closing text: examples, one a line, and the exit statuses.
const AFTER_HELP: &str = "\
Examples:
  hirl list
  hirl list --algo hi-dqn
  hirl train --env CartPole-v1 --algo hi-dqn --steps 50k --seed 123
  hirl train --env CartPole-v1 --algo hi-dqn --steps 50000 --out runs/hi-dqn.csv
  hirl train --env CartPole-v1 --algo ppo --set n_envs=8 --set net_arch=[64,64] --set activation=tanh
  hirl train --env Pendulum-v1 --algo hi-sac --set n_envs=1 --set learning_starts=1000
  hirl reproduce table1-discrete --quick
  hirl reproduce table1-discrete --plan
  hirl reproduce path/to/my-experiment/spec.toml --quick
  hirl slurm table1-continuous --partition cpu --time 24:00:00

Exit status: 0 success, 2 bad command line or configuration (before any training),
1 a run failed, 75 stopped by SIGTERM or SIGUSR1 with a checkpoint written (run the
same command again to continue; train needs --resume).";

/// Research-reproduction suite for Conceptual Belief-Informed RL (HI-RL).
#[derive(Parser)]
#[command(
    name = "hirl",
    version = concat!(env!("CARGO_PKG_VERSION"), " (commit ", env!("HIRL_GIT_COMMIT"), ")"),
    about = "Research-reproduction suite for Conceptual Belief-Informed RL (HI-RL)",
    after_help = AFTER_HELP
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// List environments, algorithms and every algorithm's hyperparameters with defaults.
    List {
        /// Show only this algorithm's hyperparameters.
        #[arg(long)]
        algo: Option<String>,
        /// Folder of experiment specs.
        #[arg(long, default_value = "experiments")]
        experiments: PathBuf,
    },
    /// Train one agent on one environment and write its evaluation rows as CSV.
    ///
    /// The CSV goes to --out, by default runs/<env>__<algo>__<seed>.csv (an
    /// existing file is refused unless --force or --resume). Progress goes to
    /// stderr: a bar on a terminal, else a line after an evaluation (at most
    /// one every 30 s).
    ///
    /// On SIGTERM or SIGUSR1 the run checkpoints at its next step (to --checkpoint, or
    /// the CSV path with .ckpt appended) and exits with status 75; the same command
    /// with --resume continues it.
    Train(Box<train::TrainArgs>),
    /// Reproduce a paper table or ablation: every (env, algo, seed) of experiments/<NAME>/spec.toml.
    ///
    /// Full budgets write to results/<NAME>/ (what `figures` reads); --quick budgets
    /// write to scratch/results/<NAME>/ unless --out says otherwise. Complete runs are
    /// skipped and every run checkpoints (default: every tenth of its budget), so an
    /// interrupted reproduction continues where it stopped: an interrupted run resumes
    /// from its last checkpoint and writes the CSV it would have written anyway.
    /// Runs that others warm-start from (`init_from`, `concepts_from`) run first.
    ///
    /// Without --envs it runs every env set up on this machine (the others are named
    /// with the script they need); with --quick, the same envs on every machine: those
    /// that need no optional set-up (unless every env of the experiment needs one).
    /// When every run is done it prints the finding (per env, each HI agent minus its
    /// baseline: final, best and AUC with 95% bootstrap intervals, the verdict, the
    /// paper's gap) and writes figures to <out>/../figures/<NAME>/ and RESULTS.md to
    /// <out>/../experiments/<NAME>/, or, where that folder holds the spec (full budgets
    /// in results/), prints the `figures` command that rewrites the committed files.
    ///
    /// --plan lists the runs with their index; --run-index and --shard do some of
    /// them (e.g. one per cluster task). On SIGTERM or SIGUSR1 the runs in progress
    /// checkpoint and stop, no further run starts, and the exit status is 75. The
    /// results folder's manifest.toml records the hirl commit and the spec's hash;
    /// a folder written by another commit or spec is refused (--allow-mixed overrides).
    Reproduce(ReproduceArgs),
    /// Play episodes of a saved agent (networks from train --save-networks or
    /// --save-best, or a reproduce run's .networks file).
    ///
    /// The agent is rebuilt from what the networks' .safetensors records
    /// (algorithm, hyperparameters, env, observation statistics); without
    /// --seed the episodes replay the run's evaluation that scored the
    /// networks, so the mean equals that CSV row's eval_return_mean. Prints
    /// each episode's return and length, then the mean +- std. A file that
    /// does not fit the algorithm or the env's observation/action shapes
    /// exits with status 2.
    Eval(EvalArgs),
    /// Write (and with --submit, submit) Slurm jobs that reproduce an experiment.
    ///
    /// Writes <out>/<NAME>/slurm/{runs.sbatch,figures.sbatch,submit.sh}: a job array
    /// with one task per run of `hirl reproduce NAME --plan` (task id = run index),
    /// each task requeued from its checkpoint when it reaches --time (Slurm signals
    /// USR1 --signal-before seconds ahead), then the figures and RESULTS.md job
    /// after every run (--dependency=afterok). Task logs: <out>/<NAME>/slurm/logs/.
    Slurm(SlurmArgs),
}

#[derive(clap::Args)]
struct EvalArgs {
    /// Networks saved by a run (hirl's file or its .safetensors copy).
    #[arg(long, value_name = "FILE")]
    networks: PathBuf,
    /// Environment id (default: the run's).
    #[arg(long)]
    env: Option<String>,
    /// gym.make kwargs of a bridged environment, as a JSON object (default: the run's).
    #[arg(long, value_name = "JSON")]
    env_kwargs: Option<String>,
    /// Algorithm of the networks (default: the one recorded with them).
    #[arg(long)]
    algo: Option<String>,
    /// Override one hyperparameter (network shapes of files that record none).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    sets: Vec<String>,
    /// Episodes (default: the recorded evaluation's, else 10).
    #[arg(long)]
    episodes: Option<usize>,
    /// Act with the deterministic policy (greedy, or the mean action).
    #[arg(long, conflicts_with = "stochastic")]
    deterministic: bool,
    /// Act with the exploration policy (sampled actions; epsilon-greedy for the DQN family).
    #[arg(long)]
    stochastic: bool,
    /// Cut an episode after N env steps (default: the recorded evaluation's, else none).
    #[arg(long, value_name = "N", value_parser = steps::parse, allow_negative_numbers = true)]
    max_steps: Option<u64>,
    /// Fresh episodes as a run with this seed evaluates (first reset seed + 10000)
    /// instead of replaying the recorded evaluation.
    #[arg(long)]
    seed: Option<u64>,
    /// Write the first episode as an animated GIF into DIR (<env>__<algo>__<seed>.gif).
    #[arg(long, value_name = "DIR")]
    video: Option<PathBuf>,
}

#[derive(clap::Args)]
struct SlurmArgs {
    #[command(flatten)]
    select: select::SelectArgs,
    /// Slurm partition (default: the cluster's default partition).
    #[arg(long)]
    partition: Option<String>,
    /// Time limit of one allocation; longer runs continue in the next one.
    #[arg(long, default_value = "24:00:00", value_name = "[D-]HH:MM:SS")]
    time: String,
    /// Seconds before the time limit at which Slurm signals the task to checkpoint.
    #[arg(long, default_value_t = 300, value_name = "S")]
    signal_before: u64,
    /// CPUs per task (exported as RAYON_NUM_THREADS: the conv layers split image chunks over them).
    #[arg(long, default_value_t = 1)]
    cpus_per_task: usize,
    /// Memory per task, as sbatch --mem takes it.
    #[arg(long, default_value = "4G")]
    mem: String,
    /// Array tasks running at a time (default: as many as the cluster gives).
    #[arg(long, value_name = "N")]
    max_parallel: Option<usize>,
    /// Submit the jobs (runs submit.sh) instead of only writing them.
    #[arg(long)]
    submit: bool,
}

#[derive(clap::Args)]
struct ReproduceArgs {
    #[command(flatten)]
    select: select::SelectArgs,
    /// Runs at a time (default: the number of cores); RAYON_NUM_THREADS, unless set, becomes cores / jobs.
    #[arg(long)]
    jobs: Option<usize>,
    /// No progress (bars on a terminal, a line per run now and then elsewhere).
    #[arg(long)]
    quiet: bool,
    /// Also write TensorBoard event files, one folder per run named like its
    /// CSV: DIR/<experiment>/<env>__<label>__<seed>/ (watch with
    /// `tensorboard --logdir DIR`).
    #[arg(long, value_name = "DIR")]
    tensorboard: Option<PathBuf>,
    /// Print the runs (index, env, label, seed, budget, estimated CPU-hours, CSV) and exit.
    #[arg(long)]
    plan: bool,
    /// With --plan: one JSON object per line.
    #[arg(long, requires = "plan")]
    json: bool,
    /// Do only the run with this index of --plan.
    #[arg(long, value_name = "I", conflicts_with = "shard")]
    run_index: Option<usize>,
    /// Do only the runs whose index is I mod N, e.g. --shard 0/4.
    #[arg(long, value_name = "I/N")]
    shard: Option<String>,
}

/// `--env-kwargs` as JSON.
pub(crate) fn parse_env_kwargs(
    arg: Option<&str>,
) -> Result<Option<serde_json::Value>, ConfigError> {
    arg.map(serde_json::from_str::<serde_json::Value>)
        .transpose()
        .map_err(|e| ConfigError::BadArgument {
            flag: "--env-kwargs",
            value: format!("{} ({e})", arg.unwrap_or_default()),
            expected: "a JSON object, e.g. '{\"continuous\": true}'",
        })
}

fn eval_cmd(args: EvalArgs) -> Result<ExitCode, ConfigError> {
    use hirl::run::evaluate::{evaluate, EvalRequest};
    let request = EvalRequest {
        networks: args.networks,
        env: args.env,
        env_kwargs: parse_env_kwargs(args.env_kwargs.as_deref())?,
        algo: args.algo,
        overrides: args
            .sets
            .iter()
            .map(|s| parse_set(s))
            .collect::<Result<_, _>>()?,
        episodes: args.episodes,
        stochastic: match (args.stochastic, args.deterministic) {
            (true, _) => Some(true),
            (_, true) => Some(false),
            _ => None,
        },
        max_steps: args.max_steps,
        seed: args.seed,
        video: args.video,
    };
    match evaluate(&request) {
        Ok(report) => {
            for line in report.lines() {
                println!("{line}");
            }
            Ok(ExitCode::SUCCESS)
        }
        Err(LaunchError::Config(e)) => Err(e),
        Err(LaunchError::Run(e)) => {
            eprintln!("error: {e}");
            Ok(ExitCode::from(1))
        }
    }
}

/// The results root: `--out`, else `results` (or `scratch/results` with --quick).
/// Estimated CPU-seconds of each run, from measured runs in `dirs`.
fn estimates(runs: &[experiment::PlannedRun], dirs: &[PathBuf]) -> Vec<Option<f64>> {
    runs.iter()
        .map(|r| {
            dirs.iter()
                .find_map(|d| hirl::report::estimate::cpu_seconds(r, d))
        })
        .collect()
}

fn reproduce_cmd(args: ReproduceArgs) -> Result<ExitCode, ConfigError> {
    use hirl::run::reproduce::{check, claim, reproduce, Selection};
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let jobs = args.jobs.unwrap_or(cores);
    // Rayon's pool (the conv layers' image chunks, linfa's K-means
    // assignments) gets the cores the runs leave: one thread a run when
    // they fill the machine. `hirl train`, one run, leaves it all cores.
    if std::env::var_os("RAYON_NUM_THREADS").is_none() {
        std::env::set_var(
            "RAYON_NUM_THREADS",
            (cores / jobs.max(1)).max(1).to_string(),
        );
    }
    let selection = match (&args.run_index, &args.shard) {
        (Some(i), _) => Selection::Index(*i),
        (None, Some(s)) => Selection::shard(s)?,
        (None, None) => Selection::All,
    };
    let opts = args.select.options(select::Execution {
        jobs,
        progress: !args.quiet,
        tensorboard: args.tensorboard.clone(),
        selection,
    })?;
    let out = opts.out.clone();
    let plan = check(&opts)?;
    let dir = out.join(&opts.experiment);
    if args.plan {
        let measured = [dir.clone(), Path::new("results").join(&opts.experiment)];
        let cpu_s = estimates(&plan.runs, &measured);
        if args.json {
            print!("{}", hirl::run::plan::json_lines(&plan.runs, &dir, &cpu_s));
        } else {
            print!("{}", hirl::run::plan::table(&plan.runs, &dir, &cpu_s));
        }
        return Ok(ExitCode::SUCCESS);
    }
    if let Err(e) = claim(&opts, &plan) {
        eprintln!("error: {e}");
        return Ok(ExitCode::from(2));
    }
    eprintln!(
        "{}: {} runs ({} budgets), {} at a time, into {}",
        opts.experiment,
        plan.runs.len(),
        if opts.quick { "quick" } else { "full" },
        jobs,
        dir.display()
    );
    let planned = plan.runs.len();
    let outcomes = reproduce(&opts, plan);
    let mut failed = 0;
    let w = outcomes
        .iter()
        .map(|o| o.run.label.len())
        .max()
        .unwrap_or(0)
        .max(22);
    println!(
        "{:<26} {:<w$} {:>5} {:>9} {:>20} {:>8}",
        "env", "run", "seed", "steps", "final eval return", "sps"
    );
    for o in &outcomes {
        let r = &o.run;
        match &o.result {
            Ok(Some(s)) => println!(
                "{:<26} {:<w$} {:>5} {:>9} {:>11.2} +- {:<6.2} {:>8.0}",
                r.env, r.label, r.seed, s.steps, s.eval_return_mean, s.eval_return_std, s.sps
            ),
            Ok(None) => println!(
                "{:<26} {:<w$} {:>5} {:>9} {:>20} {:>8}",
                r.env, r.label, r.seed, r.steps, "(complete, skipped)", "-"
            ),
            Err(e) if o.interrupted => {
                println!(
                    "{:<26} {:<w$} {:>5} INTERRUPTED: {e}",
                    r.env, r.label, r.seed
                );
            }
            Err(e) => {
                failed += 1;
                println!("{:<26} {:<w$} {:>5} FAILED: {e}", r.env, r.label, r.seed);
            }
        }
    }
    // Unfinished work after a signal: interrupted runs or runs not started
    // (a signal after the last run completed leaves nothing to continue).
    let unfinished = outcomes.iter().any(|o| o.interrupted) || outcomes.len() < planned;
    let stopped = signal::pending().filter(|_| unfinished);
    if let Some(sig) = stopped {
        eprintln!(
            "stopped by {sig}: {} of {planned} runs not started; the same command continues (interrupted runs resume from their checkpoint)",
            planned - outcomes.len()
        );
    }
    // The finding, once every run of the experiment was tried: not after
    // a signal (the same command continues), nor for one index or shard
    // (a cluster's array task; its figures job draws the whole).
    let mut report_failed = false;
    match (stopped, &opts.selection) {
        (Some(_), _) => {}
        (None, Selection::All) => {
            if let Err(e) =
                finish::finish(&out, &opts.experiment, &opts.experiments_dir, opts.quick)
            {
                eprintln!("error: the summary of {}: {e}", dir.display());
                report_failed = true;
            }
        }
        (None, _) => println!(
            "figures and RESULTS.md, once every run is done: {}",
            finish::figures_command(&out)
        ),
    }
    Ok(if failed > 0 || report_failed {
        ExitCode::from(1)
    } else if stopped.is_some() {
        ExitCode::from(signal::EXIT_INTERRUPTED)
    } else {
        ExitCode::SUCCESS
    })
}

fn slurm_cmd(args: SlurmArgs) -> Result<ExitCode, ConfigError> {
    use hirl::run::reproduce::{check, claim, Selection};
    use hirl::run::slurm::{scripts, SlurmOptions};
    let opts = args.select.options(select::Execution {
        jobs: 1,
        progress: false,
        tensorboard: None,
        selection: Selection::All,
    })?;
    let plan = check(&opts)?;
    // Claimed now: the jobs must find this build and spec there.
    if let Err(e) = claim(&opts, &plan) {
        eprintln!("error: {e}");
        return Ok(ExitCode::from(2));
    }
    let absolute = |p: &Path| {
        std::fs::canonicalize(p).map_err(|e| ConfigError::File {
            path: p.display().to_string(),
            message: e.to_string(),
        })
    };
    let out = absolute(&opts.out)?;
    let hirl_bin = std::env::current_exe()
        .map_err(|e| ConfigError::File {
            path: "hirl".into(),
            message: e.to_string(),
        })
        .and_then(|p| absolute(&p))?;
    let slurm = SlurmOptions {
        experiment: opts.experiment.clone(),
        quick: opts.quick,
        seeds: opts.seeds.clone(),
        partition: args.partition,
        time: args.time,
        signal_before: args.signal_before,
        cpus_per_task: args.cpus_per_task,
        mem: args.mem,
        max_parallel: args.max_parallel,
        experiments_dir: absolute(&opts.experiments_dir)?,
        figures: hirl_bin.with_file_name("figures"),
        hirl: hirl_bin,
        workdir: absolute(Path::new("."))?,
        figures_root: out.parent().map_or_else(|| out.clone(), Path::to_path_buf),
        out,
    };
    let command = std::env::args().collect::<Vec<_>>().join(" ");
    let s = scripts(&slurm, &plan, &command)?;
    let submit = s.write().map_err(|e| ConfigError::File {
        path: s.dir.display().to_string(),
        message: e.to_string(),
    })?;
    eprintln!(
        "{}: {} runs (indices {}) as a Slurm job array; wrote {}/{{runs.sbatch,figures.sbatch,submit.sh}}",
        opts.experiment,
        plan.runs.len(),
        hirl::run::plan::index_ranges(&plan.runs),
        s.dir.display()
    );
    if !args.submit {
        println!("submit with: {}", submit.display());
        return Ok(ExitCode::SUCCESS);
    }
    match std::process::Command::new("bash").arg(&submit).status() {
        Ok(st) if st.success() => Ok(ExitCode::SUCCESS),
        Ok(st) => {
            eprintln!("error: {} failed ({st})", submit.display());
            Ok(ExitCode::from(1))
        }
        Err(e) => {
            eprintln!("error: running {}: {e}", submit.display());
            Ok(ExitCode::from(1))
        }
    }
}

/// SIGTERM and SIGUSR1 checkpoint and stop a run (exit status 75).
fn install_signals() -> Result<(), ConfigError> {
    signal::install().map_err(|e| ConfigError::Env(format!("installing signal handlers: {e}")))
}

fn main() -> ExitCode {
    hirl::run::allocator::tune_allocator();
    let cli = Cli::parse();
    let result = match cli.command {
        Command::List { algo, experiments } => {
            list::list(algo.as_deref(), &experiments).map(|_| ExitCode::SUCCESS)
        }
        Command::Train(args) => install_signals().and_then(|_| train::train_cmd(*args)),
        Command::Reproduce(args) => install_signals().and_then(|_| reproduce_cmd(args)),
        Command::Eval(args) => eval_cmd(args),
        Command::Slurm(args) => slurm_cmd(args),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}
