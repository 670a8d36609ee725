//! `hirl reproduce`: bad experiments fail before any run with a named error
//! and status 2; a tiny experiment writes one CSV per (env, run, seed) and a
//! second invocation skips the complete runs.

use common::bin::{hirl, hirl_command, hirl_env};
use std::path::{Path, PathBuf};
mod common;
mod interrupt;

use std::process::Output;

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
        &format!("unknown experiment `nosuch` (no {d}/nosuch/spec.toml); known: tiny"),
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
    assert_status_2(
        &[
            "reproduce",
            "tiny",
            "--experiments",
            d,
            "--out",
            o,
            "--envs",
            "Acrobot-v1",
        ],
        "environment of this experiment `Acrobot-v1`",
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
            "CartPole-v1__hi-dqn-k3__2.csv",
            "manifest.toml"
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

const WARM: &str = r#"
description = "warm starts"
seeds = [5]
eval_episodes = 3
expert_states = 500
compare = [["dqn-from-pretrain", "dqn"]]
[[env]]
id = "CartPole-v1"
full = { default = 3000 }
quick = { default = 3000, pretrain = 8000 }
eval_every = { full = 1000, quick = 1000 }
set = { learning_starts = 200, net_arch = [32, 32] }
[[run]]
label = "pretrain"
algo = "dqn"
[[run]]
algo = "dqn"
[[run]]
label = "dqn-from-pretrain"
algo = "dqn"
init_from = "pretrain"
[[run]]
label = "hi-dqn-expert"
algo = "hi-dqn"
concepts_from = "pretrain"
set = { concept_warmup = 300, n_concepts = 4 }
[[run]]
label = "hi-dqn-own"
algo = "hi-dqn"
set = { concept_warmup = 300, n_concepts = 4 }
"#;

#[test]
fn bad_warm_starts_fail_before_running() {
    let dir = temp("badwarm");
    let d = dir.to_str().unwrap();
    let out = dir.join("out");
    let o = out.to_str().unwrap();
    let args = |name: &'static str| -> Vec<String> {
        ["reproduce", name, "--quick", "--experiments", d, "--out", o]
            .iter()
            .map(|s| s.to_string())
            .collect()
    };
    let check = |name: &'static str, text: String, needle: &str| {
        write_spec(&dir, name, &text);
        let a = args(name);
        let a: Vec<&str> = a.iter().map(String::as_str).collect();
        assert_status_2(&a, needle);
    };
    check(
        "nosource",
        WARM.replace("init_from = \"pretrain\"", "init_from = \"pretrained\""),
        "pretrained",
    );
    check(
        "shapes",
        WARM.replace(
            "label = \"dqn-from-pretrain\"\nalgo = \"dqn\"",
            "label = \"dqn-from-pretrain\"\nalgo = \"dueling-dqn\"",
        ),
        "same layers and shapes",
    );
    check(
        "nothi",
        WARM.replace(
            "label = \"hi-dqn-expert\"\nalgo = \"hi-dqn\"\nconcepts_from = \"pretrain\"\nset = { concept_warmup = 300, n_concepts = 4 }",
            "label = \"hi-dqn-expert\"\nalgo = \"dqn\"\nconcepts_from = \"pretrain\"",
        ),
        "concepts_from",
    );
    check(
        "chain",
        WARM.replace(
            "label = \"hi-dqn-expert\"\nalgo = \"hi-dqn\"\nconcepts_from = \"pretrain\"",
            "label = \"hi-dqn-expert\"\nalgo = \"hi-dqn\"\nconcepts_from = \"dqn-from-pretrain\"",
        ),
        "starts from scratch",
    );
    check(
        "compare",
        WARM.replace(
            "[[\"dqn-from-pretrain\", \"dqn\"]]",
            "[[\"dqn-from-pretrain\", \"dqm\"]]",
        ),
        "dqm",
    );
    assert!(!out.exists(), "nothing may run for a bad experiment");
    std::fs::remove_dir_all(dir).unwrap();
}

fn column(csv: &Path, name: &str) -> Vec<String> {
    let table = hirl::report::load::read_table(csv).unwrap();
    let i = table.column(name).unwrap();
    table.rows.iter().map(|(_, r)| r[i].clone()).collect()
}

