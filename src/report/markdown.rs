//! `experiments/<experiment>/RESULTS.md`: the generated results table.
//!
//! The file is wholly generated (its first line says so): per (env, algo)
//! the final and the best evaluation (XuanCe's "best model score") on the
//! paper's three seeds and on all seeds, with sample stds, 95% bootstrap
//! intervals and n, beside the paper's cell; the AUC over the env's common
//! window; per HI-vs-baseline pair (and per pair the spec names) the
//! difference with its interval and the interval verdict
//! ([`super::pairs`]); across environments the IQM and the
//! probability of improvement with stratified bootstrap intervals; then
//! links to the figures.

use super::aggregate::{Group, Metric};
use super::pairs::{paper_cell_text, Pair};
use super::paper_values::lookup;
use super::ranges::return_range;
use super::stats;
use super::text::{interval, num};
use std::collections::BTreeMap;
use std::fmt::Write;

/// The paper's seeds: the headline subset when a spec does not say.
pub const PAPER_SEEDS: [u64; 3] = [123, 321, 666];

/// What RESULTS.md takes from the experiment's spec.
#[derive(Debug, Clone, Default)]
pub struct SpecFacts {
    /// The headline seeds (the spec's `seeds`).
    pub headline: Vec<u64>,
    /// Pairs `[first, second]` to compare.
    pub compare: Vec<[String; 2]>,
    /// Budget per (env, label): the quick ones for quick results.
    pub budgets: BTreeMap<(String, String), u64>,
    /// Whether the results ran the quick budgets (their manifest says so).
    pub quick: bool,
    /// The experiment whose spec the runs come from, when it is not this
    /// folder's own (the manifest's `source`).
    pub source: Option<String>,
    /// The command that writes the file, for its first line (`None`:
    /// `cargo run --release --bin figures`).
    pub written_by: Option<String>,
}

impl SpecFacts {
    /// From a spec, or the defaults (the paper's seeds, nothing else), for
    /// results of its quick or its full budgets.
    pub fn of(spec: Option<&crate::run::experiment::Spec>, quick: bool) -> Self {
        let Some(spec) = spec else {
            return SpecFacts {
                headline: PAPER_SEEDS.to_vec(),
                quick,
                ..SpecFacts::default()
            };
        };
        let mut budgets = BTreeMap::new();
        for e in &spec.env {
            let table = if quick { &e.quick } else { &e.full };
            for r in &spec.run {
                let label = r.label();
                if let Some(&b) = table.0.get(label).or_else(|| table.0.get("default")) {
                    budgets.insert((e.id.clone(), label.to_string()), b);
                }
            }
        }
        SpecFacts {
            headline: spec.seeds.clone(),
            compare: spec.compare.clone(),
            budgets,
            quick,
            ..SpecFacts::default()
        }
    }
}

/// `mean ± sd [lo, hi]` of a sample (`—` when empty; the sd is `n/a` for
/// one value).
fn cell(xs: &[f64]) -> String {
    if xs.is_empty() {
        return "—".to_string();
    }
    format!(
        "{} ± {} {}",
        num(stats::mean(xs)),
        num(stats::sample_std(xs)),
        interval(stats::mean_interval(xs))
    )
}

fn notes(g: &Group, expected: Option<u64>) -> String {
    let max = g.max_rows();
    let mut parts: Vec<String> = g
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
    // XuanCe's best counts the untrained step-0 evaluation; say where that
    // is what "best" is, and give the best of the trained evaluations.
    let best_after_0 = |r: &super::aggregate::RunSummary| {
        r.points
            .iter()
            .filter(|(s, v)| *s > 0 && v.is_finite())
            .map(|p| p.1)
            .max_by(f64::total_cmp)
    };
    let untrained: Vec<String> = g
        .runs
        .iter()
        .filter(|r| r.best_step == Some(0) && best_after_0(r).is_some_and(|b| b < r.best_return))
        .map(|r| r.seed.to_string())
        .collect();
    if !untrained.is_empty() {
        let after: Vec<f64> = g.runs.iter().filter_map(best_after_0).collect();
        parts.push(format!(
            "best is the untrained step-0 score for seed{} {}; best after step 0: {} (mean of {} seed{})",
            if untrained.len() == 1 { "" } else { "s" },
            untrained.join(", "),
            num(stats::mean(&after)),
            after.len(),
            if after.len() == 1 { "" } else { "s" }
        ));
    }
    if let Some(steps) = expected.filter(|&e| g.budget() < e) {
        parts.push(format!(
            "short: ran {} of the spec's {steps} steps (stopped early, or run before the budget changed)",
            g.budget()
        ));
    }
    parts.join("; ")
}

