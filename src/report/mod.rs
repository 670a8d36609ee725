//! Figures and result tables from the evaluation CSVs under `results/`.
//!
//! The pipeline, one module per step:
//!
//! - [`load`]: read `results/<experiment>/<env>__<algo>__<seed>.csv` files
//!   (the format of [`crate::run::csv_log`]) into [`load::Run`]s.
//! - [`episodes`]: the per-evaluation episode std column (the ± of the best
//!   score).
//! - [`diagnostics`]: the HI agents' fusion weight beta during the runs.
//! - [`aggregate`]: group runs by (env, algo), align them by step, mean and
//!   sample std over seeds, final and best returns, area under the curve
//!   over a common window, wall-clock time.
//! - [`stats`]: bootstrap intervals over seeds, the interval verdict, IQM
//!   and probability of improvement with stratified bootstrap intervals.
//! - [`ranges`]: the tasks' return ranges (band clipping, normalisation).
//! - [`paper_values`]: the paper's Tables 1 and 2, typed in.
//! - [`pairs`]: HI variant minus baseline (and the spec's pairs): per
//!   metric the difference, its interval, the verdict, the paper's gap.
//! - [`text`]: numbers and intervals as the reports print them.
//! - [`markdown`]: writes `experiments/<experiment>/RESULTS.md`.
//! - [`summary`]: the finding `hirl reproduce` ends with.
//! - [`plot`]: learning curves and final-return bar charts (PNG and SVG).
//! - [`estimate`]: CPU-hours of planned runs from measured ones (`hirl reproduce --plan`).
//!
//! [`Results::read`] reads one experiment's folder, [`Results::write`]
//! draws its figures and writes its RESULTS.md, [`Results::summary`] is
//! its summary; [`generate`] does the first two for every experiment
//! folder.

pub mod aggregate;
pub mod curves;
pub mod diagnostics;
pub mod episodes;
pub mod estimate;
pub mod load;
pub mod markdown;
pub mod pairs;
pub mod paper_values;
pub mod plot;
pub mod ranges;
pub mod stats;
pub mod style;
pub mod summary;
pub mod text;

use std::path::{Path, PathBuf};

/// Errors of the report pipeline.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// A CSV file does not follow the format of `run::csv_log`.
    #[error("{path}:{line}: {msg}")]
    MalformedCsv {
        path: PathBuf,
        /// 1-based line number (0 when the problem is the file name).
        line: usize,
        msg: String,
    },
    /// Reading or writing a file or folder failed.
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// plotters failed to draw or to encode a figure.
    #[error("drawing {path}: {msg}")]
    Plot { path: PathBuf, msg: String },
}

impl ReportError {
    /// Whether the error is caused by the input data (exit status 2) rather
    /// than by the machine (exit status 1).
    pub fn is_bad_input(&self) -> bool {
        matches!(self, ReportError::MalformedCsv { .. })
    }

    pub(crate) fn io(path: &Path, source: std::io::Error) -> Self {
        ReportError::Io {
            path: path.to_path_buf(),
            source,
        }
    }
}

/// Where to read and write.
#[derive(Debug, Clone)]
pub struct Dirs {
    /// Holds one folder of CSVs per experiment.
    pub results: PathBuf,
    /// Figures go to `<figures>/<experiment>/`.
    pub figures: PathBuf,
    /// Tables go to `<experiments>/<experiment>/RESULTS.md`.
    pub experiments: PathBuf,
}

/// What [`generate`] did for one experiment.
#[derive(Debug, Clone)]
pub struct ExperimentReport {
    pub experiment: String,
    /// Number of CSV files read.
    pub runs: usize,
    /// Every figure file written (PNG and SVG).
    pub figures: Vec<PathBuf>,
    /// The RESULTS.md written.
    pub results_md: PathBuf,
}

/// Experiment folder names under `results`, sorted; empty when `results`
/// does not exist. Folders without any `.csv` file are skipped.
pub fn experiment_folders(results: &Path) -> Result<Vec<String>, ReportError> {
    if !results.is_dir() {
        return Ok(Vec::new());
    }
    let mut names = Vec::new();
    for entry in std::fs::read_dir(results).map_err(|e| ReportError::io(results, e))? {
        let entry = entry.map_err(|e| ReportError::io(results, e))?;
        let path = entry.path();
        if !path.is_dir() {
            continue;
        }
        if load::csv_files(&path)?.is_empty() {
            continue;
        }
        if let Some(name) = path.file_name().and_then(|n| n.to_str()) {
            names.push(name.to_string());
        }
    }
    names.sort();
    Ok(names)
}

/// One experiment's results folder as the report reads it.
#[derive(Debug, Clone)]
pub struct Results {
    pub experiment: String,
    /// The folder of its CSVs.
    pub source: PathBuf,
    pub runs: Vec<load::Run>,
    pub groups: Vec<aggregate::Group>,
    /// What the spec and the folder's manifest say about the runs.
    pub facts: markdown::SpecFacts,
    /// The spec, where one was found.
    pub spec: Option<crate::run::experiment::Spec>,
}

