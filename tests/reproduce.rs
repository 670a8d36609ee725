//! `hirl reproduce`: bad experiments fail before any run with a named error
//! and status 2; a tiny experiment writes one CSV per (env, run, seed) and a
//! second invocation skips the complete runs.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn hirl(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_hirl"))
        .args(args)
        .output()
        .unwrap()
}

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("hirl-repro-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn write_spec(dir: &Path, name: &str, text: &str) {
    std::fs::create_dir_all(dir.join(name)).unwrap();
    std::fs::write(dir.join(name).join("spec.toml"), text).unwrap();
}

const TINY: &str = r#"
description = "tiny"
seeds = [1, 2]
eval_episodes = 2
[[env]]
id = "CartPole-v1"
full = { default = 2000 }
quick = { default = 600 }
eval_every = { full = 1000, quick = 300 }
[[run]]
algo = "dqn"
set = { learning_starts = 100 }
[[run]]
label = "hi-dqn-k3"
algo = "hi-dqn"
set = { learning_starts = 100, concept_warmup = 100, n_concepts = 3 }
"#;

fn assert_status_2(args: &[&str], needle: &str) {
    let out = hirl(args);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
    assert!(err.contains(needle), "expected `{needle}` in: {err}");
}

#[test]
fn bad_experiments_fail_before_running() {
    let dir = temp("bad");
    let d = dir.to_str().unwrap();
    let out = dir.join("out");
    let o = out.to_str().unwrap();
    write_spec(&dir, "tiny", TINY);
    assert_status_2(
        &["reproduce", "nosuch", "--experiments", d, "--out", o],
        "unknown experiment `nosuch`; known: tiny",
    );
    write_spec(&dir, "malformed", "description = \"x\"\n[[env]\n");
    assert_status_2(
        &["reproduce", "malformed", "--experiments", d, "--out", o],
        "spec.toml",
    );
    write_spec(&dir, "badenv", &TINY.replace("CartPole-v1", "CartPole-v7"));
    assert_status_2(
        &["reproduce", "badenv", "--experiments", d, "--out", o],
        "CartPole-v7",
    );
    write_spec(
        &dir,
        "badalgo",
        &TINY.replace("algo = \"dqn\"", "algo = \"dqm\""),
    );
    assert_status_2(
        &["reproduce", "badalgo", "--experiments", d, "--out", o],
        "dqm",
    );
    write_spec(
        &dir,
        "badkey",
        &TINY.replace("n_concepts = 3", "n_concept = 3"),
    );
    assert_status_2(
        &["reproduce", "badkey", "--experiments", d, "--out", o],
        "n_concept",
    );
    write_spec(
        &dir,
        "badvalue",
        &TINY.replace("n_concepts = 3", "n_concepts = 0"),
    );
    assert_status_2(
        &["reproduce", "badvalue", "--experiments", d, "--out", o],
        "n_concepts",
    );
    assert_status_2(
        &[
            "reproduce",
            "tiny",
            "--experiments",
            d,
            "--out",
            o,
            "--seeds",
            "1,x",
        ],
        "seeds",
    );
    assert!(!out.exists(), "nothing may run for a bad experiment");
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn runs_every_env_run_seed_and_skips_complete_ones() {
    let dir = temp("ok");
    let d = dir.to_str().unwrap();
    let out = dir.join("out");
    let o = out.to_str().unwrap();
    write_spec(&dir, "tiny", TINY);
    let first = hirl(&[
        "reproduce",
        "tiny",
        "--quick",
        "--experiments",
        d,
        "--out",
        o,
        "--jobs",
        "2",
        "--quiet",
    ]);
    assert!(
        first.status.success(),
        "{}",
        String::from_utf8_lossy(&first.stderr)
    );
    let mut files: Vec<String> = std::fs::read_dir(out.join("tiny"))
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    files.sort();
    assert_eq!(
        files,
        [
            "CartPole-v1__dqn__1.csv",
            "CartPole-v1__dqn__2.csv",
            "CartPole-v1__hi-dqn-k3__1.csv",
            "CartPole-v1__hi-dqn-k3__2.csv"
        ]
    );
    let csv = std::fs::read_to_string(out.join("tiny/CartPole-v1__hi-dqn-k3__2.csv")).unwrap();
    assert!(csv
        .lines()
        .nth(1)
        .unwrap()
        .starts_with("tiny,CartPole-v1,hi-dqn-k3,2,0,"));
    let second = hirl(&[
        "reproduce",
        "tiny",
        "--quick",
        "--experiments",
        d,
        "--out",
        o,
        "--quiet",
    ]);
    assert!(second.status.success());
    assert_eq!(
        String::from_utf8_lossy(&second.stdout)
            .matches("(complete, skipped)")
            .count(),
        4
    );
    std::fs::remove_dir_all(dir).unwrap();
}