/// What the headline subset is called in a table.
fn subset_name(headline: &[u64]) -> String {
    let s: Vec<String> = headline.iter().map(u64::to_string).collect();
    format!("seeds {}", s.join(", "))
}

/// The whole RESULTS.md text. `source` is the folder the CSVs were read
/// from, as shown to the reader; `spec` what the experiment's spec says
/// (headline seeds, pairs, budgets: runs shorter than their budget are
/// flagged as predating it); `diagnostics` the HI section of
/// [`super::diagnostics::section`] (empty: none); `figure_links` are paths
/// (relative to the file where possible) of the PNG figures.
pub fn render(
    experiment: &str,
    source: &str,
    groups: &[Group],
    spec: &SpecFacts,
    diagnostics: &str,
    figure_links: &[String],
) -> String {
    let (headline, compare) = (spec.headline.as_slice(), spec.compare.as_slice());
    let mut s = String::new();
    let runs: usize = groups.iter().map(|g| g.runs.len()).sum();
    let sub = subset_name(headline);
    // Writing to a String cannot fail; the results are ignored below.
    let _ = writeln!(
        s,
        "Generated file: written by `{}` from `{source}` \
         ({runs} CSV files); every edit is overwritten. Notes belong in this folder's README or notebook.",
        spec.written_by.as_deref().unwrap_or("cargo run --release --bin figures")
    );
    let _ = writeln!(s, "\n# Results: {experiment}\n");
    if let Some(src) = &spec.source {
        let _ = writeln!(
            s,
            "**Source.** These runs come from the spec of [{src}](../{src}/spec.toml) and were copied \
             here from its results (the results folder's manifest names the builds).\n"
        );
    }
    if spec.quick {
        let _ = writeln!(
            s,
            "**Quick budgets.** These runs used the experiment's quick budgets (the results \
             folder's manifest says so), which check that every part of the pipeline runs. They are \
             far too short to compare algorithms: no verdict below is evidence for or against the \
             paper.\n"
        );
    }
    definitions(&mut s, &sub);
    scores(&mut s, groups, headline, &sub, &spec.budgets);
    pairs(&mut s, groups, headline, &sub, compare, spec.quick);
    across(&mut s, groups);
    s.push_str(diagnostics);
    let _ = writeln!(s, "\n## Figures\n");
    if figure_links.is_empty() {
        let _ = writeln!(s, "(none)");
    }
    for link in figure_links {
        let _ = writeln!(s, "![{link}]({link})");
    }
    s
}

fn definitions(s: &mut String, sub: &str) {
    let _ = writeln!(s, "## Definitions\n");
    let lines = [
        "**Final**: a run's last evaluation (`eval_return_mean`: mean undiscounted return of \
         the evaluation episodes with the deterministic policy). **Best**: its highest \
         evaluation during training, XuanCe's \"best model score\", which counts the untrained \
         evaluation at step 0 (the notes say where no later evaluation reaches it, with the best after step 0)."
            .to_string(),
        format!(
            "Cells read `mean ± sd [lo, hi]` over seeds: sd is the sample std (n − 1; n/a for one \
             seed), [lo, hi] a 95% percentile-bootstrap interval of the mean: the exact bootstrap \
             distribution for up to {} seeds (every distinct resample with its probability), {} \
             resamples of the seeds (fixed stream) above. Columns \"{sub}\" use the paper's seeds \
             only (the headline subset); \"all\" every seed present, n of them.",
            stats::EXACT_MAX_N,
            stats::RESAMPLES
        ),
        "**Episode ±**: the mean over those seeds of the std over the episodes of each run's \
         best evaluation. The paper's ± is most likely this kind of number (XuanCe prints the \
         best model score ± the std over its test episodes), not a spread over seeds; see \
         docs/evaluation.md."
            .to_string(),
        "**AUC to W**: the average return over env steps 0..W (trapezoid rule, cut at W with \
         linear interpolation). In the scores table W is the shortest budget among the runs of \
         that env, so runs of different budgets are compared over the same window; in a \
         comparison of two labels it is the shorter of their two budgets."
            .to_string(),
        "**Verdicts**: \"better\" / \"worse\" only when the 95% bootstrap interval of the \
         difference of means (each side's seeds resampled on their own) excludes 0, else \"no \
         clear difference\" (also when a side has no runs); with a single run on a side, \
         \"one seed: no verdict\" (its interval is one point). A \"better\" or \"worse\" from fewer \
         than five seeds a side says \"the interval under-covers\": a percentile bootstrap over so \
         few seeds is too narrow, so such a verdict is a hint, not evidence."
            .to_string(),
        "**Paper**: the paper's Table 1/2 cell for the same environment and algorithm, as \
         printed. Environments named `*-rapier` run on rapier physics: comparable only within \
         this suite."
            .to_string(),
        "**Wall s**: `wall_s` of a run's last row, mean over seeds (depends on the machine); \
         **incomplete** runs have fewer rows than the longest seed of their group."
            .to_string(),
    ];
    for l in lines {
        let _ = writeln!(s, "- {l}");
    }
}

