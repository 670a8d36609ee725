//! `experiments/<experiment>/RESULTS.md`: the generated results table.
//!
//! The file is wholly generated (its first line says so): one row per
//! (env, algo) with our final return, seeds, the paper's cell, normalised
//! AUC and wall-clock time; then one row per HI-vs-baseline pair with the
//! verdict of [`super::verdict`] on our numbers and what the paper claimed;
//! then links to the figures.

use super::aggregate::{Group, MeanStd};
use super::paper_values::{lookup, PaperCell};
use super::verdict::{verdict, verdict_of, RULE};
use std::fmt::Write;

/// A number with two decimals, or `n/a` when not finite.
pub fn num(x: f64) -> String {
    if x.is_finite() {
        format!("{x:.2}")
    } else {
        "n/a".to_string()
    }
}

/// `mean ± std`, or `n/a`.
pub fn pm(ms: &MeanStd) -> String {
    if ms.mean.is_finite() {
        format!("{} ± {}", num(ms.mean), num(ms.std))
    } else {
        "n/a".to_string()
    }
}

fn paper_cell_text(c: &PaperCell) -> String {
    format!(
        "{} ± {} ({}, {}, row \"{}\", column \"{}\")",
        num(c.mean),
        num(c.std),
        c.table,
        c.block,
        if c.table == "Table 2" {
            c.paper_method
        } else {
            c.paper_env
        },
        if c.table == "Table 2" {
            c.paper_env
        } else {
            c.paper_method
        },
    )
}

fn notes(g: &Group) -> String {
    let max = g.max_rows();
    let parts: Vec<String> = g
        .incomplete()
        .iter()
        .map(|r| {
            format!(
                "incomplete: seed {} has {}/{} rows (last step {})",
                r.seed,
                r.rows,
                max,
                r.last_step.map_or("none".to_string(), |s| s.to_string())
            )
        })
        .collect();
    parts.join("; ")
}

