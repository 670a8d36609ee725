//! `hirl slurm`: an experiment as Slurm jobs, with no scheduler of our own.
//!
//! Writes three files into `<out>/<experiment>/slurm/` (logs go to its
//! `logs/`):
//! - `runs.sbatch`: a job array whose task id is a run index of the plan
//!   ([`super::plan`]); each task runs `hirl reproduce <exp> --run-index
//!   $SLURM_ARRAY_TASK_ID` into the shared results folder. Slurm signals the
//!   batch shell (`--signal=B:USR1@<seconds>`) before the time limit; the
//!   shell forwards the signal to `hirl`, which checkpoints and exits with
//!   [`EXIT_INTERRUPTED`], and the shell then requeues the task
//!   (`scontrol requeue <array job>_<task>`), whose next allocation resumes
//!   from the checkpoint.
//! - `figures.sbatch`: the figures and RESULTS.md, after every run.
//! - `submit.sh`: submits the runs from scratch, then the runs that start
//!   from them (`--dependency=afterok`, only when the spec has warm starts),
//!   then the figures job after all of them (`sbatch --parsable` ids).
//!
//! The scripts name the `hirl` and `figures` binaries and every folder by
//! absolute path, and record the build's commit (checked against `hirl
//! --version` before each task) and the spec's hash (in the results
//! manifest, [`super::manifest`]).

use super::manifest::Manifest;
use super::plan::index_ranges;
use super::reproduce::Plan;
use super::signal::EXIT_INTERRUPTED;
use crate::config::ConfigError;
use std::path::{Path, PathBuf};

/// What to generate.
#[derive(Debug, Clone)]
pub struct SlurmOptions {
    pub experiment: String,
    pub quick: bool,
    /// `--seeds` passed on to every task.
    pub seeds: Option<Vec<u64>>,
    /// `sbatch --partition` (None: the cluster's default).
    pub partition: Option<String>,
    /// `sbatch --time`, `[D-]HH:MM:SS`: the limit of one allocation.
    pub time: String,
    /// Seconds before the limit at which Slurm signals the task.
    pub signal_before: u64,
    pub cpus_per_task: usize,
    /// `sbatch --mem`, e.g. `4G`.
    pub mem: String,
    /// Array tasks at a time (`%N`; None: no limit).
    pub max_parallel: Option<usize>,
    /// Results root (absolute), as `hirl reproduce --out`.
    pub out: PathBuf,
    /// Folder of specs (absolute).
    pub experiments_dir: PathBuf,
    /// The `hirl` binary (absolute).
    pub hirl: PathBuf,
    /// The `figures` binary (absolute).
    pub figures: PathBuf,
    /// Where the jobs start (the repository: relative paths resolve there).
    pub workdir: PathBuf,
    /// Figures and RESULTS.md go to `<figures_root>/figures` and
    /// `<figures_root>/experiments`.
    pub figures_root: PathBuf,
}

/// The generated files.
#[derive(Debug, Clone)]
pub struct Scripts {
    pub dir: PathBuf,
    pub runs: String,
    pub figures: String,
    pub submit: String,
}

/// `[D-]HH:MM:SS` in seconds.
pub fn parse_time(text: &str) -> Result<u64, ConfigError> {
    let bad = || ConfigError::BadArgument {
        flag: "--time",
        value: text.to_string(),
        expected: "HH:MM:SS or D-HH:MM:SS, e.g. 24:00:00",
    };
    let (days, hms) = match text.split_once('-') {
        Some((d, rest)) => (d.parse::<u64>().map_err(|_| bad())?, rest),
        None => (0, text),
    };
    let parts: Vec<u64> = hms
        .split(':')
        .map(|p| p.parse::<u64>().map_err(|_| bad()))
        .collect::<Result<_, _>>()?;
    match parts[..] {
        [h, m, s] if m < 60 && s < 60 => Ok(days * 86_400 + h * 3600 + m * 60 + s),
        _ => Err(bad()),
    }
}

