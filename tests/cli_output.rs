//! Where `hirl train` writes and what it says while it runs: the default
//! CSV path, refusing to write over a file, step counts as people write
//! them, progress lines on a stderr that is not a terminal, and `hirl
//! reproduce` of a spec given by its path.

mod common;

use common::bin::{hirl_in, stderr};
use common::scratch::scratch_dir;
use std::path::Path;

/// A CSV without its timing columns (wall_s, the 6th, and sps, the last).
fn untimed(path: &Path) -> Vec<String> {
    let table = hirl::report::load::read_table(path).unwrap();
    std::iter::once(table.header)
        .chain(table.rows.into_iter().map(|(_, r)| r))
        .map(|mut f| {
            f.pop();
            f.remove(5);
            f.join(",")
        })
        .collect()
}

const SMALL: &[&str] = &[
    "train",
    "--env",
    "CartPole-v1",
    "--algo",
    "dqn",
    "--steps",
    "2k",
    "--eval-every",
    "1e3",
    "--eval-episodes",
    "2",
];

#[test]
fn train_without_out_writes_runs_env_algo_seed_and_never_over_a_file() {
    let dir = scratch_dir("hirl-cli-output", "default");
    let quiet = [SMALL, &["--quiet"]].concat();
    let o = hirl_in(&dir, &quiet, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    let csv = dir.join("runs/CartPole-v1__dqn__123.csv");
    assert!(
        stderr(&o).contains("writing runs/CartPole-v1__dqn__123.csv"),
        "{}",
        stderr(&o)
    );
    let first = untimed(&csv);
    // 2k steps evaluated every 1e3: rows at 0, 1000 and 2000.
    let steps: Vec<&str> = first[1..]
        .iter()
        .map(|r| r.split(',').nth(4).unwrap())
        .collect();
    assert_eq!(steps, ["0", "1000", "2000"]);
    let bytes = std::fs::read(&csv).unwrap();

    // The same command again is refused, the file left as it was.
    let o = hirl_in(&dir, &quiet, &[]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("runs/CartPole-v1__dqn__123.csv exists already")
            && err.contains("--force")
            && err.contains("--resume"),
        "{err}"
    );
    assert_eq!(std::fs::read(&csv).unwrap(), bytes);
    // A bad setting is reported before the existing file.
    let o = hirl_in(&dir, &[&quiet[..], &["--set", "gama=0.9"]].concat(), &[]);
    assert!(
        stderr(&o).contains("did you mean `gamma`"),
        "{}",
        stderr(&o)
    );

    // --force writes it again: the same numbers.
    let o = hirl_in(&dir, &[&quiet[..], &["--force"]].concat(), &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(untimed(&csv), first);

    // --out into folders that do not exist yet: made, same numbers.
    let o = hirl_in(&dir, &[&quiet[..], &["--out", "a/b/c.csv"]].concat(), &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    let other = untimed(&dir.join("a/b/c.csv"));
    assert_eq!(other, first);
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn step_counts_take_units_and_exponents_and_refuse_negatives() {
    let dir = scratch_dir("hirl-cli-output", "steps");
    for flag in ["--steps", "--eval-every", "--checkpoint-every", "--stop-at"] {
        let o = hirl_in(&dir, &[&SMALL[..5], &[flag, "-5"]].concat(), &[]);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{flag}: {err}");
        assert!(
            err.contains("'-5'") && err.contains("must be a positive whole number of env steps"),
            "{flag}: {err}"
        );
    }
    // Parsed (the run then stops at the typo'd key, before training).
    for steps in ["1e5", "100k", "1.5M", "1_000_000", "200,000"] {
        let o = hirl_in(
            &dir,
            &[&SMALL[..5], &["--steps", steps, "--set", "lerning_rate=1"]].concat(),
            &[],
        );
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{steps}: {err}");
        assert!(err.contains("unknown key `lerning_rate`"), "{steps}: {err}");
    }
    let o = hirl_in(&dir, &[&SMALL[..5], &["--steps", "1.5"]].concat(), &[]);
    assert!(stderr(&o).contains("not a whole number"), "{}", stderr(&o));
    let _ = std::fs::remove_dir_all(dir);
}

/// The `step` of each progress line of `err` whose label is `label`.
fn progress_steps(err: &str, label: &str) -> Vec<String> {
    err.lines()
        .filter_map(|l| l.strip_prefix(label)?.strip_prefix(": step "))
        .map(|rest| rest.split('/').next().unwrap().to_string())
        .collect()
}

#[test]
fn progress_lines_go_to_a_stderr_that_is_not_a_terminal() {
    let dir = scratch_dir("hirl-cli-output", "progress");
    let every = [("HIRL_PROGRESS_SECS", "0")];
    let o = hirl_in(&dir, &[SMALL, &["--out", "p.csv"]].concat(), &every);
    let err = stderr(&o);
    assert!(o.status.success(), "{err}");
    // One line per evaluation, each with the CSV's mean return.
    assert_eq!(
        progress_steps(&err, "CartPole-v1 dqn seed 123"),
        ["0", "1,000", "2,000"],
        "{err}"
    );
    let table = hirl::report::load::read_table(&dir.join("p.csv")).unwrap();
    let mean = table.column("eval_return_mean").unwrap();
    for (line, (_, row)) in err
        .lines()
        .filter(|l| l.contains(": step "))
        .zip(&table.rows)
    {
        let eval: f64 = row[mean].parse().unwrap();
        assert!(line.contains(&format!("eval {eval:.1},")), "{line}");
        assert!(line.contains("/2,000 ("), "{line}");
    }
    assert!(err.contains("steps/s"), "{err}");
    // With the default interval the first evaluation still prints one.
    let o = hirl_in(&dir, &[SMALL, &["--out", "q.csv"]].concat(), &[]);
    assert!(!progress_steps(&stderr(&o), "CartPole-v1 dqn seed 123").is_empty());
    // --quiet: none.
    let o = hirl_in(
        &dir,
        &[SMALL, &["--out", "r.csv", "--quiet"]].concat(),
        &every,
    );
    assert!(o.status.success());
    assert!(!stderr(&o).contains(": step "), "{}", stderr(&o));
    let _ = std::fs::remove_dir_all(dir);
}

const SPEC: &str = r#"
description = "a spec outside experiments/"
seeds = [1]
[[env]]
id = "CartPole-v1"
full = { default = 1000 }
quick = { default = 1000 }
eval_every = { full = 500, quick = 500 }
eval_episodes = { full = 1, quick = 1 }
[[run]]
algo = "dqn"
"#;

#[test]
fn reproduce_takes_the_path_of_a_spec_and_keeps_quiet_when_asked() {
    let dir = scratch_dir("hirl-cli-output", "spec-path");
    std::fs::create_dir_all(dir.join("specs/my-exp")).unwrap();
    std::fs::write(dir.join("specs/my-exp/spec.toml"), SPEC).unwrap();
    for arg in ["specs/my-exp/spec.toml", "specs/my-exp"] {
        let o = hirl_in(
            &dir,
            &["reproduce", arg, "--quick", "--plan", "--out", "res"],
            &[],
        );
        let out = String::from_utf8_lossy(&o.stdout);
        assert!(o.status.success(), "{arg}: {}", stderr(&o));
        assert!(out.contains("res/my-exp/CartPole-v1__dqn__1.csv"), "{out}");
    }
    let quick = ["reproduce", "specs/my-exp", "--quick", "--jobs", "1"];
    let o = hirl_in(
        &dir,
        &[&quick[..], &["--quiet", "--out", "quiet"]].concat(),
        &[("HIRL_PROGRESS_SECS", "0")],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(dir.join("quiet/my-exp/CartPole-v1__dqn__1.csv").is_file());
    assert!(!stderr(&o).contains(": step "), "{}", stderr(&o));
    let o = hirl_in(
        &dir,
        &[&quick[..], &["--out", "loud"]].concat(),
        &[("HIRL_PROGRESS_SECS", "0")],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        progress_steps(&stderr(&o), "CartPole-v1 dqn seed 1"),
        ["0", "500", "1,000"],
        "{}",
        stderr(&o)
    );
    // A spec file of another name, or none there, is a configuration error.
    std::fs::write(dir.join("specs/other.toml"), SPEC).unwrap();
    for (arg, needle) in [
        ("specs/other.toml", "named spec.toml"),
        ("specs/none/spec.toml", "no such spec.toml"),
    ] {
        let o = hirl_in(&dir, &["reproduce", arg, "--plan"], &[]);
        assert_eq!(o.status.code(), Some(2), "{arg}: {}", stderr(&o));
        assert!(stderr(&o).contains(needle), "{arg}: {}", stderr(&o));
    }
    let _ = std::fs::remove_dir_all(dir);
}
