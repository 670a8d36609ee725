//! VecEnv: seeding (seed + i), same-step autoreset with the true final
//! observation, episode statistics.

use hirl::env::{make, Action, Env, VecActions, VecEnv};

#[test]
fn copies_are_seeded_with_seed_plus_index() {
    let mut venv = VecEnv::make("CartPole-v1", 3).unwrap();
    let obs = venv.reset(Some(100)).unwrap();
    assert_eq!(obs.len(), 12);
    for i in 0..3 {
        let mut env = make("CartPole-v1").unwrap();
        let o = env.reset(Some(100 + i as u64)).unwrap();
        assert_eq!(&obs[i * 4..(i + 1) * 4], &o[..], "copy {i}");
    }
}

#[test]
fn autoreset_returns_final_obs_and_next_episode_obs() {
    let n = 2;
    let mut venv = VecEnv::make("CartPole-v1", n).unwrap();
    venv.reset(Some(5)).unwrap();
    // shadow copies stepped by hand
    let mut shadow: Vec<Box<dyn Env>> = (0..n).map(|_| make("CartPole-v1").unwrap()).collect();
    for (i, e) in shadow.iter_mut().enumerate() {
        e.reset(Some(5 + i as u64)).unwrap();
    }
    let mut ends = 0;
    for t in 0..300 {
        let acts: Vec<usize> = (0..n).map(|i| (t + i) % 3 / 2).collect();
        let out = venv.step(VecActions::Discrete(&acts)).unwrap();
        for i in 0..n {
            let s = shadow[i].step(Action::Discrete(acts[i])).unwrap();
            assert_eq!(out.rewards[i], s.reward);
            assert_eq!(out.terminated[i], s.terminated);
            assert_eq!(out.truncated[i], s.truncated);
            if s.done() {
                ends += 1;
                assert_eq!(
                    out.final_obs[i].as_deref(),
                    Some(&s.obs[..]),
                    "true final obs"
                );
                let next = shadow[i].reset(None).unwrap();
                assert_eq!(out.obs_row(i), &next[..], "obs is the reset obs");
                assert_ne!(out.obs_row(i), &s.obs[..]);
            } else {
                assert!(out.final_obs[i].is_none());
                assert_eq!(out.obs_row(i), &s.obs[..]);
            }
        }
    }
    assert!(ends >= 4, "only {ends} episode ends");
}

#[test]
fn episode_returns_and_lengths_are_tracked() {
    let mut venv = VecEnv::make("MountainCar-v0", 2).unwrap();
    venv.reset(Some(0)).unwrap();
    let mut records = Vec::new();
    for _ in 0..400 {
        let out = venv.step(VecActions::Discrete(&[1, 1])).unwrap();
        records.extend(out.episodes);
    }
    // doing nothing never reaches the goal: every episode is 200 steps of -1
    assert_eq!(records.len(), 4);
    for r in &records {
        assert_eq!(r.len, 200);
        assert_eq!(r.ret, -200.0);
        assert!(!r.terminated);
    }
    assert_eq!(venv.episodes_done(), 4);
}

#[test]
fn truncated_final_obs_allows_bootstrapping() {
    let mut venv = VecEnv::make("Pendulum-v1", 1).unwrap();
    venv.reset(Some(9)).unwrap();
    let mut last = Vec::new();
    for t in 1..=200 {
        let out = venv.step(VecActions::Continuous(&[0.0])).unwrap();
        if t < 200 {
            last = out.obs.clone();
            assert!(!out.truncated[0]);
        } else {
            assert!(out.truncated[0] && !out.terminated[0]);
            let f = out.final_obs[0].clone().unwrap();
            // the final obs continues the trajectory (|d theta_dot| small)
            assert!((f[2] - last[2]).abs() < 1.0);
            assert_ne!(f, out.obs);
        }
    }
}

#[test]
fn continuous_actions_are_split_per_copy_and_checked() {
    let mut venv = VecEnv::make("Pendulum-v1", 2).unwrap();
    venv.reset(Some(1)).unwrap();
    assert!(venv.step(VecActions::Continuous(&[0.0])).is_err());
    assert!(venv.step(VecActions::Discrete(&[0, 0])).is_err());
    let mut a = make("Pendulum-v1").unwrap();
    let mut b = make("Pendulum-v1").unwrap();
    a.reset(Some(1)).unwrap();
    b.reset(Some(2)).unwrap();
    let out = venv.step(VecActions::Continuous(&[1.5, -0.5])).unwrap();
    assert_eq!(
        out.obs_row(0),
        &a.step(Action::Continuous(&[1.5])).unwrap().obs[..]
    );
    assert_eq!(
        out.obs_row(1),
        &b.step(Action::Continuous(&[-0.5])).unwrap().obs[..]
    );
}

#[test]
fn zero_copies_and_step_before_reset_are_errors() {
    assert!(VecEnv::make("CartPole-v1", 0).is_err());
    let mut venv = VecEnv::make("CartPole-v1", 2).unwrap();
    assert!(venv.step(VecActions::Discrete(&[0, 1])).is_err());
    assert!(venv.reset(Some(u64::MAX)).is_err());
}
