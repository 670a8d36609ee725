//! Aggregation over seeds.
//!
//! Runs are grouped by (env, algo). Within a group the learning curve is
//! aligned by step: at each evaluation step the mean and the sample std are
//! taken over the seeds that have a finite `eval_return_mean` at that step
//! (so an incomplete run only contributes to the steps it reached).
//!
//! Per run:
//! - final return: the `eval_return_mean` of the last row with a finite value;
//! - best return: the highest `eval_return_mean` of any evaluation during
//!   training (XuanCe's "best model score"), with the std over that
//!   evaluation's episodes (`eval_return_std`, the ± XuanCe prints);
//! - AUC: the average return over the env's common window (see
//!   [`window_auc`]);
//! - wall-clock time: `wall_s` of the last row.
//!
//! Stds over seeds are sample stds (divide by n - 1; undefined for one
//! seed). A run is *incomplete* when it has fewer rows than the longest run
//! of its group.

use super::load::Run;
use super::stats;
use std::collections::BTreeMap;

/// Mean and sample std of the finite values of a sample, and how many
/// there were. The mean is NaN when there are none, the std with fewer
/// than two.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeanStd {
    pub mean: f64,
    pub std: f64,
    pub n: usize,
}

/// Mean and sample std (n - 1) of the finite entries of `xs` (NaN and
/// infinities are left out).
pub fn mean_std(xs: &[f64]) -> MeanStd {
    let finite: Vec<f64> = xs.iter().copied().filter(|x| x.is_finite()).collect();
    MeanStd {
        mean: stats::mean(&finite),
        std: stats::sample_std(&finite),
        n: finite.len(),
    }
}

/// Normalised area under a learning curve over its own steps: the
/// trapezoid-rule integral of `value` over `step`, divided by the step range
/// (last step - first step), i.e. the time-average of the piecewise-linear
/// curve in return units. Points with a non-finite value are left out; one
/// point gives its value; none gives NaN. `points` must be sorted by step.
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

/// [`normalised_auc`] of the part of the curve up to step `end` (the curve
/// is cut there, interpolating linearly between the evaluations on either
/// side), so runs of different budgets are compared over the same window.
/// NaN when the run stops before `end`.
pub fn window_auc(points: &[(f64, f64)], end: f64) -> f64 {
    let pts: Vec<(f64, f64)> = points
        .iter()
        .copied()
        .filter(|(x, y)| x.is_finite() && y.is_finite())
        .collect();
    let Some(last) = pts.last() else {
        return f64::NAN;
    };
    if last.0 < end {
        return f64::NAN;
    }
    let mut cut: Vec<(f64, f64)> = pts.iter().copied().take_while(|p| p.0 <= end).collect();
    if cut.last().map(|p| p.0) != Some(end) {
        let after = pts.iter().find(|p| p.0 > end).copied().unwrap_or(*last);
        let value = match cut.last() {
            Some(&(x0, y0)) => y0 + (after.1 - y0) * (end - x0) / (after.0 - x0),
            None => after.1,
        };
        cut.push((end, value));
    }
    normalised_auc(&cut)
}

/// One step of an aggregated learning curve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CurvePoint {
    pub step: u64,
    pub mean: f64,
    /// Sample std over the seeds present (NaN for one seed).
    pub std: f64,
    /// Seeds with a finite value at this step.
    pub n: usize,
    /// 95% percentile-bootstrap interval of the mean over those seeds
    /// ([`stats::mean_interval`]; one point for one seed).
    pub mean_interval: stats::Interval,
}

/// Per-run numbers.
#[derive(Debug, Clone, PartialEq)]
pub struct RunSummary {
    pub seed: u64,
    pub rows: usize,
    pub last_step: Option<u64>,
    pub final_return: f64,
    /// Highest evaluation during training.
    pub best_return: f64,
    /// Step of that evaluation.
    pub best_step: Option<u64>,
    /// Std over the episodes of that evaluation (NaN when not read).
    pub best_episode_std: f64,
    /// AUC over the env's common window ([`Group::auc_window`]).
    pub auc: f64,
    pub wall_s: f64,
    /// (step, eval_return_mean) of every evaluation.
    pub points: Vec<(u64, f64)>,
}

/// Which per-run number.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Metric {
    Final,
    Best,
    Auc,
}

impl Metric {
    /// All three, in table order.
    pub const ALL: [Metric; 3] = [Metric::Final, Metric::Best, Metric::Auc];

