//! Learning tests: quick budgets, fixed seed 123, thresholds a broken agent
//! misses. CartPole-v1's random policy scores about 22 (SPEC section 10);
//! 195, the threshold here, is the classic "solved" bar of CartPole-v0.
//! HI agents use exactly their baseline's configuration.

use hirl::agent::build;
use hirl::config::parse_set;
use hirl::env::spec;
use hirl::run::{train, RunConfig, Summary};

fn run(algo: &str, steps: u64, sets: &[&str]) -> Summary {
    let overrides: Vec<_> = sets.iter().map(|s| parse_set(s).unwrap()).collect();
    let env = spec("CartPole-v1").unwrap();
    let agent = build(algo, &env, &overrides, steps, 123).unwrap();
    let cfg = RunConfig::new("CartPole-v1", algo, steps, 123, steps);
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