impl SlurmOptions {
    /// Checks the settings that do not depend on the plan.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let limit = parse_time(&self.time)?;
        crate::config::check(
            self.signal_before >= 10 && self.signal_before + 30 <= limit,
            "signal-before",
            self.signal_before,
            "10 or more seconds, and at least 30 s less than --time",
        )?;
        crate::config::check(
            self.cpus_per_task >= 1,
            "cpus-per-task",
            self.cpus_per_task,
            ">= 1",
        )?;
        crate::config::check(self.max_parallel != Some(0), "max-parallel", 0, ">= 1")?;
        let plain = |c: char| c.is_ascii_alphanumeric() || "-_:.,".contains(c);
        for (flag, value) in [("--mem", &self.mem), ("--time", &self.time)]
            .into_iter()
            .chain(self.partition.iter().map(|p| ("--partition", p)))
        {
            if value.is_empty() || !value.chars().all(plain) {
                return Err(ConfigError::BadArgument {
                    flag,
                    value: value.clone(),
                    expected: "letters, digits and - _ : . , only",
                });
            }
        }
        // #SBATCH lines cannot quote: the log folder's path must not need it.
        let logs = self.results_dir().display().to_string();
        if logs
            .chars()
            .any(|c| c.is_whitespace() || "'\"%".contains(c))
        {
            return Err(ConfigError::BadArgument {
                flag: "--out",
                value: logs,
                expected: "a path without spaces, quotes or % (Slurm's --output cannot quote)",
            });
        }
        for (what, binary) in [("hirl", &self.hirl), ("figures", &self.figures)] {
            if !binary.is_file() {
                return Err(ConfigError::File {
                    path: binary.display().to_string(),
                    message: format!(
                        "the {what} binary the jobs run is missing: build both with `cargo build --release`"
                    ),
                });
            }
        }
        Ok(())
    }

    fn results_dir(&self) -> PathBuf {
        self.out.join(&self.experiment)
    }
}

/// Single-quotes `p` for the shell.
fn quote(p: &Path) -> String {
    format!("'{}'", p.display().to_string().replace('\'', r"'\''"))
}

/// The `hirl reproduce` arguments shared by every task (the environments
/// are named, so a node without a simulator's set-up fails loudly instead
/// of renumbering the runs).
fn reproduce_args(opts: &SlurmOptions, plan: &Plan) -> String {
    let mut args = format!(
        "reproduce {} --out {} --experiments {} --jobs 1 --quiet",
        opts.experiment,
        quote(&opts.out),
        quote(&opts.experiments_dir)
    );
    if opts.quick {
        args.push_str(" --quick");
    }
    if let Some(seeds) = &opts.seeds {
        let s: Vec<String> = seeds.iter().map(u64::to_string).collect();
        args.push_str(&format!(" --seeds {}", s.join(",")));
    }
    let envs: Vec<&str> = plan.spec.env.iter().map(|e| e.id.as_str()).collect();
    args.push_str(&format!(" --envs {}", envs.join(",")));
    args
}

fn sbatch_common(opts: &SlurmOptions) -> String {
    let mut s = String::new();
    if let Some(p) = &opts.partition {
        s.push_str(&format!("#SBATCH --partition={p}\n"));
    }
    s.push_str(&format!(
        "#SBATCH --cpus-per-task={}\n#SBATCH --mem={}\n",
        opts.cpus_per_task, opts.mem
    ));
    s
}

/// The three scripts for a checked plan (all of its runs).
pub fn scripts(opts: &SlurmOptions, plan: &Plan, command: &str) -> Result<Scripts, ConfigError> {
    opts.validate()?;
    if plan.runs.is_empty() {
        return Err(ConfigError::OutOfRange {
            field: "plan",
            value: "no runs".into(),
            allowed: "at least one run (see hirl reproduce --plan)".into(),
        });
    }
    let dir = opts.results_dir().join("slurm");
    let logs = dir.join("logs");
    let Manifest {
        commit, spec_hash, ..
    } = &plan.manifest;
    let (first, second): (Vec<_>, Vec<_>) = plan.runs.iter().cloned().partition(|r| !r.depends());
    let throttle = opts
        .max_parallel
        .map(|n| format!("%{n}"))
        .unwrap_or_default();
    let budgets = if opts.quick { "quick" } else { "full" };
    let header = format!(
        "# Generated by `{command}`\n\
         # hirl commit {commit}; spec {}/{}/spec.toml {spec_hash}; {} runs ({budgets} budgets)\n",
        opts.experiments_dir.display(),
        opts.experiment,
        plan.runs.len(),
    );
    let runs = format!(
        r#"#!/bin/bash
# `hirl reproduce {exp}` as a Slurm job array: task id = run index
# (`hirl reproduce {exp} --plan` lists them). Submit with submit.sh, or
# `sbatch runs.sbatch` when the spec has no warm starts.
{header}#SBATCH --job-name=hirl-{exp}
#SBATCH --array={array}{throttle}
#SBATCH --time={time}
{common}#SBATCH --output={logs}/%A_%a.out
#SBATCH --open-mode=append
#SBATCH --requeue
#SBATCH --signal=B:USR1@{before}
set -u
HIRL={hirl}
COMMIT={commit}
TASK="${{SLURM_ARRAY_JOB_ID}}_${{SLURM_ARRAY_TASK_ID}}"
cd {workdir} || exit 1
export RAYON_NUM_THREADS="${{SLURM_CPUS_PER_TASK:-1}}"
case "$("$HIRL" --version)" in
  *"commit $COMMIT)"*) ;;
  *) echo "error: $HIRL is not the build this script was generated by (commit $COMMIT): regenerate it with hirl slurm" >&2
     exit 1 ;;
