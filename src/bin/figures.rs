//! `figures`: regenerates every figure and results table from the CSVs under
//! `results/` (docs/README.md §1). See `--help`, and [`hirl::report`] for the
//! definitions it applies.

use clap::Parser;
use hirl::report::{experiment_folders, generate, Dirs};
use std::path::PathBuf;
use std::process::ExitCode;

const LONG_ABOUT: &str = "\
Regenerates every figure and results table from the evaluation CSVs.

INPUT
  <results>/<experiment>/<env>__<algo>__<seed>.csv, as written by
  `hirl train` (one row per evaluation; header
  experiment,env,algo,seed,step,wall_s,eval_return_mean,eval_return_std,episodes
  then training metrics, which are ignored). Files ending in .csv.partial
  (runs still writing) are not read.

OUTPUT, per experiment
  <figures>/<experiment>/<env>__learning_curve.{png,svg}
      eval return against env steps: per algorithm a thin line per seed
      under the mean over the seeds present at each step, a band of +- one
      sample std over seeds clipped to the task's possible returns; runs
      with under a third of the longest budget in a second panel;
      warm-started runs shifted by their source's steps.
  <figures>/<experiment>/<env>__final_return.{png,svg}
      one bar per algorithm from the axis minimum to the mean final return,
      a point per seed, a +- one sample std error bar.
  <experiments>/<experiment>/RESULTS.md (wholly generated, overwritten)
      per (env, algo): final and best evaluation (XuanCe's best model
      score, with the std over that evaluation's episodes) on the spec's
      seeds and on all seeds: mean +- sample std [95% bootstrap interval],
      n; the paper's cell; AUC over the env's common window (the shortest
      budget); wall-clock seconds; incomplete runs. Per HI-vs-baseline pair
      (and per pair the spec's `compare` names) the difference of means
      with its 95% bootstrap interval and the verdict: 'better' / 'worse'
      only when the interval excludes 0, else 'no clear difference'.
      Across environments: IQM and probability of improvement with
      stratified bootstrap intervals (Agarwal et al. 2021). Other files
      there (README.md, notebook.md) are left alone.

Stds over seeds are sample stds (n - 1); intervals use a fixed resampling
stream, so the same CSVs give the same files. With no results folder (or
no CSVs) it prints 'no results yet' and exits 0.

EXIT STATUS
  0 success, 1 a file could not be read or written or a figure could not be
  drawn, 2 a malformed CSV (the message names the file and line) or bad
  options.

EXAMPLE
  cargo run --release --bin figures
  cargo run --release --bin figures -- --results /tmp/res --figures /tmp/fig --experiments /tmp/exp";

/// Command-line options.
#[derive(Parser, Debug)]
#[command(
    name = "figures",
    version,
    about = "Regenerates every figure and RESULTS.md from the CSVs under results/",
    long_about = LONG_ABOUT
)]
struct Cli {
    /// Folder with one sub-folder of CSVs per experiment.
    #[arg(long, value_name = "DIR", default_value = "results")]
    results: PathBuf,
    /// Where figures go (one sub-folder per experiment).
    #[arg(long, value_name = "DIR", default_value = "figures")]
    figures: PathBuf,
    /// Where RESULTS.md goes (one sub-folder per experiment).
    #[arg(long, value_name = "DIR", default_value = "experiments")]
    experiments: PathBuf,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let dirs = Dirs {
        results: cli.results,
        figures: cli.figures,
        experiments: cli.experiments,
    };
    match experiment_folders(&dirs.results) {
        Ok(list) if list.is_empty() => {
            println!(
                "no results yet: no CSV files under {}/<experiment>/",
                dirs.results.display()
            );
            return ExitCode::SUCCESS;
        }
        Ok(_) => {}
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(1);
        }
    }
    match generate(&dirs) {
        Ok(reports) => {
            for r in reports {
                println!(
                    "{}: {} runs -> {} figures in {}, {}",
                    r.experiment,
                    r.runs,
                    r.figures.len(),
                    dirs.figures.join(&r.experiment).display(),
                    r.results_md.display()
                );
            }
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(if e.is_bad_input() { 2 } else { 1 })
        }
    }
}