/// The whole RESULTS.md text. `source` is the folder the CSVs were read
/// from, as shown to the reader; `figure_links` are paths (relative to the
/// file where possible) of the PNG figures.
pub fn render(
    experiment: &str,
    source: &str,
    groups: &[Group],
    compare: &[[String; 2]],
    figure_links: &[String],
) -> String {
    let mut s = String::new();
    let runs: usize = groups.iter().map(|g| g.runs.len()).sum();
    // Writing to a String cannot fail; the results are ignored below.
    let _ = writeln!(
        s,
        "Generated file: written by `cargo run --release --bin figures` from `{source}` \
         ({runs} CSV files); every edit is overwritten. Notes belong in this folder's README or notebook."
    );
    let _ = writeln!(s, "\n# Results: {experiment}\n");
    let _ = writeln!(s, "## Definitions\n");
    let _ = writeln!(
        s,
        "- **Final return** of a run: `eval_return_mean` of its last evaluation (mean undiscounted \
         return of the evaluation episodes with the deterministic policy). The table shows mean ± \
         std over seeds; std is the population std (divide by n), 0 for one seed."
    );
    let _ = writeln!(
        s,
        "- **AUC (normalised)** of a run: the trapezoid-rule area under its learning curve \
         (`eval_return_mean` against env steps) divided by the step range (last step − first \
         step), i.e. the average return over training in return units; higher means it learned \
         sooner. Shown as mean ± std over seeds."
    );
    let _ = writeln!(
        s,
        "- **Wall s**: `wall_s` of a run's last row, mean over seeds (depends on the machine)."
    );
    let _ = writeln!(
        s,
        "- **Incomplete** runs have fewer rows than the longest seed of the same (env, algo); \
         learning curves use, at each step, the seeds present at that step."
    );
    let _ = writeln!(s, "- **Verdict**: {RULE}");
    let _ = writeln!(
        s,
        "- **Paper**: the paper's Table 1/2 cell for the same environment and algorithm (mean ± \
         std over its three seeds, as printed). The paper's environments run on MuJoCo; ours named \
         `*-rapier` run on rapier3d, so those returns are comparable only within this suite. \
         (The paper prints one negative std, MetaDrive-CYrXT PPO, -38.66; the rule uses its \
         absolute value.)\n"
    );

    let _ = writeln!(s, "## Final returns\n");
    let _ = writeln!(
        s,
        "| env | algo | final return (mean ± std) | seeds | paper | AUC (mean ± std) | wall s | notes |"
    );
    let _ = writeln!(s, "| --- | --- | --- | --- | --- | --- | --- | --- |");
    for g in groups {
        let seeds: Vec<String> = g.runs.iter().map(|r| r.seed.to_string()).collect();
        let paper = lookup(&g.env, &g.algo).map_or("—".to_string(), paper_cell_text);
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} ({}) | {} | {} | {} | {} |",
            g.env,
            g.algo,
            pm(&g.final_return),
            g.runs.len(),
            seeds.join(", "),
            paper,
            pm(&g.auc),
            num(g.wall_s.mean),
            notes(g)
        );
    }

    let _ = writeln!(s, "\n## HI vs baseline\n");
    let _ = writeln!(
        s,
        "Our verdict applies the rule above to our final returns. \"Paper claimed HI better\" \
         says whether the paper printed a higher mean for the HI agent than for the baseline (it \
         bolds the HI agent in every row); \"paper by our rule\" applies our rule to the paper's \
         own two cells.\n"
    );
    let _ = writeln!(
        s,
        "| env | HI | baseline | ours HI | ours baseline | verdict | paper HI | paper baseline | paper claimed HI better | paper by our rule |"
    );
    let _ = writeln!(
        s,
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"
    );
    let mut envs: Vec<&str> = groups.iter().map(|g| g.env.as_str()).collect();
    envs.dedup();
    let mut any_pair = false;
    for env in envs {
        let find = |algo: &str| groups.iter().find(|g| g.env == env && g.algo == algo);
        for (hi, base) in crate::agent::hi_pairs() {
            let (gh, gb) = (find(hi), find(base));
            if gh.is_none() && gb.is_none() {
                continue;
            }
            any_pair = true;
            let ours = |g: Option<&Group>| g.map_or("no runs".to_string(), |g| pm(&g.final_return));
            let v = match (gh, gb) {
                (Some(h), Some(b)) => verdict_of(&h.final_return, &b.final_return).to_string(),
                (None, _) => format!("n/a (no {hi} runs)"),
                (_, None) => format!("n/a (no {base} runs)"),
            };
            let (ph, pb) = (lookup(env, hi), lookup(env, base));
            let cell = |c: Option<&PaperCell>| {
                c.map_or("—".to_string(), |c| {
                    format!("{} ± {} ({})", num(c.mean), num(c.std), c.table)
                })
            };
            let (claimed, by_rule) = match (ph, pb) {
                (Some(h), Some(b)) => (
                    if h.mean > b.mean { "yes" } else { "no" }.to_string(),
                    verdict(h.mean, h.std.abs(), b.mean, b.std.abs()).to_string(),
                ),
                _ => ("no claim (no paper cell)".to_string(), "—".to_string()),
            };
            let _ = writeln!(
                s,
                "| {env} | {hi} | {base} | {} | {} | {v} | {} | {} | {claimed} | {by_rule} |",
                ours(gh),
                ours(gb),
                cell(ph),
                cell(pb),
            );
        }
    }
    if !any_pair {
        let _ = writeln!(
            s,
            "| (no HI or baseline runs in this experiment) | | | | | | | | | |"
        );
    }

    if !compare.is_empty() {
        comparisons(&mut s, groups, compare);
    }

    let _ = writeln!(s, "\n## Figures\n");
    if figure_links.is_empty() {
        let _ = writeln!(s, "(none)");
    }
    for link in figure_links {
        let _ = writeln!(s, "![{link}]({link})");
    }
    s
}

/// The spec's `compare` pairs: the verdict rule applied to any two run
/// labels (first against second), on final return and on AUC.
fn comparisons(s: &mut String, groups: &[Group], compare: &[[String; 2]]) {
    let _ = writeln!(s, "\n## Comparisons named in the spec\n");
    let _ = writeln!(
        s,
        "The verdict rule above with the first run in the role of \"HI\" and the second in the \
         role of the baseline (\"HI better\" reads \"first better\"), applied to final returns \
         and to AUCs.\n"
    );
    let _ = writeln!(
        s,
        "| env | first | second | first final | second final | final-return verdict | first AUC | second AUC | AUC verdict |"
    );
    let _ = writeln!(s, "| --- | --- | --- | --- | --- | --- | --- | --- | --- |");
    let mut envs: Vec<&str> = groups.iter().map(|g| g.env.as_str()).collect();
    envs.dedup();
    let word = |v: super::verdict::Verdict| match v {
        super::verdict::Verdict::HiBetter => "first better",
        super::verdict::Verdict::HiWorse => "first worse",
        super::verdict::Verdict::NoClearDifference => "no clear difference",
    };
    for env in envs {
        let find = |label: &str| groups.iter().find(|g| g.env == env && g.algo == label);
        for [a, b] in compare {
            let (Some(ga), Some(gb)) = (find(a), find(b)) else {
                continue;
            };
            let _ = writeln!(
                s,
                "| {env} | {a} | {b} | {} | {} | {} | {} | {} | {} |",
                pm(&ga.final_return),
                pm(&gb.final_return),
                word(verdict_of(&ga.final_return, &gb.final_return)),
                pm(&ga.auc),
                pm(&gb.auc),
                word(verdict_of(&ga.auc, &gb.auc)),
            );
        }
    }
}
