//! Same seed, same build: byte-identical CSVs apart from the timing columns
//! (docs/evaluation.md §6; SB3's `test_deterministic.py`).

use hirl::report::load::read_table;
use std::path::Path;
use std::process::Command;

fn run(algo: &str, out: &Path, seed: u64) {
    let status = Command::new(env!("CARGO_BIN_EXE_hirl"))
        .args([
            "train",
            "--env",
            "CartPole-v1",
            "--algo",
            algo,
            "--steps",
            "4000",
            "--eval-every",
            "1000",
            "--quiet",
        ])
        .args(["--seed", &seed.to_string(), "--out", out.to_str().unwrap()])
        .env("RAYON_NUM_THREADS", "1")
        .status()
        .unwrap();
    assert!(status.success());
}

/// The CSV with the wall_s and sps columns blanked.
fn without_timing(path: &Path) -> Vec<String> {
    let table = read_table(path).unwrap();
    let skip: Vec<usize> = ["wall_s", "sps"]
        .iter()
        .filter_map(|c| table.column(c))
        .collect();
    assert_eq!(skip.len(), 2, "timing columns present: {:?}", table.header);
    table
        .rows
        .iter()
        .map(|(_, r)| {
            r.iter()
                .enumerate()
                .filter(|(i, _)| !skip.contains(i))
                .map(|(_, v)| v.as_str())
                .collect::<Vec<_>>()
                .join(",")
        })
        .collect()
}

#[test]
fn same_seed_gives_identical_csv() {
    let dir = std::env::temp_dir().join(format!("hirl-det-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for algo in ["hi-dqn", "hi-ppo"] {
        let (a, b, c) = (
            dir.join(format!("{algo}-a.csv")),
            dir.join(format!("{algo}-b.csv")),
            dir.join(format!("{algo}-c.csv")),
        );
        run(algo, &a, 7);
        run(algo, &b, 7);
        run(algo, &c, 8);
        let (ra, rb, rc) = (without_timing(&a), without_timing(&b), without_timing(&c));
        assert_eq!(ra, rb, "{algo}: same seed, different results");
        // The check can fail: another seed changes the numbers (the seed column aside).
        let strip_seed = |rows: &[String]| {
            rows.iter()
                .map(|r| r.replacen(",7,", ",_,", 1).replacen(",8,", ",_,", 1))
                .collect::<Vec<_>>()
        };
        assert_ne!(
            strip_seed(&ra),
            strip_seed(&rc),
            "{algo}: seed has no effect"
        );
    }
    std::fs::remove_dir_all(dir).unwrap();
}

/// Columns that must agree between an HI agent with beta = 0 and its baseline.
fn columns(path: &Path, names: &[&str]) -> Vec<String> {
    let table = read_table(path).unwrap();
    let idx: Vec<usize> = names.iter().map(|n| table.column(n).unwrap()).collect();
    table
        .rows
        .iter()
        .map(|(_, f)| {
            idx.iter()
                .map(|&i| f[i].as_str())
                .collect::<Vec<_>>()
                .join(",")
        })
        .collect()
}

fn run_with(algo: &str, out: &Path, sets: &[&str]) {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_hirl"));
    cmd.args([
        "train",
        "--env",
        "CartPole-v1",
        "--algo",
        algo,
        "--steps",
        "6000",
        "--eval-every",
        "2000",
        "--quiet",
        "--seed",
        "5",
    ])
    // The second hi-dqn run writes over the first one's CSV.
    .args(["--out", out.to_str().unwrap(), "--force"])
    .env("RAYON_NUM_THREADS", "1");
    for s in sets {
        cmd.args(["--set", s]);
    }
    assert!(cmd.status().unwrap().success());
}

/// With beta = 0 (and, for HI-DQN, the greedy smoothing, since the authors'
/// top-k softmax alone already changes the target) an HI agent is its
/// baseline exactly: same evaluations, same losses. Fitting K-means on its
/// own seed stream must not disturb the baseline's random numbers.
#[test]
fn hi_with_beta_zero_equals_the_baseline() {
    let dir = std::env::temp_dir().join(format!("hirl-beta0-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let cols = [
        "step",
        "eval_return_mean",
        "eval_return_std",
        "episodes",
        "loss",
        "q_mean",
    ];
    let (base, hi) = (dir.join("dqn.csv"), dir.join("hi-dqn.csv"));
    run_with("dqn", &base, &[]);
    run_with(
        "hi-dqn",
        &hi,
        &["beta_start=0", "beta_end=0", "smoothing=greedy"],
    );
    assert_eq!(columns(&base, &cols), columns(&hi, &cols));
    // The top-k softmax with beta = 0 is not DQN: the claim above can fail.
    run_with("hi-dqn", &hi, &["beta_start=0", "beta_end=0"]);
    assert_ne!(columns(&base, &cols), columns(&hi, &cols));

    let cols = [
        "step",
        "eval_return_mean",
        "eval_return_std",
        "episodes",
        "policy_loss",
        "value_loss",
        "entropy",
    ];
    let (base, hi) = (dir.join("ppo.csv"), dir.join("hi-ppo.csv"));
    run_with("ppo", &base, &[]);
    run_with("hi-ppo", &hi, &["beta_start=0", "beta_end=0"]);
    assert_eq!(columns(&base, &cols), columns(&hi, &cols));
    std::fs::remove_dir_all(dir).unwrap();
}
