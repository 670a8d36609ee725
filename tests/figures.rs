//! Tests of the `figures` binary and the `report` module behind it:
//! aggregation over seeds, the normalised AUC, the interval verdict, the
//! paper's values, and end-to-end runs of the binary on temporary folders of
//! synthetic CSVs.

use hirl::report::aggregate::{group_runs, mean_std, normalised_auc, window_auc};
use hirl::report::load::{parse_run, Point, Run};
use hirl::report::paper_values::{lookup, PAPER_CELLS};
use hirl::report::stats::{difference_interval, verdict, Verdict};
use std::path::{Path, PathBuf};
use std::process::Command;

const HEADER: &str =
    "experiment,env,algo,seed,step,wall_s,eval_return_mean,eval_return_std,episodes,loss,epsilon";

fn run(env: &str, algo: &str, seed: u64, points: &[(u64, f64, f64)]) -> Run {
    Run {
        experiment: "e".into(),
        env: env.into(),
        algo: algo.into(),
        seed,
        path: PathBuf::from(format!("{env}__{algo}__{seed}.csv")),
        points: points
            .iter()
            .map(|&(step, wall_s, eval_return_mean)| Point {
                step,
                wall_s,
                eval_return_mean,
            })
            .collect(),
    }
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() < 1e-9
}

#[test]
fn aggregation_over_seeds_aligns_by_step() {
    let runs = vec![
        run(
            "CartPole-v1",
            "dqn",
            1,
            &[(10, 1.0, 0.0), (20, 2.0, 10.0), (30, 3.0, 20.0)],
        ),
        run(
            "CartPole-v1",
            "dqn",
            2,
            &[(10, 1.0, 2.0), (20, 2.0, 14.0), (30, 5.0, 26.0)],
        ),
        // Incomplete: stopped after step 20.
        run("CartPole-v1", "dqn", 3, &[(10, 1.0, 4.0), (20, 2.0, 18.0)]),
        run("CartPole-v1", "hi-dqn", 1, &[(10, 1.0, 7.0)]),
    ];
    let groups = group_runs(&runs);
    assert_eq!(groups.len(), 2);
    // HI variant sorts before its baseline.
    assert_eq!(groups[0].algo, "hi-dqn");
    let g = &groups[1];
    assert_eq!(g.algo, "dqn");
    assert_eq!(g.curve.len(), 3);
    // Step 10: values 0, 2, 4 -> mean 2, sample std sqrt(8/2) = 2.
    assert_eq!(g.curve[0].n, 3);
    assert!(close(g.curve[0].mean, 2.0));
    assert!(close(g.curve[0].std, 2.0));
    // Step 30: only seeds 1 and 2 -> mean 23, sample std sqrt(18).
    assert_eq!((g.curve[2].step, g.curve[2].n), (30, 2));
    assert!(close(g.curve[2].mean, 23.0) && close(g.curve[2].std, 18f64.sqrt()));
    // Final returns 20, 26, 18: mean 64/3.
    assert_eq!(g.final_return.n, 3);
    assert!(close(g.final_return.mean, 64.0 / 3.0));
    // Wall: last rows 3, 5, 2.
    assert!(close(g.wall_s.mean, 10.0 / 3.0));
    let inc = g.incomplete();
    assert_eq!(inc.len(), 1);
    assert_eq!((inc[0].seed, inc[0].rows, g.max_rows()), (3, 2, 3));
    // One seed: no sample std.
    assert!(groups[0].final_return.std.is_nan());
    // Best: the highest evaluation (seed 1: 20 at step 30).
    assert_eq!(g.runs[0].best_return, 20.0);
    assert_eq!(g.runs[0].best_step, Some(30));
    // AUC window: the shortest group budget of the env (hi-dqn: step 10).
    assert_eq!(g.auc_window, 10);
}

#[test]
fn nan_evaluations_are_skipped() {
    let runs = vec![
        run(
            "Pendulum-v1",
            "sac",
            1,
            &[(10, 1.0, f64::NAN), (20, 2.0, -300.0), (30, 3.0, f64::NAN)],
        ),
        run(
            "Pendulum-v1",
            "sac",
            2,
            &[(10, 1.0, -900.0), (20, 2.0, -100.0), (30, 3.0, -200.0)],
        ),
    ];
    let g = &group_runs(&runs)[0];
    assert_eq!(g.curve[0].n, 1);
    assert!(close(g.curve[0].mean, -900.0));
    // Seed 1's final return is its last finite value, -300.
    assert!(close(g.final_return.mean, -250.0));
    let ms = mean_std(&[f64::NAN]);
    assert!(ms.mean.is_nan() && ms.n == 0);
}