impl Results {
    /// Reads the CSVs and the manifest of `source`, the folder of
    /// `experiment`'s results, and its spec: the first of `spec_dirs` that
    /// holds it (the spec of the manifest's `source` experiment for runs
    /// copied from another experiment's results).
    pub fn read(source: &Path, experiment: &str, spec_dirs: &[&Path]) -> Result<Self, ReportError> {
        let runs = load::load_experiment(source)?;
        let stds = runs
            .iter()
            .map(episodes::episode_stds)
            .collect::<Result<Vec<_>, _>>()?;
        let groups = aggregate::group_runs_with(&runs, &stds);
        // The results folder's manifest: whether the runs used the quick
        // budgets, and, for runs copied from another experiment's results,
        // whose spec they come from.
        let manifest = crate::run::manifest::Manifest::read(source).ok().flatten();
        let quick = manifest.as_ref().is_some_and(|m| m.budgets == "quick");
        let spec_name = manifest
            .as_ref()
            .and_then(|m| m.source.clone())
            .unwrap_or_else(|| experiment.to_string());
        // The spec names the headline seeds, the pairs to compare and the
        // warm starts.
        let spec = spec_dirs
            .iter()
            .find_map(|d| crate::run::experiment::load(d, &spec_name).ok());
        let mut facts = markdown::SpecFacts::of(spec.as_ref(), quick);
        facts.source = manifest.and_then(|m| m.source);
        Ok(Self {
            experiment: experiment.to_string(),
            source: source.to_path_buf(),
            runs,
            groups,
            facts,
            spec,
        })
    }

    /// Draws the figures into `fig_dir` and writes `<md_dir>/RESULTS.md`.
    pub fn write(&self, fig_dir: &Path, md_dir: &Path) -> Result<ExperimentReport, ReportError> {
        style::register_bundled_font()?;
        let shift = warm_start_shifts(self.spec.as_ref(), &self.groups);
        std::fs::create_dir_all(fig_dir).map_err(|e| ReportError::io(fig_dir, e))?;
        let figures = plot::draw_experiment(&self.experiment, &self.groups, &shift, fig_dir)?;
        std::fs::create_dir_all(md_dir).map_err(|e| ReportError::io(md_dir, e))?;
        let results_md = md_dir.join("RESULTS.md");
        let text = markdown::render(
            &self.experiment,
            &format!("{}/", self.source.display()),
            &self.groups,
            &self.facts,
            &diagnostics::section(&self.runs)?,
            &figure_links(md_dir, &figures),
        );
        write_atomically(&results_md, text.as_bytes())?;
        Ok(ExperimentReport {
            experiment: self.experiment.clone(),
            runs: self.runs.len(),
            figures,
            results_md,
        })
    }

    /// The summary `hirl reproduce` prints ([`summary::render`]).
    pub fn summary(&self) -> String {
        summary::render(&self.experiment, &self.groups, &self.facts)
    }
}

/// Reads every experiment under `dirs.results` and writes its figures and
/// RESULTS.md. Returns one report per experiment (empty when there are no
/// results yet). Specs are read from `dirs.experiments`, else from
/// `experiments/` (quick runs write their RESULTS.md to a scratch folder
/// without specs).
pub fn generate(dirs: &Dirs) -> Result<Vec<ExperimentReport>, ReportError> {
    let spec_dirs = [dirs.experiments.as_path(), Path::new("experiments")];
    let mut reports = Vec::new();
    for experiment in experiment_folders(&dirs.results)? {
        let results = Results::read(&dirs.results.join(&experiment), &experiment, &spec_dirs)?;
        reports.push(results.write(
            &dirs.figures.join(&experiment),
            &dirs.experiments.join(&experiment),
        )?);
    }
    Ok(reports)
}

/// Per run label that starts from another run's networks (`init_from`),
/// the budget of that source run (the longest over the envs where it ran):
/// the figures draw such runs after their pretraining.
fn warm_start_shifts(
    spec: Option<&crate::run::experiment::Spec>,
    groups: &[aggregate::Group],
) -> std::collections::BTreeMap<String, u64> {
    let mut shift = std::collections::BTreeMap::new();
    for r in spec.map(|s| s.run.as_slice()).unwrap_or_default() {
        let Some(src) = &r.init_from else { continue };
        let steps = groups
            .iter()
            .filter(|g| &g.algo == src)
            .map(aggregate::Group::budget)
            .max()
            .unwrap_or(0);
        shift.insert(r.label().to_string(), steps);
    }
    shift
}

/// Links from RESULTS.md (in `md_dir`) to the PNG figures, relative when
/// both folders resolve on disk.
fn figure_links(md_dir: &Path, figures: &[PathBuf]) -> Vec<String> {
    let base = std::fs::canonicalize(md_dir).ok();
    figures
        .iter()
        .filter(|p| p.extension().and_then(|e| e.to_str()) == Some("png"))
        .map(|p| {
            let target = std::fs::canonicalize(p).ok();
            match (&base, target) {
                (Some(b), Some(t)) => relative_path(b, &t),
                _ => p.display().to_string(),
            }
        })
        .collect()
}

/// `target` relative to the folder `base` (both absolute), with `/`.
fn relative_path(base: &Path, target: &Path) -> String {
    let b: Vec<_> = base.components().collect();
    let t: Vec<_> = target.components().collect();
    let common = b.iter().zip(&t).take_while(|(x, y)| x == y).count();
    let mut parts: Vec<String> = vec!["..".to_string(); b.len() - common];
    parts.extend(
        t[common..]
            .iter()
            .map(|c| c.as_os_str().to_string_lossy().into_owned()),
    );
    parts.join("/")
}

/// Writes `<path>.tmp` then renames it to `path`.
fn write_atomically(path: &Path, bytes: &[u8]) -> Result<(), ReportError> {
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".tmp");
    let tmp = PathBuf::from(tmp);
    std::fs::write(&tmp, bytes).map_err(|e| ReportError::io(&tmp, e))?;
    std::fs::rename(&tmp, path).map_err(|e| ReportError::io(path, e))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn relative_path_climbs_and_descends() {
        let r = relative_path(
            Path::new("/repo/experiments/table1"),
            Path::new("/repo/figures/table1/a.png"),
        );
        assert_eq!(r, "../../figures/table1/a.png");
    }
}
