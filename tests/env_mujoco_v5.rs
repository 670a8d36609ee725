//! The MuJoCo v5 tasks beyond the golden replays: Gymnasium's registrations
//! (ids, time limits, reward thresholds), spaces, the order and action
//! errors, `set_state`, and the checkpoint contract (RNG before a reset plus
//! replayed actions restore an env). Needs `scripts/setup-mujoco.sh`: listed
//! as ignored without it, failing under `HIRL_REQUIRE_SETUP=1`.

use hirl::env::backends;
use hirl::env::tasks::mujoco;
use hirl::env::{Action, Env, EnvError, TimeLimit};

fn ready() -> bool {
    match backends::mujoco::available() {
        Ok(()) => true,
        Err(e) => {
            assert!(
                std::env::var("HIRL_REQUIRE_SETUP").as_deref() != Ok("1"),
                "HIRL_REQUIRE_SETUP=1 but {e}"
            );
            eprintln!("skipped: {e}");
            false
        }
    }
}

fn make(id: &str) -> Box<dyn Env> {
    let r = mujoco::REGISTRATIONS
        .iter()
        .find(|r| r.id == id)
        .expect("v5 id");
    r.make_unlimited().expect("make")
}

/// A deterministic action in the box.
fn action(env: &dyn Env, t: usize) -> Vec<f32> {
    let n = env.action_space().dim();
    (0..n)
        .map(|i| (((t * 7 + i * 3) % 11) as f32 / 5.0 - 1.0) * 0.4)
        .collect()
}

#[test]
fn registrations_are_gymnasiums() {
    let want: [(&str, usize, Option<f64>, usize, usize); 11] = [
        ("InvertedPendulum-v5", 1000, Some(950.0), 4, 1),
        ("InvertedDoublePendulum-v5", 1000, Some(9100.0), 9, 1),
        ("Reacher-v5", 50, Some(-3.75), 10, 2),
        ("Swimmer-v5", 1000, Some(360.0), 8, 2),
        ("Hopper-v5", 1000, Some(3800.0), 11, 3),
        ("HalfCheetah-v5", 1000, Some(4800.0), 17, 6),
        ("Walker2d-v5", 1000, None, 17, 6),
        ("Ant-v5", 1000, Some(6000.0), 105, 8),
        ("Pusher-v5", 100, Some(0.0), 23, 7),
        ("Humanoid-v5", 1000, None, 348, 17),
        ("HumanoidStandup-v5", 1000, None, 348, 17),
    ];
    for (r, w) in mujoco::REGISTRATIONS.iter().zip(&want) {
        assert_eq!(
            (r.id, r.max_episode_steps, r.reward_threshold),
            (w.0, Some(w.1), w.2)
        );
    }
    if !ready() {
        return;
    }
    for (id, _, _, obs, act) in want {
        let env = make(id);
        assert_eq!(env.id(), id);
        assert_eq!(env.observation_space().dim(), obs, "{id}");
        assert_eq!(env.action_space().dim(), act, "{id}");
    }
}

#[cfg_attr(not(hirl_mujoco), ignore = "needs scripts/setup-mujoco.sh")]
#[test]
fn order_and_action_errors() {
    if !ready() {
        return;
    }
    let mut env = make("Hopper-v5");
    assert!(matches!(
        env.step(Action::Continuous(&[0.0; 3])),
        Err(EnvError::ResetNeeded { .. })
    ));
    env.reset(Some(0)).expect("reset");
    assert!(matches!(
        env.step(Action::Continuous(&[0.0; 2])),
        Err(EnvError::ActionLength { .. })
    ));
    assert!(matches!(
        env.step(Action::Continuous(&[0.0, f32::NAN, 0.0])),
        Err(EnvError::NanAction { index: 1, .. })
    ));
    assert!(matches!(
        env.step(Action::Discrete(0)),
        Err(EnvError::ActionKind { .. })
    ));
    // a falling hopper terminates, and stepping on is an error
    let mut ended = false;
    for _ in 0..1000 {
        if env
            .step(Action::Continuous(&[1.0, -1.0, 1.0]))
            .expect("step")
            .terminated
        {
            ended = true;
            break;
        }
    }
    assert!(ended, "the hopper did not fall");
    assert!(matches!(
        env.step(Action::Continuous(&[0.0; 3])),
        Err(EnvError::EpisodeEnded { .. })
    ));
}

#[cfg_attr(not(hirl_mujoco), ignore = "needs scripts/setup-mujoco.sh")]
#[test]
fn time_limit_truncates_reacher_at_50() {
    if !ready() {
        return;
    }
    let mut env = TimeLimit::new(make("Reacher-v5"), 50).expect("limit");
    env.reset(Some(1)).expect("reset");
    for t in 1..=50 {
        let a = action(&env, t);
        let s = env.step(Action::Continuous(&a)).expect("step");
        assert_eq!(s.truncated, t == 50);
        assert!(!s.terminated);
    }
}

#[cfg_attr(not(hirl_mujoco), ignore = "needs scripts/setup-mujoco.sh")]
#[test]
fn set_state_reproduces_a_state_and_its_future() {
    if !ready() {
        return;
    }
    for r in &mujoco::REGISTRATIONS {
        let mut a = r.make_unlimited().expect("make");
        let mut b = r.make_unlimited().expect("make");
        let obs0 = a.reset(Some(5)).expect("reset");
        let state = a.state().expect("state");
        assert_eq!(b.set_state(&state).expect("set_state"), obs0, "{}", r.id);
        for t in 0..20 {
            let act = action(a.as_ref(), t);
            let sa = a.step(Action::Continuous(&act)).expect("step");
            let sb = b.step(Action::Continuous(&act)).expect("step");
            assert_eq!(sa, sb, "{} step {t}", r.id);
            if sa.done() {
                break;
            }
        }
        assert!(b.set_state(&state[1..]).is_err());
    }
}

#[cfg_attr(not(hirl_mujoco), ignore = "needs scripts/setup-mujoco.sh")]
#[test]
fn rng_state_and_replayed_actions_restore_an_env() {
    if !ready() {
        return;
    }
    for id in ["HalfCheetah-v5", "Reacher-v5", "Ant-v5"] {
        let mut a = make(id);
        assert!(a.rng_state().expect("rng").is_none());
        a.reset(Some(9)).expect("reset");
        for t in 0..5 {
            let act = action(a.as_ref(), t);
            a.step(Action::Continuous(&act)).expect("step");
        }
        // checkpoint: the RNG before the next episode's reset
        let rng = a.rng_state().expect("rng");
        let mut b = make(id);
        b.set_rng_state(rng).expect("set rng");
        assert_eq!(
            a.reset(None).expect("reset"),
            b.reset(None).expect("reset"),
            "{id}"
        );
        for t in 0..30 {
            let act = action(a.as_ref(), t);
            let sa = a.step(Action::Continuous(&act)).expect("step");
            let sb = b.step(Action::Continuous(&act)).expect("step");
            assert_eq!(sa, sb, "{id} step {t}");
            assert_eq!(a.state(), b.state());
            if sa.done() {
                break;
            }
        }
    }
}