/// Sources run first and save their networks; a warm-started run really
/// starts from them (its first evaluation differs from the identical run from
/// scratch, which it would equal bit for bit if nothing were loaded), and
/// expert concepts change the HI run.
#[test]
fn warm_starts_run_after_their_source() {
    let dir = temp("warm");
    let d = dir.to_str().unwrap();
    let out = dir.join("out");
    write_spec(&dir, "warm", WARM);
    let run = hirl(&[
        "reproduce",
        "warm",
        "--quick",
        "--experiments",
        d,
        "--out",
        out.to_str().unwrap(),
        "--jobs",
        "2",
        "--quiet",
    ]);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let r = out.join("warm");
    assert!(r.join("CartPole-v1__pretrain__5.networks").is_file());
    let scratch = column(&r.join("CartPole-v1__dqn__5.csv"), "eval_return_mean");
    let warm = column(
        &r.join("CartPole-v1__dqn-from-pretrain__5.csv"),
        "eval_return_mean",
    );
    assert_ne!(
        scratch[0], warm[0],
        "step-0 evaluation of the warm start: {warm:?}"
    );
    let expert = column(&r.join("CartPole-v1__hi-dqn-expert__5.csv"), "loss");
    let own = column(&r.join("CartPole-v1__hi-dqn-own__5.csv"), "loss");
    assert_ne!(
        expert, own,
        "the concepts differ, so the fused targets and losses differ"
    );
    let leftovers: Vec<_> = std::fs::read_dir(&r)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .filter(|f| f.ends_with(".ckpt") || f.ends_with(".partial"))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
    std::fs::remove_dir_all(dir).unwrap();
}

const ONE_RUN: &str = r#"
description = "one run"
seeds = [9]
eval_episodes = 3
[[env]]
id = "CartPole-v1"
full = { default = 30000 }
quick = { default = 30000 }
eval_every = { full = 5000, quick = 5000 }
checkpoint_every = { full = 2000, quick = 2000 }
[[run]]
algo = "hi-dqn"
"#;

/// `hirl reproduce` killed part-way resumes the interrupted run from its
/// checkpoint and ends with the CSV of an uninterrupted reproduction.
#[test]
fn killed_reproduce_resumes_from_the_checkpoint() {
    let dir = temp("kill");
    let d = dir.to_str().unwrap();
    write_spec(&dir, "one", ONE_RUN);
    let args = |out: &Path| -> Vec<String> {
        [
            "reproduce",
            "one",
            "--quick",
            "--jobs",
            "1",
            "--quiet",
            "--experiments",
            d,
            "--out",
        ]
        .iter()
        .map(|s| s.to_string())
        .chain([out.display().to_string()])
        .collect()
    };
    let (full, killed) = (dir.join("full"), dir.join("killed"));
    let status = hirl_command(&args(&full)).status().unwrap();
    assert!(status.success());
    let ckpt = killed.join("one/CartPole-v1__hi-dqn__9.csv.ckpt");
    interrupt::kill_after_checkpoint(hirl_command(&args(&killed)), &ckpt);
    let csv = |root: &Path| root.join("one/CartPole-v1__hi-dqn__9.csv");
    assert!(!csv(&killed).exists());
    let out = hirl(&args(&killed));
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for col in [
        "step",
        "eval_return_mean",
        "eval_return_std",
        "episodes",
        "loss",
        "train_return",
    ] {
        assert_eq!(
            column(&csv(&full), col),
            column(&csv(&killed), col),
            "column {col}"
        );
    }
    std::fs::remove_dir_all(dir).unwrap();
}

/// TINY with a MetaDrive row (it needs scripts/setup-python-envs.sh).
fn with_metadrive(dir: &Path) {
    let spec = format!(
        "{TINY}\n[[env]]\nid = \"MetaDrive-XTSC\"\nfull = {{ default = 2000 }}\nquick = {{ default = 600 }}\neval_every = {{ full = 1000, quick = 300 }}\n"
    );
    write_spec(dir, "mixed", &spec);
}

/// `hirl reproduce mixed --seeds 1 ...` with the bridge's Python at `python`.
fn run_mixed(dir: &Path, python: &str, extra: &[&str]) -> Output {
    let out = dir.join("out");
    let mut args = vec!["reproduce", "mixed", "--seeds", "1", "--quiet"];
    args.extend_from_slice(&["--experiments", dir.to_str().unwrap()]);
    args.extend_from_slice(&["--out", out.to_str().unwrap()]);
    args.extend_from_slice(extra);
    hirl_env(&args, &[("HIRL_PYTHON", python)])
}

