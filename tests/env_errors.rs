//! Error cases of the Env interface and registry.

use hirl::env::{make, Action, CartPoleEnv, Env, EnvError, Physics, TimeLimit};

/// `step` before `reset` is `ResetNeeded` on every registered id whose
/// simulator needs `physics`'s set-up (`Physics::Native`: none).
fn step_before_reset_fails_where_the_set_up_is(physics: Physics) {
    let setup = physics.setup_script();
    let ids: Vec<&str> = hirl::env::ids()
        .into_iter()
        .filter(|id| hirl::env::setup_script(id) == setup)
        .collect();
    assert!(!ids.is_empty(), "no id needs {setup:?}");
    for id in ids {
        let mut env = make(id).unwrap_or_else(|e| panic!("{id}: {e}"));
        let a = if env.action_space().is_discrete() {
            Action::Discrete(0)
        } else {
            Action::Continuous(&[0.0])
        };
        let e = env.step(a).unwrap_err();
        assert!(matches!(e, EnvError::ResetNeeded { .. }), "{id}: {e}");
    }
}

#[test]
fn step_before_reset_is_an_error() {
    step_before_reset_fails_where_the_set_up_is(Physics::Native);
}

#[cfg_attr(not(hirl_python), ignore = "needs scripts/setup-python-envs.sh")]
#[test]
fn step_before_reset_is_an_error_on_the_bridged_ids() {
    step_before_reset_fails_where_the_set_up_is(Physics::Gymnasium("gym"));
}

#[cfg_attr(not(hirl_mujoco), ignore = "needs scripts/setup-mujoco.sh")]
#[test]
fn step_before_reset_is_an_error_on_the_mujoco_ids() {
    step_before_reset_fails_where_the_set_up_is(Physics::Mujoco);
}

#[cfg_attr(
    not(feature = "box2d"),
    ignore = "needs scripts/setup-box2d.sh and a build with --features box2d"
)]
#[test]
fn step_before_reset_is_an_error_on_the_box2d_ids() {
    step_before_reset_fails_where_the_set_up_is(Physics::Box2d);
}

#[test]
fn step_after_termination_is_an_error_until_reset() {
    let mut env = make("CartPole-v1").unwrap();
    env.reset(Some(0)).unwrap();
    let mut n = 0;
    loop {
        n += 1;
        let s = env.step(Action::Discrete(1)).unwrap();
        if s.done() {
            assert!(s.terminated && !s.truncated);
            break;
        }
    }
    assert!(n < 100, "pushing right must tip the pole quickly");
    let e = env.step(Action::Discrete(1)).unwrap_err();
    assert!(
        matches!(
            e,
            EnvError::EpisodeEnded {
                terminated: true,
                ..
            }
        ),
        "{e}"
    );
    env.reset(None).unwrap();
    assert!(env.step(Action::Discrete(0)).is_ok());
}

#[test]
fn step_after_truncation_is_an_error() {
    let mut env = TimeLimit::new(CartPoleEnv::new(), 2).unwrap();
    env.reset(Some(1)).unwrap();
    env.step(Action::Discrete(0)).unwrap();
    assert!(env.step(Action::Discrete(1)).unwrap().truncated);
    let e = env.step(Action::Discrete(0)).unwrap_err();
    assert!(
        matches!(
            e,
            EnvError::EpisodeEnded {
                truncated: true,
                ..
            }
        ),
        "{e}"
    );
}

#[test]
fn discrete_action_out_of_range_names_the_allowed_values() {
    let mut env = make("Acrobot-v1").unwrap();
    env.reset(Some(0)).unwrap();
    let e = env.step(Action::Discrete(3)).unwrap_err();
    assert!(matches!(
        e,
        EnvError::ActionOutOfRange {
            action: 3,
            n: 3,
            ..
        }
    ));
    assert!(e.to_string().contains("0..3"), "{e}");
    // a rejected action does not advance the env
    let before = env.state().unwrap();
    assert!(env.step(Action::Discrete(7)).is_err());
    assert_eq!(env.state().unwrap(), before);
    assert!(env.step(Action::Discrete(2)).is_ok());
}

#[test]
fn wrong_action_kind_length_and_nan_are_errors() {
    let mut cp = make("CartPole-v1").unwrap();
    cp.reset(Some(0)).unwrap();
    assert!(matches!(
        cp.step(Action::Continuous(&[1.0])).unwrap_err(),
        EnvError::ActionKind {
            expected: "discrete",
            ..
        }
    ));
    let mut pe = make("Pendulum-v1").unwrap();
    pe.reset(Some(0)).unwrap();
    assert!(matches!(
        pe.step(Action::Discrete(0)).unwrap_err(),
        EnvError::ActionKind {
            expected: "continuous",
            ..
        }
    ));
    assert!(matches!(
        pe.step(Action::Continuous(&[0.1, 0.2])).unwrap_err(),
        EnvError::ActionLength {
            got: 2,
            expected: 1,
            ..
        }
    ));
    assert!(matches!(
        pe.step(Action::Continuous(&[])).unwrap_err(),
        EnvError::ActionLength {
            got: 0,
            expected: 1,
            ..
        }
    ));
    assert!(matches!(
        pe.step(Action::Continuous(&[f32::NAN])).unwrap_err(),
        EnvError::NanAction { index: 0, .. }
    ));
    // still usable afterwards
    assert!(pe.step(Action::Continuous(&[0.5])).is_ok());
}

#[test]
fn unknown_id_lists_the_known_ids() {
    let e = make("CartPole-v0").unwrap_err();
    let msg = e.to_string();
    for id in hirl::env::ids() {
        assert!(msg.contains(id), "{msg}");
    }
    assert!(hirl::env::spec("Nope").is_err());
}

#[test]
fn zero_time_limit_and_bad_buffers_are_rejected() {
    assert!(TimeLimit::new(CartPoleEnv::new(), 0).is_err());
    let mut env = make("CartPole-v1").unwrap();
    let mut small = [0.0f32; 3];
    assert!(matches!(
        env.reset_into(Some(0), &mut small).unwrap_err(),
        EnvError::BufferLength {
            got: 3,
            expected: 4,
            ..
        }
    ));
    let mut env = make("Pendulum-v1").unwrap();
    assert!(env.set_state(&[0.0]).is_err());
    assert!(env.set_state(&[f64::NAN, 0.0]).is_err());
}
