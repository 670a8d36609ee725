//! Reading evaluation CSVs written by [`crate::run::csv_log`].
//!
//! A file is `<env>__<algo>__<seed>.csv` inside `results/<experiment>/`. Its
//! header starts with [`FIXED_COLUMNS`]; training-metric columns after those
//! are read past and ignored. Empty fields are NaN. The env, algo and seed
//! columns must agree with the file name, the experiment column must be
//! the same in every row, the steps must strictly increase and every
//! `eval_return_mean` must be a finite number (a run never writes anything
//! else, so an empty, NaN or infinite score is damage) within the task's
//! possible returns where [`return_range`] knows them; anything else is a
//! [`ReportError::MalformedCsv`] naming the file and line. `*.csv.partial` files (runs still writing) are not read.
//! Records are read with the `csv` crate ([`parse_table`]), so quoted fields
//! (a label or metric name with a comma, quote or line break) read back as
//! they were written.

use super::ranges::return_range;
use super::ReportError;
use crate::run::csv_log::{env_in_file_name, FIXED_COLUMNS};
use std::path::{Path, PathBuf};

/// One evaluation of one run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Point {
    pub step: u64,
    pub wall_s: f64,
    pub eval_return_mean: f64,
}

/// One CSV file: a single (env, algo, seed) run.
#[derive(Debug, Clone, PartialEq)]
pub struct Run {
    /// The experiment folder the file was found in.
    pub experiment: String,
    pub env: String,
    pub algo: String,
    pub seed: u64,
    pub path: PathBuf,
    /// Evaluations in increasing step order.
    pub points: Vec<Point>,
}

/// `.csv` files directly inside `dir`, sorted by name.
pub fn csv_files(dir: &Path) -> Result<Vec<PathBuf>, ReportError> {
    let mut files = Vec::new();
    for entry in std::fs::read_dir(dir).map_err(|e| ReportError::io(dir, e))? {
        let path = entry.map_err(|e| ReportError::io(dir, e))?.path();
        if path.is_file() && path.extension().and_then(|e| e.to_str()) == Some("csv") {
            files.push(path);
        }
    }
    files.sort();
    Ok(files)
}

/// Reads every CSV of one experiment folder.
pub fn load_experiment(dir: &Path) -> Result<Vec<Run>, ReportError> {
    let experiment = dir
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    csv_files(dir)?
        .iter()
        .map(|path| {
            let text = std::fs::read_to_string(path).map_err(|e| ReportError::io(path, e))?;
            parse_run(&experiment, path, &text)
        })
        .collect()
}

/// Splits `<env>__<algo>__<seed>.csv` into its parts.
pub fn parse_file_name(path: &Path) -> Result<(String, String, u64), ReportError> {
    let bad = |msg: String| ReportError::MalformedCsv {
        path: path.to_path_buf(),
        line: 0,
        msg,
    };
    let stem = path
        .file_stem()
        .and_then(|s| s.to_str())
        .ok_or_else(|| bad("file name is not valid UTF-8".into()))?;
    let parts: Vec<&str> = stem.rsplitn(3, "__").collect();
    if parts.len() != 3 || parts.iter().any(|p| p.is_empty()) {
        return Err(bad(format!(
            "file name `{stem}.csv` is not of the form <env>__<algo>__<seed>.csv"
        )));
    }
    let seed = parts[0].parse::<u64>().map_err(|_| {
        bad(format!(
            "seed `{}` in the file name is not an integer",
            parts[0]
        ))
    })?;
    Ok((parts[2].to_string(), parts[1].to_string(), seed))
}

fn parse_f64(field: &str) -> Option<f64> {
    if field.is_empty() {
        Some(f64::NAN)
    } else {
        field.parse::<f64>().ok()
    }
}

/// A CSV file's header and records as text, through the `csv` crate (quoted
/// fields unquoted; blank lines skipped).
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    /// Column names.
    pub header: Vec<String>,
    /// Records with the line each starts on (1-based; the header is line 1).
    pub rows: Vec<(usize, Vec<String>)>,
}

impl Table {
    /// The index of column `name`.
    pub fn column(&self, name: &str) -> Option<usize> {
        self.header.iter().position(|h| h == name)
    }
}

/// Reads the CSV file at `path` into a [`Table`] ([`parse_table`]).
pub fn read_table(path: &Path) -> Result<Table, ReportError> {
    let text = std::fs::read_to_string(path).map_err(|e| ReportError::io(path, e))?;
    parse_table(path, &text)
}

