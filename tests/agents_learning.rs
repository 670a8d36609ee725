//! Learning tests: quick budgets, fixed seed 123, thresholds a broken agent
//! misses. CartPole-v1's random policy scores about 22 (SPEC section 10);
//! 195, the threshold here, is the classic "solved" bar of CartPole-v0.
//! HI agents use exactly their baseline's configuration.

use hirl::agent::build;
use hirl::config::parse_set;
use hirl::env::spec;
use hirl::run::{train, RunConfig, Summary};

fn run(algo: &str, steps: u64, sets: &[&str]) -> Summary {
    run_on("CartPole-v1", algo, steps, sets)
}

fn run_on(env_id: &str, algo: &str, steps: u64, sets: &[&str]) -> Summary {
    let overrides: Vec<_> = sets.iter().map(|s| parse_set(s).unwrap()).collect();
    let env = spec(env_id).unwrap();
    let agent = build(algo, &env, &overrides, steps, 123).unwrap();
    let cfg = RunConfig::new(env_id, algo, steps, 123, steps);
    let s = train(&cfg, agent).unwrap();
    eprintln!("{}", s.final_line(&cfg));
    s
}

/// XuanCe's DQN config with 4 gradient steps per iteration (a quick budget).
const DQN_QUICK: &[&str] = &["gradient_steps=4"];

#[test]
fn dqn_reaches_195_on_cartpole() {
    assert!(run("dqn", 50_000, DQN_QUICK).eval_return_mean >= 195.0);
}

#[test]
fn hi_dqn_reaches_195_on_cartpole() {
    assert!(run("hi-dqn", 50_000, DQN_QUICK).eval_return_mean >= 195.0);
}

#[test]
fn ppo_reaches_195_on_cartpole() {
    assert!(run("ppo", 51_200, &[]).eval_return_mean >= 195.0);
}

#[test]
fn hi_ppo_reaches_195_on_cartpole() {
    assert!(run("hi-ppo", 51_200, &[]).eval_return_mean >= 195.0);
}

/// A2C must show learning: well above the random policy's 22.
#[test]
fn a2c_learns_on_cartpole() {
    assert!(run("a2c", 51_200, &[]).eval_return_mean >= 100.0);
}

// The belief must reach the update. At beta = 1 an HI agent's update is
// driven by the belief alone, so these runs learn, or fail to, only
// through it: an implementation whose update ignored the belief, or
// weighed it with 1 - beta, would learn like its baseline and fail the
// second half of each test. The first half (beta = 0, otherwise the same
// run) shows that the task is learnt in the budget. Thresholds measured
// on seed 123 (the values in each comment); the equation tests in
// src/agent/*/ check the formulas themselves.

/// `--set`s that hold beta at `b` for the whole run.
fn constant_beta(b: f64) -> [String; 2] {
    [format!("beta_start={b}"), format!("beta_end={b}")]
}

/// Acrobot-v1 (random policy about -500, the 500-step limit). The count
/// belief of eq. 3 covers every action the agent took since the start, so
/// on Acrobot it stays close to uniform in every concept; at beta = 1 the
/// target `r + gamma sum_a b(a|c(s')) Q(s', a)` is the value of that
/// near-uniform policy, whose greedy policy does not swing up.
/// Measured: beta = 0 -81.4 (DQN -92.1), beta = 1 -500.0.
#[test]
fn hi_dqn_acrobot_learns_at_beta_0_and_follows_its_belief_at_beta_1() {
    let at = |b: f64| {
        let start = format!("beta_start={b}");
        let end = format!("beta_end={b}");
        run_on(
            "Acrobot-v1",
            "hi-dqn",
            50_000,
            &[DQN_QUICK[0], &start, &end],
        )
        .eval_return_mean
    };
    let (zero, one) = (at(0.0), at(1.0));
    assert!(zero >= -150.0, "beta = 0 should learn Acrobot: {zero}");
    assert!(
        one <= -400.0,
        "beta = 1 should follow the near-uniform belief: {one}"
    );
}

/// CartPole-v1. At beta = 1 the HI-PPO ratio of eq. 8,
/// `(1 - beta) + beta b(a|c(s)) / pi_old(a|s)`, no longer depends on the
/// policy being trained, so the clipped surrogate has no gradient and the
/// greedy policy stays where it started. Measured: beta = 0 500.0,
/// beta = 1 10.8.
#[test]
fn hi_ppo_cartpole_learns_at_beta_0_and_not_at_beta_1() {
    let at = |b: f64| {
        let [start, end] = constant_beta(b);
        run("hi-ppo", 51_200, &[&start, &end]).eval_return_mean
    };
    let (zero, one) = (at(0.0), at(1.0));
    assert!(zero >= 195.0, "beta = 0 should learn CartPole: {zero}");
    assert!(one <= 50.0, "beta = 1 leaves the policy untrained: {one}");
}