#[test]
fn auc_of_known_curves() {
    // Ramp 0 -> 10 over [0, 10], then flat at 10 until 20: area 50 + 100.
    let auc = normalised_auc(&[(0.0, 0.0), (10.0, 10.0), (20.0, 10.0)]);
    assert!(close(auc, 150.0 / 20.0));
    // Constant curve: its value, whatever the grid.
    assert!(close(
        normalised_auc(&[(5.0, -3.0), (6.0, -3.0), (100.0, -3.0)]),
        -3.0
    ));
    // Uneven grid: trapezoids weighted by width.
    let auc = normalised_auc(&[(0.0, 0.0), (1.0, 2.0), (4.0, 2.0)]);
    assert!(close(auc, (1.0 + 6.0) / 4.0));
    // One point gives its value, none gives NaN.
    assert!(close(normalised_auc(&[(3.0, 7.0)]), 7.0));
    assert!(normalised_auc(&[]).is_nan());
    // Over a common window: a 200-step run cut at 100 (ramp 0 -> 10 by
    // step 200, so 5 at 100: average 2.5); a run shorter than the window
    // has none.
    let long = [(0.0, 0.0), (200.0, 10.0)];
    assert!(close(window_auc(&long, 100.0), 2.5));
    assert!(window_auc(&long, 300.0).is_nan());
}

#[test]
fn interval_verdict_on_constructed_numbers() {
    // Every resampled difference is 5 - 1 = 4: the interval is [4, 4].
    let d = difference_interval(&[5.0, 5.0, 5.0], &[1.0, 1.0, 1.0]);
    assert_eq!(verdict(d), Verdict::Better);
    assert_eq!(verdict(difference_interval(&[1.0], &[5.0])), Verdict::Worse);
    // Overlapping samples: the interval contains 0.
    let d = difference_interval(&[1.0, 9.0, 5.0], &[4.0, 6.0, 5.0]);
    assert_eq!(verdict(d), Verdict::NoClearDifference);
    // A side without runs.
    let d = difference_interval(&[], &[5.0]);
    assert_eq!(verdict(d), Verdict::NoClearDifference);
}

#[test]
fn paper_values_are_mapped_to_our_ids() {
    let c = lookup("CartPole-v1", "hi-dqn").expect("Table 1 CartPole HI-DQN");
    assert_eq!((c.mean, c.std, c.table), (499.78, 0.22, "Table 1"));
    let c = lookup("LunarLander-v3", "dueling-dqn").expect("Table 1 LunarLander Duel_DQN");
    assert_eq!((c.mean, c.std), (-58.97, 4.08));
    let c = lookup("HalfCheetah-v5", "hi-td3").expect("Table 2 HalfCheetah HI-TD3");
    assert_eq!((c.mean, c.std, c.table), (13706.98, 399.64, "Table 2"));
    let c = lookup("BipedalWalker-v3", "a2c").expect("Table 1 BipedalWalker A2C");
    assert_eq!((c.mean, c.std), (-115.66, 1.95));
    assert!(lookup("Pendulum-v1", "sac").is_none());
    assert!(PAPER_CELLS
        .iter()
        .all(|c| !c.env.is_empty() && !c.algo.is_empty()));
}

#[test]
fn malformed_csv_names_file_and_line() {
    let text = format!(
        "{HEADER}\ne,CartPole-v1,dqn,1,10,0.5,9.5,0.5,3,,\ne,CartPole-v1,dqn,1,5,0.5,9.5,0.5,3,,\n"
    );
    let err = parse_run("e", Path::new("x/CartPole-v1__dqn__1.csv"), &text).unwrap_err();
    let msg = err.to_string();
    assert!(msg.contains("CartPole-v1__dqn__1.csv:3:"), "{msg}");
    assert!(err.is_bad_input());
    let text = format!("{HEADER}\ne,CartPole-v1,ppo,1,10,0.5,9.5,0.5,3,,\n");
    let err = parse_run("e", Path::new("CartPole-v1__dqn__1.csv"), &text).unwrap_err();
    assert!(err.to_string().contains(":2:"), "{err}");
    let err = parse_run("e", Path::new("CartPole-v1__dqn__1.csv"), "step,wall_s\n").unwrap_err();
    assert!(err.to_string().contains(":1:"), "{err}");
}

