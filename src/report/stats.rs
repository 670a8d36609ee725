//! Statistics over seeds and across environments, for RESULTS.md.
//!
//! - Sample standard deviation (divide by n - 1).
//! - 95% percentile-bootstrap confidence intervals of a mean over seeds, and
//!   of the difference of two means (each side resampled on its own), and
//!   the interval verdict: "better"/"worse" only when the interval of the
//!   difference excludes 0.
//! - Across environments, as in Agarwal et al. 2021 ("Deep RL at the Edge
//!   of the Statistical Precipice", the rliable library): the interquartile
//!   mean (IQM, the 25% trimmed mean of all runs of all tasks, as
//!   `scipy.stats.trim_mean(x, 0.25)`), the probability of improvement
//!   `P(X > Y)` (per task the Mann-Whitney statistic over all pairs of runs,
//!   ties counting 1/2, then averaged over tasks), and stratified bootstrap
//!   intervals for both (runs resampled with replacement within each task,
//!   percentile interval).
//!
//! Resampling uses a fixed-seed ChaCha8 stream, so the same CSVs give the
//! same intervals (figures and tables regenerate byte-identically).

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Bootstrap resamples per interval.
pub const RESAMPLES: usize = 4000;
/// Seed of the resampling stream.
const SEED: u64 = 14;
/// Two-sided level of every interval.
pub const LEVEL: f64 = 0.95;

/// Mean of `xs` (NaN when empty).
#[must_use]
pub fn mean(xs: &[f64]) -> f64 {
    if xs.is_empty() {
        f64::NAN
    } else {
        xs.iter().sum::<f64>() / xs.len() as f64
    }
}

/// Sample standard deviation (n - 1); NaN for fewer than two values.
#[must_use]
pub fn sample_std(xs: &[f64]) -> f64 {
    if xs.len() < 2 {
        return f64::NAN;
    }
    let m = mean(xs);
    (xs.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (xs.len() - 1) as f64).sqrt()
}

/// A two-sided interval.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Interval {
    pub lo: f64,
    pub hi: f64,
}

impl Interval {
    pub const NAN: Interval = Interval {
        lo: f64::NAN,
        hi: f64::NAN,
    };

    /// Whether both ends are finite.
    #[must_use]
    pub fn is_finite(&self) -> bool {
        self.lo.is_finite() && self.hi.is_finite()
    }
}

/// The `q` quantile (0..=1) of sorted values, linear interpolation between
/// order statistics (numpy's default).
#[must_use]
pub fn quantile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let pos = q.clamp(0.0, 1.0) * (sorted.len() - 1) as f64;
    let (i, frac) = (pos.floor() as usize, pos - pos.floor());
    if i + 1 < sorted.len() {
        sorted[i] + frac * (sorted[i + 1] - sorted[i])
    } else {
        sorted[i]
    }
}

fn percentile_interval(mut stats: Vec<f64>) -> Interval {
    stats.retain(|x| x.is_finite());
    if stats.is_empty() {
        return Interval::NAN;
    }
    stats.sort_by(f64::total_cmp);
    let a = (1.0 - LEVEL) / 2.0;
    Interval {
        lo: quantile(&stats, a),
        hi: quantile(&stats, 1.0 - a),
    }
}

fn resample_mean(xs: &[f64], rng: &mut ChaCha8Rng) -> f64 {
    let n = xs.len();
    (0..n).map(|_| xs[rng.gen_range(0..n)]).sum::<f64>() / n as f64
}

/// Seeds up to which the bootstrap distribution of a mean is enumerated
/// exactly (C(2n - 1, n) distinct resamples: 6,435 for n = 8) instead of
/// sampled: at a few seeds 4000 resamples leave its tails uneven.
pub const EXACT_MAX_N: usize = 8;

/// Atoms (value, probability) of a difference's exact bootstrap enumerated
/// at most; above, the difference is resampled.
const EXACT_MAX_PAIRS: usize = 1 << 21;

