//! The finding `hirl reproduce` ends with: per environment, each
//! HI-vs-baseline pair (and each pair the spec's `compare` names) with its
//! final, best and AUC differences over the seeds both sides ran, their 95%
//! bootstrap intervals and verdicts, and the paper's gap where the paper
//! has both cells. The rows are [`super::pairs`]'s, the numbers of
//! RESULTS.md's "all common seeds" columns.

use super::aggregate::{Group, Metric};
use super::markdown::SpecFacts;
use super::pairs::{hi_pairs, named_pairs, placement, Pair};
use super::paper_values::PaperCell;
use super::text::num;
use std::fmt::Write;

/// What a summary of quick-budget runs opens with.
pub const QUICK_BANNER: &str =
    "Quick budgets check that the pipeline runs; they are not evidence for or against the paper.";

/// The summary of `experiment`'s runs (`groups`), for the results `facts`
/// describe (quick budgets add [`QUICK_BANNER`] and mark each verdict).
pub fn render(experiment: &str, groups: &[Group], facts: &SpecFacts) -> String {
    let mut s = String::new();
    let runs: usize = groups.iter().map(|g| g.runs.len()).sum();
    let _ = writeln!(
        s,
        "\n{experiment}: {runs} runs, {} budgets. Differences are first minus second, over the seeds \
         both ran, with 95% bootstrap intervals.",
        if facts.quick { "quick" } else { "full" }
    );
    if facts.quick {
        let _ = writeln!(s, "{QUICK_BANNER}");
    }
    let hi = hi_pairs(groups, &facts.headline, facts.quick);
    let named = named_pairs(groups, &facts.headline, &facts.compare, facts.quick);
    if hi.is_empty() && named.is_empty() {
        let _ = writeln!(
            s,
            "No HI agent ran with its baseline, and the spec names no pair to compare."
        );
    }
    let mut env = "";
    for p in hi.iter().chain(&named) {
        if p.env != env {
            env = p.env;
            let _ = writeln!(s, "{env}");
        }
        pair(&mut s, p);
    }
    s
}

fn pair(s: &mut String, p: &Pair) {
    let n = p.rows.first().map_or([0, 0], |r| r.common.n);
    let _ = writeln!(
        s,
        "  {} vs {} ({} vs {} seeds)",
        p.first.algo, p.second.algo, n[0], n[1]
    );
    let chars = |t: &str| t.chars().count();
    let width = p.rows.iter().map(|r| chars(&r.label())).max().unwrap_or(0);
    let text = p
        .rows
        .iter()
        .map(|r| chars(&r.common.text))
        .max()
        .unwrap_or(0);
    for r in &p.rows {
        let _ = writeln!(
            s,
            "    {:<width$}  {:<text$}  {}",
            r.label(),
            r.common.text,
            r.common.verdict
        );
    }
    let Some(paper) = &p.paper else { return };
    let Some([h, b]) = paper.cells else {
        let _ = writeln!(s, "    paper: no cells for this pair");
        return;
    };
    let gap = h.mean - b.mean;
    let against: Vec<String> = p
        .rows
        .iter()
        .filter(|r| matches!(r.metric, Metric::Final | Metric::Best))
        .map(|r| {
            let label = r.label();
            match placement(gap, r.common.interval) {
                "outside, above" => format!("above our {label} interval"),
                "outside, below" => format!("below our {label} interval"),
                "inside" => format!("inside our {label} interval"),
                _ => format!("no {label} interval"),
            }
        })
        .collect();
    let cells = if h.table == b.table {
        format!("{}: {} vs {}", h.table, cell(h), cell(b))
    } else {
        format!("{} ({}) vs {} ({})", cell(h), h.table, cell(b), b.table)
    };
    let _ = writeln!(
        s,
        "    paper ({cells}): a gap of {}, {}",
        num(gap),
        against.join(", ")
    );
}

fn cell(c: &PaperCell) -> String {
    format!("{} ± {}", num(c.mean), num(c.std))
}
