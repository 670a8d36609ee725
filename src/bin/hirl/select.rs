//! What `hirl reproduce` and `hirl slurm` both take: the experiment, its
//! budgets, the seeds, envs and runs to do, and where the results go. Both
//! commands flatten [`SelectArgs`] into their own flags and turn it into the
//! same [`Options`] with [`SelectArgs::options`].

use super::spec_arg;
use hirl::config::ConfigError;
use hirl::run::experiment;
use hirl::run::reproduce::{Options, Selection};
use std::path::{Path, PathBuf};

#[derive(clap::Args)]
pub struct SelectArgs {
    /// Experiment name, e.g. table1-discrete (see `hirl list`), or the path of
    /// a spec.toml (or of the folder holding it; its name names the results
    /// folder).
    experiment: String,
    /// Use the quick budgets (minutes on 2 cores) instead of the paper-scale ones;
    /// without --envs, only the envs that need no optional set-up.
    #[arg(long)]
    quick: bool,
    /// Seeds to run, e.g. --seeds 123,321 (default: the spec's, 123,321,666).
    #[arg(long)]
    seeds: Option<String>,
    /// Only these environments of the spec, e.g. --envs Pendulum-v1,CartPole-v1
    /// (with --quick too, whatever set-up they need).
    #[arg(long, value_delimiter = ',')]
    envs: Option<Vec<String>>,
    /// Only the runs with these labels, e.g. --runs hi-sac,sac (a run's label is
    /// its [[run]] `label`, else its algo; see `hirl reproduce --plan`). Run
    /// indices stay those of the whole spec.
    #[arg(long, value_delimiter = ',')]
    runs: Option<Vec<String>>,
    /// Results root (default: results, or scratch/results with --quick).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Folder of experiment specs.
    #[arg(long, default_value = "experiments")]
    experiments: PathBuf,
    /// Write into a results folder whose manifest names another commit or spec.
    #[arg(long)]
    allow_mixed: bool,
}

/// The settings of a reproduction that only the command knows.
pub struct Execution {
    /// Runs at a time.
    pub jobs: usize,
    /// Progress bars or lines.
    pub progress: bool,
    /// TensorBoard root.
    pub tensorboard: Option<PathBuf>,
    /// Which runs of the plan.
    pub selection: Selection,
}

impl SelectArgs {
    /// The reproduction these flags select, run as `exec` says: the spec
    /// argument resolved (a name or a path), the results root defaulted
    /// from `--quick`, the seeds parsed.
    pub fn options(&self, exec: Execution) -> Result<Options, ConfigError> {
        let (experiments_dir, experiment) = spec_arg::resolve(&self.experiment, &self.experiments)?;
        let out = self.out.clone().unwrap_or_else(|| {
            Path::new(if self.quick {
                "scratch/results"
            } else {
                "results"
            })
            .to_path_buf()
        });
        Ok(Options {
            experiment,
            quick: self.quick,
            seeds: self
                .seeds
                .as_deref()
                .map(experiment::parse_seeds)
                .transpose()?,
            envs: self.envs.clone(),
            runs: self.runs.clone(),
            jobs: exec.jobs,
            out,
            experiments_dir,
            progress: exec.progress,
            tensorboard: exec.tensorboard,
            selection: exec.selection,
            allow_mixed: self.allow_mixed,
        })
    }
}