#[test]
fn environments_without_their_set_up_are_skipped_unless_named() {
    let dir = temp("setup");
    let out = dir.join("out");
    with_metadrive(&dir);
    // Full budgets without the bridge's Python: the MetaDrive row is left
    // out, the rest runs.
    let all = run_mixed(&dir, "/nonexistent/python", &[]);
    let err = String::from_utf8_lossy(&all.stderr);
    assert_eq!(all.status.code(), Some(0), "{err}");
    assert!(
        err.contains("MetaDrive-XTSC: skipped (run scripts/setup-python-envs.sh"),
        "{err}"
    );
    assert!(out.join("mixed/CartPole-v1__dqn__1.csv").is_file());
    assert!(!out.join("mixed/MetaDrive-XTSC__dqn__1.csv").exists());
    // Named in --envs, the missing set-up is a configuration error naming the script.
    let named = run_mixed(
        &dir,
        "/nonexistent/python",
        &["--quick", "--envs", "MetaDrive-XTSC"],
    );
    let err = String::from_utf8_lossy(&named.stderr);
    assert_eq!(named.status.code(), Some(2), "{err}");
    assert!(err.contains("scripts/setup-python-envs.sh"), "{err}");
}

#[test]
fn a_quick_run_is_the_same_whatever_is_installed() {
    let dir = temp("quick-envs");
    with_metadrive(&dir);
    // /bin/sh stands in for an installed Python (the bridge checks that
    // its interpreter exists): were the MetaDrive row kept, checking it
    // would start /bin/sh as the bridge's worker and fail.
    let plan = |python: &str| {
        let out = run_mixed(&dir, python, &["--quick", "--plan"]);
        let err = String::from_utf8_lossy(&out.stderr).into_owned();
        assert_eq!(out.status.code(), Some(0), "{err}");
        assert!(
            err.contains(
                "MetaDrive-XTSC: not in a --quick run without --envs (it needs \
                 scripts/setup-python-envs.sh; --envs MetaDrive-XTSC runs it)"
            ),
            "{err}"
        );
        String::from_utf8_lossy(&out.stdout).into_owned()
    };
    let installed = plan("/bin/sh");
    assert_eq!(installed, plan("/nonexistent/python"));
    assert!(installed.contains("CartPole-v1"), "{installed}");
    assert!(!installed.contains("MetaDrive"), "{installed}");
    // Full budgets take every row set up here.
    let full = run_mixed(&dir, "/nonexistent/python", &["--plan"]);
    assert!(String::from_utf8_lossy(&full.stderr).contains("MetaDrive-XTSC: skipped"));
    // An experiment whose every env needs a set-up runs those set up here
    // at quick budgets too.
    write_spec(
        &dir,
        "bridged",
        "description = \"x\"\n[[env]]\nid = \"MetaDrive-XTSC\"\nfull = { default = 2000 }\nquick = { default = 600 }\neval_every = { full = 1000, quick = 300 }\n[[run]]\nalgo = \"dqn\"\n",
    );
    let only = hirl_command(&["reproduce", "bridged", "--quick", "--plan", "--experiments"])
        .arg(&dir)
        .env("HIRL_PYTHON", "/nonexistent/python")
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&only.stderr);
    assert!(
        err.contains("MetaDrive-XTSC: skipped (run scripts/setup-python-envs.sh"),
        "{err}"
    );
    std::fs::remove_dir_all(dir).unwrap();
}

/// A spec given by its absolute path is named for its folder: its results go
/// to `<out>/<folder name>/`, not into the spec's folder.
#[test]
fn a_spec_given_by_absolute_path_writes_under_out() {
    let dir = temp("abs-spec");
    write_spec(&dir, "tiny", TINY);
    let spec = dir.join("tiny").join("spec.toml");
    let out = dir.join("out");
    for arg in [spec.clone(), dir.join("tiny")] {
        let o = hirl(&[
            "reproduce",
            arg.to_str().unwrap(),
            "--plan",
            "--out",
            out.to_str().unwrap(),
        ]);
        let stdout = String::from_utf8_lossy(&o.stdout);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let expected = out.join("tiny").join("CartPole-v1__dqn__1.csv");
        assert!(
            stdout.contains(&expected.display().to_string()),
            "{arg:?}: {stdout}"
        );
    }
    std::fs::remove_dir_all(dir).unwrap();
}
