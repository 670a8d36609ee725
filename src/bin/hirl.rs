//! `hirl`: train any agent on any environment, list what exists.
//!
//! Exit status: 0 on success, 2 for a bad command line or configuration
//! (reported before any training starts), 1 for a failure during a run.

use clap::{Parser, Subcommand};
use hirl::agent;
use hirl::config::{parse_set, read_table, show_value, ConfigError};
use hirl::env;
use hirl::run::experiment;
use hirl::run::launch::{prepare, ConceptsFrom, LaunchError, RunRequest};
use hirl::run::{CheckpointOptions, ProgressMode, RunError};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Research-reproduction suite for Conceptual Belief-Informed RL (HI-RL).
///
/// Examples:
///   hirl list
///   hirl train --env CartPole-v1 --algo hi-dqn --steps 50000 --seed 123 --out runs/hi-dqn.csv
///   hirl train --env CartPole-v1 --algo ppo --set n_envs=8 --set net_arch=[64,64] --set activation=tanh
#[derive(Parser)]
#[command(
    name = "hirl",
    version,
    about = "Research-reproduction suite for Conceptual Belief-Informed RL (HI-RL)",
    after_help = "Examples:\n  hirl list\n  hirl list --algo hi-dqn\n  hirl train --env CartPole-v1 --algo hi-dqn --steps 50000 --seed 123 --out runs/hi-dqn.csv\n  hirl train --env Pendulum-v1 --algo hi-sac --set n_envs=1 --set learning_starts=1000\n  hirl reproduce table1-discrete --quick\n\nExit status: 0 success, 2 bad command line or configuration (before any training), 1 a run failed."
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
    Train(Box<TrainArgs>),
    /// Reproduce a paper table or ablation: every (env, algo, seed) of experiments/<NAME>/spec.toml.
    ///
    /// Full budgets write to results/<NAME>/ (what `figures` reads); --quick budgets
    /// write to scratch/results/<NAME>/ unless --out says otherwise. Complete runs are
    /// skipped and every run checkpoints (default: every tenth of its budget), so an
    /// interrupted reproduction continues where it stopped: an interrupted run resumes
    /// from its last checkpoint and writes the CSV it would have written anyway.
    /// Runs that others warm-start from (`init_from`, `concepts_from`) run first.
    Reproduce(ReproduceArgs),
}

#[derive(clap::Args)]
struct ReproduceArgs {
    /// Experiment name, e.g. table1-discrete (see `hirl list`).
    experiment: String,
    /// Use the quick budgets (minutes on 2 cores) instead of the paper-scale ones.
    #[arg(long)]
    quick: bool,
    /// Seeds to run, e.g. --seeds 123,321 (default: the spec's, 123,321,666).
    #[arg(long)]
    seeds: Option<String>,
    /// Only these environments of the spec, e.g. --envs Pendulum-v1,CartPole-v1.
    #[arg(long, value_delimiter = ',')]
    envs: Option<Vec<String>>,
    /// Runs at a time (default: the number of cores).
    #[arg(long)]
    jobs: Option<usize>,
    /// Results root (default: results, or scratch/results with --quick).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Folder of experiment specs.
    #[arg(long, default_value = "experiments")]
    experiments: PathBuf,
    /// No progress bars.
    #[arg(long)]
    quiet: bool,
}

