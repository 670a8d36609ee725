//! docs/method.md §3.6: at theta = theta_old the HI-PPO ratio is
//! `(1 - beta) + beta b(a|c(s)) / pi_old(a|s)`, not 1, so the clip acts from
//! the first minibatch on; PPO's ratio is exactly 1 there.

use std::process::Command;

/// The clip fraction of the first minibatch of the last update (made at
/// theta = theta_old), and the mean ratio over that update.
fn first_update(algo: &str, beta: f64, steps: &str) -> (f64, f64) {
    let path = std::env::temp_dir().join(format!("hirl-ratio-{algo}-{}.csv", std::process::id()));
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_hirl"));
    cmd.args([
        "train",
        "--env",
        "CartPole-v1",
        "--algo",
        algo,
        "--steps",
        steps,
        "--eval-every",
        steps,
        "--quiet",
    ])
    .args(["--out", path.to_str().unwrap()]);
    if algo == "hi-ppo" {
        for s in [
            format!("beta_start={beta}"),
            format!("beta_end={beta}"),
            "concept_warmup=100".into(),
            "n_concepts=1".into(),
        ] {
            cmd.args(["--set", &s]);
        }
    }
    assert!(cmd.status().unwrap().success());
    let table = hirl::report::load::read_table(&path).unwrap();
    std::fs::remove_file(&path).unwrap();
    let last = &table.rows.last().unwrap().1;
    let col = |name: &str| last[table.column(name).unwrap()].parse::<f64>().unwrap();
    (col("clip_fraction_old"), col("ratio_mean"))
}

#[test]
fn ppo_ratio_is_one_at_theta_old() {
    let (clipped, _) = first_update("ppo", 0.0, "25600");
    assert_eq!(clipped, 0.0);
}

#[test]
fn hi_ppo_ratio_is_not_one_at_theta_old() {
    // After 10 rollouts the policy is state-dependent while the one-concept
    // belief is the overall action frequency: where they disagree,
    // |ratio - 1| > clip = 0.2 already at theta_old.
    let (clipped, _) = first_update("hi-ppo", 0.5, "25600");
    assert!(clipped > 0.05, "clip fraction at theta_old: {clipped}");
}
