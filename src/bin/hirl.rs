//! `hirl`: train any agent on any environment, list what exists.
//!
//! Exit status: 0 on success, 2 for a bad command line or configuration
//! (reported before any training starts), 1 for a failure during a run.

use clap::{Parser, Subcommand};
use hirl::agent;
use hirl::checkpoint::Archive;
use hirl::config::{parse_set, read_table, show_value, ConfigError};
use hirl::env;
use hirl::run::resume::{expert_states, Networks};
use hirl::run::setup::fingerprint;
use hirl::run::{train, CheckpointOptions, RunConfig, WarmStart};
use std::path::PathBuf;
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
    /// Gymnasium id, e.g. CartPole-v1 (see `hirl list`).
    #[arg(long)]
    env: String,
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

fn list(algo: Option<&str>) -> Result<(), ConfigError> {
    let algos = agent::algorithms();
    if let Some(name) = algo {
        let a = algos
            .iter()
            .find(|a| a.name == name)
            .ok_or_else(|| ConfigError::Unknown {
                what: "algorithm",
                value: name.to_string(),
                known: algos.iter().map(|a| a.name).collect::<Vec<_>>().join(", "),
            })?;
        println!("{} ({} actions): {}", a.name, a.actions, a.summary);
        for (k, v) in &a.defaults {
            println!("  {k} = {}", show_value(v));
        }
        return Ok(());
    }
    println!("Environments:");
    for spec in env::specs() {
        println!("  {spec}");
    }
    let experiments = hirl::run::experiment::list(std::path::Path::new("experiments"));
    println!("\nExperiments (hirl reproduce NAME [--quick]):");
    for name in &experiments {
        let desc = hirl::run::experiment::load(std::path::Path::new("experiments"), name)
            .map(|s| s.description)
            .unwrap_or_else(|e| format!("(spec error: {e})"));
        println!("  {name:<20} {desc}");
    }
    println!("\nAlgorithms (hirl list --algo NAME for all hyperparameters):");
    for a in &algos {
        println!("  {:<12} {} actions; {}", a.name, a.actions, a.summary);
    }
    for a in &algos {
        println!("\n[{}]", a.name);
        let keys: Vec<String> = a
            .defaults
            .iter()
            .map(|(k, v)| format!("{k}={}", show_value(v)))
            .collect();
        println!("  {}", keys.join("  "));
    }
    Ok(())
}