// ---------- end to end ----------

struct TempDir(PathBuf);

impl TempDir {
    fn new(name: &str) -> Self {
        let dir = std::env::temp_dir().join(format!("hirl-figures-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        TempDir(dir)
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// Writes a CSV whose return grows linearly to `final_return` over `rows`
/// evaluations every 1000 steps, with wall_s = 2 * row index.
fn write_csv(dir: &Path, env: &str, algo: &str, seed: u64, rows: usize, final_return: f64) {
    let mut text = format!("{HEADER}\n");
    for k in 1..=rows {
        let ret = final_return * k as f64 / rows as f64;
        text.push_str(&format!(
            "exp,{env},{algo},{seed},{},{:.3},{ret},1.5,{k},0.25,\n",
            k * 1000,
            2.0 * k as f64
        ));
    }
    std::fs::write(dir.join(format!("{env}__{algo}__{seed}.csv")), text).unwrap();
}

fn figures(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_figures"))
        .args(args)
        .output()
        .expect("run figures")
}

fn dir_args(t: &TempDir) -> Vec<String> {
    ["results", "figures", "experiments"]
        .iter()
        .flat_map(|d| [format!("--{d}"), t.0.join(d).display().to_string()])
        .collect()
}

/// `figures` on the folders of `t`.
fn figures_in(t: &TempDir) -> std::process::Output {
    let args = dir_args(t);
    figures(&args.iter().map(String::as_str).collect::<Vec<_>>())
}

/// [`figures_in`], which must succeed.
fn figures_ok(t: &TempDir) {
    let out = figures_in(t);
    assert!(
        out.status.success(),
        "stderr: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn end_to_end_writes_figures_and_results_md() {
    let t = TempDir::new("e2e");
    let res = t.0.join("results").join("exp");
    std::fs::create_dir_all(&res).unwrap();
    // hi-dqn finals 100, 200, 300 -> 200.00 ± 81.65; dqn finals 100 x 3.
    for (seed, fin) in [(123, 100.0), (321, 200.0), (666, 300.0)] {
        write_csv(&res, "CartPole-v1", "hi-dqn", seed, 5, fin);
        write_csv(&res, "CartPole-v1", "dqn", seed, 5, 100.0);
    }
    // One incomplete ppo seed.
    write_csv(&res, "CartPole-v1", "ppo", 123, 5, 50.0);
    write_csv(&res, "CartPole-v1", "ppo", 321, 3, 30.0);
    // An environment with a single algorithm and seed.
    write_csv(&res, "Pendulum-v1", "sac", 123, 4, -400.0);
    // A run still writing is not read.
    std::fs::write(res.join("CartPole-v1__dqn__7.csv.partial"), "garbage").unwrap();
    // A hand-written notebook next to RESULTS.md must survive.
    let exp_dir = t.0.join("experiments").join("exp");
    std::fs::create_dir_all(&exp_dir).unwrap();
    std::fs::write(exp_dir.join("notebook.md"), "my notes\n").unwrap();

    figures_ok(&t);

    let fig = t.0.join("figures").join("exp");
    for env in ["CartPole-v1", "Pendulum-v1"] {
        for kind in ["learning_curve", "final_return"] {
            let png = std::fs::read(fig.join(format!("{env}__{kind}.png"))).unwrap();
            assert!(
                png.len() > 1000 && png.starts_with(b"\x89PNG"),
                "{env} {kind}"
            );
            let svg = std::fs::read_to_string(fig.join(format!("{env}__{kind}.svg"))).unwrap();
            assert!(svg.starts_with("<svg"), "{env} {kind}");
            // The title and axis labels are in the SVG as text.
            assert!(svg.contains(env) && svg.contains("(exp)"), "{env} {kind}");
        }
    }
    let svg = std::fs::read_to_string(fig.join("CartPole-v1__learning_curve.svg")).unwrap();
    assert!(svg.contains("env steps") && svg.contains("hi-dqn (n=3)"));

    assert_eq!(
        std::fs::read_to_string(exp_dir.join("notebook.md")).unwrap(),
        "my notes\n"
    );
    let md = std::fs::read_to_string(exp_dir.join("RESULTS.md")).unwrap();
    assert!(
        md.lines().next().unwrap().starts_with("Generated file"),
        "{md}"
    );
    let row = |env: &str, algo: &str| {
        md.lines()
            .find(|l| l.starts_with(&format!("| {env} | {algo} |")))
            .unwrap_or_else(|| panic!("no row {env} {algo} in\n{md}"))
            .to_string()
    };
    let hi = row("CartPole-v1", "hi-dqn");
    // Finals 100, 200, 300: mean 200, sample std 100; n 3.
    assert!(
        hi.starts_with("| CartPole-v1 | hi-dqn | 3 | 200.00 ± 100.00 ["),
        "{hi}"
    );
    assert!(hi.contains("499.78 ± 0.22 (Table 1)"), "{hi}");
    // Best = final for a rising ramp; its episode std is 1.5.
    assert!(hi.contains("(± 1.50)"), "{hi}");
    // AUC to 5000 of a ramp from f/5 at step 1000 to f at 5000: 0.6 f;
    // 0.6 * 200 = 120, sample std 0.6 * 100 = 60. Wall: 10 s.
    assert!(hi.contains("| 120.00 ± 60.00 ["), "{hi}");
    assert!(hi.contains("(5000) | 10.00 |"), "{hi}");
    let dqn = row("CartPole-v1", "dqn");
    assert!(
        dqn.starts_with("| CartPole-v1 | dqn | 3 | 100.00 ± 0.00 [100.00, 100.00] |")
            && dqn.contains("478.44 ± 21.56"),
        "{dqn}"
    );
    let ppo = row("CartPole-v1", "ppo");
    // Finals 50 and 30 -> 40 ± 14.14; seed 321 incomplete.
    assert!(ppo.contains("| 40.00 ± 14.14 ["), "{ppo}");
    assert!(
        ppo.contains("incomplete: seed 321 has 3/5 rows (last step 3000)"),
        "{ppo}"
    );
    let sac = row("Pendulum-v1", "sac");
    assert!(
        sac.starts_with("| Pendulum-v1 | sac | 1 | -400.00 ± n/a [-400.00, -400.00] |"),
        "{sac}"
    );

    let pair = md
        .lines()
        .find(|l| l.starts_with("| CartPole-v1 | hi-dqn | dqn | final |"))
        .unwrap_or_else(|| panic!("no pair row in\n{md}"));
    // 200 - 100 = 100, but a resample of hi-dqn's three seeds is all 100
    // with probability 1/27 > 2.5%: the interval reaches 0.
    assert!(pair.contains("| 100.00 [0.00, "), "{pair}");
    assert!(pair.contains("| no clear difference |"), "{pair}");
    assert!(pair.contains("HI higher: yes"), "{pair}");
    assert!(md.contains("## Figures") && md.contains("CartPole-v1__learning_curve.png"));
    assert!(md.contains("excludes 0"));
}

#[test]
fn reads_csvs_written_by_the_crates_logger() {
    use hirl::run::csv_log::{CsvLog, Row, RunId};
    let t = TempDir::new("logger");
    let exp = t.0.join("results").join("exp");
    for seed in [123u64, 321] {
        let path = exp.join(format!("Acrobot-v1__hi-dqn__{seed}.csv"));
        let id = RunId {
            experiment: "exp".into(),
            env: "Acrobot-v1".into(),
            algo: "hi-dqn".into(),
            seed,
        };
        let mut log = CsvLog::create(&path, id, vec!["loss".into(), "beta".into()]).unwrap();
        for k in 1..=3u64 {
            log.write(&Row {
                step: 500 * k,
                wall_s: k as f64,
                eval_return_mean: -500.0 + 100.0 * k as f64 + seed as f64 / 1000.0,
                eval_return_std: f64::NAN,
                episodes: k,
                metrics: vec![f64::NAN, 0.5],
            })
            .unwrap();
        }
        log.finish().unwrap();
    }
    let runs = hirl::report::load::load_experiment(&exp).unwrap();
    assert_eq!(runs.len(), 2);
    assert_eq!(runs[0].points.len(), 3);
    let g = &group_runs(&runs)[0];
    assert!(close(g.final_return.mean, -200.0 + 0.222));
    assert!(close(g.best_return.mean, -200.0 + 0.222));
}

#[test]
fn no_results_folder_prints_no_results_yet() {
    let t = TempDir::new("empty");
    let out = figures_in(&t);
    assert!(out.status.success());
    assert!(String::from_utf8_lossy(&out.stdout).contains("no results yet"));
    assert!(!t.0.join("figures").exists());
}

#[test]
fn malformed_csv_exits_with_status_2() {
    let t = TempDir::new("bad");
    let res = t.0.join("results").join("exp");
    std::fs::create_dir_all(&res).unwrap();
    write_csv(&res, "CartPole-v1", "dqn", 1, 3, 10.0);
    std::fs::write(
        res.join("CartPole-v1__dqn__2.csv"),
        format!("{HEADER}\nexp,CartPole-v1,dqn,2,1000,1.0,oops,1,1,,\n"),
    )
    .unwrap();
    let out = figures_in(&t);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("CartPole-v1__dqn__2.csv:2:") && err.contains("oops"),
        "{err}"
    );
}

#[test]
fn help_explains_inputs_outputs_and_options() {
    let out = figures(&["--help"]);
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    for needle in [
        "--results",
        "--figures",
        "--experiments",
        "RESULTS.md",
        "learning_curve",
        "no clear difference",
        "EXIT STATUS",
    ] {
        assert!(text.contains(needle), "--help lacks {needle}:\n{text}");
    }
}

/// Lines of one figure never share a colour, also for spec labels that are
/// not algorithm names (ablation variants), and known algorithms keep theirs.
#[test]
fn every_line_of_a_figure_has_its_own_colour() {
    use hirl::report::style::{algo_color, color_distance, figure_colors, MIN_DISTANCE};
    let algos = [
        "hi-dqn",
        "dqn",
        "pretrain",
        "dqn-from-pretrain",
        "hi-dqn-from-pretrain",
        "hi-dqn-from-pretrain-expert",
        "hi-dqn-expert",
        "dueling-dqn",
    ];
    // And the fourteen series of the K ablation.
    let k: Vec<String> = ["dqn", "ppo"]
        .into_iter()
        .map(String::from)
        .chain(
            ["dqn", "ppo"]
                .iter()
                .flat_map(|a| [1, 2, 5, 10, 20, 40].map(|k| format!("hi-{a}-k{k}"))),
        )
        .collect();
    let k: Vec<&str> = k.iter().map(String::as_str).collect();
    for algos in [&algos[..], &k[..]] {
        let colors = figure_colors(algos);
        for i in 0..colors.len() {
            for j in i + 1..colors.len() {
                assert!(
                    color_distance(colors[i], colors[j]) >= MIN_DISTANCE,
                    "{} and {}: {:?} vs {:?}",
                    algos[i],
                    algos[j],
                    colors[i],
                    colors[j]
                );
            }
        }
        assert_eq!(colors[1], algo_color(algos[1]));
    }
}

#[test]
fn a_best_that_is_the_untrained_score_is_flagged_with_the_best_after_step_0() {
    use hirl::report::markdown::{render, SpecFacts};
    let runs = vec![
        // Seed 1: nothing after step 0 reaches its untrained 50.
        run(
            "CartPole-v1",
            "dqn",
            1,
            &[(0, 0.0, 50.0), (10, 1.0, 20.0), (20, 2.0, 30.0)],
        ),
        // Seed 2: a tie with step 0 is not flagged.
        run(
            "CartPole-v1",
            "dqn",
            2,
            &[(0, 0.0, 40.0), (10, 1.0, 40.0), (20, 2.0, 10.0)],
        ),
    ];
    let md = render(
        "e",
        "results/e/",
        &group_runs(&runs),
        &SpecFacts::of(None, false),
        "",
        &[],
    );
    assert!(
        md.contains("best is the untrained step-0 score for seed 1; best after step 0: 35.00 (mean of 2 seeds)"),
        "{md}"
    );
    let later = vec![run(
        "CartPole-v1",
        "dqn",
        1,
        &[(0, 0.0, 5.0), (10, 1.0, 20.0)],
    )];
    let md = render(
        "e",
        "results/e/",
        &group_runs(&later),
        &SpecFacts::of(None, false),
        "",
        &[],
    );
    assert!(!md.contains("untrained step-0"), "{md}");
}

#[test]
fn the_algorithms_have_fixed_colours_far_apart() {
    use hirl::report::style::{algo_color, figure_colors};
    let algos = [
        "hi-dqn",
        "dqn",
        "ddqn",
        "dueling-dqn",
        "hi-ppo",
        "ppo",
        "a2c",
        "hi-sac",
        "sac",
        "hi-td3",
        "td3",
        "ddpg",
    ];
    // One colour per algorithm whatever else a figure holds.
    assert_eq!(
        figure_colors(&algos[7..9]),
        vec![algo_color("hi-sac"), algo_color("sac")]
    );
    assert_eq!(figure_colors(&["x", "sac"])[1], algo_color("sac"));
    // No two algorithms look alike: RGB distance at least 80.
    let dist = |a: plotters::style::RGBColor, b: plotters::style::RGBColor| {
        let d = |x: u8, y: u8| (f64::from(x) - f64::from(y)).powi(2);
        (d(a.0, b.0) + d(a.1, b.1) + d(a.2, b.2)).sqrt()
    };
    for i in 0..algos.len() {
        for j in i + 1..algos.len() {
            let (a, b) = (algo_color(algos[i]), algo_color(algos[j]));
            assert!(
                dist(a, b) >= 80.0,
                "{} and {}: {a:?} vs {b:?}",
                algos[i],
                algos[j]
            );
        }
    }
}

#[test]
fn quick_results_carry_the_banner_and_are_measured_against_the_quick_budgets() {
    use hirl::report::markdown::{render, SpecFacts};
    let spec: hirl::run::experiment::Spec = toml::from_str(
        r#"
        description = "x"
        [[env]]
        id = "CartPole-v1"
        full = { default = 200000 }
        quick = { default = 20 }
        eval_every = { full = 10000, quick = 10 }
        [[run]]
        algo = "dqn"
        [[run]]
        algo = "hi-dqn"
        "#,
    )
    .unwrap();
    let runs: Vec<Run> = [
        ("dqn", 123, 10.0),
        ("dqn", 321, 11.0),
        ("hi-dqn", 123, 30.0),
        ("hi-dqn", 321, 31.0),
    ]
    .iter()
    .map(|&(algo, seed, last)| run("CartPole-v1", algo, seed, &[(0, 0.0, 9.0), (20, 1.0, last)]))
    .collect();
    let groups = group_runs(&runs);
    let quick = render(
        "e",
        "r/",
        &groups,
        &SpecFacts::of(Some(&spec), true),
        "",
        &[],
    );
    assert!(quick.contains("**Quick budgets.**"), "{quick}");
    assert!(!quick.contains("predate the spec"), "{quick}");
    assert!(!quick.contains("short: ran"), "{quick}");
    // Every verdict of the HI-vs-baseline table says it is no evidence.
    let verdicts: Vec<&str> = quick
        .lines()
        .filter(|l| l.starts_with("| CartPole-v1 | hi-dqn | dqn |"))
        .collect();
    assert_eq!(verdicts.len(), 3, "{quick}");
    for row in &verdicts {
        assert_eq!(
            row.matches("quick budgets: not evidence)").count(),
            2,
            "{row}"
        );
    }
    assert!(
        verdicts[0].contains(
            "| HI better (n = 2: the interval under-covers; quick budgets: not evidence) |"
        ),
        "{}",
        verdicts[0]
    );
    let full = render(
        "e",
        "r/",
        &groups,
        &SpecFacts::of(Some(&spec), false),
        "",
        &[],
    );
    assert!(!full.contains("**Quick budgets.**"));
    assert!(!full.contains("not evidence)"), "{full}");
    assert!(
        full.contains("short: ran 20 of the spec's 200000 steps"),
        "{full}"
    );
}

#[test]
fn a_label_beside_its_sb3_twin_gets_a_figure_of_the_two_without_paper_cells() {
    let t = TempDir::new("sb3pair");
    let res = t.0.join("results").join("exp");
    std::fs::create_dir_all(&res).unwrap();
    for seed in [123, 321] {
        write_csv(&res, "Hopper-v5", "sac", seed, 4, 1000.0);
        write_csv(&res, "Hopper-v5", "sb3-sac", seed, 4, 800.0);
        write_csv(&res, "Hopper-v5", "td3", seed, 4, 900.0);
    }
    figures_ok(&t);
    let fig = t.0.join("figures").join("exp");
    let all = std::fs::read_to_string(fig.join("Hopper-v5__learning_curve.svg")).unwrap();
    let pair = std::fs::read_to_string(fig.join("Hopper-v5__sac_vs_sb3-sac.svg")).unwrap();
    // Hopper-v5 has paper cells for sac: the figure of every run marks
    // them, the pair's (budgets not the paper's) does not.
    assert!(all.contains("Cross with bar"), "all runs: paper caption");
    assert!(!pair.contains("Cross with bar"), "pair: no paper caption");
    assert!(pair.contains("sac and sb3-sac") && !pair.contains("td3"));
    // td3 has no sb3-td3 beside it: no pair figure.
    assert!(!fig.join("Hopper-v5__td3_vs_sb3-td3.svg").exists());
}