#[derive(clap::Args)]
struct TrainArgs {
    /// Environment id, e.g. CartPole-v1, Hopper-v5, LunarLander-v3, MetaDrive-XTSC
    /// (see `hirl list`), or gym:<any installed Gymnasium id>, e.g. gym:Hopper-v5.
    #[arg(long)]
    env: String,
    /// Keyword arguments for gym.make of a bridged environment, as a JSON object,
    /// e.g. --env-kwargs '{"continuous": true}'.
    #[arg(long, value_name = "JSON")]
    env_kwargs: Option<String>,
    /// Algorithm, e.g. dqn, ddqn, dueling-dqn, hi-dqn, ppo, hi-ppo, a2c.
    #[arg(long)]
    algo: String,
    /// Env-step budget over all parallel environments.
    #[arg(long, default_value_t = 100_000)]
    steps: u64,
    /// The one seed that decides everything (env, exploration, init, K-means).
    #[arg(long, default_value_t = 123)]
    seed: u64,
    /// Evaluate every this many env steps (10 deterministic episodes).
    #[arg(long, default_value_t = 5_000)]
    eval_every: u64,
    /// Episodes per evaluation.
    #[arg(long, default_value_t = 10)]
    eval_episodes: usize,
    /// CSV output file (one row per evaluation).
    #[arg(long)]
    out: Option<PathBuf>,
    /// TOML file of hyperparameters (applied before --set).
    #[arg(long)]
    config: Option<PathBuf>,
    /// Override one hyperparameter, e.g. --set learning_rate=3e-4 (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    sets: Vec<String>,
    /// Experiment name written in the CSV.
    #[arg(long, default_value = "train")]
    experiment: String,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
    /// Write a checkpoint every N env steps (to --checkpoint, default <out>.ckpt).
    #[arg(long, value_name = "N", default_value_t = 0)]
    checkpoint_every: u64,
    /// Checkpoint file (default: the CSV path with .ckpt appended).
    #[arg(long, value_name = "FILE")]
    checkpoint: Option<PathBuf>,
    /// Resume from the checkpoint if it exists (else start afresh). The
    /// resumed run writes the same CSV as an uninterrupted one (wall_s and sps aside).
    #[arg(long)]
    resume: bool,
    /// Keep the checkpoint after the run completes (default: delete it).
    #[arg(long)]
    keep_checkpoint: bool,
    /// Stop after N env steps with a checkpoint; continue later with --resume.
    #[arg(long, value_name = "N")]
    stop_at: Option<u64>,
    /// Warm start: load the networks another run saved with --save-networks.
    #[arg(long, value_name = "FILE")]
    init_from: Option<PathBuf>,
    /// Save the final networks (online and target) to FILE.
    #[arg(long, value_name = "FILE")]
    save_networks: Option<PathBuf>,
    /// HI agents: fit the concepts on states of the deterministic policy in
    /// FILE (saved with --save-networks) instead of the agent's own warm-up.
    #[arg(long, value_name = "FILE")]
    concepts_from: Option<PathBuf>,
    /// Algorithm whose networks --concepts-from holds (default: --algo).
    #[arg(long, value_name = "ALGO")]
    concepts_algo: Option<String>,
    /// Number of expert states for --concepts-from (the authors used 10,000).
    #[arg(long, value_name = "N", default_value_t = 10_000)]
    expert_states: usize,
}

fn list(algo: Option<&str>, experiments: &Path) -> Result<(), ConfigError> {
    let algos = agent::algorithms();
    if let Some(name) = algo {
        let a = agent::algorithm(name)?;
        println!("{} ({} actions): {}", a.name, a.actions.as_str(), a.summary);
        for (k, v) in &a.defaults() {
            println!(
                "  {k} = {}    # {}",
                show_value(v),
                agent::provenance::describe(a.name, k)
            );
        }
        return Ok(());
    }
    println!("Environments (--env ID; also gym:<any installed Gymnasium id>):");
    for r in env::registrations() {
        let setup = match r.physics {
            env::Physics::Mujoco => "scripts/setup-mujoco.sh",
            _ => "scripts/setup-python-envs.sh",
        };
        match r.make {
            env::Maker::Rust(_) => match env::spec(r.id) {
                Ok(spec) => println!("  {spec}"),
                Err(_) => println!("  {}  [{}; needs {setup}]", r.id, r.physics.describe()),
            },
            env::Maker::Bridge => println!(
                "  {}  max_episode_steps {}  [{}; needs {setup}]",
                r.id,
                r.max_episode_steps
                    .map_or("simulator's own".into(), |n| n.to_string()),
                r.physics.describe()
            ),
        }
    }
    println!(
        "\nExperiments (hirl reproduce NAME [--quick]), from {}:",
        experiments.display()
    );
    for name in &experiment::list(experiments) {
        let desc = experiment::load(experiments, name)
            .map(|s| s.description)
            .unwrap_or_else(|e| format!("(spec error: {e})"));
        println!("  {name:<20} {desc}");
    }
    println!("\nAlgorithms (hirl list --algo NAME for all hyperparameters):");
    for a in algos {
        let vs = a
            .baseline
            .map(|b| format!(" (HI; baseline {b})"))
            .unwrap_or_default();
        println!(
            "  {:<12} {} actions; {}{vs}",
            a.name,
            a.actions.as_str(),
            a.summary
        );
    }
    for a in algos {
        println!("\n[{}]", a.name);
        let keys: Vec<String> = a
            .defaults()
            .iter()
            .map(|(k, v)| format!("{k}={}", show_value(v)))
            .collect();
        println!("  {}", keys.join("  "));
    }
    Ok(())
}