fn train_cmd(args: TrainArgs) -> Result<ExitCode, ConfigError> {
    // ---- everything is validated before any training starts ----
    let spec = env::spec(&args.env).map_err(|_| ConfigError::Unknown {
        what: "environment",
        value: args.env.clone(),
        known: env::ids().join(", "),
    })?;
    let mut overrides = Vec::new();
    if let Some(path) = &args.config {
        overrides.extend(read_table(path)?);
    }
    for s in &args.sets {
        overrides.push(parse_set(s)?);
    }
    if args.steps == 0 {
        return Err(ConfigError::OutOfRange {
            field: "steps",
            value: "0".into(),
            allowed: ">= 1".into(),
        });
    }
    if args.eval_every == 0 || args.eval_episodes == 0 {
        return Err(ConfigError::OutOfRange {
            field: "eval_every/eval_episodes",
            value: format!("{}/{}", args.eval_every, args.eval_episodes),
            allowed: ">= 1".into(),
        });
    }
    agent::check(&args.algo, &spec, &overrides)?;
    let checkpoint = CheckpointOptions {
        every: args.checkpoint_every,
        path: args.checkpoint.clone(),
        resume: args.resume,
        keep: args.keep_checkpoint,
        stop_at: args.stop_at,
        fingerprint: fingerprint(&overrides),
    };
    if (checkpoint.every > 0 || checkpoint.resume || checkpoint.stop_at.is_some())
        && checkpoint.file(args.out.as_deref()).is_none()
    {
        return Err(ConfigError::OutOfRange {
            field: "checkpoint",
            value: "no file".into(),
            allowed: "--checkpoint FILE or --out FILE (the checkpoint goes to FILE.ckpt)".into(),
        });
    }
    for (flag, file) in [
        ("init-from", &args.init_from),
        ("concepts-from", &args.concepts_from),
    ] {
        if let Some(f) = file.as_ref().filter(|f| !f.is_file()) {
            return Err(ConfigError::File {
                path: f.display().to_string(),
                message: format!("--{flag}: no such file"),
            });
        }
    }
    let concepts_algo = args
        .concepts_algo
        .clone()
        .unwrap_or_else(|| args.algo.clone());
    if args.concepts_from.is_some() {
        if !args.algo.starts_with("hi-") {
            return Err(ConfigError::OutOfRange {
                field: "concepts-from",
                value: format!("with --algo {}", args.algo),
                allowed: "an HI algorithm (it fits the concepts)".into(),
            });
        }
        agent::check(&concepts_algo, &spec, &[])?;
    }
    let built = |algo: &str, o: &[(String, toml::Value)]| {
        agent::build(algo, &spec, o, args.steps, args.seed)
    };
    let mut agent = match built(&args.algo, &overrides) {
        Ok(a) => a,
        Err(agent::BuildError::Config(e)) => return Err(e),
        Err(agent::BuildError::Agent(e)) => {
            eprintln!("error: {e}");
            return Ok(ExitCode::from(1));
        }
    };
    if let Some(file) = &args.init_from {
        // Networks of another shape are a configuration error: check now.
        Archive::load_file(&mut Networks(agent.learner_mut()), file).map_err(|e| {
            ConfigError::File {
                path: file.display().to_string(),
                message: format!("--init-from into `{}`: {e}", args.algo),
            }
        })?;
    }
    let mut warm_start = WarmStart {
        init_from: args.init_from.clone(),
        concept_states: None,
        save_networks: args.save_networks.clone(),
    };
    if let Some(file) = &args.concepts_from {
        let expert = built(&concepts_algo, &[]).map_err(|e| ConfigError::BadSet(e.to_string()))?;
        match expert_states(expert, &args.env, file, args.expert_states, args.seed) {
            Ok(states) => warm_start.concept_states = Some(states),
            Err(e) => {
                eprintln!("error: expert states: {e}");
                return Ok(ExitCode::from(1));
            }
        }
    }
    let cfg = RunConfig {
        experiment: args.experiment,
        env: args.env,
        algo: args.algo,
        steps: args.steps,
        seed: args.seed,
        eval_every: args.eval_every,
        eval_episodes: args.eval_episodes,
        out: args.out,
        progress: if args.quiet {
            hirl::run::ProgressMode::Off
        } else {
            hirl::run::ProgressMode::Bar
        },
        checkpoint,
        warm_start,
    };
    match train(&cfg, agent) {
        Ok(summary) => {
            if let Some(csv) = &summary.csv {
                eprintln!("wrote {}", csv.display());
            }
            println!("{}", summary.final_line(&cfg));
            Ok(ExitCode::SUCCESS)
        }
        Err(hirl::run::RunError::Paused { step, checkpoint }) => {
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
            .map(hirl::run::experiment::parse_seeds)
            .transpose()?,
        envs: args.envs.clone(),
        jobs,
        out: out.clone(),
        experiments_dir: args.experiments.clone(),
        progress: !args.quiet,
    };
    let runs = check(&opts)?;
    eprintln!(
        "{}: {} runs ({} budgets), {} at a time, into {}",
        opts.experiment,
        runs.len(),
        if opts.quick { "quick" } else { "full" },
        jobs,
        out.join(&opts.experiment).display()
    );
    let outcomes = reproduce(&opts)?;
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
        Command::List { algo } => list(algo.as_deref()).map(|_| ExitCode::SUCCESS),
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
