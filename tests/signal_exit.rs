//! SIGTERM and SIGUSR1 stop `hirl train` and `hirl reproduce` at their next
//! safe point with a checkpoint, a named message and exit status 75; the
//! same command (train: with --resume) then ends with the CSV of an
//! uninterrupted run, timing columns aside.

mod common;
mod interrupt;

use common::bin::{hirl_command as hirl, strings};
use std::path::{Path, PathBuf};

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("hirl-signal-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn run_ok(args: &[String]) {
    let out = hirl(args).output().unwrap();
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

fn train_args(out: &Path) -> Vec<String> {
    let mut a = strings(&[
        "train",
        "--env",
        "CartPole-v1",
        "--algo",
        "dqn",
        "--steps",
        "40000",
        "--eval-every",
        "10000",
        "--eval-episodes",
        "2",
        "--quiet",
        "--checkpoint-every",
        "2000",
        "--resume",
        "--out",
    ]);
    a.push(out.display().to_string());
    a
}

#[test]
fn sigusr1_checkpoints_train_and_exits_75() {
    let dir = temp("train");
    let (full, cut) = (dir.join("full.csv"), dir.join("cut.csv"));
    run_ok(&train_args(&full));
    let ckpt = dir.join("cut.csv.ckpt");
    let out = interrupt::signal_after_checkpoint(hirl(&train_args(&cut)), &ckpt, libc::SIGUSR1);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(75), "{err}");
    assert!(err.contains("stopped by SIGUSR1 at env step"), "{err}");
    assert!(err.contains("--resume"), "{err}");
    assert!(ckpt.exists() && !cut.exists());
    run_ok(&train_args(&cut));
    assert_eq!(interrupt::untimed_csv(&full), interrupt::untimed_csv(&cut));
    assert!(!ckpt.exists());
    let _ = std::fs::remove_dir_all(dir);
}

const SPEC: &str = r#"
description = "signal test"
seeds = [5]
eval_episodes = 2
[[env]]
id = "CartPole-v1"
full = { default = 40000 }
quick = { default = 40000 }
eval_every = { full = 10000, quick = 10000 }
checkpoint_every = { full = 2000, quick = 2000 }
[[run]]
algo = "dqn"
[[run]]
algo = "ppo"
"#;

#[test]
fn sigterm_checkpoints_reproduce_and_exits_75() {
    let dir = temp("reproduce");
    std::fs::create_dir_all(dir.join("specs/sig")).unwrap();
    std::fs::write(dir.join("specs/sig/spec.toml"), SPEC).unwrap();
    let args = |out: &str| {
        strings(&[
            "reproduce",
            "sig",
            "--experiments",
            dir.join("specs").to_str().unwrap(),
            "--out",
            dir.join(out).to_str().unwrap(),
            "--jobs",
            "1",
            "--quiet",
        ])
    };
    run_ok(&args("full"));
    let ckpt = dir.join("cut/sig/CartPole-v1__dqn__5.csv.ckpt");
    let out = interrupt::signal_after_checkpoint(hirl(&args("cut")), &ckpt, libc::SIGTERM);
    let (stdout, stderr) = (
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr),
    );
    assert_eq!(out.status.code(), Some(75), "{stdout}{stderr}");
    assert!(
        stdout.contains("INTERRUPTED: stopped by SIGTERM"),
        "{stdout}"
    );
    assert!(stderr.contains("1 of 2 runs not started"), "{stderr}");
    assert!(ckpt.exists());
    run_ok(&args("cut"));
    for name in ["CartPole-v1__dqn__5.csv", "CartPole-v1__ppo__5.csv"] {
        assert_eq!(
            interrupt::untimed_csv(&dir.join("full/sig").join(name)),
            interrupt::untimed_csv(&dir.join("cut/sig").join(name)),
            "{name}"
        );
    }
    let _ = std::fs::remove_dir_all(dir);
}