fn scores(
    s: &mut String,
    groups: &[Group],
    headline: &[u64],
    sub: &str,
    budgets: &BTreeMap<(String, String), u64>,
) {
    let _ = writeln!(s, "\n## Scores\n");
    let _ = writeln!(
        s,
        "| env | algo | n | final, {sub} | final, all | best, {sub} (episode ±) | best, all | paper | AUC to W, all (W) | wall s | notes |"
    );
    let _ = writeln!(
        s,
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"
    );
    for g in groups {
        let h = Some(headline);
        let paper = lookup(&g.env, &g.algo).map_or("—".to_string(), paper_cell_text);
        let best_h = g.values(Metric::Best, h);
        let best_h_text = if best_h.is_empty() {
            "—".to_string()
        } else {
            format!("{} (± {})", cell(&best_h), num(g.best_episode_std(h)))
        };
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} ({}) | {} | {} |",
            g.env,
            g.algo,
            g.runs.len(),
            cell(&g.values(Metric::Final, h)),
            cell(&g.values(Metric::Final, None)),
            best_h_text,
            cell(&g.values(Metric::Best, None)),
            paper,
            cell(&g.values(Metric::Auc, None)),
            g.auc_window,
            num(g.wall_s.mean),
            notes(g, budgets.get(&(g.env.clone(), g.algo.clone())).copied())
        );
    }
}

/// One table line per metric of a pair; `gap`: with the paper's-gap column.
fn pair_rows(s: &mut String, p: &Pair, gap: bool) {
    for r in &p.rows {
        let paper_text = match (&p.paper, r.metric) {
            (Some(pp), Metric::Final) => pp.text(),
            _ => String::new(),
        };
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} ({} vs {}) | {} | {paper_text} |{}",
            p.env,
            p.first.algo,
            p.second.algo,
            r.label(),
            r.headline.text,
            r.headline.verdict,
            r.common.text,
            r.common.n[0],
            r.common.n[1],
            r.common.verdict,
            if gap {
                format!(" {} |", r.gap)
            } else {
                String::new()
            },
        );
    }
}

fn pairs(
    s: &mut String,
    groups: &[Group],
    headline: &[u64],
    sub: &str,
    compare: &[[String; 2]],
    quick: bool,
) {
    let header = |s: &mut String, first: &str, gap: bool| {
        let _ = writeln!(
            s,
            "| env | {first} | second | score | difference, {sub} [95%] | verdict, {sub} | difference, all common seeds [95%] (n) | verdict, all common seeds | paper |{}",
            if gap { " paper's gap inside our interval (all common seeds)? |" } else { "" }
        );
        let _ = writeln!(
            s,
            "| --- | --- | --- | --- | --- | --- | --- | --- | --- |{}",
            if gap { " --- |" } else { "" }
        );
    };
    let _ = writeln!(s, "\n## HI vs baseline\n");
    let _ = writeln!(
        s,
        "Differences are HI minus baseline. \"paper\" gives the paper's two cells and whether it \
         printed the higher mean for HI (it bolds HI in every row); its per-seed numbers are not \
         published, so it gets no interval. The last column gives the paper's printed gap (HI cell \
         minus baseline cell) and whether it lies inside our 95% interval of the difference, for the \
         final and the best score (the paper's cells are most likely best scores).\n"
    );
    header(s, "HI", true);
    let hi = super::pairs::hi_pairs(groups, headline, quick);
    for p in &hi {
        pair_rows(s, p, true);
    }
    if hi.is_empty() {
        let _ = writeln!(
            s,
            "| (no HI agent with its baseline in this experiment) | | | | | | | | | |"
        );
    }
    if compare.is_empty() {
        return;
    }
    let _ = writeln!(s, "\n## Comparisons named in the spec\n");
    let _ = writeln!(s, "Differences are first minus second.\n");
    header(s, "first", false);
    for p in &super::pairs::named_pairs(groups, headline, compare, quick) {
        pair_rows(s, p, false);
    }
}