/// The exact bootstrap distribution of the mean of `xs`: each distinct
/// resample (a multiset of n draws with replacement, counts c_i) with its
/// multinomial probability n! / prod c_i! / n^n.
fn exact_means(xs: &[f64]) -> Vec<(f64, f64)> {
    let n = xs.len();
    let ln_fact = |k: usize| (1..=k).map(|i| (i as f64).ln()).sum::<f64>();
    let base = ln_fact(n) - n as f64 * (n as f64).ln();
    let mut out = Vec::new();
    let mut counts = vec![0usize; n];
    fn walk(
        i: usize,
        left: usize,
        counts: &mut [usize],
        xs: &[f64],
        base: f64,
        ln_fact: &dyn Fn(usize) -> f64,
        out: &mut Vec<(f64, f64)>,
    ) {
        if i + 1 == counts.len() {
            counts[i] = left;
            let n = xs.len() as f64;
            let mean = counts
                .iter()
                .zip(xs)
                .map(|(&c, &x)| c as f64 * x)
                .sum::<f64>()
                / n;
            let lp = base - counts.iter().map(|&c| ln_fact(c)).sum::<f64>();
            out.push((mean, lp.exp()));
            return;
        }
        for c in 0..=left {
            counts[i] = c;
            walk(i + 1, left - c, counts, xs, base, ln_fact, out);
        }
    }
    walk(0, n, &mut counts, xs, base, &ln_fact, &mut out);
    out
}

/// The 2.5% and 97.5% quantiles of a discrete distribution (inverse CDF:
/// the smallest value whose cumulative probability reaches the level).
fn exact_interval(mut atoms: Vec<(f64, f64)>) -> Interval {
    atoms.retain(|a| a.0.is_finite());
    if atoms.is_empty() {
        return Interval::NAN;
    }
    atoms.sort_by(|a, b| a.0.total_cmp(&b.0));
    let total: f64 = atoms.iter().map(|a| a.1).sum();
    let at = |q: f64| {
        let mut cum = 0.0;
        for &(v, p) in &atoms {
            cum += p / total;
            if cum >= q - 1e-12 {
                return v;
            }
        }
        atoms[atoms.len() - 1].0
    };
    let a = (1.0 - LEVEL) / 2.0;
    Interval {
        lo: at(a),
        hi: at(1.0 - a),
    }
}

/// 95% percentile-bootstrap interval of the mean of `xs` (NaN when empty):
/// exact for up to [`EXACT_MAX_N`] values, else from [`RESAMPLES`]
/// resamples.
#[must_use]
pub fn mean_interval(xs: &[f64]) -> Interval {
    if xs.is_empty() {
        return Interval::NAN;
    }
    if xs.len() <= EXACT_MAX_N {
        return exact_interval(exact_means(xs));
    }
    let mut rng = ChaCha8Rng::seed_from_u64(SEED);
    percentile_interval(
        (0..RESAMPLES)
            .map(|_| resample_mean(xs, &mut rng))
            .collect(),
    )
}

/// 95% percentile-bootstrap interval of `mean(a) - mean(b)`, each sample
/// resampled on its own (NaN when either is empty): exact when both have at
/// most [`EXACT_MAX_N`] values and their resample pairs are few enough
/// (three or five seeds a side), else from [`RESAMPLES`] resamples.
#[must_use]
pub fn difference_interval(a: &[f64], b: &[f64]) -> Interval {
    if a.is_empty() || b.is_empty() {
        return Interval::NAN;
    }
    if a.len() <= EXACT_MAX_N && b.len() <= EXACT_MAX_N {
        let (ea, eb) = (exact_means(a), exact_means(b));
        if ea.len() * eb.len() <= EXACT_MAX_PAIRS {
            let atoms = ea
                .iter()
                .flat_map(|&(x, p)| eb.iter().map(move |&(y, q)| (x - y, p * q)))
                .collect();
            return exact_interval(atoms);
        }
    }
    let mut rng = ChaCha8Rng::seed_from_u64(SEED);
    percentile_interval(
        (0..RESAMPLES)
            .map(|_| resample_mean(a, &mut rng) - resample_mean(b, &mut rng))
            .collect(),
    )
}

/// The interval verdict on a difference "first minus second".
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// The interval lies above 0.
    Better,
    /// The interval lies below 0.
    Worse,
    /// The interval contains 0, or a side has no runs.
    NoClearDifference,
    /// A side has a single run: its bootstrap interval is one point, so no
    /// verdict is given.
    TooFewSeeds,
}

