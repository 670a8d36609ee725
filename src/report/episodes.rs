//! The `eval_return_std` column of a run's CSV: the standard deviation of
//! the returns of that evaluation's episodes (the ± XuanCe prints beside its
//! "best model score"), read through [`super::load::parse_table`], the one
//! CSV reader of the report (so quoted fields read back as written).

use super::load::{parse_table, Run};
use super::ReportError;

/// Column name in the CSV header (see `run::csv_log`).
const COLUMN: &str = "eval_return_std";

/// `eval_return_std` of each row of `run`'s CSV, in row order (NaN where
/// empty). The file is the one `run` was read from.
pub fn episode_stds(run: &Run) -> Result<Vec<f64>, ReportError> {
    let text = std::fs::read_to_string(&run.path).map_err(|e| ReportError::io(&run.path, e))?;
    parse(run, &text)
}

fn parse(run: &Run, text: &str) -> Result<Vec<f64>, ReportError> {
    let bad = |line: usize, msg: String| ReportError::MalformedCsv {
        path: run.path.clone(),
        line,
        msg,
    };
    let table = parse_table(&run.path, text)?;
    let col = table
        .column(COLUMN)
        .ok_or_else(|| bad(1, format!("no `{COLUMN}` column")))?;
    table
        .rows
        .iter()
        .map(|(line, fields)| {
            let field = fields[col].as_str();
            if field.is_empty() {
                Ok(f64::NAN)
            } else {
                field
                    .parse::<f64>()
                    .map_err(|_| bad(*line, format!("`{COLUMN}` = `{field}` is not a number")))
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::PathBuf;

    #[test]
    fn reads_the_column_by_name() {
        let run = Run {
            experiment: "x".into(),
            env: "CartPole-v1".into(),
            algo: "dqn".into(),
            seed: 1,
            path: PathBuf::from("CartPole-v1__dqn__1.csv"),
            points: Vec::new(),
        };
        let text =
            "experiment,env,algo,seed,step,wall_s,eval_return_mean,eval_return_std,episodes\n\
                    x,CartPole-v1,dqn,1,0,0,9.5,0.5,0\n\
                    x,CartPole-v1,dqn,1,10,1,20,,3\n";
        let v = parse(&run, text).unwrap();
        assert_eq!(v[0], 0.5);
        assert!(v[1].is_nan());
        assert!(parse(&run, "a,b\n1,2\n").is_err());
        // A quoted label with a comma stays one field.
        let quoted =
            "experiment,env,algo,seed,step,wall_s,eval_return_mean,eval_return_std,episodes\n\
                    \"x, y\",CartPole-v1,dqn,1,0,0,9.5,0.25,0\n";
        assert_eq!(parse(&run, quoted).unwrap(), vec![0.25]);
    }
}
