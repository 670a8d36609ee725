//! `hirl train`: one agent on one environment, its evaluation rows written
//! as CSV (to `runs/<env>__<algo>__<seed>.csv` unless `--out` says where;
//! an existing file is written over only with `--force`, or continued with
//! `--resume`).

use super::{parse_env_kwargs, steps};
use hirl::agent;
use hirl::config::{parse_set, read_table, ConfigError};
use hirl::run::launch::{prepare, ConceptsFrom, LaunchError, RunRequest};
use hirl::run::{signal, CheckpointOptions, ProgressMode, RunError};
use std::path::PathBuf;
use std::process::ExitCode;

/// `--algo`'s help: every registered algorithm.
fn algo_help() -> String {
    let names: Vec<&str> = agent::algorithms().iter().map(|a| a.name).collect();
    format!(
        "Algorithm: {} (`hirl list` says which action spaces each takes)",
        names.join(", ")
    )
}

/// `runs/<env>__<algo>__<seed>.csv`, the env id made file-safe
/// (`ALE/Breakout-v5` -> `ALE_Breakout-v5`, `gym:Hopper-v5` -> `gym_Hopper-v5`).
pub fn default_out(env: &str, algo: &str, seed: u64) -> PathBuf {
    let env = hirl::run::csv_log::env_in_file_name(env).replace(':', "_");
    PathBuf::from("runs").join(format!("{env}__{algo}__{seed}.csv"))
}

#[derive(clap::Args)]
pub struct TrainArgs {
    /// Environment id, e.g. CartPole-v1, Hopper-v5, LunarLander-v3, MetaDrive-XTSC
    /// (see `hirl list`), or gym:<id> for any id registered in the bridge's
    /// Gymnasium, e.g. gym:Hopper-v5.
    #[arg(long)]
    env: String,
    /// Keyword arguments for gym.make of a bridged environment, as a JSON object,
    /// e.g. --env-kwargs '{"continuous": true}'.
    #[arg(long, value_name = "JSON")]
    env_kwargs: Option<String>,
    #[arg(long, help = algo_help())]
    algo: String,
    /// Env-step budget over all parallel environments, e.g. 100000, 100k, 1e5, 1.5M.
    #[arg(long, value_name = "N", default_value_t = 100_000, value_parser = steps::parse, allow_negative_numbers = true)]
    steps: u64,
    /// The one seed that decides everything (env, exploration, init, K-means).
    #[arg(long, default_value_t = 123)]
    seed: u64,
    /// Evaluate every this many env steps (--eval-episodes deterministic episodes).
    #[arg(long, value_name = "N", default_value_t = 5_000, value_parser = steps::parse, allow_negative_numbers = true)]
    eval_every: u64,
    /// Episodes per evaluation.
    #[arg(long, default_value_t = 10)]
    eval_episodes: usize,
    /// CSV output file, one row per evaluation (default:
    /// runs/<env>__<algo>__<seed>.csv); missing folders are made. An
    /// existing file is refused unless --force or --resume.
    #[arg(long, value_name = "FILE")]
    out: Option<PathBuf>,
    /// Write over an existing --out file.
    #[arg(long)]
    force: bool,
    /// Also write TensorBoard event files of the evaluation rows (return and
    /// every training metric) to DIR/<env>__<algo>__<seed>/.
    #[arg(long, value_name = "DIR")]
    tensorboard: Option<PathBuf>,
    /// TOML file of hyperparameters (applied before --set).
    #[arg(long)]
    config: Option<PathBuf>,
    /// Override one hyperparameter, e.g. --set learning_rate=3e-4 (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    sets: Vec<String>,
    /// Experiment name written in the CSV.
    #[arg(long, default_value = "train")]
    experiment: String,
    /// No progress (a bar on a terminal, else a line on stderr after an
    /// evaluation, at most one every 30 s).
    #[arg(long)]
    quiet: bool,
    /// Write a checkpoint every N env steps (to --checkpoint, default <out>.ckpt).
    #[arg(long, value_name = "N", default_value_t = 0, value_parser = steps::parse, allow_negative_numbers = true)]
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
    #[arg(long, value_name = "N", value_parser = steps::parse, allow_negative_numbers = true)]
    stop_at: Option<u64>,
    /// Warm start: load the networks another run saved with --save-networks
    /// (hirl's file, or its .safetensors copy).
    #[arg(long, value_name = "FILE")]
    init_from: Option<PathBuf>,
    /// Save the final networks (online and target) to FILE, and as
    /// safetensors (PyTorch nn.Linear names and shapes, metadata with the
    /// architecture and observation normalisation) to FILE with the extension
    /// .safetensors (only that, if FILE ends in .safetensors).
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
    /// Keep the networks of the best evaluation so far in FILE (and its
    /// .safetensors), rewritten when an evaluation beats every earlier one.
    #[arg(long, value_name = "FILE")]
    save_best: Option<PathBuf>,
    /// Evaluate with the exploration policy (its draws come from the agent's
    /// exploration stream, so the run trains differently from one without).
    #[arg(long)]
    eval_stochastic: bool,
    /// Cut evaluation episodes after N env steps.
    #[arg(long, value_name = "N", value_parser = steps::parse, allow_negative_numbers = true)]
    eval_max_steps: Option<u64>,
}