    /// Short name for tables.
    pub fn name(self) -> &'static str {
        match self {
            Metric::Final => "final",
            Metric::Best => "best",
            Metric::Auc => "AUC",
        }
    }

    fn of(self, r: &RunSummary) -> f64 {
        match self {
            Metric::Final => r.final_return,
            Metric::Best => r.best_return,
            Metric::Auc => r.auc,
        }
    }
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
    pub best_return: MeanStd,
    pub auc: MeanStd,
    pub wall_s: MeanStd,
    /// End of the AUC window: the shortest budget (last step of the longest
    /// run of each group) among the groups of this env.
    pub auc_window: u64,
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

    /// The finite values of `metric` of the runs whose seed is in `seeds`
    /// (all runs for `None`), in seed order.
    pub fn values(&self, metric: Metric, seeds: Option<&[u64]>) -> Vec<f64> {
        self.runs
            .iter()
            .filter(|r| seeds.is_none_or(|s| s.contains(&r.seed)))
            .map(|r| metric.of(r))
            .filter(|x| x.is_finite())
            .collect()
    }

    /// The AUC of each run in `seeds` (all for `None`) over steps 0..`window`,
    /// finite values only, in seed order: a pair's own common window, where
    /// [`Metric::Auc`] uses the env's.
    pub fn auc_values(&self, window: u64, seeds: Option<&[u64]>) -> Vec<f64> {
        self.runs
            .iter()
            .filter(|r| seeds.is_none_or(|s| s.contains(&r.seed)))
            .map(|r| {
                let pts: Vec<(f64, f64)> = r.points.iter().map(|&(s, v)| (s as f64, v)).collect();
                window_auc(&pts, window as f64)
            })
            .filter(|x| x.is_finite())
            .collect()
    }

    /// Mean over the runs in `seeds` of the episode std at each run's best
    /// evaluation (the paper's kind of ±).
    pub fn best_episode_std(&self, seeds: Option<&[u64]>) -> f64 {
        let v: Vec<f64> = self
            .runs
            .iter()
            .filter(|r| seeds.is_none_or(|s| s.contains(&r.seed)))
            .map(|r| r.best_episode_std)
            .filter(|x| x.is_finite())
            .collect();
        stats::mean(&v)
    }

    /// Step budget of the group: the last step of its longest run.
    pub fn budget(&self) -> u64 {
        self.runs
            .iter()
            .filter_map(|r| r.last_step)
            .max()
            .unwrap_or(0)
    }
}

/// Where an algorithm goes in tables and legends: registered algorithms in
/// the registry's order (each HI variant right before its baseline), the
/// rest in natural order (numbers inside labels compare as numbers:
/// k1, k2, k5, k10).
pub fn algo_rank(algo: &str) -> (usize, Vec<NaturalPart>) {
    let order = crate::agent::algorithms();
    let i = order
        .iter()
        .position(|a| a.name == algo)
        .unwrap_or(order.len());
    (i, natural_key(algo))
}

/// A piece of a label for natural ordering: text, or a number.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord)]
pub enum NaturalPart {
    Text(String),
    Number(u64),
}

fn natural_key(s: &str) -> Vec<NaturalPart> {
    let mut parts = Vec::new();
    let mut text = String::new();
    let mut digits = String::new();
    for c in s.chars() {
        if c.is_ascii_digit() {
            if !text.is_empty() {
                parts.push(NaturalPart::Text(std::mem::take(&mut text)));
            }
            digits.push(c);
        } else {
            if !digits.is_empty() {
                parts.push(NaturalPart::Number(
                    std::mem::take(&mut digits).parse().unwrap_or(u64::MAX),
                ));
            }
            text.push(c);
        }
    }
    if !text.is_empty() {
        parts.push(NaturalPart::Text(text));
    }
    if !digits.is_empty() {
        parts.push(NaturalPart::Number(digits.parse().unwrap_or(u64::MAX)));
    }
    parts
}

fn summarise_run(run: &Run, episode_stds: Option<&[f64]>) -> RunSummary {
    let final_return = run
        .points
        .iter()
        .rev()
        .map(|p| p.eval_return_mean)
        .find(|v| v.is_finite())
        .unwrap_or(f64::NAN);
    // The first evaluation reaching the highest value.
    let best = run
        .points
        .iter()
        .enumerate()
        .filter(|(_, p)| p.eval_return_mean.is_finite())
        .fold(None::<(usize, f64)>, |acc, (i, p)| match acc {
            Some((_, v)) if v >= p.eval_return_mean => acc,
            _ => Some((i, p.eval_return_mean)),
        });
    RunSummary {
        seed: run.seed,
        rows: run.points.len(),
        last_step: run.points.last().map(|p| p.step),
        final_return,
        best_return: best.map_or(f64::NAN, |b| b.1),
        best_step: best.map(|b| run.points[b.0].step),
        best_episode_std: match (best, episode_stds) {
            (Some((i, _)), Some(s)) => s.get(i).copied().unwrap_or(f64::NAN),
            _ => f64::NAN,
        },
        auc: f64::NAN,
        wall_s: run.points.last().map_or(f64::NAN, |p| p.wall_s),
        points: run
            .points
            .iter()
            .map(|p| (p.step, p.eval_return_mean))
            .collect(),
    }
}