fn train_cmd(args: TrainArgs) -> Result<ExitCode, ConfigError> {
    // ---- everything is validated before any training starts ----
    let mut overrides = Vec::new();
    if let Some(path) = &args.config {
        overrides.extend(read_table(path)?);
    }
    for s in &args.sets {
        overrides.push(parse_set(s)?);
    }
    let env_kwargs = args
        .env_kwargs
        .as_deref()
        .map(serde_json::from_str::<serde_json::Value>)
        .transpose()
        .map_err(|e| ConfigError::BadArgument {
            flag: "--env-kwargs",
            value: format!("{} ({e})", args.env_kwargs.clone().unwrap_or_default()),
            expected: "a JSON object, e.g. '{\"continuous\": true}'",
        })?;
    let request = RunRequest {
        env_kwargs,
        experiment: args.experiment,
        env: args.env,
        algo: args.algo.clone(),
        label: None,
        overrides,
        steps: args.steps,
        seed: args.seed,
        eval_every: args.eval_every,
        eval_episodes: args.eval_episodes,
        out: args.out,
        progress: if args.quiet {
            ProgressMode::Off
        } else {
            ProgressMode::Bar
        },
        checkpoint: CheckpointOptions {
            every: args.checkpoint_every,
            path: args.checkpoint,
            resume: args.resume,
            keep: args.keep_checkpoint,
            stop_at: args.stop_at,
            fingerprint: String::new(),
        },
        init_from: args.init_from,
        save_networks: args.save_networks,
        concepts_from: args.concepts_from.map(|networks| ConceptsFrom {
            networks,
            algo: args.concepts_algo.unwrap_or(args.algo),
            overrides: Vec::new(),
            states: args.expert_states,
        }),
    };
    let run = match prepare(request) {
        Ok(run) => run,
        Err(LaunchError::Config(e)) => return Err(e),
        Err(LaunchError::Run(e)) => {
            eprintln!("error: {e}");
            return Ok(ExitCode::from(1));
        }
    };
    let cfg = run.config.clone();
    match run.train() {
        Ok(summary) => {
            if let Some(csv) = &summary.csv {
                eprintln!("wrote {}", csv.display());
            }
            println!("{}", summary.final_line(&cfg));
            Ok(ExitCode::SUCCESS)
        }
        Err(RunError::Paused { step, checkpoint }) => {
            eprintln!(
                "paused at env step {step}: checkpoint {}; continue with the same command and --resume",
                checkpoint.display()
            );
            Ok(ExitCode::SUCCESS)
        }
        Err(e) => {
            eprintln!("error: run stopped: {e}");
            Ok(ExitCode::from(1))
        }
    }
}

fn reproduce_cmd(args: ReproduceArgs) -> Result<ExitCode, ConfigError> {
    use hirl::run::reproduce::{check, reproduce, Options};
    let jobs = args
        .jobs
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let out = args.out.clone().unwrap_or_else(|| {
        PathBuf::from(if args.quick {
            "scratch/results"
        } else {
            "results"
        })
    });
    let opts = Options {
        experiment: args.experiment.clone(),
        quick: args.quick,
        seeds: args
            .seeds
            .as_deref()
            .map(experiment::parse_seeds)
            .transpose()?,
        envs: args.envs.clone(),
        jobs,
        out: out.clone(),
        experiments_dir: args.experiments.clone(),
        progress: !args.quiet,
    };
    let plan = check(&opts)?;
    eprintln!(
        "{}: {} runs ({} budgets), {} at a time, into {}",
        opts.experiment,
        plan.runs.len(),
        if opts.quick { "quick" } else { "full" },
        jobs,
        out.join(&opts.experiment).display()
    );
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
            Err(e) => {
                failed += 1;
                println!("{:<26} {:<w$} {:>5} FAILED: {e}", r.env, r.label, r.seed);
            }
        }
    }
    let figures = if opts.quick {
        format!(
            "cargo run --release --bin figures -- --results {} --figures scratch/figures --experiments scratch/experiments",
            out.display()
        )
    } else {
        "cargo run --release --bin figures".to_string()
    };
    println!("figures and RESULTS.md: {figures}");
    Ok(if failed > 0 {
        ExitCode::from(1)
    } else {
        ExitCode::SUCCESS
    })
}

fn main() -> ExitCode {
    // Several runs at once each use one matmul thread (as fast, and they share the cores).
    if std::env::var_os("RAYON_NUM_THREADS").is_none() {
        std::env::set_var("RAYON_NUM_THREADS", "1");
    }
    hirl::run::allocator::tune_allocator();
    let cli = Cli::parse();
    let result = match cli.command {
        Command::List { algo, experiments } => {
            list(algo.as_deref(), &experiments).map(|_| ExitCode::SUCCESS)
        }
        Command::Train(args) => train_cmd(*args),
        Command::Reproduce(args) => reproduce_cmd(args),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}