/// "Better" when the whole interval is above 0, "worse" when below.
#[must_use]
pub fn verdict(diff: Interval) -> Verdict {
    if !diff.is_finite() {
        Verdict::NoClearDifference
    } else if diff.lo > 0.0 {
        Verdict::Better
    } else if diff.hi < 0.0 {
        Verdict::Worse
    } else {
        Verdict::NoClearDifference
    }
}

/// The verdict on `mean(a) - mean(b)` from [`difference_interval`]; with
/// fewer than two runs on a side, [`Verdict::TooFewSeeds`] (the bootstrap of
/// one value is that value, an interval of width 0 that would exclude 0 for
/// any difference).
#[must_use]
pub fn verdict_of(a: &[f64], b: &[f64]) -> Verdict {
    if !a.is_empty() && !b.is_empty() && (a.len() < 2 || b.len() < 2) {
        Verdict::TooFewSeeds
    } else {
        verdict(difference_interval(a, b))
    }
}

/// Interquartile mean: the mean of the values left after cutting
/// `floor(n / 4)` from each end of the sorted sample (scipy's
/// `trim_mean(x, 0.25)`, rliable's IQM). NaN when empty.
#[must_use]
pub fn iqm(xs: &[f64]) -> f64 {
    let mut v: Vec<f64> = xs.to_vec();
    v.sort_by(f64::total_cmp);
    let cut = v.len() / 4;
    mean(&v[cut..v.len() - cut])
}

/// The probability that a run of X scores above a run of Y on the same
/// task: per task the fraction of (x, y) pairs with x > y, ties 1/2, then
/// the mean over tasks. `x[t]` and `y[t]` are the runs of task `t`; tasks
/// where either side has no runs are left out (NaN when none remain).
#[must_use]
pub fn probability_of_improvement(x: &[Vec<f64>], y: &[Vec<f64>]) -> f64 {
    let per_task: Vec<f64> = x
        .iter()
        .zip(y)
        .filter(|(a, b)| !a.is_empty() && !b.is_empty())
        .map(|(a, b)| {
            let wins: f64 = a
                .iter()
                .flat_map(|xa| {
                    b.iter().map(move |yb| {
                        if xa > yb {
                            1.0
                        } else if xa == yb {
                            0.5
                        } else {
                            0.0
                        }
                    })
                })
                .sum();
            wins / (a.len() * b.len()) as f64
        })
        .collect();
    mean(&per_task)
}

fn resample_tasks(tasks: &[Vec<f64>], rng: &mut ChaCha8Rng) -> Vec<Vec<f64>> {
    tasks
        .iter()
        .map(|t| (0..t.len()).map(|_| t[rng.gen_range(0..t.len())]).collect())
        .collect()
}

/// IQM of all runs of all tasks with its 95% stratified-bootstrap interval
/// (runs resampled within each task).
#[must_use]
pub fn iqm_with_interval(tasks: &[Vec<f64>]) -> (f64, Interval) {
    let all: Vec<f64> = tasks.iter().flatten().copied().collect();
    if all.is_empty() {
        return (f64::NAN, Interval::NAN);
    }
    let mut rng = ChaCha8Rng::seed_from_u64(SEED);
    let stats = (0..RESAMPLES)
        .map(|_| {
            let r: Vec<f64> = resample_tasks(tasks, &mut rng).concat();
            iqm(&r)
        })
        .collect();
    (iqm(&all), percentile_interval(stats))
}