/// Groups runs by (env, algo); sorted by env, then by [`algo_rank`].
pub fn group_runs(runs: &[Run]) -> Vec<Group> {
    group_runs_with(runs, &[])
}

/// [`group_runs`] with each run's `eval_return_std` column
/// ([`super::episodes::episode_stds`]), in the order of `runs` (empty: not
/// read, the best score's episode std is NaN).
pub fn group_runs_with(runs: &[Run], episode_stds: &[Vec<f64>]) -> Vec<Group> {
    type Key = (String, (usize, Vec<NaturalPart>));
    type Member<'a> = (&'a Run, Option<&'a [f64]>);
    let mut by_key: BTreeMap<Key, Vec<Member>> = BTreeMap::new();
    for (i, run) in runs.iter().enumerate() {
        by_key
            .entry((run.env.clone(), algo_rank(&run.algo)))
            .or_default()
            .push((run, episode_stds.get(i).map(Vec::as_slice)));
    }
    let mut groups: Vec<Group> = by_key
        .into_iter()
        .map(|((env, _), mut members)| {
            members.sort_by_key(|(r, _)| r.seed);
            let algo = members[0].0.algo.clone();
            let summaries: Vec<RunSummary> =
                members.iter().map(|(r, s)| summarise_run(r, *s)).collect();
            let mut at_step: BTreeMap<u64, Vec<f64>> = BTreeMap::new();
            for (run, _) in &members {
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
                        mean_interval: stats::mean_interval(&values),
                    }
                })
                .collect();
            let pick =
                |f: fn(&RunSummary) -> f64| mean_std(&summaries.iter().map(f).collect::<Vec<_>>());
            Group {
                final_return: pick(|r| r.final_return),
                best_return: pick(|r| r.best_return),
                auc: mean_std(&[]),
                wall_s: pick(|r| r.wall_s),
                env,
                algo,
                runs: summaries,
                curve,
                auc_window: 0,
            }
        })
        .collect();
    // The common AUC window of each env.
    let mut window: BTreeMap<String, u64> = BTreeMap::new();
    for g in &groups {
        let w = window.entry(g.env.clone()).or_insert(u64::MAX);
        *w = (*w).min(g.budget());
    }
    for g in &mut groups {
        g.auc_window = window[&g.env];
        for r in &mut g.runs {
            let pts: Vec<(f64, f64)> = r.points.iter().map(|&(s, v)| (s as f64, v)).collect();
            r.auc = window_auc(&pts, g.auc_window as f64);
        }
        g.auc = mean_std(&g.runs.iter().map(|r| r.auc).collect::<Vec<_>>());
    }
    groups
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mean_std_is_sample() {
        let ms = mean_std(&[1.0, 3.0, f64::NAN]);
        assert_eq!(ms.n, 2);
        assert!((ms.mean - 2.0).abs() < 1e-12);
        assert!((ms.std - 2f64.sqrt()).abs() < 1e-12);
        assert!(mean_std(&[]).mean.is_nan());
        assert!(mean_std(&[4.0]).std.is_nan());
    }

    #[test]
    fn auc_of_line_is_its_midpoint() {
        let auc = normalised_auc(&[(0.0, 0.0), (10.0, 10.0)]);
        assert!((auc - 5.0).abs() < 1e-12);
    }

    #[test]
    fn window_auc_cuts_and_interpolates() {
        let pts = [(0.0, 0.0), (10.0, 10.0), (20.0, 10.0)];
        // Up to 10: the ramp, average 5.
        assert!((window_auc(&pts, 10.0) - 5.0).abs() < 1e-12);
        // Up to 5: the ramp to 5 (interpolated), average 2.5.
        assert!((window_auc(&pts, 5.0) - 2.5).abs() < 1e-12);
        // Up to 15: area 50 + 50 over 15.
        assert!((window_auc(&pts, 15.0) - 100.0 / 15.0).abs() < 1e-12);
        assert!(window_auc(&pts, 30.0).is_nan());
    }

    #[test]
    fn labels_sort_with_numbers_as_numbers() {
        let mut v = vec![
            "hi-dqn-k10",
            "hi-dqn-k2",
            "hi-dqn-k1",
            "hi-dqn-k40",
            "hi-dqn-k5",
        ];
        v.sort_by_key(|s| natural_key(s));
        assert_eq!(
            v,
            [
                "hi-dqn-k1",
                "hi-dqn-k2",
                "hi-dqn-k5",
                "hi-dqn-k10",
                "hi-dqn-k40"
            ]
        );
    }
}