/// IQM and probability of improvement across the paper's environments
/// (those with a known return range, `-rapier` left out).
fn across(s: &mut String, groups: &[Group]) {
    let mut envs: Vec<&str> = groups
        .iter()
        .map(|g| g.env.as_str())
        .filter(|e| !e.ends_with("-rapier") && return_range(e).is_some())
        .collect();
    envs.dedup();
    if envs.len() < 2 {
        return;
    }
    let mut algos: Vec<&Group> = Vec::new();
    for g in groups {
        if !algos.iter().any(|a| a.algo == g.algo) {
            algos.push(g);
        }
    }
    let tasks = |algo: &str, m: Metric| -> Vec<Vec<f64>> {
        envs.iter()
            .map(|env| {
                let range = return_range(env).expect("filtered above");
                groups
                    .iter()
                    .find(|g| g.env == *env && g.algo == algo)
                    .map(|g| {
                        g.values(m, None)
                            .into_iter()
                            .map(|x| range.normalised(x))
                            .collect()
                    })
                    .unwrap_or_default()
            })
            .collect()
    };
    let _ = writeln!(s, "\n## Across environments\n");
    let notes: Vec<String> = envs
        .iter()
        .map(|e| format!("{e} {}", return_range(e).map_or("", |r| r.note)))
        .collect();
    let _ = writeln!(
        s,
        "Scores normalised to (x − lo) / (hi − lo) per task: {}. IQM: the mean of the middle \
         50% of all runs of all tasks (an algorithm missing on a task is over fewer tasks); \
         P(first > second): per task the chance that a random run of the first scores above a \
         random run of the second (ties 1/2), averaged over the tasks both ran. Intervals: 95% \
         stratified bootstrap (runs resampled within each task), as in Agarwal et al. 2021. All \
         seeds.\n",
        notes.join("; ")
    );
    let _ = writeln!(s, "| algo | tasks | IQM final [95%] | IQM best [95%] |");
    let _ = writeln!(s, "| --- | --- | --- | --- |");
    for g in &algos {
        let (tf, tb) = (tasks(&g.algo, Metric::Final), tasks(&g.algo, Metric::Best));
        let ran = tf.iter().filter(|t| !t.is_empty()).count();
        let (mf, cf) = stats::iqm_with_interval(&tf);
        let (mb, cb) = stats::iqm_with_interval(&tb);
        let _ = writeln!(
            s,
            "| {} | {ran} | {} {} | {} {} |",
            g.algo,
            num(mf),
            interval(cf),
            num(mb),
            interval(cb)
        );
    }
    let _ = writeln!(
        s,
        "\n| first | second | tasks | P(first > second), final [95%] | P, best [95%] |"
    );
    let _ = writeln!(s, "| --- | --- | --- | --- | --- |");
    for hi in algos
        .iter()
        .filter(|g| crate::agent::algorithm(&g.algo).is_ok_and(|a| a.is_hi()))
    {
        for other in algos.iter().filter(|g| g.algo != hi.algo) {
            let both = envs
                .iter()
                .filter(|e| {
                    groups.iter().any(|g| g.env == **e && g.algo == hi.algo)
                        && groups.iter().any(|g| g.env == **e && g.algo == other.algo)
                })
                .count();
            if both < 2 {
                continue;
            }
            let (pf, cf) = stats::improvement_with_interval(
                &tasks(&hi.algo, Metric::Final),
                &tasks(&other.algo, Metric::Final),
            );
            let (pb, cb) = stats::improvement_with_interval(
                &tasks(&hi.algo, Metric::Best),
                &tasks(&other.algo, Metric::Best),
            );
            let _ = writeln!(
                s,
                "| {} | {} | {both} | {} {} | {} {} |",
                hi.algo,
                other.algo,
                num(pf),
                interval(cf),
                num(pb),
                interval(cb)
            );
        }
    }
}
