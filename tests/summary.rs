//! The finding `hirl reproduce` ends with ([`hirl::report::summary`]): per
//! env each HI-vs-baseline pair's final, best and AUC differences with
//! intervals and verdicts, the paper's gap, the quick banner; and, run on a
//! tiny spec, the same numbers as the RESULTS.md it writes beside the
//! results (or the `figures` command when that is the spec's folder).

use hirl::report::aggregate::group_runs;
use hirl::report::load::{Point, Run};
use hirl::report::markdown::SpecFacts;
use hirl::report::summary::{render, QUICK_BANNER};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// A run whose evaluations at steps 0, 50 and 100 return `first`, then
/// `last` twice.
fn run(env: &str, algo: &str, seed: u64, first: f64, last: f64) -> Run {
    Run {
        experiment: "e".into(),
        env: env.into(),
        algo: algo.into(),
        seed,
        path: PathBuf::from(format!("{env}__{algo}__{seed}.csv")),
        points: [(0, first), (50, last), (100, last)]
            .iter()
            .map(|&(step, eval_return_mean)| Point {
                step,
                wall_s: 1.0,
                eval_return_mean,
            })
            .collect(),
    }
}

/// Five seeds of hi-dqn and dqn on CartPole-v1 (HI clearly higher) and on
/// Acrobot-v1 (HI clearly lower), and a dqn without its HI variant.
fn runs() -> Vec<Run> {
    let mut runs = Vec::new();
    for seed in 1..=5 {
        let x = seed as f64;
        runs.push(run("CartPole-v1", "hi-dqn", seed, 10.0, 200.0 + x));
        runs.push(run("CartPole-v1", "dqn", seed, 10.0, 100.0 + 2.0 * x));
        runs.push(run("Acrobot-v1", "hi-dqn", seed, -500.0, -400.0 - x));
        runs.push(run("Acrobot-v1", "dqn", seed, -500.0, -100.0 + x));
        runs.push(run("MountainCar-v0", "dqn", seed, -200.0, -150.0));
    }
    runs
}

fn lines(s: &str) -> Vec<&str> {
    s.lines().collect()
}

#[test]
fn each_pair_has_its_differences_intervals_verdicts_and_the_papers_gap() {
    let groups = group_runs(&runs());
    let text = render("e", &groups, &SpecFacts::of(None, false));
    let l = lines(&text);
    assert!(!text.contains(QUICK_BANNER), "{text}");
    // Envs in the groups' order, each pair under its env.
    let at = |needle: &str| {
        l.iter()
            .position(|x| *x == needle)
            .unwrap_or_else(|| panic!("no line `{needle}` in:\n{text}"))
    };
    let (acrobot, cartpole) = (at("Acrobot-v1"), at("CartPole-v1"));
    assert_eq!(l[acrobot + 1], "  hi-dqn vs dqn (5 vs 5 seeds)");
    assert_eq!(l[cartpole + 1], "  hi-dqn vs dqn (5 vs 5 seeds)");
    assert!(!text.contains("MountainCar-v0"), "no pair there:\n{text}");
    // CartPole: final and best 203 - 106 = 97, every resample above 0.
    let final_ = l[cartpole + 2];
    assert!(final_.starts_with("    final  "), "{final_}");
    assert!(final_.contains(" 97.00 ["), "{final_}");
    assert!(
        final_.ends_with("HI better"),
        "five seeds a side: no caveat: {final_}"
    );
    assert!(l[cartpole + 3].starts_with("    best  "), "{text}");
    assert!(l[cartpole + 3].ends_with("HI better"), "{text}");
    let auc = l[cartpole + 4];
    assert!(auc.starts_with("    AUC to 100  "), "{auc}");
    assert!(auc.ends_with("HI better"), "{auc}");
    // The paper's CartPole cells: HI-DQN 499.78, DQN 478.44.
    assert_eq!(
        l[cartpole + 5],
        "    paper (Table 1: 499.78 ± 0.22 vs 478.44 ± 21.56): a gap of 21.34, \
         below our final interval, below our best interval"
    );
    // Acrobot: HI lower, final and best -403 against -97.
    for line in &l[acrobot + 2..acrobot + 4] {
        assert!(line.contains(" -306.00 ["), "{text}");
        assert!(line.ends_with("HI worse"), "{text}");
    }
}

#[test]
fn quick_results_open_with_the_banner_and_mark_every_verdict() {
    let groups = group_runs(&runs());
    let text = render("e", &groups, &SpecFacts::of(None, true));
    let l = lines(&text);
    assert!(l[1].starts_with("e: 25 runs, quick budgets."), "{text}");
    assert_eq!(l[2], QUICK_BANNER);
    let verdicts: Vec<&&str> = l
        .iter()
        .filter(|x| {
            x.starts_with("    final") || x.starts_with("    best") || x.starts_with("    AUC")
        })
        .collect();
    assert_eq!(verdicts.len(), 6, "{text}");
    for v in verdicts {
        assert!(v.ends_with(" (quick budgets: not evidence)"), "{v}");
    }
}

// ------------------------------------------------ `hirl reproduce` end to end