/// Reads the text of a CSV file found at `path` into a [`Table`]; every
/// record must have as many fields as the header.
pub fn parse_table(path: &Path, text: &str) -> Result<Table, ReportError> {
    let bad = |line: usize, msg: String| ReportError::MalformedCsv {
        path: path.to_path_buf(),
        line,
        msg,
    };
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .from_reader(text.as_bytes());
    let mut records = reader.records();
    let header: Vec<String> = match records.next() {
        Some(Ok(r)) => r.iter().map(str::to_string).collect(),
        Some(Err(e)) => return Err(bad(1, e.to_string())),
        None => return Err(bad(1, "empty file: no header".into())),
    };
    let mut rows = Vec::new();
    for record in records {
        let record = record.map_err(|e| {
            let line = e.position().map_or(0, |p| p.line() as usize);
            bad(line, e.to_string())
        })?;
        let line = record.position().map_or(0, |p| p.line() as usize);
        if record.len() != header.len() {
            return Err(bad(
                line,
                format!(
                    "{} fields, the header has {} columns",
                    record.len(),
                    header.len()
                ),
            ));
        }
        rows.push((line, record.iter().map(str::to_string).collect()));
    }
    Ok(Table { header, rows })
}

/// Parses the text of one CSV file found at `path`.
pub fn parse_run(experiment: &str, path: &Path, text: &str) -> Result<Run, ReportError> {
    let (env, algo, seed) = parse_file_name(path)?;
    let bad = |line: usize, msg: String| ReportError::MalformedCsv {
        path: path.to_path_buf(),
        line,
        msg,
    };
    let table = parse_table(path, text)?;
    let columns = &table.header;
    if columns.len() < FIXED_COLUMNS.len() || columns[..FIXED_COLUMNS.len()] != FIXED_COLUMNS {
        return Err(bad(
            1,
            format!(
                "header must start with `{}`, found `{}`",
                FIXED_COLUMNS.join(","),
                columns.join(",")
            ),
        ));
    }
    let mut points: Vec<Point> = Vec::new();
    // File names carry the env id with `/` as `_` (`ALE/Amidar-v5` ->
    // `ALE_Amidar-v5__...`); the run keeps the id its rows name.
    let mut env_id = env.clone();
    for (line, fields) in &table.rows {
        let line = *line;
        for (col, got, want) in [
            (1, env_in_file_name(&fields[1]), env.as_str()),
            (2, fields[2].clone(), algo.as_str()),
        ] {
            if got != want {
                return Err(bad(
                    line,
                    format!(
                        "{} is `{}` but the file name says `{want}`",
                        FIXED_COLUMNS[col], fields[col]
                    ),
                ));
            }
        }
        env_id.clone_from(&fields[1]);
        if fields[3].parse::<u64>().ok() != Some(seed) {
            return Err(bad(
                line,
                format!("seed is `{}` but the file name says `{seed}`", fields[3]),
            ));
        }
        let step = fields[4]
            .parse::<u64>()
            .map_err(|_| bad(line, format!("step `{}` is not an integer", fields[4])))?;
        if let Some(prev) = points.last() {
            if step <= prev.step {
                return Err(bad(
                    line,
                    format!(
                        "step {step} does not increase (previous row: {})",
                        prev.step
                    ),
                ));
            }
        }
        let wall_s = parse_f64(&fields[5])
            .ok_or_else(|| bad(line, format!("wall_s `{}` is not a number", fields[5])))?;
        if fields[0] != table.rows[0].1[0] {
            return Err(bad(
                line,
                format!(
                    "experiment is `{}` but the first row says `{}`",
                    fields[0], table.rows[0].1[0]
                ),
            ));
        }
        let finite = |col: usize| {
            parse_f64(&fields[col])
                .filter(|x| x.is_finite())
                .ok_or_else(|| {
                    bad(
                        line,
                        format!(
                            "{} `{}` is not a finite number",
                            FIXED_COLUMNS[col], fields[col]
                        ),
                    )
                })
        };
        let eval_return_mean = finite(6)?;
        if let Some(r) = return_range(&fields[1]) {
            // A score no episode of the task can have is damage too.
            let slack = |b: f64| 1e-6 * b.abs().max(1.0);
            let below = r.min.is_some_and(|m| eval_return_mean < m - slack(m));
            let above = r.max.is_some_and(|m| eval_return_mean > m + slack(m));
            if below || above {
                return Err(bad(
                    line,
                    format!(
                        "eval_return_mean {eval_return_mean} is not a return of {} ({})",
                        fields[1], r.note
                    ),
                ));
            }
        }
        points.push(Point {
            step,
            wall_s,
            eval_return_mean,
        });
    }
    Ok(Run {
        experiment: experiment.to_string(),
        env: env_id,
        algo,
        seed,
        path: path.to_path_buf(),
        points,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const HEADER: &str =
        "experiment,env,algo,seed,step,wall_s,eval_return_mean,eval_return_std,episodes,loss";

    #[test]
    fn parses_rows_and_empty_fields() {
        let text = format!(
            "{HEADER}\ne,CartPole-v1,dqn,1,10,,9.5,0.5,3,\ne,CartPole-v1,dqn,1,20,1.0,8,0,4,0.1\n"
        );
        let run = parse_run("e", Path::new("r/CartPole-v1__dqn__1.csv"), &text).unwrap();
        assert_eq!(run.points.len(), 2);
        assert_eq!(run.points[0].eval_return_mean, 9.5);
        assert!(run.points[0].wall_s.is_nan());
    }

    #[test]
    fn non_finite_evaluations_and_mixed_experiments_are_refused() {
        for (mean, std) in [("", "0"), ("NaN", "0"), ("inf", "0"), ("-inf", "0")] {
            let text = format!(
                "{HEADER}\ne,CartPole-v1,dqn,1,10,0.5,9.5,0.5,3,\ne,CartPole-v1,dqn,1,20,1.0,{mean},{std},4,\n"
            );
            let err = parse_run("e", Path::new("CartPole-v1__dqn__1.csv"), &text).unwrap_err();
            assert!(err.to_string().contains(":3:"), "{mean}/{std}: {err}");
            assert!(err.to_string().contains("not a finite number"), "{err}");
        }
        let text = format!(
            "{HEADER}\ne,CartPole-v1,dqn,1,10,0.5,9.5,0.5,3,\nee,CartPole-v1,dqn,1,20,1.0,9,0,4,\n"
        );
        let err = parse_run("e", Path::new("CartPole-v1__dqn__1.csv"), &text).unwrap_err();
        assert!(err.to_string().contains("experiment is `ee`"), "{err}");
        let text = format!("{HEADER}\ne,CartPole-v1,dqn,1,10,0.5,1e300,0.5,3,\n");
        let err = parse_run("e", Path::new("CartPole-v1__dqn__1.csv"), &text).unwrap_err();
        assert!(err.to_string().contains("[0, 500]"), "{err}");
    }

    #[test]
    fn names_line_of_bad_field() {
        let text = format!("{HEADER}\ne,CartPole-v1,dqn,1,10,0.5,abc,0.5,3,\n");
        let err = parse_run("e", Path::new("CartPole-v1__dqn__1.csv"), &text).unwrap_err();
        assert!(err.to_string().contains(":2:"), "{err}");
    }

    #[test]
    fn an_id_with_a_slash_is_read_from_its_underscored_file_name() {
        let text = format!("{HEADER}\ne,ALE/Amidar-v5,ppo,1,10,0.5,9.5,0.5,3,\n");
        let run = parse_run("e", Path::new("ALE_Amidar-v5__ppo__1.csv"), &text).unwrap();
        assert_eq!(run.env, "ALE/Amidar-v5");
        let other = format!("{HEADER}\ne,ALE/Zaxxon-v5,ppo,1,10,0.5,9.5,0.5,3,\n");
        let err = parse_run("e", Path::new("ALE_Amidar-v5__ppo__1.csv"), &other).unwrap_err();
        assert!(err.to_string().contains("file name says"), "{err}");
    }

    #[test]
    fn rejects_bad_file_names() {
        assert!(parse_file_name(Path::new("CartPole-v1__dqn.csv")).is_err());
        assert!(parse_file_name(Path::new("CartPole-v1__dqn__x.csv")).is_err());
        let (e, a, s) = parse_file_name(Path::new("Hopper-rapier__hi-td3__123.csv")).unwrap();
        assert_eq!(
            (e.as_str(), a.as_str(), s),
            ("Hopper-rapier", "hi-td3", 123)
        );
    }
}
