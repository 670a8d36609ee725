//! What the HI part did during the runs: the fusion weight beta that each
//! HI agent logs (`beta` for HI-DQN, HI-PPO and HI-SAC, `beta_mean` for
//! HI-TD3, whose beta is per sample), read from the CSVs' metric columns
//! through [`super::load::read_table`] at a tenth of the run, half of it
//! and its end. A gap between an HI agent and its baseline at a small beta
//! is not the belief's doing; this table says how small.

use super::load::{read_table, Run};
use super::text::num;
use super::ReportError;
use std::collections::BTreeMap;
use std::fmt::Write as _;

/// The metric columns that hold an HI agent's fusion weight, in the order tried.
pub const BETA_COLUMNS: [&str; 2] = ["beta", "beta_mean"];

/// The fractions of a run's last step at which beta is read.
pub const FRACTIONS: [f64; 3] = [0.1, 0.5, 1.0];

/// One run's beta at [`FRACTIONS`] of its last step: `(step, beta)` of the
/// last row at or before each target step whose beta is a number.
#[derive(Debug, Clone, PartialEq)]
pub struct BetaTrace {
    pub env: String,
    pub algo: String,
    pub column: &'static str,
    pub at: Vec<Option<(u64, f64)>>,
}

/// The trace of `run`, or `None` when its CSV has no beta column or no
/// numeric beta (baselines log none, or only empty fields).
pub fn beta_trace(run: &Run) -> Result<Option<BetaTrace>, ReportError> {
    let table = read_table(&run.path)?;
    let Some((column, col)) = BETA_COLUMNS
        .iter()
        .find_map(|c| table.column(c).map(|i| (*c, i)))
    else {
        return Ok(None);
    };
    let step_col = table.column("step").unwrap_or(4);
    let rows: Vec<(u64, f64)> = table
        .rows
        .iter()
        .filter_map(|(_, f)| {
            let step = f[step_col].parse::<u64>().ok()?;
            let beta = f[col].parse::<f64>().ok().filter(|b| b.is_finite())?;
            Some((step, beta))
        })
        .collect();
    // Baselines write 0 or nothing; an HI agent's beta is positive somewhere.
    if rows.iter().all(|&(_, b)| b == 0.0) {
        return Ok(None);
    }
    let last = run.points.last().map_or(0, |p| p.step);
    let at = FRACTIONS
        .iter()
        .map(|f| {
            let target = (f * last as f64).round() as u64;
            rows.iter().rev().find(|(s, _)| *s <= target).copied()
        })
        .collect();
    Ok(Some(BetaTrace {
        env: run.env.clone(),
        algo: run.algo.clone(),
        column,
        at,
    }))
}

/// The RESULTS.md section: per (env, algo) the mean beta over seeds at each
/// fraction with its range, or an empty string when no run logs a beta.
pub fn section(runs: &[Run]) -> Result<String, ReportError> {
    let mut by: BTreeMap<(String, String), Vec<BetaTrace>> = BTreeMap::new();
    for run in runs {
        if let Some(t) = beta_trace(run)? {
            by.entry((t.env.clone(), t.algo.clone()))
                .or_default()
                .push(t);
        }
    }
    if by.is_empty() {
        return Ok(String::new());
    }
    let mut s = String::new();
    let _ = writeln!(s, "\n## Fusion weight beta during the runs\n");
    let _ = writeln!(
        s,
        "The HI agents' logged fusion weight (`beta`; HI-TD3's `beta_mean`, the batch mean of its per-sample clamp(b . g_hat, 0, 1)) \
         at the last evaluation row at or before 10%, 50% and 100% of each run: mean over seeds [min, max] (step of the first seed's row). \
         The belief carries weight beta in B = (1 - beta) Z + beta b; at a small beta a gap to the baseline is not the belief's doing.\n"
    );
    let _ = writeln!(
        s,
        "| env | algo | n | column | at 10% | at 50% | at the end |"
    );
    let _ = writeln!(s, "| --- | --- | --- | --- | --- | --- | --- |");
    for ((env, algo), traces) in &by {
        let mut cells = Vec::new();
        for i in 0..FRACTIONS.len() {
            let vals: Vec<(u64, f64)> = traces.iter().filter_map(|t| t.at[i]).collect();
            cells.push(match vals.first() {
                None => "—".to_string(),
                Some(&(step, _)) => {
                    let b: Vec<f64> = vals.iter().map(|v| v.1).collect();
                    let mean = b.iter().sum::<f64>() / b.len() as f64;
                    let lo = b.iter().copied().fold(f64::INFINITY, f64::min);
                    let hi = b.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                    format!(
                        "{} [{}, {}] ({step})",
                        beta_num(mean),
                        beta_num(lo),
                        beta_num(hi)
                    )
                }
            });
        }
        let _ = writeln!(
            s,
            "| {env} | {algo} | {} | `{}` | {} |",
            traces.len(),
            traces[0].column,
            cells.join(" | ")
        );
    }
    Ok(s)
}

/// Betas are small numbers: four significant digits below 0.1.
fn beta_num(x: f64) -> String {
    if x != 0.0 && x.abs() < 0.1 {
        format!("{x:.4}")
    } else {
        num(x)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::report::load::parse_run;

    fn run_in(dir: &std::path::Path, name: &str, text: &str) -> Run {
        let path = dir.join(name);
        std::fs::write(&path, text).unwrap();
        parse_run("x", &path, text).unwrap()
    }

    #[test]
    fn beta_is_read_at_a_tenth_half_and_end_and_averaged_over_seeds() {
        let dir = std::env::temp_dir().join(format!("hirl-diag-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let head = "experiment,env,algo,seed,step,wall_s,eval_return_mean,eval_return_std,episodes,beta_mean\n";
        let rows = |b: [&str; 5]| {
            let mut t = head.to_string();
            for (i, s) in [0, 100, 500, 900, 1000].iter().enumerate() {
                t.push_str(&format!(
                    "x,Swimmer-v5,hi-td3,{},{s},0,1,0,10,{}\n",
                    1, b[i]
                ));
            }
            t
        };
        let a = run_in(
            &dir,
            "Swimmer-v5__hi-td3__1.csv",
            &rows(["", "0.2", "0.4", "0.5", "0.6"]),
        );
        let b_text = rows(["", "0.4", "0.6", "0.7", "0.8"]).replace(",1,", ",2,");
        let b = run_in(&dir, "Swimmer-v5__hi-td3__2.csv", &b_text);
        let t = beta_trace(&a).unwrap().unwrap();
        assert_eq!(t.column, "beta_mean");
        assert_eq!(
            t.at,
            vec![Some((100, 0.2)), Some((500, 0.4)), Some((1000, 0.6))]
        );
        let s = section(&[a, b]).unwrap();
        assert!(s.contains("| Swimmer-v5 | hi-td3 | 2 | `beta_mean` | 0.30 [0.20, 0.40] (100) | 0.50 [0.40, 0.60] (500) | 0.70 [0.60, 0.80] (1000) |"), "{s}");
        assert_eq!(beta_num(0.024623), "0.0246");
        assert_eq!(beta_num(0.5), "0.50");
        // A baseline's zeros give no row and no section.
        let base = run_in(
            &dir,
            "Swimmer-v5__td3__1.csv",
            &rows(["", "0", "0", "0", "0"]).replace("hi-td3", "td3"),
        );
        assert_eq!(beta_trace(&base).unwrap(), None);
        assert_eq!(section(&[base]).unwrap(), "");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