esac
echo "$(date -u +%FT%TZ) task $TASK on $(hostname), start ${{SLURM_RESTART_COUNT:-0}}: run index $SLURM_ARRAY_TASK_ID"
"$HIRL" {args} --run-index "$SLURM_ARRAY_TASK_ID" &
pid=$!
# Slurm signals this shell (B:); hirl checkpoints on either signal.
trap 'kill -USR1 "$pid" 2>/dev/null' USR1
trap 'kill -TERM "$pid" 2>/dev/null' TERM
# A trapped signal ends `wait` early (status > 128): wait until hirl exits.
while :; do
  wait "$pid"
  status=$?
  kill -0 "$pid" 2>/dev/null || break
done
if [ "$status" -gt 128 ]; then
  wait "$pid"
  s=$?
  [ "$s" -ne 127 ] && status=$s
fi
echo "$(date -u +%FT%TZ) task $TASK: hirl exited with status $status"
if [ "$status" -eq {interrupted} ]; then
  # Checkpointed on the signal: the next allocation resumes from it.
  scontrol requeue "$TASK" && exit 0
  echo "error: scontrol requeue $TASK failed; resubmit the task to continue" >&2
fi
exit "$status"
"#,
        exp = opts.experiment,
        array = index_ranges(&first),
        time = opts.time,
        common = sbatch_common(opts),
        logs = logs.display(),
        before = opts.signal_before,
        hirl = quote(&opts.hirl),
        workdir = quote(&opts.workdir),
        args = reproduce_args(opts, plan),
        interrupted = EXIT_INTERRUPTED,
    );
    let figures = format!(
        r#"#!/bin/bash
# Figures and RESULTS.md of every experiment under {out}, once the runs are done.
{header}#SBATCH --job-name=hirl-{exp}-figures
#SBATCH --time=01:00:00
{common}#SBATCH --output={logs}/figures_%j.out
set -eu
cd {workdir}
{figures} --results {out_q} --figures {fig} --experiments {md}
"#,
        out = opts.out.display(),
        exp = opts.experiment,
        common = sbatch_common(opts),
        logs = logs.display(),
        workdir = quote(&opts.workdir),
        figures = quote(&opts.figures),
        out_q = quote(&opts.out),
        fig = quote(&opts.figures_root.join("figures")),
        md = quote(&opts.figures_root.join("experiments")),
    );
    let second_submit = if second.is_empty() {
        "after=$runs\n".to_string()
    } else {
        format!(
            "# Runs that start from other runs' networks, once those are done.\n\
             warm=$(sbatch --parsable --array={}{throttle} --dependency=afterok:$runs runs.sbatch)\n\
             warm=${{warm%%;*}}\n\
             echo \"warm-started runs: job $warm\"\n\
             after=$runs:$warm\n",
            index_ranges(&second)
        )
    };
    let submit = format!(
        r#"#!/bin/bash
# Submits the runs of {exp}, then the figures job after all of them.
{header}set -euo pipefail
cd {dir}
mkdir -p logs
runs=$(sbatch --parsable --array={array}{throttle} runs.sbatch)
runs=${{runs%%;*}}
echo "runs: job $runs"
{second_submit}figures=$(sbatch --parsable --dependency=afterok:$after figures.sbatch)
figures=${{figures%%;*}}
echo "figures: job $figures"
echo "watch: squeue --me; logs in {dir_plain}/logs; results in {results}"
"#,
        exp = opts.experiment,
        dir = quote(&dir),
        array = index_ranges(&first),
        results = opts.results_dir().display(),
        dir_plain = dir.display(),
    );
    Ok(Scripts {
        dir,
        runs,
        figures,
        submit,
    })
}

impl Scripts {
    /// Writes the scripts (executable) and creates the log folder; returns
    /// the path of `submit.sh`.
    pub fn write(&self) -> std::io::Result<PathBuf> {
        use std::os::unix::fs::PermissionsExt;
        std::fs::create_dir_all(self.dir.join("logs"))?;
        for (name, text) in [
            ("runs.sbatch", &self.runs),
            ("figures.sbatch", &self.figures),
            ("submit.sh", &self.submit),
        ] {
            let path = self.dir.join(name);
            std::fs::write(&path, text)?;
            std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o755))?;
        }
        Ok(self.dir.join("submit.sh"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn times_parse_to_seconds() {
        assert_eq!(parse_time("00:01:00").unwrap(), 60);
        assert_eq!(parse_time("1-02:03:04").unwrap(), 93_784);
        for bad in ["", "1:00", "00:61:00", "x-01:00:00", "01:00:00:00"] {
            assert!(parse_time(bad).is_err(), "{bad}");
        }
    }
}
