//! Continuous-action learning tests on Pendulum-v1 with quick budgets and
//! seed 123. The random policy scores about -1195 (SPEC section 10); SB3's
//! SAC reaches about -120 at 10k steps with its defaults. To keep CI short
//! the off-policy agents use [64, 64] networks, the same for HI and
//! baseline; thresholds: -300 for SAC/TD3 and their HI versions,
//! "learning" (above -1000, clear of the random -1195) for DDPG, PPO, A2C.

use hirl::agent::build;
use hirl::config::parse_set;
use hirl::env::spec;
use hirl::run::{train, RunConfig, Summary};

fn run(algo: &str, steps: u64, sets: &[&str]) -> Summary {
    let overrides: Vec<_> = sets.iter().map(|s| parse_set(s).unwrap()).collect();
    let env = spec("Pendulum-v1").unwrap();
    let agent = build(algo, &env, &overrides, steps, 123).unwrap();
    let cfg = RunConfig::new("Pendulum-v1", algo, steps, 123, steps);
    let s = train(&cfg, agent).unwrap();
    eprintln!("{}", s.final_line(&cfg));
    s
}

/// Off-policy quick configuration shared by baseline and HI.
const OFF: &[&str] = &[
    "n_envs=1",
    "net_arch=[64, 64]",
    "critic_arch=[64, 64]",
    "learning_starts=1000",
    "batch_size=128",
];
const HI: &[&str] = &["concept_warmup=1000"];

fn with(a: &[&'static str], b: &[&'static str]) -> Vec<&'static str> {
    a.iter().chain(b).copied().collect()
}

#[test]
fn sac_reaches_minus_300_on_pendulum() {
    assert!(run("sac", 10_000, OFF).eval_return_mean >= -300.0);
}

#[test]
fn hi_sac_reaches_minus_300_on_pendulum() {
    assert!(run("hi-sac", 10_000, &with(OFF, HI)).eval_return_mean >= -300.0);
}

#[test]
fn td3_reaches_minus_300_on_pendulum() {
    assert!(run("td3", 10_000, OFF).eval_return_mean >= -300.0);
}

#[test]
fn hi_td3_reaches_minus_300_on_pendulum() {
    assert!(
        run(
            "hi-td3",
            10_000,
            &with(OFF, &["concept_warmup=1000", "n_concepts=10"])
        )
        .eval_return_mean
            >= -300.0
    );
}

#[test]
fn ddpg_learns_on_pendulum() {
    assert!(run("ddpg", 10_000, OFF).eval_return_mean >= -1000.0);
}

#[test]
fn ppo_learns_on_pendulum() {
    let sets = [
        "n_envs=4",
        "n_steps=512",
        "batch_size=256",
        "n_epochs=10",
        "gamma=0.99",
    ];
    assert!(run("ppo", 60_000, &sets).eval_return_mean >= -1000.0);
}

#[test]
fn a2c_learns_on_pendulum() {
    // XuanCe's MuJoCo A2C horizon (16) and learning rate (7e-4), 16 envs.
    let sets = [
        "n_envs=16",
        "n_steps=16",
        "gamma=0.95",
        "learning_rate=7e-4",
        "ent_coef=0",
        "init_log_std=-0.5",
    ];
    assert!(run("a2c", 300_000, &sets).eval_return_mean >= -1000.0);
}

/// The belief must reach the update: at beta = 1 HI-SAC's actor and
/// temperature losses use `B(.|s)` = the concept's belief Gaussian alone
/// (eq. 12-14), which does not depend on the actor, so the actor it acts
/// with stays untrained; an update that ignored the belief, or weighed it
/// with 1 - beta, would learn like SAC. Beta = 0 (otherwise the same run)
/// shows the task is learnt in the budget. Measured on seed 123: beta = 0
/// -208.5, beta = 1 -1722.6 (below the random policy's -1195).
#[test]
fn hi_sac_pendulum_learns_at_beta_0_and_not_at_beta_1() {
    let at = |b: f64| {
        let start = format!("beta_start={b}");
        let end = format!("beta_end={b}");
        let mut sets: Vec<&str> = with(OFF, HI);
        sets.extend([start.as_str(), end.as_str()]);
        run("hi-sac", 10_000, &sets).eval_return_mean
    };
    let (zero, one) = (at(0.0), at(1.0));
    assert!(zero >= -300.0, "beta = 0 should learn Pendulum: {zero}");
    assert!(one <= -1000.0, "beta = 1 leaves the actor untrained: {one}");
}
