//! TimeLimit semantics (Gymnasium `wrappers/common.py::TimeLimit`).

use hirl::env::{make, Action, CartPoleEnv, Env, MountainCarContinuousEnv, TimeLimit};

#[test]
fn nth_step_truncates_for_every_registered_env() {
    for (id, n) in [
        ("CartPole-v1", 500),
        ("Acrobot-v1", 500),
        ("MountainCar-v0", 200),
        ("MountainCarContinuous-v0", 999),
        ("Pendulum-v1", 200),
    ] {
        let mut env = make(id).unwrap();
        assert_eq!(env.max_episode_steps(), Some(n));
        env.reset(Some(7)).unwrap();
        // MountainCar with no push / no torque never reaches the goal
        let a = match id {
            "CartPole-v1" => None,
            "MountainCar-v0" | "Acrobot-v1" => Some(Action::Discrete(1)),
            _ => Some(Action::Continuous(&[0.0])),
        };
        let Some(a) = a else { continue };
        for t in 1..=n {
            let s = env.step(a).unwrap();
            assert_eq!(s.truncated, t == n, "{id} step {t}");
            assert!(!s.terminated, "{id} step {t}");
        }
    }
}

#[test]
fn cartpole_balanced_is_truncated_at_500() {
    let mut env = make("CartPole-v1").unwrap();
    let mut obs = env.reset(Some(4)).unwrap();
    let mut t = 0;
    loop {
        t += 1;
        let u = 0.1 * obs[0] + 0.5 * obs[1] + 10.0 * obs[2] + 2.0 * obs[3];
        let s = env.step(Action::Discrete(usize::from(u > 0.0))).unwrap();
        if s.done() {
            assert!(s.truncated && !s.terminated);
            break;
        }
        obs = s.obs;
    }
    assert_eq!(t, 500);
}

#[test]
fn terminated_and_truncated_can_both_be_true() {
    // MountainCarContinuous from just below the goal with full throttle
    // terminates on the first step; a limit of 1 truncates that same step.
    let mut env = TimeLimit::new(MountainCarContinuousEnv::new(), 1).unwrap();
    env.reset(Some(0)).unwrap();
    env.set_state(&[0.449, 0.05]).unwrap();
    let s = env.step(Action::Continuous(&[1.0])).unwrap();
    assert!(s.terminated && s.truncated, "{s:?}");
    assert!(s.reward > 99.0);

    // same with CartPole: a state that fails on the next step
    let mut env = TimeLimit::new(CartPoleEnv::new(), 3).unwrap();
    env.reset(Some(0)).unwrap();
    env.set_state(&[2.35, 1.0, 0.0, 0.0]).unwrap();
    let s1 = env.step(Action::Discrete(1)).unwrap();
    assert!(!s1.done());
    let s2 = env.step(Action::Discrete(1)).unwrap();
    assert!(!s2.done());
    let s3 = env.step(Action::Discrete(1)).unwrap();
    assert!(s3.terminated && s3.truncated, "{s3:?}");
}

#[test]
fn reset_and_set_state_restart_the_count() {
    let mut env = TimeLimit::new(CartPoleEnv::new(), 3).unwrap();
    env.reset(Some(0)).unwrap();
    env.step(Action::Discrete(0)).unwrap();
    env.step(Action::Discrete(1)).unwrap();
    assert_eq!(env.elapsed_steps(), 2);
    env.reset(None).unwrap();
    assert_eq!(env.elapsed_steps(), 0);
    env.step(Action::Discrete(0)).unwrap();
    env.set_state(&[0.0; 4]).unwrap();
    assert_eq!(env.elapsed_steps(), 0);
    assert!(!env.step(Action::Discrete(0)).unwrap().truncated);
    assert!(!env.step(Action::Discrete(1)).unwrap().truncated);
    assert!(env.step(Action::Discrete(0)).unwrap().truncated);
}

#[test]
fn failed_steps_do_not_count() {
    let mut env = TimeLimit::new(CartPoleEnv::new(), 2).unwrap();
    env.reset(Some(0)).unwrap();
    assert!(env.step(Action::Discrete(5)).is_err());
    assert_eq!(env.elapsed_steps(), 0);
}
