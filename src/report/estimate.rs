//! CPU-time estimates of planned runs from measured ones: a run's CSV (or
//! that of another seed of the same env and label) in a results folder
//! gives its wall-clock seconds at its last evaluation, which scaled to the
//! planned budget estimates the run's CPU-seconds (a run uses one core).

use super::load::parse_run;
use crate::run::experiment::PlannedRun;
use std::path::Path;

/// Estimated CPU-seconds of `run` from a CSV of the same env and label in
/// `dir` (its own seed first); None without one.
pub fn cpu_seconds(run: &PlannedRun, dir: &Path) -> Option<f64> {
    let own = run.csv_path(dir);
    let prefix = own.file_name()?.to_str()?.rsplit_once("__")?.0.to_string();
    let mut others: Vec<_> = std::fs::read_dir(dir)
        .ok()?
        .flatten()
        .map(|e| e.path())
        .filter(|p| {
            p.extension().is_some_and(|e| e == "csv")
                && p.file_name()
                    .and_then(|n| n.to_str())
                    .and_then(|n| n.rsplit_once("__"))
                    .is_some_and(|(head, _)| head == prefix)
        })
        .collect();
    others.sort();
    std::iter::once(own).chain(others).find_map(|path| {
        let text = std::fs::read_to_string(&path).ok()?;
        let last = *parse_run("", &path, &text).ok()?.points.last()?;
        (last.step > 0 && last.wall_s > 0.0)
            .then(|| last.wall_s * run.steps as f64 / last.step as f64)
    })
}
