//! Addressing the runs of an experiment: the plan as a table or as JSON
//! lines (`hirl reproduce --plan [--json]`), and which of its runs one
//! invocation does ([`Selection`]: all, `--run-index I`, `--shard I/N`).
//!
//! A run's index is its position in [`super::experiment::plan`]'s order
//! (env-major, then the spec's run order, then seeds), so the same spec,
//! budgets, seeds and environments give the same indices on every machine:
//! a Slurm array task id is a run index.
//!
//! Shards are index mod N (shard I does the runs whose index is I mod N):
//! stable (adding seeds or runs at the end moves no earlier run to another
//! shard's list of indices) and, because consecutive indices are the seeds
//! of one (env, run), every shard gets a share of each configuration, which
//! balances budgets well enough without measuring anything.

use super::experiment::PlannedRun;
use crate::config::ConfigError;
use std::path::Path;

/// Which runs of a plan to do.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Selection {
    /// Every run.
    #[default]
    All,
    /// Only the run with this index.
    Index(usize),
    /// The runs whose index is `index` mod `count`.
    Shard { index: usize, count: usize },
}

impl Selection {
    /// Parses `--shard I/N` (0 <= I < N).
    pub fn shard(text: &str) -> Result<Self, ConfigError> {
        let bad = || ConfigError::BadArgument {
            flag: "--shard",
            value: text.to_string(),
            expected: "I/N with 0 <= I < N, e.g. 0/4 (the runs whose index is I mod N)",
        };
        let (i, n) = text.split_once('/').ok_or_else(bad)?;
        let (index, count) = (
            i.trim().parse::<usize>().map_err(|_| bad())?,
            n.trim().parse::<usize>().map_err(|_| bad())?,
        );
        if count == 0 || index >= count {
            return Err(bad());
        }
        Ok(Selection::Shard { index, count })
    }

    /// Whether run `index` is selected.
    pub fn contains(&self, index: usize) -> bool {
        match *self {
            Selection::All => true,
            Selection::Index(i) => i == index,
            Selection::Shard { index: i, count } => index % count == i,
        }
    }

    /// Checks the selection against the planned runs: a run index must be
    /// one of theirs.
    pub fn check(&self, runs: &[PlannedRun]) -> Result<(), ConfigError> {
        match *self {
            Selection::Index(i) if !runs.iter().any(|r| r.index == i) => {
                Err(ConfigError::OutOfRange {
                    field: "run-index",
                    value: i.to_string(),
                    allowed: format!(
                        "an index of the planned runs ({}; see --plan)",
                        index_ranges(runs)
                    ),
                })
            }
            _ => Ok(()),
        }
    }
}

/// The runs' indices as ranges, e.g. `0-5, 9-11`.
pub fn index_ranges(runs: &[PlannedRun]) -> String {
    let mut parts: Vec<String> = Vec::new();
    let mut it = runs.iter().map(|r| r.index).peekable();
    while let Some(start) = it.next() {
        let mut end = start;
        while it.peek() == Some(&(end + 1)) {
            end += 1;
            it.next();
        }
        parts.push(if start == end {
            start.to_string()
        } else {
            format!("{start}-{end}")
        });
    }
    if parts.is_empty() {
        "none".into()
    } else {
        parts.join(",")
    }
}

/// The columns of [`table`] and the keys of [`json_lines`].
fn fields(run: &PlannedRun, dir: &Path) -> (String, String, bool) {
    let after = run
        .init_from
        .iter()
        .chain(run.concepts_from.iter())
        .map(|s| s.label.clone())
        .collect::<Vec<_>>();
    let after = if after.is_empty() {
        "-".to_string()
    } else {
        after.join("+")
    };
    (
        after,
        run.csv_path(dir).display().to_string(),
        run.complete(dir),
    )
}

fn hours(seconds: Option<f64>) -> String {
    seconds.map_or("-".into(), |s| format!("{:.2}", s / 3600.0))
}

/// The plan as a table: index, env, label, algorithm, seed, budget, the
/// runs it starts from, whether it is complete in `dir`, the estimated
/// CPU-hours (`cpu_s`, one entry per run, from measured runs) and its CSV.
/// Ends with the totals.
pub fn table(runs: &[PlannedRun], dir: &Path, cpu_s: &[Option<f64>]) -> String {
    let w = runs.iter().map(|r| r.label.len()).max().unwrap_or(0).max(5);
    let we = runs.iter().map(|r| r.env.len()).max().unwrap_or(0).max(3);
    let mut out = format!(
        "{:>5}  {:<we$}  {:<w$}  {:<10}  {:>5}  {:>10}  {:<10}  {:<8}  {:>6}  csv\n",
        "index", "env", "label", "algo", "seed", "steps", "after", "complete", "cpu_h"
    );
    for (i, run) in runs.iter().enumerate() {
        let (after, csv, complete) = fields(run, dir);
        out.push_str(&format!(
            "{:>5}  {:<we$}  {:<w$}  {:<10}  {:>5}  {:>10}  {:<10}  {:<8}  {:>6}  {csv}\n",
            run.index,
            run.env,
            run.label,
            run.algo,
            run.seed,
            run.steps,
            after,
            if complete { "yes" } else { "no" },
            hours(cpu_s.get(i).copied().flatten()),
        ));
    }
    let steps: u64 = runs.iter().map(|r| r.steps).sum();
    let known: Vec<f64> = cpu_s.iter().flatten().copied().collect();
    out.push_str(&format!(
        "{} runs, {steps} env steps; estimated {:.1} CPU-hours for the {} runs with a measured speed{}\n",
        runs.len(),
        known.iter().fold(0.0, |a, b| a + b) / 3600.0,
        known.len(),
        match runs.len() - known.len() {
            0 => String::new(),
            n => format!(" ({n} without one: cpu_h -)"),
        }
    ));
    out
}

/// The plan as JSON lines, one object per run with the keys `index`,
/// `env`, `label`, `algo`, `seed`, `steps`, `eval_every`,
/// `checkpoint_every`, `after` (labels it starts from), `complete`,
/// `cpu_hours` (null without a measurement) and `csv`.
pub fn json_lines(runs: &[PlannedRun], dir: &Path, cpu_s: &[Option<f64>]) -> String {
    let mut out = String::new();
    for (i, run) in runs.iter().enumerate() {
        let (_, csv, complete) = fields(run, dir);
        let after: Vec<&str> = run
            .init_from
            .iter()
            .chain(run.concepts_from.iter())
            .map(|s| s.label.as_str())
            .collect();
        let line = serde_json::json!({
            "index": run.index,
            "env": run.env,
            "label": run.label,
            "algo": run.algo,
            "seed": run.seed,
            "steps": run.steps,
            "eval_every": run.eval_every,
            "checkpoint_every": run.checkpoint_every,
            "after": after,
            "complete": complete,
            "cpu_hours": cpu_s.get(i).copied().flatten().map(|s| s / 3600.0),
            "csv": csv,
        });
        out.push_str(&line.to_string());
        out.push('\n');
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_partition_the_indices() {
        assert!(Selection::shard("4/4").is_err());
        assert!(Selection::shard("1/0").is_err());
        assert!(Selection::shard("x/2").is_err());
        let shards: Vec<Selection> = (0..3)
            .map(|i| Selection::shard(&format!("{i}/3")).unwrap())
            .collect();
        for index in 0..10 {
            let n = shards.iter().filter(|s| s.contains(index)).count();
            assert_eq!(n, 1, "index {index}");
        }
    }
}
