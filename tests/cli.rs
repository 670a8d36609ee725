//! The CLI: `train` works as documented, and bad input fails before any
//! training with a message naming what is wrong and exit status 2.

mod common;
mod interrupt;

use common::bin::{hirl, hirl_command};

fn assert_config_error(args: &[&str], needle: &str) {
    let out = hirl(args);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
    assert!(
        stderr.contains(needle),
        "{args:?}: expected `{needle}` in: {stderr}"
    );
    assert!(out.stdout.is_empty() || !String::from_utf8_lossy(&out.stdout).contains("final:"));
}

const TRAIN: &[&str] = &[
    "train",
    "--env",
    "CartPole-v1",
    "--steps",
    "2000",
    "--quiet",
];

fn with(extra: &[&'static str]) -> Vec<&'static str> {
    TRAIN.iter().copied().chain(extra.iter().copied()).collect()
}

#[test]
fn train_writes_csv_and_final_line() {
    let path = std::env::temp_dir().join(format!("hirl-cli-{}.csv", std::process::id()));
    let p = path.to_str().unwrap();
    let out = hirl(&[
        "train",
        "--env",
        "CartPole-v1",
        "--algo",
        "hi-dqn",
        "--steps",
        "3000",
        "--seed",
        "123",
        "--eval-every",
        "1000",
        "--quiet",
        "--out",
        p,
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains(&format!("writing {p}")) && !stderr.contains("warning"),
        "{stderr}"
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    let last = stdout.lines().last().unwrap();
    assert!(
        last.starts_with("final: env=CartPole-v1 algo=hi-dqn seed=123 steps=3000 eval_return="),
        "{last}"
    );
    assert!(last.contains(" +- ") && last.contains(" sps="), "{last}");
    let table = hirl::report::load::read_table(&path).unwrap();
    let header = table.header.join(",");
    assert!(
        header.starts_with(
            "experiment,env,algo,seed,step,wall_s,eval_return_mean,eval_return_std,episodes,"
        ),
        "{header}"
    );
    for col in ["loss", "epsilon", "beta", "q_mean", "sps"] {
        assert!(table.column(col).is_some(), "missing {col} in {header}");
    }
    assert_eq!(table.rows.len(), 4, "rows at steps 0, 1000, 2000, 3000");
    std::fs::remove_file(path).unwrap();
}

#[test]
fn unknown_environment_and_algorithm() {
    assert_config_error(
        &with(&["--algo", "dqn"])
            .iter()
            .map(|a| {
                if *a == "CartPole-v1" {
                    "CartPole-v9"
                } else {
                    a
                }
            })
            .collect::<Vec<_>>(),
        "CartPole-v1",
    );
    assert_config_error(&with(&["--algo", "dqnn"]), "unknown algorithm `dqnn`");
}

#[test]
fn unknown_and_foreign_keys() {
    assert_config_error(
        &with(&["--algo", "dqn", "--set", "lerning_rate=1e-3"]),
        "unknown key `lerning_rate`",
    );
    // An HI key is not a key of the baseline.
    assert_config_error(
        &with(&["--algo", "dqn", "--set", "n_concepts=5"]),
        "unknown key `n_concepts` for algorithm `dqn`",
    );
    // The algorithm's name fixes these flags.
    assert_config_error(
        &with(&["--algo", "ddqn", "--set", "double=false"]),
        "unknown key `double`",
    );
    // A PPO key on DQN.
    assert_config_error(
        &with(&["--algo", "hi-dqn", "--set", "clip_range=0.1"]),
        "unknown key `clip_range`",
    );
}

#[test]
fn wrong_types_and_ranges() {
    assert_config_error(
        &with(&["--algo", "dqn", "--set", "batch_size=many"]),
        "batch_size",
    );
    assert_config_error(
        &with(&["--algo", "dqn", "--set", "gamma=1.5"]),
        "`gamma` = 1.5",
    );
    assert_config_error(
        &with(&["--algo", "hi-dqn", "--set", "n_concepts=0"]),
        "n_concepts",
    );
    assert_config_error(&with(&["--algo", "hi-dqn", "--set", "top_k=3"]), "top_k");
    assert_config_error(
        &with(&["--algo", "ppo", "--set", "activation=swish"]),
        "activation",
    );
    assert_config_error(&with(&["--algo", "ppo", "--set", "noequals"]), "key=value");
    assert_config_error(
        &with(&["--algo", "dqn", "--config", "/nonexistent/x.toml"]),
        "/nonexistent/x.toml",
    );
    assert_config_error(
        &["train", "--env", "Pendulum-v1", "--algo", "dqn"],
        "continuous",
    );
}

#[test]
fn list_shows_environments_algorithms_and_defaults() {
    let out = hirl(&["list"]);
    assert!(out.status.success());
    let s = String::from_utf8_lossy(&out.stdout);
    for needle in [
        "CartPole-v1",
        "Pendulum-v1",
        "hi-dqn",
        "hi-ppo",
        "a2c",
        "learning_rate=0.001",
        "beta_end=0.25",
    ] {
        assert!(s.contains(needle), "missing {needle}");
    }
}

/// `hirl train` killed (SIGKILL) after its first checkpoint and started again
/// with `--resume` ends with the CSV of an uninterrupted run, timing aside.
#[test]
fn killed_train_resumes_to_the_same_csv() {
    let dir = std::env::temp_dir().join(format!("hirl-cli-kill-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let (full, killed) = (dir.join("full.csv"), dir.join("killed.csv"));
    let args = |out: &std::path::Path| -> Vec<String> {
        [
            "train",
            "--env",
            "CartPole-v1",
            "--algo",
            "hi-dqn",
            "--steps",
            "30000",
            "--eval-every",
            "5000",
            "--eval-episodes",
            "3",
            "--quiet",
            "--checkpoint-every",
            "2000",
            "--resume",
            "--out",
        ]
        .iter()
        .map(|s| s.to_string())
        .chain([out.display().to_string()])
        .collect()
    };
    let status = hirl_command(&args(&full)).status().unwrap();
    assert!(status.success());
    let ckpt = dir.join("killed.csv.ckpt");
    interrupt::kill_after_checkpoint(hirl_command(&args(&killed)), &ckpt);
    assert!(!killed.exists() && ckpt.exists());
    let out = hirl(&args(&killed));
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let strip = |p: &std::path::Path| -> Vec<String> {
        // drop wall_s (column 6) and sps (the last column)
        let table = hirl::report::load::read_table(p).unwrap();
        std::iter::once(table.header)
            .chain(table.rows.into_iter().map(|(_, r)| r))
            .map(|mut f| {
                f.pop();
                f.remove(5);
                f.join(",")
            })
            .collect()
    };
    assert_eq!(strip(&full), strip(&killed));
    assert!(
        !ckpt.exists(),
        "the checkpoint of a complete run is deleted"
    );
    std::fs::remove_dir_all(dir).unwrap();
}

/// Bad checkpoint and warm-start options stop before training with status 2.
#[test]
fn bad_checkpoint_and_warm_start_options() {
    assert_config_error(
        &with(&["--algo", "dqn", "--init-from", "/nonexistent/dqn.networks"]),
        "no such file",
    );
    let nets = std::env::temp_dir().join(format!("hirl-cli-nets-{}.networks", std::process::id()));
    let csv = nets.with_extension("csv");
    // `with` takes 'static strings; small leaks in a test are fine.
    let n: &'static str = Box::leak(nets.display().to_string().into_boxed_str());
    let c: &'static str = Box::leak(csv.display().to_string().into_boxed_str());
    let out = hirl(&with(&["--algo", "dqn", "--save-networks", n, "--out", c]));
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_config_error(
        &with(&["--algo", "dueling-dqn", "--init-from", n]),
        "mismatch at `architecture`",
    );
    assert_config_error(
        &with(&["--algo", "dqn", "--concepts-from", n]),
        "an HI algorithm",
    );
    std::fs::remove_file(nets).unwrap();
    std::fs::remove_file(csv).unwrap();
}

#[test]
fn configuration_errors_are_named_for_what_they_are() {
    // `--seeds` is not a `--set`.
    let out = hirl(&["reproduce", "table1-discrete", "--quick", "--seeds", "1,x"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("`--seeds 1,x`"), "{stderr}");
    assert!(!stderr.contains("--set"), "{stderr}");
    // A layer of width 0 in the shared representation is refused up front.
    for algo in ["ppo", "a2c"] {
        assert_config_error(
            &[
                "train",
                "--env",
                "CartPole-v1",
                "--steps",
                "100",
                "--quiet",
                "--algo",
                algo,
                "--set",
                "rep_arch=[0]",
            ],
            "rep_arch",
        );
    }
    // A typed option lists the allowed values.
    assert_config_error(
        &[
            "train",
            "--env",
            "CartPole-v1",
            "--steps",
            "100",
            "--quiet",
            "--algo",
            "hi-dqn",
            "--set",
            "smoothing=argmax",
        ],
        "top_k",
    );
}
