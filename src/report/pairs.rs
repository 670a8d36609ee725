//! The comparisons of an experiment: each HI variant against its baseline
//! ([`crate::agent::hi_pairs`]) and each pair the spec's `compare` names.
//! Per metric (final, best, AUC over the pair's common window) the
//! difference of means "first minus second" with its 95% bootstrap
//! interval and the interval verdict ([`super::stats::verdict_of`]), on the
//! headline seeds and on the seeds both sides ran, and for HI pairs the
//! paper's printed gap placed against our interval. RESULTS.md
//! ([`super::markdown`]) and the summary of `hirl reproduce`
//! ([`super::summary`]) print these same rows.

use super::aggregate::{Group, Metric};
use super::paper_values::{lookup, PaperCell};
use super::stats::{self, Interval, Verdict};
use super::text::{interval, num};

/// Seeds a side below which a "better" / "worse" carries a warning: a
/// percentile-bootstrap interval of a mean over so few seeds is too narrow
/// (it covers the true difference less often than 95%).
pub const FEW_SEEDS: usize = 5;

/// What a verdict on quick-budget runs adds: they check the mechanics only.
pub const QUICK_CAVEAT: &str = "quick budgets: not evidence";

/// The verdict in words; `n` is the smaller side's number of seeds, `quick`
/// whether the runs used the quick budgets.
pub fn word(v: Verdict, first: &str, n: usize, quick: bool) -> String {
    let mut caveats = Vec::new();
    if matches!(v, Verdict::Better | Verdict::Worse) && n < FEW_SEEDS {
        caveats.push(format!("n = {n}: the interval under-covers"));
    }
    if quick {
        caveats.push(QUICK_CAVEAT.to_string());
    }
    let text = match v {
        Verdict::Better => format!("{first} better"),
        Verdict::Worse => format!("{first} worse"),
        Verdict::NoClearDifference => "no clear difference".to_string(),
        Verdict::TooFewSeeds => "one seed: no verdict".to_string(),
    };
    if caveats.is_empty() {
        text
    } else {
        format!("{text} ({})", caveats.join("; "))
    }
}

/// One difference on one set of seeds.
#[derive(Debug, Clone)]
pub struct Side {
    /// `difference [lo, hi]`, or `—` when a side has no runs.
    pub text: String,
    /// [`word`] of the verdict.
    pub verdict: String,
    /// Seeds of the first and of the second side.
    pub n: [usize; 2],
    pub interval: Interval,
}

/// One metric of a pair.
#[derive(Debug, Clone)]
pub struct Row {
    pub metric: Metric,
    /// The AUC's window: the shorter of the two budgets.
    pub window: u64,
    /// On the headline seeds.
    pub headline: Side,
    /// On the seeds both sides ran.
    pub common: Side,
    /// Where the paper's gap lies against `common`'s interval (final and
    /// best of an HI pair; empty otherwise).
    pub gap: String,
}

impl Row {
    /// `final`, `best`, or `AUC to <window>`.
    pub fn label(&self) -> String {
        match self.metric {
            Metric::Auc => format!("AUC to {}", self.window),
            m => m.name().to_string(),
        }
    }
}

/// The paper's two cells of an HI-vs-baseline pair (`None`: it has not
/// both).
#[derive(Debug, Clone, Copy)]
pub struct PaperPair {
    pub cells: Option<[&'static PaperCell; 2]>,
}

impl PaperPair {
    /// The printed gap, HI cell minus baseline cell.
    pub fn gap(&self) -> Option<f64> {
        self.cells.map(|[h, b]| h.mean - b.mean)
    }

    /// Both cells and whether HI's mean is the higher (RESULTS.md's column).
    pub fn text(&self) -> String {
        match self.cells {
            Some([h, b]) => format!(
                "{} vs {}: HI higher: {}",
                paper_cell_text(h),
                paper_cell_text(b),
                if h.mean > b.mean { "yes" } else { "no" }
            ),
            None => "no paper cell".to_string(),
        }
    }
}

/// One comparison "first minus second" on one env.
#[derive(Debug, Clone)]
pub struct Pair<'a> {
    pub env: &'a str,
    pub first: &'a Group,
    pub second: &'a Group,
    /// For HI pairs: the paper's cells.
    pub paper: Option<PaperPair>,
    pub rows: Vec<Row>,
}

/// A paper cell as `mean ± std (table)`.
pub fn paper_cell_text(c: &PaperCell) -> String {
    format!("{} ± {} ({})", num(c.mean), num(c.std), c.table)
}

/// Where the paper's printed gap lies against our 95% interval of the
/// difference (all common seeds): the sharpest check this suite can make of
/// a cell pair whose per-seed numbers are not published.
pub fn placement(gap: f64, ours: Interval) -> &'static str {
    if !ours.is_finite() {
        "no interval"
    } else if gap < ours.lo {
        "outside, below"
    } else if gap > ours.hi {
        "outside, above"
    } else {
        "inside"
    }
}

