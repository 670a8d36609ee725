//! Shared helpers of the pixel-agent tests: an image environment's spec,
//! with no environment behind it, and a `hirl train` run's CSV.
#![allow(dead_code)]

use hirl::env::{EnvSpec, Physics, Space};

/// The spec of an environment `id` with observations of `shape` (values
/// 0-255) and `n_actions` discrete actions.
pub fn image_spec(id: &str, shape: [usize; 3], n_actions: usize, physics: Physics) -> EnvSpec {
    let dim = shape.iter().product();
    EnvSpec {
        id: id.to_string(),
        observation_space: Space::Box {
            low: vec![0.0; dim],
            high: vec![255.0; dim],
        },
        observation_shape: shape.to_vec(),
        action_space: Space::Discrete { n: n_actions },
        max_episode_steps: Some(1000),
        reward_threshold: None,
        physics,
    }
}

/// Runs `hirl train <args> --quiet --out <tmp>` and returns the CSV's
/// header and rows (the run must succeed).
pub fn train_csv(tag: &str, args: &[&str]) -> (Vec<String>, Vec<Vec<String>>) {
    let out = std::env::temp_dir().join(format!("hirl-{tag}-{}.csv", std::process::id()));
    let status = std::process::Command::new(env!("CARGO_BIN_EXE_hirl"))
        .arg("train")
        .args(args)
        .args(["--quiet", "--out"])
        .arg(&out)
        .status()
        .unwrap();
    assert!(status.success(), "hirl train failed");
    let csv = std::fs::read_to_string(&out).unwrap();
    let _ = std::fs::remove_file(&out);
    let mut lines = csv.lines();
    let split = |l: &str| l.split(',').map(str::to_string).collect::<Vec<_>>();
    let header = split(lines.next().unwrap());
    (header, lines.map(split).collect())
}

/// `hirl train --env <env> --algo hi-dqn` on a CarRacing id with XuanCe's
/// CarRacing preset, a short budget (learning and K-means start after 100
/// steps, one evaluation episode at 0 and at 300 steps), and its checks:
/// the CSV reaches step 300 with a finite return and loss, and 101 updates
/// (one per iteration of 2 envs from step 100 to 300).
pub fn car_racing_hi_dqn_trains(env: &str) {
    let (header, rows) = train_csv(
        &format!("hi-dqn-{}", env.replace('/', "_")),
        &[
            "--env",
            env,
            "--algo",
            "hi-dqn",
            "--steps",
            "300",
            "--seed",
            "1",
            "--eval-every",
            "300",
            "--eval-episodes",
            "1",
            "--set",
            "learning_starts=100",
            "--set",
            "concept_warmup=100",
            "--set",
            "batch_size=8",
        ],
    );
    let col = |name: &str| header.iter().position(|h| h == name).expect(name);
    let last = rows.last().expect("rows");
    assert_eq!(last[col("step")], "300");
    let ret: f64 = last[col("eval_return_mean")].parse().expect("return");
    let loss: f64 = last[col("loss")].parse().expect("loss");
    assert!(
        ret.is_finite() && ret < 1000.0 && loss.is_finite(),
        "{last:?}"
    );
    let updates: f64 = last[col("updates")].parse().expect("updates");
    assert_eq!(
        updates, 101.0,
        "one update per iteration of 2 envs from step 100 to 300"
    );
}