pub fn train_cmd(args: TrainArgs) -> Result<ExitCode, ConfigError> {
    // ---- everything is validated before any training starts ----
    let mut overrides = Vec::new();
    if let Some(path) = &args.config {
        overrides.extend(read_table(path)?);
    }
    for s in &args.sets {
        overrides.push(parse_set(s)?);
    }
    let env_kwargs = parse_env_kwargs(args.env_kwargs.as_deref())?;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| default_out(&args.env, &args.algo, args.seed));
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
        evaluation: hirl::run::eval::EvalOptions {
            stochastic: args.eval_stochastic,
            max_steps: args.eval_max_steps,
            save_best: args.save_best,
        },
        out: Some(out.clone()),
        tensorboard: args.tensorboard,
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
    // Checked after the settings, so that a bad setting is reported first.
    if out.exists() && !args.force && !args.resume {
        return Err(ConfigError::OutputExists {
            path: out.display().to_string(),
        });
    }
    eprintln!("writing {}", out.display());
    for warning in run.warnings() {
        eprintln!("warning: {warning}");
    }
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
        Err(e @ RunError::Interrupted { .. }) => {
            eprintln!("{e}; continue with the same command and --resume");
            Ok(ExitCode::from(signal::EXIT_INTERRUPTED))
        }
        Err(e) => {
            eprintln!("error: run stopped: {e}");
            let last = cfg.checkpoint.file(cfg.out.as_deref());
            if let Some(f) = last.filter(|f| f.is_file()) {
                if !matches!(e, RunError::Resume { .. } | RunError::Busy { .. }) {
                    eprintln!(
                        "the last checkpoint is {}: the same command with --resume continues from it",
                        f.display()
                    );
                }
            }
            Ok(ExitCode::from(1))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::default_out;
    use std::path::Path;

    #[test]
    fn the_default_output_is_a_file_safe_run_name_under_runs() {
        for (env, algo, seed, path) in [
            (
                "CartPole-v1",
                "hi-dqn",
                123,
                "runs/CartPole-v1__hi-dqn__123.csv",
            ),
            (
                "ALE/Breakout-v5",
                "ppo",
                1,
                "runs/ALE_Breakout-v5__ppo__1.csv",
            ),
            ("gym:Hopper-v5", "sac", 7, "runs/gym_Hopper-v5__sac__7.csv"),
        ] {
            assert_eq!(default_out(env, algo, seed), Path::new(path));
        }
    }
}