/// [`placement`] after the gap, as RESULTS.md prints it.
pub fn paper_gap(gap: Option<f64>, ours: Interval) -> String {
    match gap {
        None => "no paper cell".to_string(),
        Some(g) => format!("{}: {}", num(g), placement(g, ours)),
    }
}

/// The envs of `groups`, in their order.
fn envs(groups: &[Group]) -> Vec<&str> {
    let mut envs: Vec<&str> = groups.iter().map(|g| g.env.as_str()).collect();
    envs.dedup();
    envs
}

/// The rows of "a minus b"; `first` names a in verdicts.
fn rows(
    a: &Group,
    b: &Group,
    headline: &[u64],
    first: &str,
    paper: Option<&PaperPair>,
    quick: bool,
) -> Vec<Row> {
    // The pair's own common window: the shorter of the two budgets (the
    // env's window can be a third label's shorter budget).
    let window = a.budget().min(b.budget());
    // "All" seeds: those both sides ran, so that two runs of the same
    // configuration differ by exactly 0 and unequal seed sets do not pass
    // for a difference.
    let common: Vec<u64> = a
        .runs
        .iter()
        .map(|r| r.seed)
        .filter(|x| b.runs.iter().any(|r| r.seed == *x))
        .collect();
    Metric::ALL
        .into_iter()
        .map(|m| {
            let side = |seeds: &[u64]| {
                let (x, y) = match m {
                    Metric::Auc => (
                        a.auc_values(window, Some(seeds)),
                        b.auc_values(window, Some(seeds)),
                    ),
                    _ => (a.values(m, Some(seeds)), b.values(m, Some(seeds))),
                };
                let d = stats::difference_interval(&x, &y);
                let text = if x.is_empty() || y.is_empty() {
                    "—".to_string()
                } else {
                    format!("{} {}", num(stats::mean(&x) - stats::mean(&y)), interval(d))
                };
                let n = x.len().min(y.len());
                Side {
                    text,
                    verdict: word(stats::verdict_of(&x, &y), first, n, quick),
                    n: [x.len(), y.len()],
                    interval: d,
                }
            };
            let common = side(&common);
            let gap = match (paper, m) {
                (Some(p), Metric::Final | Metric::Best) => paper_gap(p.gap(), common.interval),
                _ => String::new(),
            };
            Row {
                metric: m,
                window,
                headline: side(headline),
                common,
                gap,
            }
        })
        .collect()
}

/// Every HI variant against its baseline, per env, where both ran.
pub fn hi_pairs<'a>(groups: &'a [Group], headline: &[u64], quick: bool) -> Vec<Pair<'a>> {
    let mut out = Vec::new();
    for env in envs(groups) {
        let find = |algo: &str| groups.iter().find(|g| g.env == env && g.algo == algo);
        for (hi, base) in crate::agent::hi_pairs() {
            let (Some(gh), Some(gb)) = (find(hi), find(base)) else {
                continue;
            };
            let paper = PaperPair {
                cells: lookup(env, hi).zip(lookup(env, base)).map(|(h, b)| [h, b]),
            };
            out.push(Pair {
                env,
                first: gh,
                second: gb,
                rows: rows(gh, gb, headline, "HI", Some(&paper), quick),
                paper: Some(paper),
            });
        }
    }
    out
}

/// Each pair of labels the spec's `compare` names, per env, where both ran.
pub fn named_pairs<'a>(
    groups: &'a [Group],
    headline: &[u64],
    compare: &[[String; 2]],
    quick: bool,
) -> Vec<Pair<'a>> {
    let mut out = Vec::new();
    for env in envs(groups) {
        let find = |label: &str| groups.iter().find(|g| g.env == env && g.algo == label);
        for [a, b] in compare {
            let (Some(ga), Some(gb)) = (find(a), find(b)) else {
                continue;
            };
            out.push(Pair {
                env,
                first: ga,
                second: gb,
                paper: None,
                rows: rows(ga, gb, headline, "first", None, quick),
            });
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_gap_is_placed_against_our_interval() {
        let ours = Interval {
            lo: -10.0,
            hi: 20.0,
        };
        assert_eq!(paper_gap(Some(82.39), ours), "82.39: outside, above");
        assert_eq!(paper_gap(Some(-12.0), ours), "-12.00: outside, below");
        assert_eq!(paper_gap(Some(20.0), ours), "20.00: inside");
        assert_eq!(paper_gap(Some(-10.0), ours), "-10.00: inside");
        assert_eq!(paper_gap(None, ours), "no paper cell");
        assert_eq!(paper_gap(Some(1.0), Interval::NAN), "1.00: no interval");
    }

    #[test]
    fn quick_verdicts_say_they_are_not_evidence() {
        assert_eq!(
            word(Verdict::Better, "HI", 3, true),
            "HI better (n = 3: the interval under-covers; quick budgets: not evidence)"
        );
        assert_eq!(
            word(Verdict::NoClearDifference, "HI", 3, true),
            "no clear difference (quick budgets: not evidence)"
        );
        assert_eq!(word(Verdict::Worse, "first", 5, false), "first worse");
        assert_eq!(
            word(Verdict::NoClearDifference, "HI", 3, false),
            "no clear difference"
        );
    }
}