/// [`probability_of_improvement`] with its 95% stratified-bootstrap
/// interval (each side's runs resampled within each task).
#[must_use]
pub fn improvement_with_interval(x: &[Vec<f64>], y: &[Vec<f64>]) -> (f64, Interval) {
    let p = probability_of_improvement(x, y);
    if !p.is_finite() {
        return (p, Interval::NAN);
    }
    let mut rng = ChaCha8Rng::seed_from_u64(SEED);
    let stats = (0..RESAMPLES)
        .map(|_| {
            let (rx, ry) = (resample_tasks(x, &mut rng), resample_tasks(y, &mut rng));
            probability_of_improvement(&rx, &ry)
        })
        .collect();
    (p, percentile_interval(stats))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn small_samples_have_the_exact_bootstrap_interval() {
        // n = 2: resample means 0 (1/4), 0.5 (1/2), 1 (1/4).
        assert_eq!(mean_interval(&[0.0, 1.0]), Interval { lo: 0.0, hi: 1.0 });
        let atoms = exact_means(&[0.0, 1.0]);
        assert_eq!(atoms.len(), 3);
        assert!((atoms.iter().map(|a| a.1).sum::<f64>() - 1.0).abs() < 1e-12);
        // n = 3 with one outlier: the mean is (c1 * 0 + c2 * 0 + c3 * 9) / 3;
        // P(c3 = 0) = (2/3)^3 = 8/27 > 2.5%, P(c3 = 3) = 1/27 > 2.5%.
        assert_eq!(
            mean_interval(&[0.0, 0.0, 9.0]),
            Interval { lo: 0.0, hi: 9.0 }
        );
        // n = 4, values 0, 0, 0, 8: P(mean = 0) = (3/4)^4 = 0.316; the upper
        // tail P(c4 >= 3) = 13/256 = 0.051 > 2.5%, P(c4 = 4) = 1/256 < 2.5%,
        // so the 97.5% quantile is 3 * 8 / 4 = 6.
        assert_eq!(
            mean_interval(&[0.0, 0.0, 0.0, 8.0]),
            Interval { lo: 0.0, hi: 6.0 }
        );
        // Multisets: C(2n - 1, n) of them.
        assert_eq!(exact_means(&[1.0; 5]).len(), 126);
        assert_eq!(exact_means(&[1.0; 8]).len(), 6435);
        // The difference of two exact distributions: n = 1 against n = 2.
        assert_eq!(
            difference_interval(&[1.0], &[0.0, 1.0]),
            Interval { lo: 0.0, hi: 1.0 }
        );
    }

    #[test]
    fn the_exact_interval_is_what_many_resamples_approach() {
        let xs = [3.0, -1.0, 4.0, 1.0, 5.0, -9.0, 2.0];
        let exact = mean_interval(&xs);
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let sampled =
            percentile_interval((0..400_000).map(|_| resample_mean(&xs, &mut rng)).collect());
        assert!(
            (exact.lo - sampled.lo).abs() < 0.05,
            "{exact:?} vs {sampled:?}"
        );
        assert!(
            (exact.hi - sampled.hi).abs() < 0.05,
            "{exact:?} vs {sampled:?}"
        );
    }

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() < 1e-12
    }

    #[test]
    fn sample_std_divides_by_n_minus_one() {
        // mean 2; squares 1 + 0 + 1 = 2; 2 / (3 - 1) = 1.
        assert!(close(sample_std(&[1.0, 2.0, 3.0]), 1.0));
        // -75.6, -73, -75.1: squares 1.0677.. + 2.4544.. + 0.2844.. = 3.8067; / 2 = 1.9033
        assert!(close(
            sample_std(&[-75.6, -73.0, -75.1]),
            (3.806_666_666_666_667_f64 / 2.0).sqrt()
        ));
        assert!(sample_std(&[5.0]).is_nan());
    }

    #[test]
    fn quantile_interpolates_like_numpy() {
        let v = [1.0, 2.0, 3.0, 4.0];
        // numpy.quantile([1, 2, 3, 4], 0.025) = 1 + 0.075 * 1 = 1.075
        assert!(close(quantile(&v, 0.025), 1.075));
        assert!(close(quantile(&v, 0.5), 2.5));
        assert!(close(quantile(&v, 1.0), 4.0));
    }

    #[test]
    fn bootstrap_of_a_constant_is_that_constant() {
        let ci = mean_interval(&[500.0, 500.0, 500.0]);
        assert_eq!((ci.lo, ci.hi), (500.0, 500.0));
        let d = difference_interval(&[1.0, 1.0], &[3.0]);
        assert_eq!((d.lo, d.hi), (-2.0, -2.0));
        assert_eq!(verdict(d), Verdict::Worse);
    }

    #[test]
    fn bootstrap_interval_of_two_values_spans_the_possible_means() {
        // Resampled means of {0, 1} (n = 2) are 0, 0.5 or 1 with
        // probabilities 1/4, 1/2, 1/4: the 2.5% and 97.5% quantiles of
        // 4000 draws are 0 and 1.
        let ci = mean_interval(&[0.0, 1.0]);
        assert_eq!((ci.lo, ci.hi), (0.0, 1.0));
    }

    #[test]
    fn verdict_needs_the_interval_to_exclude_zero() {
        let i = |lo, hi| Interval { lo, hi };
        assert_eq!(verdict(i(0.1, 2.0)), Verdict::Better);
        assert_eq!(verdict(i(-2.0, -0.1)), Verdict::Worse);
        assert_eq!(verdict(i(-0.1, 2.0)), Verdict::NoClearDifference);
        assert_eq!(verdict(i(0.0, 2.0)), Verdict::NoClearDifference);
        assert_eq!(verdict(Interval::NAN), Verdict::NoClearDifference);
        assert_eq!(verdict_of(&[5.0], &[1.0]), Verdict::TooFewSeeds);
        assert_eq!(verdict_of(&[5.0, 6.0], &[1.0]), Verdict::TooFewSeeds);
        assert_eq!(verdict_of(&[5.0, 6.0], &[1.0, 1.5]), Verdict::Better);
        assert_eq!(verdict_of(&[], &[1.0]), Verdict::NoClearDifference);
        // Well-separated samples: the difference interval excludes 0.
        let d = difference_interval(&[10.0, 11.0, 12.0, 10.5], &[1.0, 2.0, 1.5, 0.5]);
        assert_eq!(verdict(d), Verdict::Better);
    }

    #[test]
    fn iqm_trims_a_quarter_from_each_end() {
        // n = 8, sorted 1 2 3 5 6 7 8 100: cut 2 from each end: mean(3, 5, 6, 7).
        assert!(close(
            iqm(&[8.0, 1.0, 7.0, 2.0, 6.0, 3.0, 5.0, 100.0]),
            (3.0 + 5.0 + 6.0 + 7.0) / 4.0
        ));
        // n = 5: cut floor(5 / 4) = 1 from each end: mean(2, 3, 4) = 3.
        assert!(close(iqm(&[1.0, 2.0, 3.0, 4.0, 50.0]), 3.0));
        // n = 3: nothing cut.
        assert!(close(iqm(&[1.0, 2.0, 6.0]), 3.0));
    }

    #[test]
    fn probability_of_improvement_by_hand() {
        // Task 1: x = {1, 3}, y = {2}: pairs (1,2) loss, (3,2) win: 1/2.
        // Task 2: x = {5}, y = {5, 4}: tie 1/2, win 1: 3/4.
        // Mean over tasks: (0.5 + 0.75) / 2 = 0.625.
        let x = vec![vec![1.0, 3.0], vec![5.0]];
        let y = vec![vec![2.0], vec![5.0, 4.0]];
        assert!(close(probability_of_improvement(&x, &y), 0.625));
        assert!(close(probability_of_improvement(&y, &x), 0.375));
        // A task without runs on one side is left out.
        let x2 = vec![vec![1.0, 3.0], vec![]];
        assert!(close(probability_of_improvement(&x2, &y), 0.5));
    }

    #[test]
    fn stratified_bootstrap_keeps_runs_in_their_task() {
        // Every resample of task 1 is all 0 and of task 2 all 1, so the
        // IQM of a resample (n = 4, cut 1 each end) is always 0.5, and
        // X beats Y on every task in every resample.
        let tasks = vec![vec![0.0, 0.0], vec![1.0, 1.0]];
        let (m, ci) = iqm_with_interval(&tasks);
        assert!(close(m, 0.5));
        assert_eq!((ci.lo, ci.hi), (0.5, 0.5));
        let y = vec![vec![-1.0], vec![0.5]];
        let (p, ci) = improvement_with_interval(&tasks, &y);
        assert_eq!((p, ci.lo, ci.hi), (1.0, 1.0, 1.0));
    }
}
