//! Aggregation over seeds.
//!
//! Runs are grouped by (env, algo). Within a group the learning curve is
//! aligned by step: at each evaluation step the mean and std are taken over
//! the seeds that have a finite `eval_return_mean` at that step (so an
//! incomplete run only contributes to the steps it reached).
//!
//! Standard deviations over seeds are population stds (divide by n, as
//! numpy's default `np.std`, which XuanCe's reports use); one seed gives 0.
//!
//! Per run:
//! - final return: the `eval_return_mean` of the last row with a finite value;
//! - normalised AUC: see [`normalised_auc`];
//! - wall-clock time: `wall_s` of the last row.
//!
//! A run is *incomplete* when it has fewer rows than the longest run of its
//! group.

use super::load::Run;
use std::collections::BTreeMap;

/// Mean and population std of the finite values of a sample, and how many
/// there were. Both are NaN when there are none.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeanStd {
    pub mean: f64,
    pub std: f64,
    pub n: usize,
}

/// Mean and population std of the finite entries of `xs` (NaN and infinities
/// are left out).
pub fn mean_std(xs: &[f64]) -> MeanStd {
    let finite: Vec<f64> = xs.iter().copied().filter(|x| x.is_finite()).collect();
    let n = finite.len();
    if n == 0 {
        return MeanStd {
            mean: f64::NAN,
            std: f64::NAN,
            n,
        };
    }
    let mean = finite.iter().sum::<f64>() / n as f64;
    let var = finite.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64;
    MeanStd {
        mean,
        std: var.sqrt(),
        n,
    }
}

/// Normalised area under a learning curve: the trapezoid-rule integral of
/// `value` over `step`, divided by the step range (last step - first step).
/// Equivalently, the time-average of the piecewise-linear curve, in return
/// units, so runs with different budgets stay comparable. Points with a
/// non-finite value are left out; one point gives its value; none gives NaN.
/// `points` must be sorted by step.
pub fn normalised_auc(points: &[(f64, f64)]) -> f64 {
    let pts: Vec<(f64, f64)> = points
        .iter()
        .copied()
        .filter(|(x, y)| x.is_finite() && y.is_finite())
        .collect();
    match pts.len() {
        0 => f64::NAN,
        1 => pts[0].1,
        _ => {
            let range = pts[pts.len() - 1].0 - pts[0].0;
            if range <= 0.0 {
                return pts.iter().map(|p| p.1).sum::<f64>() / pts.len() as f64;
            }
            let area: f64 = pts
                .windows(2)
                .map(|w| (w[1].0 - w[0].0) * (w[0].1 + w[1].1) / 2.0)
                .sum();
            area / range
        }
    }
}

/// One step of an aggregated learning curve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CurvePoint {
    pub step: u64,
    pub mean: f64,
    pub std: f64,
    /// Seeds with a finite value at this step.
    pub n: usize,
}

/// Per-run numbers.
#[derive(Debug, Clone, PartialEq)]
pub struct RunSummary {
    pub seed: u64,
    pub rows: usize,
    pub last_step: Option<u64>,
    pub final_return: f64,
    pub auc: f64,
    pub wall_s: f64,
}

/// All seeds of one (env, algo).
#[derive(Debug, Clone, PartialEq)]
pub struct Group {
    pub env: String,
    pub algo: String,
    /// Sorted by seed.
    pub runs: Vec<RunSummary>,
    pub curve: Vec<CurvePoint>,
    pub final_return: MeanStd,
    pub auc: MeanStd,
    pub wall_s: MeanStd,
}

impl Group {
    /// Rows of the longest run.
    pub fn max_rows(&self) -> usize {
        self.runs.iter().map(|r| r.rows).max().unwrap_or(0)
    }

    /// Runs with fewer rows than the longest run of the group.
    pub fn incomplete(&self) -> Vec<&RunSummary> {
        let max = self.max_rows();
        self.runs.iter().filter(|r| r.rows < max).collect()
    }
}

/// Where an algorithm goes in tables and legends: registered algorithms in
/// the registry's order (each HI variant right before its baseline), the
/// rest alphabetically.
pub fn algo_rank(algo: &str) -> (usize, String) {
    let order = crate::agent::algorithms();
    let i = order
        .iter()
        .position(|a| a.name == algo)
        .unwrap_or(order.len());
    (i, algo.to_string())
}

fn summarise_run(run: &Run) -> RunSummary {
    let final_return = run
        .points
        .iter()
        .rev()
        .map(|p| p.eval_return_mean)
        .find(|v| v.is_finite())
        .unwrap_or(f64::NAN);
    let curve: Vec<(f64, f64)> = run
        .points
        .iter()
        .map(|p| (p.step as f64, p.eval_return_mean))
        .collect();
    RunSummary {
        seed: run.seed,
        rows: run.points.len(),
        last_step: run.points.last().map(|p| p.step),
        final_return,
        auc: normalised_auc(&curve),
        wall_s: run.points.last().map_or(f64::NAN, |p| p.wall_s),
    }
}

/// Groups runs by (env, algo); sorted by env, then by [`algo_rank`].
pub fn group_runs(runs: &[Run]) -> Vec<Group> {
    let mut by_key: BTreeMap<(String, (usize, String)), Vec<&Run>> = BTreeMap::new();
    for run in runs {
        by_key
            .entry((run.env.clone(), algo_rank(&run.algo)))
            .or_default()
            .push(run);
    }
    by_key
        .into_iter()
        .map(|((env, (_, algo)), mut members)| {
            members.sort_by_key(|r| r.seed);
            let summaries: Vec<RunSummary> = members.iter().map(|r| summarise_run(r)).collect();
            let mut at_step: BTreeMap<u64, Vec<f64>> = BTreeMap::new();
            for run in &members {
                for p in &run.points {
                    if p.eval_return_mean.is_finite() {
                        at_step.entry(p.step).or_default().push(p.eval_return_mean);
                    }
                }
            }
            let curve = at_step
                .into_iter()
                .map(|(step, values)| {
                    let ms = mean_std(&values);
                    CurvePoint {
                        step,
                        mean: ms.mean,
                        std: ms.std,
                        n: ms.n,
                    }
                })
                .collect();
            let pick =
                |f: fn(&RunSummary) -> f64| mean_std(&summaries.iter().map(f).collect::<Vec<_>>());
            Group {
                final_return: pick(|r| r.final_return),
                auc: pick(|r| r.auc),
                wall_s: pick(|r| r.wall_s),
                env,
                algo,
                runs: summaries,
                curve,
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mean_std_is_population() {
        let ms = mean_std(&[1.0, 3.0, f64::NAN]);
        assert_eq!((ms.mean, ms.std, ms.n), (2.0, 1.0, 2));
        assert!(mean_std(&[]).mean.is_nan());
    }

    #[test]
    fn auc_of_line_is_its_midpoint() {
        let auc = normalised_auc(&[(0.0, 0.0), (10.0, 10.0)]);
        assert!((auc - 5.0).abs() < 1e-12);
    }
}
