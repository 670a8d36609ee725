//! `hirl eval` of saved networks and `train --save-best`: the final networks
//! replay the CSV's final evaluation exactly, the best networks its best
//! row, also when the run was split by `--stop-at` and `--resume`; a file
//! that does not fit the algorithm or the env exits with status 2.

mod common;

use common::bin::hirl;
use common::scratch::scratch_dir;
use std::path::Path;
use std::process::Output;

fn ok(args: &[&str]) -> String {
    let out = hirl(args);
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

/// CartPole-v1 DQN, 16k steps, 5 episodes every 2k: its best evaluation
/// (14k) is not its last (16k); the outcome of `train` with those flags,
/// `--out dir/csv` and `extra`.
fn train_output(dir: &Path, csv: &str, extra: &[&str]) -> Output {
    let csv = dir.join(csv);
    let mut args = vec![
        "train",
        "--env",
        "CartPole-v1",
        "--algo",
        "dqn",
        "--steps",
        "16000",
        "--eval-every",
        "2000",
        "--eval-episodes",
        "5",
        "--seed",
        "5",
        "--quiet",
        "--out",
        csv.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    hirl(&args)
}

/// [`train_output`], which must succeed; its stdout.
fn train(dir: &Path, csv: &str, extra: &[&str]) -> String {
    let out = train_output(dir, csv, extra);
    assert!(
        out.status.success(),
        "{extra:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

/// (step, eval_return_mean, eval_return_std) of every row.
fn rows(csv: &Path) -> Vec<(u64, f64, f64)> {
    let mut r = csv::Reader::from_path(csv).unwrap();
    let h = r.headers().unwrap().clone();
    let col = |name: &str| h.iter().position(|c| c == name).unwrap();
    let (s, m, d) = (col("step"), col("eval_return_mean"), col("eval_return_std"));
    r.records()
        .map(|rec| {
            let rec = rec.unwrap();
            (
                rec[s].parse().unwrap(),
                rec[m].parse().unwrap(),
                rec[d].parse().unwrap(),
            )
        })
        .collect()
}

/// `hirl eval`'s exact mean and std (its `final:` line) and its episode lines.
fn eval(networks: &Path, extra: &[&str]) -> (f64, f64, usize) {
    let mut args = vec!["eval", "--networks", networks.to_str().unwrap()];
    args.extend_from_slice(extra);
    let out = ok(&args);
    let last = out.lines().last().unwrap();
    let field = |k: &str| -> f64 {
        let v = last
            .split_whitespace()
            .find_map(|kv| kv.strip_prefix(&format!("{k}=")))
            .unwrap_or_else(|| panic!("no {k} in {last}"));
        v.parse().unwrap()
    };
    let episodes = out.lines().filter(|l| l.starts_with("episode ")).count();
    (
        field("eval_return_mean"),
        field("eval_return_std"),
        episodes,
    )
}

/// The first row with the highest mean (the report's "best").
fn best(rows: &[(u64, f64, f64)]) -> (u64, f64, f64) {
    rows.iter()
        .fold(rows[0], |b, r| if r.1 > b.1 { *r } else { b })
}

#[test]
fn final_networks_replay_the_final_evaluation_and_best_networks_the_best_row() {
    let dir = scratch_dir("hirl-eval-saved", "final-best");
    let (nets, best_nets) = (dir.join("run.networks"), dir.join("best.networks"));
    train(
        &dir,
        "run.csv",
        &[
            "--save-networks",
            nets.to_str().unwrap(),
            "--save-best",
            best_nets.to_str().unwrap(),
        ],
    );
    let rows = rows(&dir.join("run.csv"));
    let last = *rows.last().unwrap();
    let top = best(&rows);
    assert_ne!(
        top.0, last.0,
        "the run's best must not be its last: {rows:?}"
    );
    assert_ne!(top.1, last.1, "{rows:?}");
    // No flag but the file: algorithm, env, episodes and the evaluation's
    // env stream come from the networks' metadata.
    assert_eq!(eval(&nets, &[]), (last.1, last.2, 5), "final networks");
    assert_eq!(eval(&best_nets, &[]), (top.1, top.2, 5), "best networks");
    // A fresh stream (as a run with seed 5 starts its evaluations) is
    // another set of episodes, and --episodes plays that many.
    let (_, _, n) = eval(&nets, &["--seed", "5", "--episodes", "3"]);
    assert_eq!(n, 3);
}

#[test]
fn best_networks_survive_a_resume() {
    let dir = scratch_dir("hirl-eval-saved", "resume");
    let a = dir.join("a.networks");
    train(&dir, "a.csv", &["--save-best", a.to_str().unwrap()]);
    let b = dir.join("b.networks");
    let split = [
        "--save-best",
        b.to_str().unwrap(),
        "--checkpoint-every",
        "2000",
    ];
    // Stopped at the best evaluation (14k); the one after it (16k) is worse,
    // so a resumed run that forgot its best would overwrite the file.
    let rows_a = rows(&dir.join("a.csv"));
    let top = best(&rows_a);
    assert_eq!(top.0, 14_000, "{rows_a:?}");
    assert!(rows_a.last().unwrap().1 < top.1, "{rows_a:?}");
    train(
        &dir,
        "b.csv",
        &[&split[..], &["--stop-at", "14000"]].concat(),
    );
    train(&dir, "b.csv", &[&split[..], &["--resume"]].concat());
    assert_eq!(rows(&dir.join("b.csv")), rows_a);
    assert_eq!(
        std::fs::read(&a).unwrap(),
        std::fs::read(&b).unwrap(),
        "the resumed run's best networks"
    );
    let meta = |p: &Path| {
        let bytes = std::fs::read(p.with_extension("safetensors")).unwrap();
        hirl::nn::safetensors::metadata(&bytes).unwrap()
    };
    assert_eq!(meta(&a), meta(&b));
    assert_eq!(eval(&b, &[]), (top.1, top.2, 5));

    // A checkpoint of a run without --save-best does not resume one with it.
    train(&dir, "c.csv", &["--stop-at", "4000"]);
    let best = dir.join("c.networks");
    let out = train_output(
        &dir,
        "c.csv",
        &["--resume", "--save-best", best.to_str().unwrap()],
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("cannot resume") && stderr.contains("save_best=true"),
        "{stderr}"
    );
}

#[test]
fn networks_that_do_not_fit_exit_with_status_2() {
    let dir = scratch_dir("hirl-eval-saved", "mismatch");
    let nets = dir.join("dqn.networks");
    ok(&[
        "train",
        "--env",
        "CartPole-v1",
        "--algo",
        "dqn",
        "--steps",
        "500",
        "--quiet",
        "--save-networks",
        nets.to_str().unwrap(),
        "--out",
        dir.join("dqn.csv").to_str().unwrap(),
    ]);
    let n = nets.to_str().unwrap();
    for (args, needle) in [
        (vec!["--algo", "ppo"], "does not fit `ppo` on CartPole-v1"),
        (
            vec!["--env", "Acrobot-v1"],
            "does not fit `dqn` on Acrobot-v1",
        ),
        (vec!["--set", "net_arch=[8]"], "architecture"),
    ] {
        let out = hirl(&[&["eval", "--networks", n][..], &args].concat());
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(stderr.contains(needle), "{args:?}: {stderr}");
        assert!(stderr.contains("saved by `dqn` on CartPole-v1"), "{stderr}");
    }
    // Without its .safetensors the file says nothing of its algorithm.
    std::fs::remove_file(nets.with_extension("safetensors")).unwrap();
    let out = hirl(&["eval", "--networks", n]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("--algo NAME"), "{stderr}");
    let out = ok(&[
        "eval",
        "--networks",
        n,
        "--algo",
        "dqn",
        "--env",
        "CartPole-v1",
        "--episodes",
        "2",
    ]);
    assert!(out.contains("no evaluation recorded"), "{out}");
    assert_eq!(out.lines().filter(|l| l.starts_with("episode ")).count(), 2);
}