const TINY: &str = r#"
description = "tiny"
seeds = [1, 2]
eval_episodes = 2
[[env]]
id = "CartPole-v1"
full = { default = 600 }
quick = { default = 600 }
eval_every = { full = 300, quick = 300 }
[[run]]
algo = "dqn"
set = { learning_starts = 100 }
[[run]]
algo = "hi-dqn"
set = { learning_starts = 100, concept_warmup = 100, n_concepts = 3 }
"#;

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("hirl-summary-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn reproduce(specs: &Path, out: &Path, extra: &[&str]) -> Output {
    let mut args = vec!["reproduce", "tiny", "--quiet", "--jobs", "2"];
    args.extend_from_slice(extra);
    let out = Command::new(env!("CARGO_BIN_EXE_hirl"))
        .args(&args)
        .arg("--experiments")
        .arg(specs)
        .arg("--out")
        .arg(out)
        .env("RAYON_NUM_THREADS", "1")
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

#[test]
fn reproduce_ends_with_the_summary_and_writes_the_report_beside_its_results() {
    let dir = temp("quick");
    std::fs::create_dir_all(dir.join("specs/tiny")).unwrap();
    std::fs::write(dir.join("specs/tiny/spec.toml"), TINY).unwrap();
    let (specs, results) = (dir.join("specs"), dir.join("results"));
    // --plan: the runs only.
    let plan = reproduce(&specs, &results, &["--quick", "--plan"]);
    let plan = String::from_utf8_lossy(&plan.stdout);
    assert!(!plan.contains("hi-dqn vs dqn"), "{plan}");
    let out = reproduce(&specs, &results, &["--quick"]);
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    let l = lines(&stdout);
    let at = l
        .iter()
        .position(|x| x.starts_with("tiny: 4 runs, quick budgets."))
        .unwrap_or_else(|| panic!("no summary in:\n{stdout}"));
    assert_eq!(l[at + 1], QUICK_BANNER);
    assert_eq!(l[at + 2], "CartPole-v1");
    assert_eq!(l[at + 3], "  hi-dqn vs dqn (2 vs 2 seeds)");
    let md_path = dir.join("experiments/tiny/RESULTS.md");
    let md = std::fs::read_to_string(&md_path).unwrap();
    // Each metric line holds RESULTS.md's "all common seeds" difference
    // and verdict for that metric.
    for (i, metric) in ["final", "best", "AUC to 600"].iter().enumerate() {
        let line = l[at + 4 + i];
        let row = md
            .lines()
            .find(|r| r.starts_with(&format!("| CartPole-v1 | hi-dqn | dqn | {metric} |")))
            .unwrap_or_else(|| panic!("no {metric} row in:\n{md}"));
        let cells: Vec<&str> = row.split(" | ").collect();
        let (diff, verdict) = (cells[6].trim_end_matches(" (2 vs 2)"), cells[7]);
        assert!(verdict.ends_with("(quick budgets: not evidence)"), "{row}");
        let rest = line
            .trim_start()
            .strip_prefix(metric)
            .and_then(|r| r.strip_suffix(verdict))
            .unwrap_or_else(|| panic!("summary `{line}` against RESULTS.md `{row}`"));
        assert_eq!(
            rest.trim(),
            diff,
            "summary `{line}` against RESULTS.md `{row}`"
        );
    }
    assert!(l[at + 7]
        .starts_with("    paper (Table 1: 499.78 ± 0.22 vs 478.44 ± 21.56): a gap of 21.34"));
    let figures = dir.join("figures/tiny");
    assert_eq!(
        l[at + 8],
        format!(
            "figures: {} (4 files); RESULTS.md: {}",
            figures.display(),
            md_path.display()
        )
    );
    assert!(figures.join("CartPole-v1__learning_curve.png").is_file());
    // RESULTS.md of quick runs: the banner, and no run flagged short of
    // its budget (the quick budget is the one the manifest names).
    assert!(md.contains("**Quick budgets.**"), "{md}");
    assert!(
        md.starts_with("Generated file: written by `hirl reproduce tiny --quick`"),
        "{md}"
    );
    assert!(!md.contains("short: ran"), "{md}");
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn beside_the_spec_reproduce_names_the_figures_command_instead() {
    let dir = temp("full");
    std::fs::create_dir_all(dir.join("experiments/tiny")).unwrap();
    std::fs::write(dir.join("experiments/tiny/spec.toml"), TINY).unwrap();
    let results = dir.join("results");
    let out = reproduce(&dir.join("experiments"), &results, &["--seeds", "1"]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("tiny: 2 runs, full budgets."), "{stdout}");
    assert!(!stdout.contains(QUICK_BANNER), "{stdout}");
    assert!(
        stdout.contains("    final  ") && stdout.contains("one seed: no verdict"),
        "{stdout}"
    );
    let command = format!(
        "figures and RESULTS.md: cargo run --release --bin figures -- --results {} --figures {} --experiments {}",
        results.display(),
        dir.join("figures").display(),
        dir.join("experiments").display()
    );
    assert!(stdout.lines().any(|x| x == command), "{stdout}");
    assert!(!dir.join("experiments/tiny/RESULTS.md").exists());
    assert!(!dir.join("figures").exists());
    std::fs::remove_dir_all(dir).unwrap();
}
